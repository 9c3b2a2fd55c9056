"""The net reading's refusal of an unstable alpha names the field, the limit and the growth
factor worked out by hand: at alpha 0.75 the zig-zag mode is multiplied by 1 - 4 * 0.75 = -2
per sub-step; alpha 0.5, the limit itself, is accepted."""

from __future__ import annotations

import pytest

from sim_core.errors import ParamError
from sim_core.model.params import ModelParams


def test_refusal_names_the_limit_and_the_growth_factor() -> None:
    with pytest.raises(ParamError) as caught:
        ModelParams(reading="net", alpha=0.75)
    err = caught.value
    assert err.field == "alpha"
    assert err.expected.startswith("expected alpha <= 0.5 under reading net, got 0.75: ")
    assert "by 1 - 4*alpha = -2 per sub-step" in err.expected
    assert ModelParams(reading="net", alpha=0.5).alpha == 0.5
