"""Tests of sim_core/errors.py: the typed errors and the one line a user reads."""
