"""Running protocols: jobs in worker processes, records committed to the store as they finish."""
