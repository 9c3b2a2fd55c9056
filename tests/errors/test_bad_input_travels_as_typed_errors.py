"""Bad input travels as typed errors (where, field, expected), never as strings parsed back."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest

from sim_core.errors import InputError, ParamError
from sim_core.files.scene import load_scene
from sim_core.model.params import Material, ModelParams
from tests.conftest import SCENES


def test_model_params_name_the_field_where_the_fault_is_found() -> None:
    with pytest.raises(ParamError) as err:
        ModelParams(alpha=1.5)
    assert (err.value.where, err.value.field) == ("", "alpha")
    assert err.value.expected == "expected 0 < alpha <= 1, got 1.5"
    assert str(err.value) == "alpha: expected 0 < alpha <= 1, got 1.5"
    assert isinstance(err.value, ValueError)  # value checks that catch ValueError still see it


def test_at_reports_the_same_fault_at_a_file_and_field_prefix() -> None:
    moved = InputError("", "alpha", "expected 0 < alpha <= 1").at("scene.json", "model.")
    assert (moved.where, moved.field) == ("scene.json", "model.alpha")
    assert str(moved) == "scene.json: model.alpha: expected 0 < alpha <= 1"


def test_input_error_crosses_a_process_boundary_intact() -> None:
    err = pickle.loads(pickle.dumps(InputError("a.json", "pushes[0].stress", "a free point")))
    assert type(err) is InputError
    assert (err.where, err.field, err.expected) == ("a.json", "pushes[0].stress", "a free point")


def test_a_scene_file_model_error_names_file_and_model_field(tmp_path: Path) -> None:
    data = json.loads((SCENES / "fig2a.json").read_text())
    data["model"]["threshold"] = 1e9
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as err:
        load_scene(path)
    assert err.value.where == str(path) and err.value.field == "model.threshold"


def test_material_is_typed_and_reads_as_the_file_fields() -> None:
    m = Material(youngs_modulus_pa=60e9, poisson_ratio=0.3, density_kg_per_m3=1000.0, area_um2=100.0)
    # alpha = E / (2 (1 + nu)) * dt^2 / (2 A l rho), A and l in m: worked out by hand.
    by_hand = 60e9 / 2.6 * 0.1**2 / (2 * 100e-12 * 5e-6 * 1000.0)
    assert m.alpha(5.0, 0.1) == pytest.approx(by_hand, rel=1e-12)
    assert dict(m) == {
        "youngs_modulus_pa": 60e9,
        "poisson_ratio": 0.3,
        "density_kg_per_m3": 1000.0,
        "area_um2": 100.0,
    }
    with pytest.raises(AttributeError):
        m.area_um2 = 1.0  # type: ignore[misc]
