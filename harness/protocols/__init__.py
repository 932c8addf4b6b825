"""Evaluation protocols: pure functions from (protocol, object set, seed) to the list of scene tasks."""
