"""Which readings the tests run over: every one the code registers, so new ones join.

Tests parametrised over :data:`SPRING_READINGS` run for every reading in
``sim_core.model.params.READINGS`` (a new reading is tested without editing the
tests). A test whose answer depends on the reading keeps a table of answers
worked out by hand per reading and fails, naming the reading, when the table
has no entry: whoever adds a reading then works its answers out too.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeVar

import pytest

from sim_core.model.params import READINGS

NON_SPRING_MODELS = frozenset({"rod"})
"""Models selectable like a reading that are not the spring chain with a deadband
(issue 15's elastic rod): the pull and deadband rules do not apply to them; their
own validation tests cover them."""

SPRING_READINGS: tuple[str, ...] = tuple(r for r in READINGS if r not in NON_SPRING_MODELS)

T = TypeVar("T")


def hand_answer(table: Mapping[str, T], reading: str) -> T:
    """The answer worked out by hand for ``reading``; fail clearly when there is none."""
    if reading not in table:
        pytest.fail(
            f"no answer worked out by hand for reading {reading!r} in this test: add one "
            "(the other readings' entries show how it is derived)"
        )
    return table[reading]


def compiled_engine_or_skip() -> str:
    """``"compiled"`` when numba can build the kernel here, else skip the test."""
    kernel = pytest.importorskip("sim_core.model.readings.kernel")
    if kernel.compile_status() == "unavailable":
        pytest.skip("numba is not installed: no compiled engine to compare")
    return "compiled"
