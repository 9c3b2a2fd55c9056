"""Checks of command-line options that several commands share."""

from __future__ import annotations

from sim_core.engines import get_engine
from sim_core.errors import InputError


def check_engine(name: str) -> None:
    """Raise :class:`InputError` unless ``name`` is a known relaxation engine."""
    try:
        get_engine("auto")  # loads the compiled kernel if it can, so it is among the known ones
        get_engine(name)
    except ValueError as err:
        raise InputError("command line", "--engine", f"expected auto or a known engine: {err}") from None
