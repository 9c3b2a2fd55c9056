"""Checks of command-line options that several commands share."""

from __future__ import annotations

from sim_core.engine_choice import KNOWN_ENGINES
from sim_core.engines import get_engine
from sim_core.errors import InputError


def check_engine(name: str) -> None:
    """Raise :class:`InputError` unless ``name`` is a known relaxation engine.

    Checked without importing numba (a plain run must not pay for it): only
    ``compiled`` needs numba, and then it is loaded now, so a missing one fails
    before anything runs.
    """
    if name not in KNOWN_ENGINES:
        known = ", ".join(KNOWN_ENGINES)
        raise InputError("command line", "--engine", f"expected one of {known}, got {name!r}")
    if name == "compiled":
        try:
            get_engine(name)
        except ValueError:
            raise InputError("command line", "--engine", "compiled needs numba (not installed)") from None
