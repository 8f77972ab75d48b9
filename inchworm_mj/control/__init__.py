"""Closed-loop control of the crawler: PID law, tuning procedure, metrics, and the loop glue."""
