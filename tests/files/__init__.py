"""Tests of sim_core/files: scene files, CSV readers, user files, atomic writes, JSON error text."""
