"""The layers hold: imports run from the front ends down to the model, never back up.

Every module's imports are read with :mod:`ast` (top level and inside
functions alike, since a lazy import is still a dependency) and checked
against three tables: the layers (front ends above ``draw``, ``observe`` and
``sim_core``), the rooms inside ``sim_core`` (``model`` below ``rod`` below
``files``; ``studies`` on top; ``errors`` and ``version`` under all), and the
faces: a front end imports a room's ``__init__``, never a module inside it.
docs/architecture.md must name every module, and no module that is gone. Each
checker is itself tested on a small planted tree, so a rule that silently
stopped checking would fail here too.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from tests.conftest import ROOT

THIS_FILE = "tests/layers/test_imports_run_down_the_layers.py"

ALLOWED: dict[str, set[str]] = {
    "sim_core": {"sim_core"},
    "draw": {"sim_core", "draw"},
    "observe": {"sim_core", "draw", "observe"},
    "headless": {"sim_core", "draw", "observe", "headless"},
    "sandbox": {"sim_core", "draw", "observe", "sandbox"},
    "mfcr_cli": {"sim_core", "draw", "observe", "headless", "sandbox", "mfcr_cli"},
    "main": {"mfcr_cli", "main"},
}
"""Layer (top-level package or module) -> the project layers it may import."""

TOP_MODULES = ("main", "mfcr_cli")

ROOMS: dict[str, set[str]] = {
    "sim_core.errors": set(),
    "sim_core.version": set(),
    "sim_core.options": {"sim_core.errors"},
    "sim_core.model": {"sim_core.errors"},
    "sim_core.rod": {"sim_core.model", "sim_core.errors"},
    "sim_core.files": {"sim_core.model", "sim_core.rod", "sim_core.errors"},
    "sim_core.execution": {"sim_core.errors"},
    "sim_core.studies": {
        "sim_core.errors", "sim_core.version", "sim_core.model", "sim_core.rod", "sim_core.files",
        "sim_core.execution",
    },
}  # fmt: skip
"""Room of sim_core (a package, or a top-level module) -> the other rooms its modules may import.
``sim_core`` itself, the face of faces, may import every room; a room never imports it (it
imports the rooms, so that would be a circle)."""

FACES = frozenset(
    {"sim_core", "sim_core.model", "sim_core.rod", "sim_core.files", "sim_core.studies", "sim_core.execution"}
)
"""What a front end may import from sim_core: the package faces (their ``__init__``), nothing inside."""

FRONT_ENDS = ("headless", "sandbox", "draw", "observe", "mfcr_cli", "main", "bench")
"""The layers that use sim_core through its faces (bench/ scripts included)."""


def project_modules(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every package with an ``__init__.py`` and the top-level modules."""
    found: dict[str, Path] = {}
    for init in sorted(root.glob("*/__init__.py")):
        package = init.parent
        if package.name in ("tests", "bench"):
            continue
        for path in sorted(package.rglob("*.py")):
            parts = path.relative_to(root).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    for name in TOP_MODULES:
        if (root / f"{name}.py").is_file():
            found[name] = root / f"{name}.py"
    return found


def bound_names(path: Path) -> set[str]:
    """The names a package's ``__init__.py`` binds at its top level (imports, assignments, defs)."""
    if path.name != "__init__.py":
        return set()
    names: set[str] = set()
    body = ast.parse(path.read_text(encoding="utf-8")).body
    # A lazy face binds its names under ``if TYPE_CHECKING:`` (and at run time on first use).
    for node in [*body, *(n for block in body if isinstance(block, ast.If) for n in block.body)]:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names.update((a.asname or a.name).split(".")[0] for a in node.names)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                names.update(n.id for n in ast.walk(target) if isinstance(n, ast.Name))
    return names


