"""ModelParams' own checks, at each edge, as the Python API meets them.

The scene loader checks a scene's types before building ModelParams, so a scene
file never reaches some of these branches; the sweep's ``--param``, the sandbox's
sliders and a script calling ``ModelParams(...)`` or ``with_changes`` do. Each
rule is tested just inside and just outside its edge, and the refusal names the
field and what was expected.
"""

from __future__ import annotations

import math

import pytest

from sim_core.errors import ParamError
from sim_core.model.params import UPPER_LIMITS, ModelParams

REJECTED = [
    ("threshold", -1e-300, "expected a finite number >= 0, got -1e-300"),
    ("threshold", True, "expected a finite number >= 0, got True"),
    ("threshold", math.nan, "expected a finite number >= 0, got nan"),
    ("alpha", "0.2", "expected 0 < alpha <= 1, got '0.2'"),
    ("alpha", 0.0, "expected 0 < alpha <= 1, got 0.0"),
    ("substeps", 0, "expected an integer >= 1, got 0"),
    ("substeps", 2.5, "expected an integer >= 1, got 2.5"),
    ("substeps", True, "expected an integer >= 1, got True"),
    ("max_steps", 1.0, "expected an integer >= 1, got 1.0"),
    ("tolerance_um", -1e-300, "expected a finite number >= 0, got -1e-300"),
    ("tolerance_um", math.inf, "expected a finite number >= 0, got inf"),
    ("dt_s", 0.0, "expected a finite number > 0, got 0.0"),
    ("threshold", math.nextafter(100.0, math.inf), "expected at most 100, got 100.00000000000001"),
    ("substeps", 100_001, "expected at most 100000, got 100001"),
]


@pytest.mark.parametrize(("field", "value", "expected"), REJECTED, ids=lambda v: repr(v)[:24])
def test_a_value_beyond_its_edge_is_refused_naming_the_field(
    field: str, value: object, expected: str
) -> None:
    with pytest.raises(ParamError) as err:
        ModelParams(**{field: value})
    assert err.value.field == field
    assert err.value.expected == expected


ACCEPTED = [
    ("threshold", 0.0),
    ("tolerance_um", 0.0),
    ("substeps", 1),
    ("max_steps", 1),
    ("alpha", 1.0 / 3.0),
    *UPPER_LIMITS.items(),
]


@pytest.mark.parametrize(("field", "value"), ACCEPTED, ids=lambda v: repr(v)[:24])
def test_a_value_at_its_edge_is_accepted(field: str, value: object) -> None:
    params = ModelParams(reading="follow", **{field: value})
    assert getattr(params, field) == value


def test_with_changes_checks_again() -> None:
    """A copy made with ``with_changes`` is checked like a new one (the sandbox's sliders)."""
    base = ModelParams()
    assert base.with_changes(threshold=0.1).threshold == 0.1
    with pytest.raises(ParamError) as err:
        base.with_changes(tolerance_um=-1.0)
    assert (err.value.field, err.value.expected) == (
        "tolerance_um",
        "expected a finite number >= 0, got -1.0",
    )
