"""Calibration under the net reading: its search stays at alpha <= 0.5 (beyond it net is refused).

Shapes made under net at alpha 0.35, threshold 0.08 (the scene of
tests/studies/test_fit_recovers_parameters.py) pin the threshold down but not alpha: a chain
within the deadband holds no force, so alpha only shapes the path the relaxation took
(docs/model.md, "What no reading can do"); measured, every alpha from 0.14 to 0.5 fits within the
tolerance."""

from __future__ import annotations

import pytest

from sim_core.studies.fit import fit
from tests.studies.test_fit_recovers_parameters import TRUE_THRESHOLD, observed_with


@pytest.mark.slow  # a whole calibration search
def test_net_fit_recovers_the_threshold_and_never_tries_an_unstable_alpha() -> None:
    scene, observed = observed_with("net")
    scene = scene.with_params(scene.params.with_changes(alpha=0.9))  # a follow scene's own alpha
    result = fit(scene, observed, readings=("net",), evaluations=40)
    assert result.best.reading == "net"
    assert 0.05 <= result.best.params["alpha"] <= 0.5
    assert abs(result.best.params["threshold"] - TRUE_THRESHOLD) <= 0.01
    assert result.best.distance_um < 0.05
    alpha_profile = next(p for p in result.best.profiles if p.name == "alpha")
    assert max(alpha_profile.values) <= 0.5
    assert not alpha_profile.identifiable
    assert next(p for p in result.best.profiles if p.name == "threshold").identifiable
