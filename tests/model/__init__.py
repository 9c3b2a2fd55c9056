"""Tests of sim_core/model: chain, path, roles, params, specs, push, runner."""
