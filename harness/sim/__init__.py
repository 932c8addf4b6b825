"""Simulation settings and run-time checks shared by every MuJoCo model the harness builds."""
