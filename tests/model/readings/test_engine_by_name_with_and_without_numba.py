"""Which engine a caller gets by name, with numba, without it and without the kernel modules.

Without numba (or when a compiled kernel module cannot be imported at all) ``"auto"`` must give
every reading's plain kernel, ``"compiled"`` must be refused by name, the status must read
``"unavailable"`` (the sandbox shows no "compiling" screen then) and ``warm_up`` must do
nothing. With numba a reading whose compiled kernel was forgotten loads it again; asking for
"plain" never imports a compiled kernel. Each case forgets the loaded kernels first: a reading
keeps its compiled kernel once loaded, so a test that ran earlier would otherwise decide what
these tests see.
"""

from __future__ import annotations

import sys

import pytest

from sim_core.model.readings import registry as engines
from sim_core.model.readings.net import relax_net_plain
from sim_core.model.readings.sweeps import relax_plain
from tests.readings import compiled_engine_or_skip

PLAIN = {"follow": relax_plain, "two-sided": relax_plain, "net": relax_net_plain}
KERNEL_MODULES = (
    "sim_core.model.readings.kernel",
    "sim_core.model.readings.sweep_kernel",
    "sim_core.model.readings.net_kernel",
)


def _forget_compiled() -> None:
    """The readings as a fresh process has them: no compiled kernel loaded yet."""
    for reading in engines.readings():
        if isinstance(reading, engines.ChainReading):
            reading.forget_compiled()


def _check_plain_only() -> None:
    """What a caller sees when there is no compiled kernel."""
    for name, plain in PLAIN.items():
        reading = engines.get_chain(name)
        assert reading.kernel("auto") is plain
        assert reading.kernel() is plain
        assert reading.kernel("plain") is plain
        with pytest.raises(ValueError, match=r"^unknown engine 'compiled'; known: plain$"):
            reading.kernel("compiled")
    assert engines.compile_status() == "unavailable"
    assert engines.warm_up() is None  # nothing to compile, and no error


def test_every_shipped_reading_has_a_plain_and_a_compiled_kernel() -> None:
    """The three spring readings name their compiled kernels; the rod runs its own push."""
    assert engines.chain_names() == ("follow", "two-sided", "net")
    assert engines.names() == ("follow", "two-sided", "net", "rod")
    for name in PLAIN:
        assert engines.get_chain(name).compiled is not None
    assert isinstance(engines.get("rod"), engines.PushReading)


def test_without_numba_auto_is_plain(monkeypatch: pytest.MonkeyPatch) -> None:
    """The kernel modules import but numba is missing: their plain-Python functions (thousands
    of times slower than either engine) must never be offered as the compiled engine."""
    from sim_core.model.readings import kernel

    monkeypatch.setattr(kernel, "numba", None)
    _forget_compiled()
    _check_plain_only()
    _forget_compiled()  # what was (not) loaded without numba must not outlive the test


def test_without_numba_no_kernel_module_is_imported(monkeypatch: pytest.MonkeyPatch) -> None:
    """Imported without numba, a kernel module would hold plain-Python functions and stay in
    sys.modules: every later "compiled" run of the process would get them (seconds per push)
    and the compile status would never read "cached". So none is imported then."""
    import sim_core.model.readings
    from sim_core.model.readings import kernel

    for module in KERNEL_MODULES[1:]:  # the shared helper stays: it is what says numba is missing
        monkeypatch.delitem(sys.modules, module, raising=False)
        monkeypatch.delattr(sim_core.model.readings, module.rpartition(".")[2], raising=False)
    monkeypatch.setattr(kernel, "numba", None)
    _forget_compiled()
    _check_plain_only()
    assert not set(KERNEL_MODULES[1:]) & set(sys.modules)
    _forget_compiled()


def test_without_kernel_module_auto_is_plain(monkeypatch: pytest.MonkeyPatch) -> None:
    """The compiled kernel modules fail to import (injected): the plain engines, no error."""
    import sim_core.model.readings

    for module in KERNEL_MODULES:
        # None in sys.modules makes the import raise ImportError.
        monkeypatch.setitem(sys.modules, module, None)
        monkeypatch.delattr(sim_core.model.readings, module.rpartition(".")[2], raising=False)
    _forget_compiled()
    with pytest.raises(ImportError):
        from sim_core.model.readings import sweep_kernel  # noqa: F401  (the injection works)
    _check_plain_only()
    _forget_compiled()


def test_a_forgotten_compiled_kernel_is_loaded_again() -> None:
    """With numba, "auto", "compiled" and the default name all give the compiled kernel again
    after it was forgotten (asking for it loads its module)."""
    compiled_engine_or_skip()
    from sim_core.model.readings import net_kernel, sweep_kernel

    net = engines.get_chain("net")
    _forget_compiled()
    assert net.kernel() is net_kernel.relax_net_compiled
    _forget_compiled()
    assert net.kernel("compiled") is net_kernel.relax_net_compiled
    assert engines.get_chain("follow").kernel("compiled") is sweep_kernel.relax_compiled
    _forget_compiled()
    assert net.kernel("auto") is net_kernel.relax_net_compiled
    assert net.kernel("plain") is relax_net_plain
    with pytest.raises(ValueError, match=r"^unknown engine 'fast'; known: compiled, plain$"):
        net.kernel("fast")


def test_warm_up_hands_over_to_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """``engines.warm_up`` (called by the sandbox and before a batch forks its workers) runs
    the kernel's own warm-up, the one that compiles or loads the cache, exactly once."""
    from sim_core.model.readings import kernel

    calls: list[str] = []
    monkeypatch.setattr(kernel, "warm_up", lambda modules: calls.append("warm_up"))
    engines.warm_up()
    assert calls == ["warm_up"]


def test_warm_up_runs_every_compiled_kernel_module(monkeypatch: pytest.MonkeyPatch) -> None:
    """The shared warm-up compiles the kernel of every registered reading (each module once)."""
    compiled_engine_or_skip()
    from sim_core.model.readings import net_kernel, sweep_kernel

    calls: list[str] = []
    monkeypatch.setattr(sweep_kernel, "warm_up", lambda: calls.append("sweep"))
    monkeypatch.setattr(net_kernel, "warm_up", lambda: calls.append("net"))
    engines.warm_up()
    assert calls == ["sweep", "net"]


def test_plain_engine_never_imports_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """Asking for "plain" (small scenes, or the user's choice) must not load a compiled kernel
    module: with numba that import costs seconds. The kernels are taken out of this process's
    modules first (and put back afterwards) so that an import would show."""
    import sim_core.model.readings

    for module in KERNEL_MODULES:
        monkeypatch.delitem(sys.modules, module, raising=False)
        monkeypatch.delattr(sim_core.model.readings, module.rpartition(".")[2], raising=False)
    _forget_compiled()
    for name, plain in PLAIN.items():
        assert engines.get_chain(name).kernel("plain") is plain
    assert not set(KERNEL_MODULES) & set(sys.modules)
    _forget_compiled()
