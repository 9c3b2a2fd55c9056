"""The mechanical reference: an inextensible elastic rod (bending stiffness, Coulomb
drag) solved by energy minimisation, to hold the geometric readings against.

The face of the room: front ends import from here.
"""

from __future__ import annotations

from .params import RodInputError, RodParams, rod_from_dict
from .push import RodPushRun
from .solver import RodModel

__all__ = [
    "RodInputError",
    "RodModel",
    "RodParams",
    "RodPushRun",
    "rod_from_dict",
]
