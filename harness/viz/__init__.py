"""Visualisation: contact sheets of object sets; rerun recordings of trials (later)."""
