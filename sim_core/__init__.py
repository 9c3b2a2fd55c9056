"""The geometrical prediction engine for micro-fabricated continuum robots.

Pure NumPy (plus an optional compiled kernel); it never imports a front end.
Units: micrometres and seconds throughout. Its rooms, each with a face that
front ends import from: :mod:`sim_core.model` (and its readings),
:mod:`sim_core.rod`, :mod:`sim_core.files`, :mod:`sim_core.studies`,
:mod:`sim_core.execution`. This face gives the errors every room raises, the
version, and the table of numeric command-line options (:mod:`sim_core.options`).
"""

from __future__ import annotations

from .errors import InputError, ParamError
from .options import NUMBERS, Number, add_number, parse_size
from .version import VERSION

__all__ = [
    "NUMBERS",
    "VERSION",
    "InputError",
    "Number",
    "ParamError",
    "add_number",
    "parse_size",
]
