"""The relaxation engines by name: ``"plain"`` (NumPy) and ``"compiled"`` (numba).

Two sets with the same names: the sweep kernels of ``follow`` and
``two-sided`` (:func:`get_engine`) and the all-at-once kernels of ``net``
(:func:`get_net_engine`).

The one module that chooses an engine, and the only one that imports
:mod:`sim_core.model.readings.kernel` (lazily, so importing sim_core never needs numba).
The kernel depends on :mod:`sim_core.model.readings.sweeps` only, so there is no cycle.
Front ends that want to say "compiling" use :func:`compile_status` and
:func:`warm_up` from here.
"""

from __future__ import annotations

import threading
from types import ModuleType

from .net import relax_net_plain
from .sweeps import RelaxFn, relax_plain

_ENGINES: dict[str, RelaxFn] = {"plain": relax_plain}
_NET_ENGINES: dict[str, RelaxFn] = {"plain": relax_net_plain}
_COMPILED_LOCK = threading.Lock()


def _kernel() -> ModuleType | None:
    """The compiled kernel module (None if it cannot be imported); registers it once.

    The lock makes a second thread wait for the import instead of getting the
    plain path meanwhile: which engine "auto" gives must not depend on timing.
    """
    with _COMPILED_LOCK:
        try:
            from . import kernel
        except ImportError:
            return None
        if "compiled" not in _ENGINES and getattr(kernel, "numba", None) is not None:
            _ENGINES["compiled"] = kernel.relax_compiled
            _NET_ENGINES["compiled"] = kernel.relax_net_compiled
        return kernel


def get_engine(name: str = "auto") -> RelaxFn:
    """The kernel called ``name``; ``"auto"`` is the fastest one available.

    Every engine gives the same results as ``"plain"`` to 1e-9 um (tested),
    so ``"auto"`` never changes a prediction beyond that.
    """
    if name in ("auto", "compiled") and "compiled" not in _ENGINES:
        _kernel()
    if name == "auto":
        return _ENGINES.get("compiled", relax_plain)
    try:
        return _ENGINES[name]
    except KeyError:
        raise ValueError(f"unknown engine {name!r}; known: {', '.join(sorted(_ENGINES))}") from None


def get_net_engine(name: str = "auto") -> RelaxFn:
    """The net kernel called ``name`` (the names of :func:`get_engine`); ``"auto"`` is the fastest.

    Every net engine gives results bit-identical to ``"plain"`` (tested).
    """
    get_engine(name)  # loads the compiled kernel when asked for; rejects an unknown name
    if name == "auto":
        return _NET_ENGINES.get("compiled", relax_net_plain)
    return _NET_ENGINES[name]


def compile_status() -> str:
    """``"cached"``, ``"needs-compile"`` or ``"unavailable"`` (see :func:`.kernel.compile_status`)."""
    kernel = _kernel()
    return "unavailable" if kernel is None else str(kernel.compile_status())


def warm_up() -> None:
    """Compile the compiled kernel, or load it from the disk cache, up front (no-op without numba)."""
    kernel = _kernel()
    if kernel is not None:
        kernel.warm_up()
