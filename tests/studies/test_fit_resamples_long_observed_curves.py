"""A long observed curve is resampled once before the fit measures any distance.

The edge is :data:`sim_core.studies.metrics.MAX_SAMPLES` rows: a polyline of exactly that
many is kept as given (so every fit of a short curve is unchanged to the bit), one row
more is replaced by the shape distance's own sampling (at most 1 um apart). On a circle
arc the samples lie on the given curve, and the given vertices lie within the chord's
sagitta ``s^2 / (8 R)`` of the samples, worked out by hand. ``fit`` itself never hands a
polyline longer than that to the distance.
"""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from sim_core.studies.metrics import MAX_SAMPLES, point_to_polyline
from tests import builders

# The module, not the face's function of the same name.
fit_module = importlib.import_module("sim_core.studies.fit")


def arc(rows: int, radius_um: float = 100.0, angle: float = 1.0) -> np.ndarray:
    """``rows`` points evenly along a circle arc of ``radius_um`` and ``angle`` rad (100 um long)."""
    t = np.linspace(0.0, angle, rows)
    return np.column_stack((radius_um * np.cos(t), radius_um * np.sin(t)))


def test_a_curve_of_max_samples_rows_is_kept_as_given() -> None:
    curve = arc(MAX_SAMPLES)
    [kept] = fit_module.observed_at_resolution([{"r": curve}])
    assert kept["r"] is curve


def test_one_row_more_is_resampled_onto_the_curve_within_the_sagitta() -> None:
    curve = arc(MAX_SAMPLES + 1)
    [shapes] = fit_module.observed_at_resolution([{"r": curve}])
    samples = shapes["r"]
    # 100 um of arc at most 1 um apart: ceil(100 / 1) + 1 = 101 samples (the chords are a
    # little shorter than the arc, 99.99... um in all, so still 101).
    assert len(samples) == 101
    assert np.array_equal(samples[0], curve[0]) and np.array_equal(samples[-1], curve[-1])
    on_curve = point_to_polyline(samples, curve)
    assert float(on_curve.max()) < 1e-9
    # A 1 um chord of a 100 um circle departs from the arc by at most 1^2 / (8 * 100) um.
    sagitta = 1.0**2 / (8 * 100.0)
    gap = point_to_polyline(curve, samples)
    assert 0.5 * sagitta < float(gap.max()) <= sagitta * (1 + 1e-6)


def test_fit_measures_no_curve_longer_than_max_samples(monkeypatch: pytest.MonkeyPatch) -> None:
    scene = builders.shipped_scene("fig2a", "follow")  # the fit below searches under follow
    from sim_core.model import run_scene

    name, shape = next(iter(run_scene(scene, engine="plain").final_points().items()))
    seg = np.sqrt((np.diff(shape, axis=0) ** 2).sum(axis=1))
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    along = np.linspace(0.0, cum[-1], 20_000)
    dense = np.column_stack((np.interp(along, cum, shape[:, 0]), np.interp(along, cum, shape[:, 1])))
    longest = [0]
    measure = fit_module.scene_distance

    def spy(final: object, targets: dict[str, np.ndarray], lengths: object) -> object:
        longest[0] = max(longest[0], *(len(t) for t in targets.values()))
        return measure(final, targets, lengths)  # type: ignore[arg-type]

    monkeypatch.setattr(fit_module, "scene_distance", spy)
    result = fit_module.fit(scene, [{name: dense}], readings=["follow"], evaluations=1, engine="plain")
    assert 0 < longest[0] <= MAX_SAMPLES
    # The scene's own prediction is found again, to within the resampling's error.
    assert result.best.distance_um < 1e-3 and math.isfinite(result.before_um)
