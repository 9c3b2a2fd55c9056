"""Tests of sim_core/rod: the elastic rod reference (params, energy, solver, push)."""
