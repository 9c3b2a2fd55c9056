"""The readings by name: one registry, ``name -> Reading``.

A *reading* is one way of reading the paper's update rule (``follow``,
``two-sided``, ``net``), or a model selected the same way that moves the
chain by other means (the mechanical reference ``rod``). Everything that
varies with the reading sits in the reading's own module, which builds one
:class:`Reading` and hands it to :func:`register`:

- a :class:`ChainReading` (a spring chain relaxed by :class:`sim_core.model.push.PushRun`)
  gives its plan builder, its plain kernel, where its compiled kernel is
  (imported only when the compiled engine is asked for), its alpha limit and
  a one-line description;
- a :class:`PushReading` runs its own push (the rod) and gives the function
  that starts a scene's pushes.

``PushRun``, ``run_scene``, the fit, the sweep, the scene reader and the
sandbox ask this registry and never name a reading, so a new reading is one
module (plus its tests). The built-in readings are listed below by module
name and imported the first time anyone asks: importing sim_core loads
neither numba nor the rod, and the model room never imports the rod room.
A reading defined elsewhere (a plug-in, or a test) registers itself at run
time with :func:`register` and is then offered everywhere.

Engines: every chain reading has ``"plain"`` (NumPy / Python, the reference)
and, where numba is installed, ``"compiled"``; ``"auto"`` is the fastest
available. Compiled kernels give results bit-identical to the plain ones
(tested), so ``"auto"`` never changes a prediction.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar

import numpy as np

if TYPE_CHECKING:  # types only (the chain imports nothing of the model)
    from sim_core.model.chain import ChainState, RobotSlice

    from .batch import BatchPush
    from .loop import WholePush

PlanT = TypeVar("PlanT")
PlanT_contra = TypeVar("PlanT_contra", contravariant=True)
PlanT_co = TypeVar("PlanT_co", covariant=True)

_BUILT_IN = (
    "sim_core.model.readings.follow",
    "sim_core.model.readings.two_sided",
    "sim_core.model.readings.net",
    "sim_core.rod.reading",
)
"""Modules that register the shipped readings, in the order the readings are offered."""


class Kernel(Protocol[PlanT_contra]):
    """A relaxation kernel: run ``substeps`` sub-steps of ``plan``, updating ``positions``
    ((P, 2) float64, um) in place. ``alpha`` is dimensionless."""

    def __call__(self, positions: np.ndarray, plan: PlanT_contra, alpha: float, substeps: int, /) -> None: ...


RelaxFn = Kernel[Any]
"""A kernel of any plan type: what a caller may pass as ``engine`` instead of a name."""


class PlanBuilder(Protocol[PlanT_co]):
    """Plan one push: ``(state, stress point flat indices, threshold)`` -> (plan, robots it covers)."""

    def __call__(
        self, state: ChainState, stress: Sequence[int], threshold: float, /
    ) -> tuple[PlanT_co, tuple[RobotSlice, ...]]: ...


class RunningPush(Protocol):
    """What the scene runner needs of a started push (:class:`sim_core.model.push.DrivenPush` has it)."""

    def run(self) -> Any:
        """Step until done; the push's result (a :class:`sim_core.model.push.PushResult`)."""
        ...


class PushStarter(Protocol):
    """Start one push of a scene (pins applied, stress points resolved): called with the push's
    :class:`sim_core.model.specs.PushSpec`, and ``on_frame(step, positions)`` or None.

    The specs and the push are named in words, not imported: they import this registry
    (through the parameters), and imports run one way.
    """

    def __call__(
        self, spec: Any, *, keep_frames: bool, on_frame: Callable[[int, np.ndarray], None] | None
    ) -> RunningPush: ...


