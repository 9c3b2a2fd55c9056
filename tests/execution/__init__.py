"""Tests of sim_core/execution: the local pool, Dask and their workers."""
