"""Tests of sim_core/studies: metrics, planning, fitting, sweeps, comparison, budget, engine choice."""
