"""Experiments: each runs simulations, tabulates and plots (thin callers of sim.simulate)."""
