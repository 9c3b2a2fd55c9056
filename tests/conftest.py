"""Test set-up: no screen, no sound, and the project root importable."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

# Python's bytecode cache, as a user's checkout has it. The shared environment this project is
# built in sets PYTHONDONTWRITEBYTECODE=1; then each pytest worker compiles every project module
# and rewrites every test module's asserts from source again (collection: 15 s of CPU instead of
# 7 s), and so does each command a test starts in a fresh interpreter. The suite writes the cache
# as Python does by default (``__pycache__`` beside the sources, ignored by git), for itself and
# for the processes it starts (they inherit the environment). A test of that variable sets it.
if os.environ.pop("PYTHONDONTWRITEBYTECODE", None):
    sys.dont_write_bytecode = False

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SCENES = ROOT / "assets" / "scenes"

from sim_core.model.chain import ChainState  # noqa: E402  (after the path set-up above)

if TYPE_CHECKING:
    from sim_core.model.specs import PushSpec, Scene


PROCESS_FOLDERS = {"MFCR_SANDBOX_STATE": "sandbox-state.json", "MFCR_CRASH_DIR": "crash-logs"}
"""Where the code writes outside a command's own output, by environment variable: each test
process (each pytest-xdist worker) points them into its own temporary folder."""


@pytest.fixture(scope="session", autouse=True)
def own_state_file_and_crash_logs(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """The sandbox's state file and the crash logs of this test process go to a folder of its
    own, so tests running in parallel (``-n 2``) never share one in the user's home or in
    /tmp, and a run leaves nothing there. Subprocesses inherit the variables. A test of the
    default places sets or clears them itself (``monkeypatch``)."""
    base = tmp_path_factory.mktemp("process-folders")
    before = {name: os.environ.get(name) for name in PROCESS_FOLDERS}
    for name, leaf in PROCESS_FOLDERS.items():
        os.environ[name] = str(base / leaf)
    yield
    for name, value in before.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


@pytest.hookimpl(tryfirst=True)  # registered after pytest-xdist, so this runs before its own hook
def pytest_cmdline_main(config: pytest.Config) -> None:
    """``-n N`` without a ``--dist`` of its own distributes by group (``--dist loadgroup``): the
    tests sharing a module fixture then run on one worker (:func:`module_fixture_group`).

    Set here rather than in ``addopts``: there, pytest-xdist's option made a run without the
    plugin (``-p no:xdist``) a usage error. ``-n 0`` and ``-p no:xdist`` run in one process."""
    option = config.option
    if getattr(option, "numprocesses", None) and option.dist == "no" and not option.distload:
        option.dist = "loadgroup"
    # A worker parses the same command line, without this choice: it is told (below) whether
    # to send its tests' group names, as it would have been with ``--dist loadgroup`` given.
    if getattr(config, "workerinput", {}).get(LOADGROUP):
        option.loadgroup = True


LOADGROUP = "mfcr_loadgroup"
"""The key of a worker's input saying the run distributes by group."""


@pytest.hookimpl(optionalhook=True)  # a pytest-xdist hook: absent under ``-p no:xdist``
def pytest_configure_node(node: Any) -> None:
    """Tell each worker whether the run distributes by group (:func:`pytest_cmdline_main`)."""
    node.workerinput[LOADGROUP] = node.config.option.dist == "loadgroup"


def pytest_configure(config: pytest.Config) -> None:
    """Before pytest-xdist starts its workers (``-n 2``), fill numba's disk cache once when a
    kernel has no entry yet (a fresh clone): the workers then load the kernels instead of both
    compiling them at the same time (``tests/kernel_warm_up.py``, docs/testing.md)."""
    if hasattr(config, "workerinput") or config.getoption("collectonly"):
        return
    if getattr(config.option, "dist", "no") == "no" or not getattr(config.option, "tx", None):
        return  # one process: it compiles each kernel once anyway, when a test first calls it
    from tests.kernel_warm_up import cache_looks_warm, warm_in_parallel

    if not cache_looks_warm():
        warm_in_parallel()


