"""The one error for bad input: its parts stay readable and its message is one line."""

from __future__ import annotations

from sim_core.errors import InputError


def test_input_error_keeps_its_parts_and_joins_them_on_one_line() -> None:
    expected = "expected 0 < alpha <= 1,\n  got 2"
    err = InputError("scene.json", "model.alpha", expected)
    assert (err.where, err.field, err.expected) == ("scene.json", "model.alpha", expected)
    assert str(err) == "scene.json: model.alpha: expected 0 < alpha <= 1, got 2"
    no_field = InputError("track.csv line 3", "", "expected two numbers")
    assert str(no_field) == "track.csv line 3: expected two numbers"


def test_a_fault_found_without_its_file_is_reported_at_the_file() -> None:
    fault = InputError("", "alpha", "expected 0 < alpha <= 1, got 2")
    assert str(fault) == "alpha: expected 0 < alpha <= 1, got 2"
    assert str(fault.at("scene.json")) == "scene.json: alpha: expected 0 < alpha <= 1, got 2"
    assert str(fault.at("scene.json", "model.")) == "scene.json: model.alpha: expected 0 < alpha <= 1, got 2"