@dataclass(frozen=True, kw_only=True)
class Reading:
    """What every reading tells the rest of the program.

    Attributes:
        name: the value of ``model.reading`` that selects it.
        description: one line for menus and ``--help``.
        alpha_max: largest alpha it accepts (alpha > 0 always; at most 1).
        alpha_note: why an alpha above ``alpha_max`` is refused, given that alpha
            (the error message's tail); None for a plain bound.
    """

    name: str
    description: str
    alpha_max: float = 1.0
    alpha_note: Callable[[float], str] | None = None

    def alpha_problem(self, alpha: float) -> str | None:
        """The ``expected ...`` text when ``alpha`` exceeds this reading's limit, else None."""
        if alpha <= self.alpha_max:
            return None
        text = f"expected alpha <= {self.alpha_max:g} under reading {self.name}, got {alpha!r}"
        return text if self.alpha_note is None else f"{text}: {self.alpha_note(alpha)}"


@dataclass(frozen=True, kw_only=True)
class ChainReading(Reading, Generic[PlanT]):
    """A reading of the spring chain: :class:`sim_core.model.push.PushRun` plans with ``plan``
    and relaxes with one of its kernels.

    Attributes:
        plan: builds the push's plan (its own plan type).
        plain: the reference kernel for that plan type.
        compiled: ``"module:function"`` of the compiled kernel for that plan type,
            imported when the compiled engine is first asked for; None if there is none.
        compiled_push: ``"module:function"`` of the compiled whole push (a
            :data:`sim_core.model.readings.loop.WholePush`: the time-step loop around that
            kernel in one call), in the compiled kernel's module; None if there is none.
        compiled_from_visits: estimated point visits from which the compiled engine's
            start-up (numba's import and cache load) costs less than this reading's plain
            kernel would (``--engine auto``, :mod:`sim_core.studies.engine_choice`); a plain
            kernel slower per visit pays it sooner. Measured by ``bench/bench_engine_auto.py``.
        compiled_batch: ``"module:function"`` of the compiled batched push (a
            :data:`sim_core.model.readings.batch.BatchPush`: many variants of one push that differ
            only in model numbers, in one call); None if there is none (variants then run one at
            a time).
        plain_batch: ``"module:function"`` of the NumPy batched push (the same contract, no numba:
            bit-identical per variant to the plain engine's one-at-a-time run), used for the plain
            engine and where no compiled batched push can be had; None if there is none.
    """

    plan: PlanBuilder[PlanT]
    plain: Kernel[PlanT]
    compiled: str | None = None
    compiled_push: str | None = None
    compiled_from_visits: int = 3_000_000
    compiled_batch: str | None = None
    plain_batch: str | None = None
    _loaded: dict[str, Kernel[PlanT] | None] = field(default_factory=dict, repr=False, compare=False)
    _loaded_push: dict[str, WholePush] = field(default_factory=dict, repr=False, compare=False)
    _loaded_batch: dict[str, BatchPush] = field(default_factory=dict, repr=False, compare=False)

    def kernel(self, engine: str = "auto") -> Kernel[PlanT]:
        """The kernel called ``engine``; ``"auto"`` is the fastest available.

        Raises ValueError naming the available engines for an unknown name, or for
        ``"compiled"`` where there is none. ``"plain"`` never imports numba.
        """
        if engine == "plain":
            return self.plain
        compiled = self.compiled_kernel()
        if engine == "auto":
            return self.plain if compiled is None else compiled
        if engine == "compiled" and compiled is not None:
            return compiled
        known = sorted(["plain", *([] if compiled is None else ["compiled"])])
        raise ValueError(f"unknown engine {engine!r}; known: {', '.join(known)}")

    def compiled_kernel(self) -> Kernel[PlanT] | None:
        """The compiled kernel, or None when numba or the kernel module is missing."""
        if self.compiled is None:
            return None
        with _LOCK:
            # The lock makes a second thread wait for the import instead of getting the
            # plain kernel meanwhile: which engine "auto" gives must not depend on timing.
            if "compiled" not in self._loaded:
                module = compiled_module(self.compiled)
                fn = None if module is None else getattr(module, self.compiled.partition(":")[2])
                if fn is not None:
                    self._loaded["compiled"] = fn
                else:
                    return None  # not remembered: a later call (numba installed meanwhile) may find it
            return self._loaded["compiled"]

    def whole_push(self, engine: str = "auto") -> WholePush | None:
        """The compiled whole push when ``engine`` gives the compiled kernel, else None (the plain
        engine keeps the reference loop, one Python call per time step)."""
        if self.compiled_push is None or engine == "plain":
            return None
        kernel = self.compiled_kernel()
        if kernel is None or self.kernel(engine) is not kernel:
            return None
        with _LOCK:
            if "push" not in self._loaded_push:
                module = compiled_module(self.compiled_push)
                if module is None:
                    return None
                self._loaded_push["push"] = getattr(module, self.compiled_push.partition(":")[2])
            return self._loaded_push["push"]

    def batch_push(self, engine: str = "auto") -> BatchPush | None:
        """The compiled batched push when ``engine`` gives the compiled kernel, else the NumPy one
        (:attr:`plain_batch`), else None (the caller then runs the variants one at a time). The
        plain engine never imports numba."""
        if engine == "plain" or self.compiled_batch is None or self.whole_push(engine) is None:
            return self._plain_batch() if engine in ("plain", "auto") else None
        with _LOCK:
            if "batch" not in self._loaded_batch:
                module = compiled_module(self.compiled_batch)
                if module is None:
                    return None
                self._loaded_batch["batch"] = getattr(module, self.compiled_batch.partition(":")[2])
            return self._loaded_batch["batch"]

    def _plain_batch(self) -> BatchPush | None:
        """The NumPy batched push, imported on first use (no numba), or None if there is none."""
        if self.plain_batch is None:
            return None
        with _LOCK:
            if "plain" not in self._loaded_batch:
                module = importlib.import_module(self.plain_batch.partition(":")[0])
                self._loaded_batch["plain"] = getattr(module, self.plain_batch.partition(":")[2])
            return self._loaded_batch["plain"]

    def forget_compiled(self) -> None:
        """Drop the loaded compiled kernel, whole and batched push, so the next ask imports them
        again (tests)."""
        self._loaded.clear()
        self._loaded_push.clear()
        self._loaded_batch.clear()


