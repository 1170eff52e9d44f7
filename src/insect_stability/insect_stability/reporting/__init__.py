"""The markdown report and its plots."""
