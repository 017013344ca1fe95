"""Experiments: thin compositions of the simulator and the onboard stack that report."""
