"""Benchmarks that print figures (insect-hover bench)."""
