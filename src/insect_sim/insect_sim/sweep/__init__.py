"""Parameter sweeps on Dask: the task a worker runs (task), the scheduler side (runner) and the result files (results)."""
