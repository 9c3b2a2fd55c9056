"""The scene's ``model.rod`` block: every bad value is one line naming the field and the
expected value, every edge value is accepted, and the resolved values (``summary``, the
block written back by ``to_dict``) are the ones worked out by hand.

The expected lines are written out in full: they are what a user reads.
"""

from __future__ import annotations

import json
import math

import pytest

from sim_core.errors import InputError
from sim_core.files.scene import scene_from_text
from sim_core.rod.params import (
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_REGULARISATION_UM,
    DEFAULT_TOLERANCE_UM,
    GRAVITY_M_PER_S2,
    RodInputError,
    RodParams,
    rod_from_dict,
)
from tests.builders import scene_dict

EI = {"bending_stiffness_nN_um2": 1000.0}
FIELDS = (
    "bending_stiffness_nN_um2, youngs_modulus_pa, cross_section, stretch_stiffness_nN, friction_law, "
    "mu, normal_load_nN_per_um, density_kg_per_m3, regularisation_um, max_iterations, tolerance_um"
)
RECT = {"width_um": 4.0, "thickness_um": 2.0}
EIF = "model.rod.bending_stiffness_nN_um2"


def scene_text(rod: object) -> str:
    """A one-robot scene under the rod reading with the block ``rod``."""
    return json.dumps(
        scene_dict(
            [{"polyline_um": [[0, 0], [20, 0]]}],
            [{"stress": [{"index": 0, "path_um": [[0, 5]]}]}],
            model={"reading": "rod", "rod": rod},
        )
    )


def error_line(rod: object) -> str:
    with pytest.raises(InputError) as err:
        scene_from_text(scene_text(rod), "s.json")
    return str(err.value)


