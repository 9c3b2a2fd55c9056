"""Which readings the tests run over: every one the code registers, so new ones join.

Tests parametrised over :data:`SPRING_READINGS` run for every spring-chain reading the
registry holds (``sim_core.model.readings.registry.chain_names``: a new reading is
tested without editing the tests). A test whose answer depends on the reading keeps a table of answers
worked out by hand per reading and fails, naming the reading, when the table
has no entry: whoever adds a reading then works its answers out too.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TypeVar

import pytest

from sim_core.model.readings import registry

SPRING_READINGS: tuple[str, ...] = registry.chain_names()
"""Models selectable like a reading that run their own push (issue 15's elastic rod) are
left out: the pull and deadband rules do not apply to them; their own tests cover them."""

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
