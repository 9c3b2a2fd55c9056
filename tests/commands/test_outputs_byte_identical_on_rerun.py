"""Every file a command writes is byte-identical when it runs again on the same input and
machine: figures (PNG/SVG/PDF), frames and GIFs, videos (MP4, TIFF stacks, PNG folders), CSV and
JSON. Each command runs twice, in separate processes (another hash seed each) at least a second
apart (so a creation date to the second would differ), and the two outputs are compared.

A round's nine runs share one fresh interpreter (:data:`ROUND`, as ``main.py`` runs a command,
one after another): the two rounds are still two processes with their own hash seeds and
clocks, and each run's place in its process is the same in both rounds, so what is compared
is unchanged; 16 of the 18 interpreter starts (imports, numba's cache loads) are saved."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import ROOT

# name -> (argv with OUT for the output path and IN/ for the round's folder, output path). Each
# round runs in its own folder on its own videos with relative paths, so the paths recorded in
# the outputs (a traced scene's image.path, compare.json's video) are the same in both rounds.
RUNS: dict[str, tuple[list[str], str]] = {
    "replay": (["replay", "fig2a", "--figure", "--frames", "--out", "OUT"], "replay"),
    "replay-compare": (
        ["replay", "fig2a", "--compare", "rod", "--rod", "reference", "--out", "OUT"],
        "rodcmp",
    ),
    "sweep": (["sweep", "fig2a", "--param", "alpha=0.2:0.5:3", "--out", "OUT"], "sweep"),
    "synth-mp4": (["synth", "fig2a", "--um-per-px", "1", "--out", "OUT"], "video.mp4"),
    "synth-tiff": (["synth", "fig2a", "--out", "OUT"], "stack.tif"),  # 0.5 um/px: fine enough to track
    "synth-pngs": (["synth", "fig2a", "--um-per-px", "1", "--out", "OUT"], "pngs"),
    "compare": (
        ["compare", "IN/video.mp4", "--scene", "fig2a", "--um-per-px", "1", "--out", "OUT"],
        "compare",
    ),
    "trace": (["trace", "IN/stack.tif", "--out", "OUT"], "traced.json"),
    "track": (
        ["track", "IN/stack.tif", "--scene", "fig2a", "--point", "150,10", "--out", "OUT"],
        "track.csv",
    ),
}
ORDER = list(RUNS)  # compare, trace and track read their round's synth outputs (IN)

pytestmark = pytest.mark.slow
"""Every test here reads the module's two rounds of every command (about 100 s of CPU at load 9), so the
whole module is slow: listing one test would leave the rounds to whichever test the fast tier
runs first."""


ROUND = """
import json, sys
from mfcr_cli import finish, install_early, main
install_early()
for name, argv in json.loads(sys.argv[1]):
    status = main(argv)
    if status != 0:
        print(f"{name}: exit {status}", file=sys.stderr)
        finish(1)
finish(0)
"""
"""One round: every run of :data:`ORDER` in this process, as ``main.py`` runs one (signals
guarded from the start, its exit work done at the end); the first run that fails ends it."""


def files_of(path: Path) -> dict[str, bytes]:
    """Every file under ``path`` (hidden ones too, such as the manifest), or ``path`` itself."""
    if path.is_file():
        return {path.name: path.read_bytes()}
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def rounds(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two rounds of every run, each round in its own folder."""
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    env.pop("SOURCE_DATE_EPOCH", None)  # the test is of the default: no date at all
    env.pop("PYTHONHASHSEED", None)
    base = tmp_path_factory.mktemp("rounds")
    folders = [base / "one", base / "two"]
    for folder in folders:
        folder.mkdir()
        runs = [
            (name, [RUNS[name][1] if a == "OUT" else a.removeprefix("IN/") for a in RUNS[name][0]])
            for name in ORDER
        ]  # paths relative to the round's folder
        proc = subprocess.run(
            [sys.executable, "-c", ROUND, json.dumps(runs)],
            capture_output=True,
            text=True,
            env={**env, "PYTHONPATH": str(ROOT)},
            cwd=folder,
            timeout=1200,
        )
        assert proc.returncode == 0, proc.stderr
        time.sleep(1.1)  # the second round's files are written in another second
    return folders


@pytest.mark.parametrize("name", ORDER)
def test_a_second_run_writes_every_file_byte_for_byte_the_same(rounds: list[Path], name: str) -> None:
    out = RUNS[name][1]
    first, second = (files_of(folder / out) for folder in rounds)
    assert first, f"{name} wrote nothing"
    assert sorted(first) == sorted(second)
    differing = [f for f in first if first[f] != second[f]]
    assert differing == []


def test_every_output_kind_is_covered(rounds: list[Path]) -> None:
    # A check of the test itself: each kind of file the commands write is among those compared.
    suffixes = {Path(f).suffix for name in ORDER for f in files_of(rounds[0] / RUNS[name][1])}
    assert {".png", ".svg", ".pdf", ".gif", ".mp4", ".tif", ".csv", ".json"} <= suffixes