BAD = [
    ([1, 2], "model.rod: expected an object, got list"),
    ({**EI, "EI": 1.0}, f"model.rod.EI: unknown field; expected one of {FIELDS}"),
    ({}, "model.rod.bending_stiffness_nN_um2: expected exactly one of bending_stiffness_nN_um2 or "
     "youngs_modulus_pa (with cross_section)"),
    ({**EI, "youngs_modulus_pa": 1e6, "cross_section": RECT},
     "model.rod.bending_stiffness_nN_um2: expected exactly one of bending_stiffness_nN_um2 or "
     "youngs_modulus_pa (with cross_section)"),
    ({"bending_stiffness_nN_um2": "1000"},
     "model.rod.bending_stiffness_nN_um2: expected a number, got str '1000'"),
    ({"bending_stiffness_nN_um2": True}, f"{EIF}: expected a number, got bool True"),
    ({"bending_stiffness_nN_um2": 0}, "model.rod.bending_stiffness_nN_um2: expected EI > 0 (nN um^2), got 0"),
    ({"bending_stiffness_nN_um2": 1e31}, f"{EIF}: expected at most 1e+30, got 1e+31"),
    ({"youngs_modulus_pa": -2.0, "cross_section": RECT},
     "model.rod.youngs_modulus_pa: expected E > 0 (Pa), got -2.0"),
    ({"youngs_modulus_pa": 1e6}, "model.rod.cross_section: required with youngs_modulus_pa"),
    ({"youngs_modulus_pa": 1e6, "cross_section": [4, 2]},
     "model.rod.cross_section: expected an object {width_um, thickness_um} or {diameter_um}"),
    ({"youngs_modulus_pa": 1e6, "cross_section": {"width_um": 4, "height_um": 2}},
     "model.rod.cross_section.height_um: unknown field; expected one of width_um, thickness_um, diameter_um"),
    ({"youngs_modulus_pa": 1e6, "cross_section": {"diameter_um": 4, "width_um": 2}},
     "model.rod.cross_section: expected either diameter_um or width_um and thickness_um"),
    ({"youngs_modulus_pa": 1e6, "cross_section": {"thickness_um": 2}},
     "model.rod.cross_section.width_um: required field is missing"),
    ({"youngs_modulus_pa": 1e6, "cross_section": {"width_um": 4}},
     "model.rod.cross_section.thickness_um: required field is missing"),
    ({"youngs_modulus_pa": 1e6, "cross_section": {"diameter_um": 0}},
     "model.rod.cross_section.diameter_um: expected a number > 0, got 0"),
    ({"youngs_modulus_pa": 1e6, "cross_section": {"width_um": 0.0, "thickness_um": 2}},
     "model.rod.cross_section.width_um: expected a number > 0, got 0.0"),
    ({"youngs_modulus_pa": 1e6, "cross_section": {"width_um": 4, "thickness_um": -1}},
     "model.rod.cross_section.thickness_um: expected a number > 0, got -1"),
    ({"youngs_modulus_pa": 1e6, "cross_section": {"diameter_um": "4"}},
     "model.rod.cross_section.diameter_um: expected a number, got str '4'"),
    ({**EI, "stretch_stiffness_nN": 0}, "model.rod.stretch_stiffness_nN: expected a number > 0, got 0"),
    ({**EI, "friction_law": "viscous"}, "model.rod.friction_law: expected one of coulomb, got 'viscous'"),
    ({**EI, "mu": -0.1, "normal_load_nN_per_um": 1.0},
     "model.rod.mu: expected a friction coefficient >= 0, got -0.1"),
    ({**EI, "mu": 0.1}, "model.rod.normal_load_nN_per_um: required with mu > 0 (or density_kg_per_m3)"),
    ({**EI, "mu": 0.1, "normal_load_nN_per_um": 1.0, "density_kg_per_m3": 1000.0, "cross_section": RECT},
     "model.rod.normal_load_nN_per_um: give either normal_load_nN_per_um or density_kg_per_m3"),
    ({**EI, "mu": 0.1, "normal_load_nN_per_um": -1e-9},
     "model.rod.normal_load_nN_per_um: expected a load per length >= 0 (nN/um), got -1e-09"),
    ({**EI, "mu": 0.1, "density_kg_per_m3": -1.0, "cross_section": RECT},
     "model.rod.density_kg_per_m3: expected a number >= 0, got -1.0"),
    ({**EI, "mu": 0.1, "density_kg_per_m3": 1000.0},
     "model.rod.cross_section: required with density_kg_per_m3 (the weight is rho g A)"),
    ({**EI, "regularisation_um": 0.0}, "model.rod.regularisation_um: expected a number > 0, got 0.0"),
    ({**EI, "tolerance_um": -1e-8}, "model.rod.tolerance_um: expected a number > 0, got -1e-08"),
    ({**EI, "max_iterations": 0}, "model.rod.max_iterations: expected an integer 1..100000, got 0"),
    ({**EI, "max_iterations": 100001}, "model.rod.max_iterations: expected an integer 1..100000, got 100001"),
    ({**EI, "max_iterations": 2.5}, "model.rod.max_iterations: expected an integer 1..100000, got 2.5"),
    ({**EI, "max_iterations": True}, "model.rod.max_iterations: expected an integer 1..100000, got True"),
    ({**EI, "max_iterations": "200"}, "model.rod.max_iterations: expected an integer 1..100000, got '200'"),
]  # fmt: skip


@pytest.mark.parametrize(("rod", "line"), BAD)
def test_a_bad_rod_block_is_one_line_naming_the_field_and_the_expected_value(rod, line):
    assert error_line(rod) == f"s.json: {line}"


def test_non_finite_numbers_are_refused_by_name():
    """JSON has no NaN, but a library caller can pass one: refused as not finite."""
    with pytest.raises(RodInputError) as err:
        rod_from_dict({"bending_stiffness_nN_um2": math.nan})
    assert err.value.field == "bending_stiffness_nN_um2"
    assert err.value.expected == "expected a finite number, got nan"
    with pytest.raises(RodInputError) as err:
        rod_from_dict({**EI, "mu": math.inf, "normal_load_nN_per_um": 1.0})
    assert (err.value.field, err.value.expected) == ("mu", "expected a finite number, got inf")


def test_the_library_error_reads_field_then_expected():
    """A caller of rod_from_dict (not through a scene) gets the same one line, field first."""
    with pytest.raises(RodInputError) as err:
        rod_from_dict({**EI, "mu": 0.1})
    assert str(err.value) == "normal_load_nN_per_um: required with mu > 0 (or density_kg_per_m3)"
    assert isinstance(err.value, ValueError)
    # The block itself is not an object: the field is the empty path (a str, as callers
    # prefix it), so the line reads just the expected value after the file name.
    with pytest.raises(RodInputError) as err:
        rod_from_dict([1, 2])
    assert (err.value.field, err.value.expected) == ("", "expected an object, got list")