@dataclass(frozen=True, kw_only=True)
class PushReading(Reading):
    """A model selected like a reading that runs its own push (the rod reference).

    Attributes:
        start: ``start(scene, state)`` is called once per scene run (``scene`` a
            :class:`sim_core.model.specs.Scene`), before the first push, with the scene's
            initial state; it returns the function that starts each push. It raises
            :class:`sim_core.errors.InputError` when the scene lacks what it needs.
        runs_as: the class that runs its push, for messages (``"sim_core.rod.push.RodPushRun"``).
    """

    start: Callable[[Any, ChainState], PushStarter]
    runs_as: str


_READINGS: dict[str, Reading] = {}
_LOCK = threading.RLock()
_built_in_loaded = False


def register(reading: Reading) -> Reading:
    """Add ``reading`` under its name; refuse a name already taken (ValueError)."""
    if not isinstance(reading, (ChainReading, PushReading)):
        raise TypeError(f"expected a ChainReading or a PushReading, got {type(reading).__name__}")
    if not reading.name or reading.name != reading.name.strip() or "," in reading.name:
        raise ValueError(f"a reading needs a name without commas or outer spaces, got {reading.name!r}")
    if not 0 < reading.alpha_max <= 1:
        raise ValueError(f"reading {reading.name}: expected 0 < alpha_max <= 1, got {reading.alpha_max!r}")
    with _LOCK:
        if reading.name in _READINGS:
            raise ValueError(f"a reading named {reading.name!r} is already registered")
        _READINGS[reading.name] = reading
    return reading


def unregister(name: str) -> None:
    """Remove the reading ``name`` (a plug-in or test that registered it at run time)."""
    with _LOCK:
        _READINGS.pop(name, None)


