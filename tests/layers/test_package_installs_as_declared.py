"""The package installs as declared: version from one place, ranges the pins satisfy, assets found."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.version import Version

import mfcr_cli
from sim_core.files import assets
from sim_core.version import VERSION
from tests.conftest import ROOT

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def pins() -> dict[str, Version]:
    """Package name (normalised) -> pinned version, from requirements.txt."""
    out = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            req = Requirement(line)
            (spec,) = req.specifier
            out[re.sub(r"[-_.]+", "-", req.name).lower()] = Version(spec.version)
    return out


def test_every_declared_dependency_admits_its_pin() -> None:
    pinned = pins()
    project = PYPROJECT["project"]
    declared = list(project["dependencies"])
    for extra in project["optional-dependencies"].values():
        declared += extra
    for text in declared:
        req = Requirement(text)
        name = re.sub(r"[-_.]+", "-", req.name).lower()
        assert name in pinned, f"{req.name} is declared but not pinned in requirements.txt"
        assert req.specifier.contains(pinned[name]), f"{text} excludes the pin {pinned[name]}"


def test_the_version_is_written_once_and_both_commands_print_it(capsys: pytest.CaptureFixture[str]) -> None:
    assert PYPROJECT["project"]["dynamic"] == ["version"]
    assert PYPROJECT["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "sim_core.version.VERSION"}
    for prog in ("main.py", "mfcr"):
        with pytest.raises(SystemExit) as done:
            mfcr_cli.main(["--version"], prog=prog)
        assert done.value.code == 0
        assert capsys.readouterr().out == f"{prog} {VERSION}\n"


def test_main_py_is_the_same_command_table() -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "main.py"), "--help"], capture_output=True, text=True, check=True
    ).stdout
    for name in mfcr_cli.COMMANDS:
        assert name in out
    assert PYPROJECT["project"]["scripts"] == {"mfcr": "mfcr_cli:console"}


def test_every_command_module_is_packaged() -> None:
    packages = set(PYPROJECT["tool"]["setuptools"]["packages"])
    for module, _help in mfcr_cli.COMMANDS.values():
        assert module.rpartition(".")[0] in packages
        importlib.import_module(module)  # and it imports


def test_an_installed_copy_finds_its_packaged_assets(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # An installed copy: no assets/ beside sim_core, the package data of mfcr_assets instead.
    site = tmp_path / "site"
    (site / "mfcr_assets" / "scenes").mkdir(parents=True)
    monkeypatch.setattr(assets, "ROOT", tmp_path / "no-checkout")
    monkeypatch.syspath_prepend(str(site))
    importlib.invalidate_caches()
    assert assets._find_assets() == site / "mfcr_assets"


def test_the_checkout_assets_come_first() -> None:
    assert assets._find_assets() == ROOT / "assets"
    assert assets.DEFAULT_SCENE == ROOT / "assets" / "scenes" / "fig2a.json"
    assert assets.DEFAULT_SCENE.is_file() and (assets.TARGETS_DIR / "P.csv").is_file()


def test_every_top_level_package_is_packaged() -> None:
    # A package left out of the list installs without it: `mfcr trace` would then fail
    # on an installed copy only, never in a checkout.
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    on_disk = {p.parent.name for p in ROOT.glob("*/__init__.py")} - {"tests", "bench", "assets"}
    assert on_disk <= listed, sorted(on_disk - listed)