def test_edge_values_are_accepted():
    """mu = 0 needs no load, a zero load and zero density are allowed, 1e30 is the largest
    number, max_iterations 1 and 100000 are the ends, 7.0 counts as the integer 7."""
    assert rod_from_dict({**EI, "mu": 0}).friction_per_length == 0.0
    assert rod_from_dict({**EI, "mu": 0.5, "normal_load_nN_per_um": 0}).friction_per_length == 0.0
    dense = rod_from_dict({**EI, "mu": 0.5, "density_kg_per_m3": 0, "cross_section": RECT})
    assert dense.normal_load == 0.0
    assert rod_from_dict({"bending_stiffness_nN_um2": 1e30}).bending_stiffness == 1e30
    assert rod_from_dict({"bending_stiffness_nN_um2": 5e-324}).bending_stiffness == 5e-324
    assert rod_from_dict({**EI, "max_iterations": 1}).max_iterations == 1
    assert rod_from_dict({**EI, "max_iterations": 100000}).max_iterations == 100000
    seven = rod_from_dict({**EI, "max_iterations": 7.0}).max_iterations
    assert seven == 7 and type(seven) is int
    assert rod_from_dict({**EI, "friction_law": "coulomb"}).friction_law == "coulomb"


def test_defaults_of_an_ei_only_block():
    rod = rod_from_dict(EI)
    assert rod.bending_stiffness == 1000.0
    assert rod.stretch_stiffness is None
    assert (rod.friction_law, rod.mu, rod.normal_load) == ("coulomb", 0.0, 0.0)
    assert rod.regularisation_um == DEFAULT_REGULARISATION_UM == 1e-3
    assert rod.tolerance_um == DEFAULT_TOLERANCE_UM == 1e-8
    assert rod.max_iterations == DEFAULT_MAX_ITERATIONS == 200


def test_given_solver_settings_are_kept():
    rod = rod_from_dict({**EI, "regularisation_um": 0.01, "tolerance_um": 1e-6, "max_iterations": 50})
    assert (rod.regularisation_um, rod.tolerance_um, rod.max_iterations) == (0.01, 1e-6, 50)


# ---- material routes, by hand


def test_rectangle_bends_about_the_substrate_normal():
    """w = 4, t = 2 um, E = 2e6 Pa: I = t w^3 / 12 = 32/3 um^4, A = 8 um^2, so
    EI = 2e6 * 32/3 * 1e-3 = 21333.3 nN um^2 and EA = 2e6 * 8 * 1e-3 = 16000 nN."""
    rod = rod_from_dict({"youngs_modulus_pa": 2e6, "cross_section": RECT})
    assert rod.bending_stiffness == pytest.approx(64000.0 / 3.0, rel=1e-12)
    assert rod.stretch_stiffness == pytest.approx(16000.0, rel=1e-12)


def test_disc_cross_section():
    """d = 2 um, E = 1e6 Pa: I = pi d^4 / 64 = pi / 4 um^4, A = pi um^2:
    EI = 1e6 * pi/4 * 1e-3 = 250 pi nN um^2, EA = 1000 pi nN."""
    rod = rod_from_dict({"youngs_modulus_pa": 1e6, "cross_section": {"diameter_um": 2.0}})
    assert rod.bending_stiffness == pytest.approx(250.0 * math.pi, rel=1e-12)
    assert rod.stretch_stiffness == pytest.approx(1000.0 * math.pi, rel=1e-12)


def test_given_stretch_stiffness_overrides_the_material_one():
    rod = rod_from_dict({"youngs_modulus_pa": 2e6, "cross_section": RECT, "stretch_stiffness_nN": 5.0})
    assert rod.stretch_stiffness == 5.0
    assert rod.stretch_for(100.0) == 5.0


def test_density_load_of_a_rectangle():
    """rho = 2000 kg/m^3, A = 8 um^2: q = 2000 * 9.81 * 8 * 1e-9 = 1.5696e-4 nN/um."""
    rod = rod_from_dict({**EI, "mu": 0.5, "density_kg_per_m3": 2000.0, "cross_section": RECT})
    assert GRAVITY_M_PER_S2 == 9.81
    assert rod.normal_load == pytest.approx(1.5696e-4, rel=1e-12)
    assert rod.friction_per_length == pytest.approx(0.5 * 1.5696e-4, rel=1e-12)


