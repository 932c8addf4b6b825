"""Simulated training and evaluation data: scenes observed as the benchmark observes them, labelled."""