def imports_of(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules that module ``name`` imports (anywhere in the file)."""
    is_package = path.name == "__init__.py"
    package = name if is_package else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = package.split(".")
                base_parts = base_parts[: len(base_parts) - (node.level - 1)]
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            # ``from pkg import sub`` imports the submodule when there is one, unless the
            # package's face binds that name itself (``from .plan import plan``): then the
            # name is the face's, as Python resolves it.
            face_names = bound_names(modules[base]) if base in modules else set()
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in modules and a.name not in face_names else base
                for a in node.names
            ]
        else:
            continue
        out.update(t for t in targets if t in modules and t != name)
    return out


def bench_scripts(root: Path) -> dict[str, Path]:
    """``bench.<name>`` -> file for the benchmark scripts (run as scripts, so not a package)."""
    return {f"bench.{p.stem}": p for p in sorted((root / "bench").glob("*.py"))}


def import_graph(root: Path) -> dict[str, set[str]]:
    modules = project_modules(root)
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


def front_end_graph(root: Path) -> dict[str, set[str]]:
    """The import graph of the project's modules and the bench scripts (which import project modules)."""
    modules = project_modules(root)
    found = {**modules, **bench_scripts(root)}
    return {name: imports_of(name, path, modules) for name, path in found.items()}


def layer_problems(graph: dict[str, set[str]]) -> list[str]:
    """One line per import that runs against the layer table or reaches a command module."""
    problems = []
    for name, targets in sorted(graph.items()):
        layer = name.split(".")[0]
        if layer not in ALLOWED:
            problems.append(
                f"{name}: package {layer!r} is not in the layer table of "
                "tests/layers/test_imports_run_down_the_layers.py"
            )
            continue
        for target in sorted(targets):
            if target.split(".")[0] not in ALLOWED[layer]:
                problems.append(f"{name} imports {target}: {layer} may import only {sorted(ALLOWED[layer])}")
            if target.startswith("headless.commands.") and name != "main":
                problems.append(f"{name} imports the command module {target}: only main.py may")
    return problems


def room_of(name: str) -> str:
    """``sim_core.model.readings.kernel`` -> ``sim_core.model``; ``sim_core`` -> ``sim_core``."""
    return ".".join(name.split(".")[:2])


def room_problems(graph: dict[str, set[str]]) -> list[str]:
    """One line per import inside sim_core that runs against the room table (:data:`ROOMS`)."""
    problems = []
    for name, targets in sorted(graph.items()):
        if name.split(".")[0] != "sim_core" or name == "sim_core":
            continue
        room = room_of(name)
        if room not in ROOMS:
            problems.append(f"{name}: room {room!r} is not in the room table (ROOMS) of {THIS_FILE}")
            continue
        for target in sorted(targets):
            other = room_of(target)
            if other != room and other not in ROOMS[room]:
                allowed = ", ".join(sorted(ROOMS[room])) or "nothing of the project"
                problems.append(f"{name} imports {target}: {room} may import only {allowed}")
    return problems


def face_of(target: str) -> str:
    """The face a front end should import ``target``'s names from: the nearest enclosing face."""
    parts = target.split(".")
    return next(".".join(parts[:k]) for k in range(len(parts), 0, -1) if ".".join(parts[:k]) in FACES)


def face_problems(graph: dict[str, set[str]]) -> list[str]:
    """One line per front-end import of a module inside a sim_core package instead of its face."""
    problems = []
    for name, targets in sorted(graph.items()):
        if name.split(".")[0] not in FRONT_ENDS:
            continue
        for target in sorted(targets):
            if target.split(".")[0] == "sim_core" and target not in FACES:
                problems.append(f"{name} imports {target}: a front end imports the face {face_of(target)}")
    return problems


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every group of two or more modules that import each other, directly or round a circle (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return groups


ARCHITECTURE = "docs/architecture.md"
"""The page that names every package and module with its one-line job."""


def missing_from_layout(root: Path, layout: str) -> list[str]:
    """Modules the layout page does not name (as ``sim_core/x.py``; a package as ``sim_core/``)."""
    missing = []
    for path in project_modules(root).values():
        rel = path.relative_to(root).as_posix()
        shown = rel[: -len("__init__.py")] if path.name == "__init__.py" else rel
        if f"`{shown}`" not in layout:
            missing.append(shown)
    return missing


def stale_in_layout(root: Path, layout: str) -> list[str]:
    """Paths the layout page names (``` `x/y.py` ```) that are not files."""
    return [p for p in re.findall(r"`([\w/.-]+\.py)`", layout) if not (root / p).is_file()]


# ----------------------------------------------------------------- the project


def test_no_import_runs_back_up_the_layers() -> None:
    assert layer_problems(import_graph(ROOT)) == []


def test_inside_sim_core_rooms_import_only_the_rooms_below() -> None:
    assert room_problems(import_graph(ROOT)) == []


def test_front_ends_import_sim_core_only_through_its_faces() -> None:
    assert face_problems(front_end_graph(ROOT)) == []


def test_no_two_files_import_each_other_even_round_a_circle() -> None:
    assert cycles(import_graph(ROOT)) == []


def test_the_architecture_page_names_every_module_and_no_missing_one() -> None:
    layout = (ROOT / ARCHITECTURE).read_text(encoding="utf-8")
    missing = missing_from_layout(ROOT, layout)
    assert not missing, f"{ARCHITECTURE} does not name (in backquotes, with its one-line job): {missing}"
    stale = stale_in_layout(ROOT, layout)
    assert not stale, f"{ARCHITECTURE} names files that do not exist: {stale}"


# ----------------------------------------------------- the checker on a planted tree


def plant(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


BASE = {
    "sim_core/__init__.py": "from .errors import InputError\nfrom .version import VERSION\n",
    "sim_core/errors.py": "class InputError(ValueError): ...\n",
    "sim_core/version.py": "VERSION = '1'\n",
    "sim_core/model/__init__.py": "from .push import PushRun\n",
    "sim_core/model/chain.py": "x = 1\n",
    "sim_core/model/push.py": "from sim_core import errors\nfrom .chain import x\nfrom . import readings\n",
    "sim_core/model/readings/__init__.py": "",
    "sim_core/model/readings/net.py": "from ..chain import x\n",
    "sim_core/rod/__init__.py": "from .push import RodPush\n",
    "sim_core/rod/push.py": "from sim_core.model.push import PushRun\n",
    "sim_core/files/__init__.py": "from .scene import load_scene\n",
    "sim_core/files/scene.py": "from sim_core.model import PushRun\nfrom sim_core.rod import push\n",
    "sim_core/execution/__init__.py": "from .pool import run\n",
    "sim_core/execution/pool.py": "from sim_core.errors import InputError\n",
    "sim_core/studies/__init__.py": "from .fit import fit\n",
    "sim_core/studies/fit.py": "from sim_core.files import scene\nfrom sim_core.execution import pool\n",
    "draw/__init__.py": "",
    "draw/render.py": "from sim_core.model import PushRun\n",
    "headless/__init__.py": "",
    "headless/commands/__init__.py": "",
    "headless/commands/replay.py": "from draw import render\nfrom sim_core import InputError\n",
    "sandbox/__init__.py": "",
    "sandbox/app.py": "import draw.render\nimport sim_core.files\n",
    "observe/__init__.py": "",
    "observe/trace.py": "from sim_core import model\nfrom sim_core.execution import run\n",
    "mfcr_cli.py": "COMMANDS = {'replay': 'headless.commands.replay'}\n",
    "main.py": "from mfcr_cli import COMMANDS\n",
    "bench/bench_x.py": "from sim_core.studies import fit\n",
}
"""A tree that keeps every rule: the rooms import only down, the front ends only faces."""


def test_checker_passes_a_clean_tree(tmp_path: Path) -> None:
    tree = plant(tmp_path, BASE)
    graph = import_graph(tree)
    assert graph["draw.render"] == {"sim_core.model"}
    assert graph["headless.commands.replay"] == {"draw.render", "sim_core"}  # ``from pkg import sub``
    assert graph["sim_core.files.scene"] == {"sim_core.model", "sim_core.rod.push"}
    front = front_end_graph(tree)
    # ``fit`` is a module of studies and a name its face binds: Python gives the face's name.
    assert front["bench.bench_x"] == {"sim_core.studies"}
    assert layer_problems(graph) == [] and cycles(graph) == []
    assert room_problems(graph) == [] and face_problems(front) == []


@pytest.mark.parametrize(
    ("rel", "text", "expected"),
    [
        ("sim_core/model/chain.py", "def f():\n    from draw.render import x\n",
         "sim_core.model.chain imports draw.render"),
        ("draw/render.py", "import headless.commands.replay\n",
         "draw.render imports headless.commands.replay"),
        ("headless/reports/figure.py", "from sandbox.app import x\n",
         "headless.reports.figure imports sandbox.app"),
        ("sandbox/app.py", "from headless.commands import replay\n",
         "sandbox.app imports headless.commands.replay"),
        ("headless/reports/figure.py", "from ..commands.replay import x\n",
         "the command module headless.commands.replay"),
        ("gui/__init__.py", "", "package 'gui' is not in the layer table"),
    ],
)  # fmt: skip
def test_checker_catches_an_import_back_up(tmp_path: Path, rel: str, text: str, expected: str) -> None:
    problems = layer_problems(import_graph(plant(tmp_path, {**BASE, rel: text})))
    assert any(expected in p for p in problems), problems


@pytest.mark.parametrize(
    ("rel", "text", "expected"),
    [
        # The known case of today: the runner reaches into the rod.
        ("sim_core/model/runner.py", "def f():\n    from sim_core.rod import push\n",
         "sim_core.model.runner imports sim_core.rod.push: sim_core.model may import only sim_core.errors"),
        ("sim_core/model/readings/net.py", "from sim_core.files import scene\n",
         "sim_core.model.readings.net imports sim_core.files.scene: sim_core.model may"),
        ("sim_core/model/chain.py", "from sim_core import InputError\n",
         "sim_core.model.chain imports sim_core: sim_core.model may"),
        ("sim_core/model/chain.py", "from sim_core.version import VERSION\n",
         "sim_core.model.chain imports sim_core.version"),
        ("sim_core/rod/push.py", "from sim_core.files import load_scene\n",
         "sim_core.rod.push imports sim_core.files: sim_core.rod may import only sim_core.errors, sim"),
        ("sim_core/files/scene.py", "from sim_core.studies import fit\n",
         "sim_core.files.scene imports sim_core.studies: sim_core.files may"),
        ("sim_core/execution/pool.py", "import sim_core.model\n",
         "sim_core.execution.pool imports sim_core.model: sim_core.execution may import only sim_core.err"),
        ("sim_core/errors.py", "from sim_core.model import chain\n",
         "sim_core.errors imports sim_core.model.chain: sim_core.errors may import only nothing of the"),
        ("sim_core/version.py", "from .errors import InputError\n",
         "sim_core.version imports sim_core.errors: sim_core.version may import only nothing"),
        ("sim_core/gui/__init__.py", "", "room 'sim_core.gui' is not in the room table"),
        ("sim_core/helpers.py", "", "room 'sim_core.helpers' is not in the room table"),
    ],
)  # fmt: skip
def test_room_checker_catches_an_import_across_the_rooms(
    tmp_path: Path, rel: str, text: str, expected: str
) -> None:
    problems = room_problems(import_graph(plant(tmp_path, {**BASE, rel: text})))
    assert any(expected in p for p in problems), problems


def test_room_checker_lets_studies_use_every_room_and_a_room_itself(tmp_path: Path) -> None:
    studies = "from sim_core.rod import push\nfrom sim_core.model.readings import net\nimport sim_core.errors"
    inside = "from ..chain import x\nfrom sim_core.model.push import PushRun\n"  # deep inside its own room
    extra = {"sim_core/studies/plan.py": studies, "sim_core/model/readings/two.py": inside}
    tree = plant(tmp_path, {**BASE, **extra})
    assert room_problems(import_graph(tree)) == []


@pytest.mark.parametrize(
    ("rel", "text", "expected"),
    [
        ("observe/trace.py", "from sim_core.model.push import PushRun\n",
         "observe.trace imports sim_core.model.push: a front end imports the face sim_core.model"),
        ("headless/commands/replay.py", "def f():\n    import sim_core.files.scene\n",
         "headless.commands.replay imports sim_core.files.scene: a front end imports the face "
         "sim_core.files"),
        ("sandbox/app.py", "from sim_core.model import readings\n",
         "sandbox.app imports sim_core.model.readings: a front end imports the face sim_core.model"),
        ("draw/render.py", "from sim_core.errors import InputError\n",
         "draw.render imports sim_core.errors: a front end imports the face sim_core"),
        ("mfcr_cli.py", "from sim_core.version import VERSION\n", "mfcr_cli imports sim_core.version"),
        ("main.py", "from sim_core.rod.push import RodPush\n", "main imports sim_core.rod.push"),
        ("bench/bench_x.py", "from sim_core.model.readings import net\n",
         "bench.bench_x imports sim_core.model.readings.net: a front end imports the face sim_core.model"),
    ],
)  # fmt: skip
def test_face_checker_catches_a_front_end_reaching_inside_a_room(
    tmp_path: Path, rel: str, text: str, expected: str
) -> None:
    problems = face_problems(front_end_graph(plant(tmp_path, {**BASE, rel: text})))
    assert any(expected in p for p in problems), problems


def test_face_checker_leaves_sim_core_and_tests_alone(tmp_path: Path) -> None:
    """Inside sim_core (and in tests/) modules import modules directly: that is the rule, not a fault."""
    tree = plant(tmp_path, {**BASE, "tests/test_x.py": "from sim_core.model.push import PushRun\n"})
    assert face_problems(front_end_graph(tree)) == []


def test_checker_catches_a_circle_through_a_lazy_import(tmp_path: Path) -> None:
    tree = plant(tmp_path, {**BASE, "sim_core/model/chain.py": "def f():\n    from . import push\n"})
    assert cycles(import_graph(tree)) == [["sim_core.model.chain", "sim_core.model.push"]]


def test_checker_catches_a_module_missing_from_the_layout(tmp_path: Path) -> None:
    tree = plant(tmp_path, BASE)
    listed = " ".join(f"`{rel.removesuffix('__init__.py')}`" for rel in BASE if not rel.startswith("bench/"))
    listed = listed.replace("`sim_core/model/chain.py`", "")
    assert missing_from_layout(tree, listed) == ["sim_core/model/chain.py"]
    assert stale_in_layout(tree, listed + " `sim_core/gone.py`") == ["sim_core/gone.py"]