def test_default_stretch_stiffness_is_1e5_times_the_largest_force_scale():
    """EI = 1000, f = 1 nN/um: at L = 100 um, f L = 100 > EI / L^2 = 0.1, EA = 1e7 nN; at
    L = 5 um, EI / L^2 = 40 > f L = 5, EA = 4e6 nN; without friction EI / L^2 alone."""
    rod = rod_from_dict({**EI, "mu": 0.5, "normal_load_nN_per_um": 2.0})
    assert rod.stretch_for(100.0) == pytest.approx(1e7, rel=1e-12)
    assert rod.stretch_for(5.0) == pytest.approx(4e6, rel=1e-12)
    assert rod_from_dict(EI).stretch_for(100.0) == pytest.approx(1e4, rel=1e-12)


# ---- what result files say


def test_summary_holds_the_resolved_values():
    """EI = 1000 nN um^2, f = mu q = 0.5 * 2 = 1 nN/um: bending length (EI/f)^(1/3) = 10 um."""
    rod = rod_from_dict({**EI, "mu": 0.5, "normal_load_nN_per_um": 2.0, "regularisation_um": 0.002})
    summary = rod.summary()
    assert list(summary) == [
        "bending_stiffness_nN_um2",
        "friction_per_length_nN_per_um",
        "bending_length_um",
        "regularisation_um",
    ]
    assert summary["bending_stiffness_nN_um2"] == 1000.0
    assert summary["friction_per_length_nN_per_um"] == 1.0
    assert summary["bending_length_um"] == pytest.approx(10.0, rel=1e-12)
    assert summary["regularisation_um"] == 0.002


def test_bending_length_scales_as_the_cube_root():
    """EI = 64, f = 1: 4 um; EI = 1000, f = 8: 5 um; no friction: infinite."""
    four = rod_from_dict({"bending_stiffness_nN_um2": 64.0, "mu": 1.0, "normal_load_nN_per_um": 1.0})
    assert four.bending_length_um() == pytest.approx(4.0, rel=1e-12)
    eight = rod_from_dict({**EI, "mu": 2.0, "normal_load_nN_per_um": 4.0})
    assert eight.bending_length_um() == pytest.approx(5.0, rel=1e-12)
    assert rod_from_dict(EI).bending_length_um() == math.inf
    unloaded = rod_from_dict({**EI, "mu": 0.5, "normal_load_nN_per_um": 0.0})
    assert unloaded.summary()["bending_length_um"] == math.inf


def test_to_dict_writes_back_the_block_as_given():
    """Not the resolved values: the block the user wrote, with its cross-section an object."""
    block = {"youngs_modulus_pa": 2e6, "cross_section": dict(RECT), "mu": 0.3, "density_kg_per_m3": 1000.0}
    assert rod_from_dict(block).to_dict() == block
    text = json.dumps(rod_from_dict(block).to_dict())
    assert json.loads(text)["cross_section"] == RECT


def test_to_dict_of_parameters_built_in_code_is_a_block_that_reads_back():
    """RodParams made without a scene block writes the block that gives the same rod."""
    rod = RodParams(bending_stiffness=500.0, stretch_stiffness=2e4, mu=0.25, normal_load=4.0)
    block = rod.to_dict()
    assert block == {
        "bending_stiffness_nN_um2": 500.0,
        "stretch_stiffness_nN": 2e4,
        "friction_law": "coulomb",
        "mu": 0.25,
        "normal_load_nN_per_um": 4.0,
    }
    back = rod_from_dict(block)
    assert (back.bending_stiffness, back.stretch_stiffness) == (500.0, 2e4)
    assert (back.mu, back.normal_load) == (0.25, 4.0)
    # Without a stretching stiffness the default one is left to the reader (no key).
    assert rod_from_dict(RodParams(bending_stiffness=500.0).to_dict()).stretch_stiffness is None
    assert "stretch_stiffness_nN" not in RodParams(bending_stiffness=500.0).to_dict()
