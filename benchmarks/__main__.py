"""`python -m benchmarks`: the whole speed and scale suite (benchmarks/suite.py)."""

from benchmarks.suite import main

main()