def _load_built_in() -> None:
    global _built_in_loaded
    if _built_in_loaded:
        return
    with _LOCK:
        if _built_in_loaded:
            return
        _built_in_loaded = True
        order: list[str] = []
        for name in _BUILT_IN:
            module = importlib.import_module(name)
            # A built-in module may have been imported (and registered) earlier, by a face:
            # offer the built-ins in the order listed, whatever the import order was.
            found = [v for v in vars(module).values() if isinstance(v, Reading)]
            order += [v.name for v in found if _READINGS.get(v.name) is v]
        rest = [n for n in _READINGS if n not in order]
        reordered = {n: _READINGS[n] for n in [*order, *rest]}
        _READINGS.clear()
        _READINGS.update(reordered)


def readings() -> tuple[Reading, ...]:
    """Every registered reading: the built-in ones in their order, then the others as registered."""
    _load_built_in()
    with _LOCK:
        return tuple(_READINGS.values())


def names() -> tuple[str, ...]:
    """The name of every registered reading (every value ``model.reading`` accepts)."""
    return tuple(r.name for r in readings())


def chain_names() -> tuple[str, ...]:
    """The names of the spring-chain readings (the ones a fit, a sweep or the sandbox's picker
    offer; the reference models that run their own push are left out)."""
    return tuple(r.name for r in readings() if isinstance(r, ChainReading))


def get(name: str) -> Reading:
    """The reading called ``name``; ValueError listing the registered names if there is none."""
    _load_built_in()
    with _LOCK:
        reading = _READINGS.get(name)
    if reading is None:
        raise ValueError(f"expected one of {', '.join(names())}, got {name!r}")
    return reading


def get_chain(name: str) -> ChainReading[Any]:
    """The spring-chain reading called ``name``; ValueError if it is unknown or runs its own push."""
    reading = get(name)
    if not isinstance(reading, ChainReading):
        assert isinstance(reading, PushReading)
        raise ValueError(f"the {name} reading runs as {reading.runs_as}, not PushRun")
    return reading


def compiled_module(where: str) -> ModuleType | None:
    """The module of a compiled kernel (``"module:function"``), or None when it cannot be
    imported or numba is missing (then its functions are plain Python, never offered)."""
    try:
        from . import kernel

        # numba first: a kernel module imported without it holds plain-Python functions, and
        # the import would stay cached in sys.modules for the rest of the process.
        if getattr(kernel, "numba", None) is None:
            return None
        return importlib.import_module(where.partition(":")[0])
    except ImportError:
        return None


def compile_status() -> str:
    """``"cached"``, ``"needs-compile"`` or ``"unavailable"`` for the compiled kernels of every
    registered reading (see :func:`sim_core.model.readings.kernel.compile_status`)."""
    kernel = _kernel()
    modules = [] if kernel is None else compiled_modules()
    # No compiled kernel to be had (numba or the kernel modules missing): the plain path.
    return str(kernel.compile_status(modules)) if kernel is not None and modules else "unavailable"


def warm_up() -> None:
    """Compile the compiled kernels, or load them from the disk cache, up front (no-op without numba)."""
    kernel = _kernel()
    if kernel is not None:
        kernel.warm_up(compiled_modules())


def compiled_modules() -> list[ModuleType]:
    """The compiled kernel modules of the registered chain readings (each once), importable now."""
    wheres = dict.fromkeys(
        r.compiled.partition(":")[0] for r in readings() if isinstance(r, ChainReading) and r.compiled
    )
    modules = [compiled_module(w) for w in wheres]
    return [m for m in modules if m is not None]


def _kernel() -> ModuleType | None:
    """The shared compile helper module (None when it cannot be imported)."""
    try:
        from . import kernel
    except ImportError:
        return None
    return kernel


def get_engine(name: str = "auto", reading: str | None = None) -> RelaxFn:
    """The kernel called ``name`` (``"plain"``, ``"compiled"``, ``"auto"``) of the chain reading
    ``reading`` (default: the first registered); ValueError for an unknown engine name."""
    return get_chain(reading or chain_names()[0]).kernel(name)
