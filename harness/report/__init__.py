"""Metrics, statistics, tables, plots and the report writer; they read stored TrialRecords only.

Nothing here runs a simulation, and importing the package imports none of its modules (matplotlib
in particular is imported only inside the plotting functions).
"""
