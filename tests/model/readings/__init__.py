"""Tests of sim_core/model/readings: the engine registry, plans and kernels of each reading."""
