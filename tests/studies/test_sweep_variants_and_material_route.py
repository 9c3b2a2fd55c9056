"""Sweep variants: parameter changes (the material route), and runs kept in this process.

With a material the paper's alpha is ``k dt^2 / (2 A L rho)``: by hand,
twice the rest length halves alpha and twice the time step quadruples it;
an alpha the user gives wins over the derived one. One worker runs every
variant here, so the progress bar moves after each variant (a pool reports
per chunk of a quarter of the list).
"""

from __future__ import annotations

import os

import pytest

from sim_core.execution import executors
from sim_core.files.scene import scene_from_dict
from sim_core.studies import batch
from sim_core.studies.batch import SERIAL_BELOW, param_variants, run_variants
from tests.builders import scene_dict

DT = 1e-3
# nu = 0 so k = E / 2; with A = 1 um^2, rho = 1 kg/m^3, L = 5 um, alpha = E * 5e10 (about 0.2).
MATERIAL = {"youngs_modulus_pa": 4e-12, "poisson_ratio": 0.0, "density_kg_per_m3": 1.0, "area_um2": 1.0}


def scene(material: bool = True):
    model: dict = {"reading": "follow", "rest_length_um": 5.0, "dt_s": DT}
    if material:
        model["material"] = MATERIAL
    else:
        model["alpha"] = 0.5
    return scene_from_dict(
        scene_dict(
            [{"name": "r", "polyline_um": [[0, 0], [20, 0]]}],
            [{"stress": [{"robot": "r", "index": 4, "path_um": [[22, 0]]}]}],
            name="variants",
            model=model,
        )
    )


def test_material_alpha_follows_rest_length_and_time_step() -> None:
    base = scene()
    alpha0 = base.params.alpha
    longer, slower = param_variants(base, [{"rest_length_um": 10.0}, {"dt_s": 2 * DT}])
    assert longer.params.rest_length_um == 10.0
    assert longer.params.alpha == pytest.approx(alpha0 / 2, rel=1e-12)
    assert slower.params.alpha == pytest.approx(alpha0 * 4, rel=1e-12)


def test_an_alpha_given_beside_a_rest_length_is_kept() -> None:
    (v,) = param_variants(scene(), [{"alpha": 0.3, "rest_length_um": 10.0}])
    assert v.params.alpha == 0.3 and v.params.rest_length_um == 10.0


def test_without_a_material_a_rest_length_change_keeps_alpha() -> None:
    (v,) = param_variants(scene(material=False), [{"rest_length_um": 10.0}])
    assert v.params.alpha == 0.5 and v.params.rest_length_um == 10.0


def test_the_first_unknown_parameter_is_named() -> None:
    with pytest.raises(KeyError) as info:
        param_variants(scene(), [{"alpha": 0.3, "stiffness": 1.0, "colour": 2.0}])
    assert info.value.args == ("stiffness",)


def test_one_worker_runs_a_long_list_here_with_progress_after_each_variant() -> None:
    variants = param_variants(scene(False), [{"alpha": 0.2 + 0.01 * k} for k in range(SERIAL_BELOW)])
    seen: list[tuple[int, int]] = []
    results = run_variants(variants, workers=1, engine="plain", on_progress=lambda d, t: seen.append((d, t)))
    assert seen == [(k, SERIAL_BELOW) for k in range(1, SERIAL_BELOW + 1)]
    assert [r.index for r in results] == list(range(SERIAL_BELOW))


@pytest.mark.parametrize("cores", [batch.default_workers, executors.usable_cores])
def test_cores_without_an_affinity_call_are_the_cpu_count(monkeypatch, cores) -> None:
    # macOS and Windows have no os.sched_getaffinity.
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 3)
    assert cores() == 3
    monkeypatch.setattr(os, "cpu_count", lambda: None)  # "undeterminable"
    assert cores() == 1
