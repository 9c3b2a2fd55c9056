"""What the compiled kernels share: numba (when installed), the one way they are compiled,
and whether they can run now without a compile pause.

Each chain reading's compiled kernel sits next to its reading
(:mod:`.sweep_kernel` for ``follow`` and ``two-sided``, :mod:`.net_kernel` for
``net``) and is compiled with :func:`_jit`. They are imported only when a
compiled engine is asked for (:mod:`.registry`), so importing sim_core never
needs numba.

Compiled code is cached on disk (``cache=True``): numba writes it to
``__pycache__`` beside the kernel's file, or, when that folder is not writable
(an installed read-only copy), to a per-user cache folder (``NUMBA_CACHE_DIR``
when set, else numba's own user cache directory). A cache entry is only used
by the same numba version on the same CPU model; otherwise the first call
compiles again (a few seconds). :func:`compile_status` tells which case
applies so a front end can say "compiling" instead of looking frozen, and
:func:`warm_up` does the compile (or the load) up front. Both take the kernel modules to
look at (:func:`sim_core.model.readings.registry.compile_status` passes every registered
reading's); this module imports nothing of the readings.

Without numba this module still imports: :func:`compile_status` says
``"unavailable"``, :func:`warm_up` does nothing, the registry offers no
compiled engine and ``"auto"`` gives the plain kernels.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any

import numpy as np

numba: Any
try:
    import numba
except ImportError:  # the plain path still works; see compile_status()
    numba = None


def _jit(fn: Callable[..., Any]) -> Callable[..., Any]:
    # No fastmath: no reassociation and no fused multiply-add, so the arithmetic is
    # exactly that of the plain kernels. Without numba the functions stay plain Python (unused).
    if numba is None:
        return fn
    try:
        return numba.njit(cache=True, fastmath=False, nogil=True)(fn)
    except RuntimeError:
        # No writable cache folder at all (a read-only install run by a user without a
        # home): compile in memory at every start rather than fail.
        return numba.njit(cache=False, fastmath=False, nogil=True)(fn)


def _jit_depending(*sources: str) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """:func:`_jit` for a function that calls compiled functions of the files ``sources``.

    numba's disk cache checks only the stamp (time, size) of the function's own file, so an
    edited callee in another file would leave a stale compiled caller in use; the stamps
    of ``sources`` are added to the cache's stamp, so an edit of any of them compiles again.
    """

    def wrap(fn: Callable[..., Any]) -> Callable[..., Any]:
        dispatcher = _jit(fn)
        cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
        if cache_file is not None and hasattr(cache_file, "_source_stamp"):
            stamps = [(os.stat(s).st_mtime, os.stat(s).st_size) for s in sources]
            cache_file._source_stamp = (cache_file._source_stamp, *stamps)
        return dispatcher

    return wrap


def on_float64(positions: np.ndarray, run: Callable[[np.ndarray], None]) -> None:
    """Call ``run`` on ``positions`` (P, 2, um) as C-contiguous, writable float64, the one
    type signature every compiled kernel is specialised for (so the on-disk cache always
    matches), working on a copy and writing it back when the caller's array is not one."""
    work = positions
    if positions.dtype != np.float64 or not positions.flags.c_contiguous or not positions.flags.writeable:
        work = np.ascontiguousarray(positions, dtype=np.float64).copy()
    run(work)
    if work is not positions:
        positions[...] = work


def compile_status(modules: Sequence[ModuleType] = ()) -> str:
    """Whether the compiled kernel ``modules`` (each with ``signatures()``; the registry passes
    those of every registered reading) can run now without a compile pause.

    ``"cached"``: already compiled in this process, or the on-disk cache holds
    an entry for this source, this numba version and this CPU (loading it
    takes well under a second). ``"needs-compile"``: the first call compiles
    (a few seconds). ``"unavailable"``: numba is not installed; the plain
    path is used. With no modules: ``"cached"`` where numba is (nothing to compile).
    """
    if numba is None:
        return "unavailable"
    try:
        for module in modules:
            for fn, signature in module.signatures():
                if fn.signatures:
                    continue
                # numba's own FunctionCache: the index is {} when missing or stale (source changed),
                # and the key holds the argument types and the CPU (name and features).
                cache = fn._cache
                index = cache._cache_file._load_index()
                if cache._index_key(signature, fn.targetctx.codegen()) not in index:
                    return "needs-compile"
    except Exception:  # numba's private cache API changed: assume a compile
        return "needs-compile"
    return "cached"


def warm_up(modules: Sequence[ModuleType] = ()) -> None:
    """Compile the kernel ``modules`` (each with ``warm_up()``), or load them from the disk cache,
    by running each on a tiny chain. Does nothing when numba is unavailable."""
    if numba is None:
        return
    for module in modules:
        module.warm_up()
