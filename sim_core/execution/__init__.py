"""Where many runs go: a local process pool or a Dask cluster, behind one executor.

The face of the room: front ends import from here.
"""

from __future__ import annotations

from .executors import CONNECT_TIMEOUT_S, Executor, Where

__all__ = [
    "CONNECT_TIMEOUT_S",
    "Executor",
    "Where",
]
