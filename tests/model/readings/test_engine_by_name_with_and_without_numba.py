"""Which engine a caller gets by name, with numba, without it and without the kernel module.

Without numba (or when ``sim_core.model.readings.kernel`` cannot be imported at all) ``"auto"`` must give the
plain NumPy engines, ``"compiled"`` must be refused by name, the status must read
``"unavailable"`` (the sandbox shows no "compiling" screen then) and ``warm_up`` must do
nothing. With numba an emptied registry fills itself again, net engines included; asking for
"plain" never imports the kernel. Each case
empties the registries first: the module fills them once per process, so a test that ran
earlier would otherwise decide what these tests see.
"""

from __future__ import annotations

import sys

import pytest

from sim_core.model.readings import registry as engines
from sim_core.model.readings.net import relax_net_plain
from sim_core.model.readings.sweeps import relax_plain
from tests.readings import compiled_engine_or_skip


def _empty_registries(monkeypatch: pytest.MonkeyPatch) -> None:
    """The registries as a fresh process has them: the plain engines only."""
    monkeypatch.setattr(engines, "_ENGINES", {"plain": relax_plain})
    monkeypatch.setattr(engines, "_NET_ENGINES", {"plain": relax_net_plain})


def _check_plain_only() -> None:
    """What a caller sees when there is no compiled kernel."""
    assert engines.get_engine("auto") is relax_plain
    assert engines.get_engine() is relax_plain
    assert engines.get_net_engine("auto") is relax_net_plain
    assert engines.get_net_engine() is relax_net_plain
    assert engines.get_net_engine("plain") is relax_net_plain
    with pytest.raises(ValueError, match=r"^unknown engine 'compiled'; known: plain$"):
        engines.get_engine("compiled")
    with pytest.raises(ValueError, match=r"^unknown engine 'compiled'; known: plain$"):
        engines.get_net_engine("compiled")
    assert engines.compile_status() == "unavailable"
    assert engines.warm_up() is None  # nothing to compile, and no error


def test_without_numba_auto_is_plain(monkeypatch: pytest.MonkeyPatch) -> None:
    """The kernel module imports but numba is missing: its plain-Python functions (thousands
    of times slower than either engine) must never be offered as the compiled engine."""
    from sim_core.model.readings import kernel

    monkeypatch.setattr(kernel, "numba", None)
    _empty_registries(monkeypatch)
    _check_plain_only()
    assert "compiled" not in engines._ENGINES and "compiled" not in engines._NET_ENGINES


def test_without_kernel_module_auto_is_plain(monkeypatch: pytest.MonkeyPatch) -> None:
    """``sim_core.model.readings.kernel`` itself fails to import (injected): the plain engines, no error."""
    import sim_core.model.readings

    # None in sys.modules makes the import raise ImportError.
    monkeypatch.setitem(sys.modules, "sim_core.model.readings.kernel", None)
    monkeypatch.delattr(sim_core.model.readings, "kernel", raising=False)
    _empty_registries(monkeypatch)
    with pytest.raises(ImportError):
        from sim_core.model.readings import kernel  # noqa: F401  (the injection works)
    _check_plain_only()


def test_registry_refills_net_engines(monkeypatch: pytest.MonkeyPatch) -> None:
    """With numba, "auto", "compiled" and the default name all give the compiled net kernel
    again after the registries were emptied (asking for a net engine loads the kernel)."""
    compiled_engine_or_skip()
    from sim_core.model.readings import kernel

    _empty_registries(monkeypatch)
    assert engines.get_net_engine() is kernel.relax_net_compiled
    _empty_registries(monkeypatch)
    assert engines.get_net_engine("compiled") is kernel.relax_net_compiled
    assert engines.get_engine("compiled") is kernel.relax_compiled
    _empty_registries(monkeypatch)
    assert engines.get_net_engine("auto") is kernel.relax_net_compiled
    assert engines.get_net_engine("plain") is relax_net_plain
    assert sorted(engines._NET_ENGINES) == ["compiled", "plain"]
    with pytest.raises(ValueError, match=r"^unknown engine 'fast'; known: compiled, plain$"):
        engines.get_net_engine("fast")


def test_warm_up_hands_over_to_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """``engines.warm_up`` (called by the sandbox and before a batch forks its workers) runs
    the kernel's own warm-up, the one that compiles or loads the cache, exactly once."""
    from sim_core.model.readings import kernel

    calls: list[str] = []
    monkeypatch.setattr(kernel, "warm_up", lambda: calls.append("warm_up"))
    engines.warm_up()
    assert calls == ["warm_up"]


def test_plain_engine_never_imports_the_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """Asking for "plain" (small scenes, or the user's choice) must not load the compiled kernel
    module: with numba that import costs seconds. The kernel is taken out of this process's
    modules first (and put back afterwards) so that an import would show."""
    import sim_core.model.readings

    monkeypatch.delitem(sys.modules, "sim_core.model.readings.kernel", raising=False)
    monkeypatch.delattr(sim_core, "kernel", raising=False)
    _empty_registries(monkeypatch)
    assert engines.get_engine("plain") is relax_plain
    assert engines.get_net_engine("plain") is relax_net_plain
    assert "sim_core.model.readings.kernel" not in sys.modules
    assert sorted(engines._ENGINES) == ["plain"] and sorted(engines._NET_ENGINES) == ["plain"]