@pytest.fixture(scope="session")
def warm(tmp_path_factory: pytest.TempPathFactory) -> None:
    """Run a replay and a sweep once in this test process, so every child the crash and signal
    harnesses fork starts warm (imports done, display up); pytest's own signal handlers are
    kept (:func:`tests.builders.warm_commands`). Only the tests that fork ask for it.

    Session-scoped, not a module fixture of each harness: then it is no reason to group a
    harness's tests on one worker (:func:`module_fixture_group`). The replays and sweeps
    crashed at every step (minutes of CPU between them) spread over both workers, and each
    worker warms up at most once, as often as the two harness files' own fixtures did."""
    from tests.builders import warm_commands

    warm_commands(tmp_path_factory.mktemp("warm"))


SLOW_LIST = Path(__file__).with_name("slow_tests.txt")
"""Tests measured as long (over 0.5 s, ``bench/slow_tests.py``) that the fast tier leaves out."""


@pytest.hookimpl(tryfirst=True)  # before ``-m`` deselects by marker
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark ``slow`` every test listed in :data:`SLOW_LIST`."""
    listed = {
        line.strip()
        for line in SLOW_LIST.read_text(encoding="utf-8").splitlines()
        if line.strip() and not line.startswith("#")
    }
    for item in items:
        if item.nodeid in listed:
            item.add_marker(pytest.mark.slow)
        group = module_fixture_group(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))


def module_fixture_group(item: pytest.Item) -> str | None:
    """The test's file when the test uses a module-scoped fixture defined in that file, else None.

    Under ``-n 2`` (``--dist loadgroup``, ``pyproject.toml``) the tests of one group run on one
    worker, so a module fixture (two rounds of every command, a generated video, a Dask
    cluster) is built once per run rather than once on each worker that draws one of its tests.
    """
    module = item.nodeid.split("::", 1)[0]
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return None
    for name in info.names_closure:
        for fixture in info.name2fixturedefs.get(name, ()):
            if fixture.scope == "module" and fixture.baseid == module:
                return module
    return None


# Helpers only the tests use (kept here, not in the library).


def shapes_to_csv(shapes: dict[str, Any]) -> str:
    """CSV text for shapes (with a ``robot`` column unless the one key is ``NO_ROBOT``)."""
    from sim_core.files.csv_shapes import NO_ROBOT

    with_robot = list(shapes) != [NO_ROBOT]
    lines = ["robot,x_um,y_um" if with_robot else "x_um,y_um"]
    for name, pts in shapes.items():
        for x, y in np.asarray(pts, dtype=np.float64):
            lines.append(f"{name},{x:.6g},{y:.6g}" if with_robot else f"{x:.6g},{y:.6g}")
    return "\n".join(lines) + "\n"


def push_variants(scene: Scene, pushes: Sequence[Sequence[PushSpec]]) -> list[Scene]:
    """``scene`` with each entry of ``pushes`` as its list of pushes."""
    return [scene.with_pushes(p) for p in pushes]


def copy_state(state: ChainState) -> ChainState:
    """An independent copy of a state (positions and pins; the layout is shared)."""
    return ChainState(state.positions.copy(), state.rest_um, state.pinned.copy(), state.robots)


# --- Hypothesis: fixed seeds in CI, a long run on demand ------------------------------
# "ci" (the default) is derandomized: the examples are drawn from a seed derived from
# each test's source, so a verdict never depends on the run. "long" draws fresh random
# examples, many more of them; a failure prints the seed to rerun it with
# (`--hypothesis-seed=N`). Select with HYPOTHESIS_PROFILE=long (docs/testing.md).
from hypothesis import HealthCheck, settings  # noqa: E402

LONG_FACTOR = 25
"""How many times more examples each property test draws under the "long" profile."""

settings.register_profile(
    "ci",
    derandomize=True,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "long",
    derandomize=False,
    max_examples=100 * LONG_FACTOR,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(PROFILE)


def examples(n: int) -> int:
    """``n`` examples under the "ci" profile, ``LONG_FACTOR`` times as many under "long".

    Tests that set their own ``max_examples`` pass it through here, so the long
    run really draws more examples for them too.
    """
    return n * LONG_FACTOR if PROFILE == "long" else n
