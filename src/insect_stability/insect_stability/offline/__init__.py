"""Offline analysis of a recorded run (pure: records in, results out)."""
