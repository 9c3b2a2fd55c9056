"""Checks of command-line options that several commands share."""

from __future__ import annotations

import argparse
import math

from sim_core import InputError, add_number
from sim_core.model import get_engine
from sim_core.studies import KNOWN_ENGINES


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


def add_scale_arguments(parser: argparse.ArgumentParser) -> None:
    """--um-per-px and --origin-um, shared by trace, track and compare."""
    add_number(parser, "--um-per-px", metavar="S", help="micrometres per pixel")
    parser.add_argument("--origin-um", metavar="X,Y", help="scene position of the bottom-left pixel (um)")


def parse_xy(text: str, option: str) -> tuple[float, float]:
    """``"X,Y"`` as two finite numbers, or :class:`InputError` naming ``option``."""
    parts = text.split(",")
    try:
        x, y = (float(p) for p in parts)
    except ValueError:
        raise InputError("command line", option, f"expected two numbers X,Y, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError("command line", option, f"expected finite numbers, got {text!r}")
    return x, y
