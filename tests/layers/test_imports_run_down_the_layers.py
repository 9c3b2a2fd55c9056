"""The layers hold: imports run from the front ends down to the model, never back up.

Every module's imports are read with :mod:`ast` (top level and inside
functions alike, since a lazy import is still a dependency) and checked
against the layer table below; the README's layout section must name every
module. The checker is itself tested on a small planted tree, so a rule that
silently stopped checking would fail here too.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from tests.conftest import ROOT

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
            # ``from pkg import sub`` imports the submodule when there is one.
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        else:
            continue
        out.update(t for t in targets if t in modules and t != name)
    return out


def import_graph(root: Path) -> dict[str, set[str]]:
    modules = project_modules(root)
    return {name: imports_of(name, path, modules) for name, path in modules.items()}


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
            if target.endswith("_cli") and name != "main":
                problems.append(f"{name} imports the command module {target}: only main.py may")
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


def readme_layout(readme: Path) -> str:
    text = readme.read_text(encoding="utf-8")
    match = re.search(r"^## Layout\n(.*?)(?=^## |\Z)", text, flags=re.S | re.M)
    assert match, "README.md has no '## Layout' section"
    return match.group(1)


def missing_from_layout(root: Path, layout: str) -> list[str]:
    """Modules the layout section does not name (as ``sim_core/x.py``; a package as ``sim_core/``)."""
    missing = []
    for path in project_modules(root).values():
        rel = path.relative_to(root).as_posix()
        shown = rel[: -len("__init__.py")] if path.name == "__init__.py" else rel
        if f"`{shown}`" not in layout:
            missing.append(shown)
    return missing


def stale_in_layout(root: Path, layout: str) -> list[str]:
    """Paths the layout section names (``` `x/y.py` ```) that are not files."""
    return [p for p in re.findall(r"`([\w/.-]+\.py)`", layout) if not (root / p).is_file()]


# ----------------------------------------------------------------- the project


def test_no_import_runs_back_up_the_layers() -> None:
    assert layer_problems(import_graph(ROOT)) == []


def test_no_two_files_import_each_other_even_round_a_circle() -> None:
    assert cycles(import_graph(ROOT)) == []


def test_the_readme_layout_names_every_module_and_no_missing_one() -> None:
    layout = readme_layout(ROOT / "README.md")
    assert missing_from_layout(ROOT, layout) == []
    assert stale_in_layout(ROOT, layout) == []


# ----------------------------------------------------- the checker on a planted tree


def plant(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


BASE = {
    "sim_core/__init__.py": "",
    "sim_core/a.py": "from .b import x\n",
    "sim_core/b.py": "x = 1\n",
    "draw/__init__.py": "",
    "draw/render.py": "from sim_core.a import x\n",
    "headless/__init__.py": "",
    "headless/replay_cli.py": "from draw import render\n",
    "sandbox/__init__.py": "",
    "sandbox/app.py": "import draw.render\n",
    "mfcr_cli.py": "COMMANDS = {'replay': 'headless.replay_cli'}\n",
    "main.py": "from mfcr_cli import COMMANDS\n",
}


def test_checker_passes_a_clean_tree(tmp_path: Path) -> None:
    graph = import_graph(plant(tmp_path, BASE))
    assert graph["draw.render"] == {"sim_core.a"}
    assert graph["headless.replay_cli"] == {"draw.render"}  # ``from pkg import sub`` is the submodule
    assert layer_problems(graph) == [] and cycles(graph) == []


@pytest.mark.parametrize(
    ("rel", "text", "expected"),
    [
        ("sim_core/b.py", "def f():\n    from draw.render import x\n", "sim_core.b imports draw.render"),
        ("draw/render.py", "import headless.replay_cli\n", "draw.render imports headless.replay_cli"),
        ("headless/figure.py", "from sandbox.app import x\n", "headless.figure imports sandbox.app"),
        ("sandbox/app.py", "from headless import replay_cli\n", "sandbox.app imports headless.replay_cli"),
        ("headless/figure.py", "from .replay_cli import x\n", "the command module headless.replay_cli"),
        ("gui/__init__.py", "", "package 'gui' is not in the layer table"),
    ],
)
def test_checker_catches_an_import_back_up(tmp_path: Path, rel: str, text: str, expected: str) -> None:
    problems = layer_problems(import_graph(plant(tmp_path, {**BASE, rel: text})))
    assert any(expected in p for p in problems), problems


def test_checker_catches_a_circle_through_a_lazy_import(tmp_path: Path) -> None:
    tree = plant(tmp_path, {**BASE, "sim_core/b.py": "def f():\n    from . import a\n"})
    assert cycles(import_graph(tree)) == [["sim_core.a", "sim_core.b"]]


def test_checker_catches_a_module_missing_from_the_layout(tmp_path: Path) -> None:
    tree = plant(tmp_path, BASE)
    listed = "`sim_core/` `sim_core/a.py` `draw/` `draw/render.py` `headless/` `headless/replay_cli.py`"
    listed += " `sandbox/` `sandbox/app.py` `mfcr_cli.py` `main.py`"
    assert missing_from_layout(tree, listed) == ["sim_core/b.py"]
    assert stale_in_layout(tree, listed + " `sim_core/gone.py`") == ["sim_core/gone.py"]
