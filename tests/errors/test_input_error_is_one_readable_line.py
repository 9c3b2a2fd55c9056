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


def test_lookups_that_fail_name_what_was_looked_up() -> None:
    import numpy as np
    import pytest

    from sim_core.model.chain import ChainState, RobotSlice
    from sim_core.studies.metrics import combine

    state = ChainState(
        np.zeros((3, 2)),
        np.array([4.0, np.nan, np.nan]),
        np.zeros(3, dtype=bool),
        [RobotSlice("two", 0, 2), RobotSlice("one", 2, 1)],
    )
    with pytest.raises(IndexError, match=r"^7$"):
        state.robot_of(7)
    # A two-point robot is as long as its one spring; a one-point robot has no length.
    assert state.robot_lengths_um() == {"two": 4.0, "one": 0.0}
    with pytest.raises(ValueError, match="no distances to combine"):
        combine({})


def test_a_material_has_only_its_own_fields() -> None:
    import pytest

    from sim_core.model.params import MATERIAL_FIELDS, Material

    with pytest.raises(KeyError, match="colour"):
        Material(**dict.fromkeys(MATERIAL_FIELDS, 1.0))["colour"]
