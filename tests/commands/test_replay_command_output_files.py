"""``main.py replay`` run as a user runs it (a subprocess), checked through the files it writes."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pygame
import pytest

from draw.render import ROLE_COLOURS
from sim_core.files.scene import load_scene
from sim_core.model.roles import STRESS
from sim_core.model.runner import run_scene
from tests.conftest import ROOT, SCENES
from tests.readonly import read_only_for


def headless_env() -> dict[str, str]:
    """The environment of a machine with no screen and no SDL driver chosen:
    the command itself must pick the dummy driver."""
    return {k: v for k, v in os.environ.items() if k not in ("SDL_VIDEODRIVER", "DISPLAY", "WAYLAND_DISPLAY")}


def replay(*args: str | Path, prefix: list[str] = (), **kw: object) -> subprocess.CompletedProcess[str]:
    """Run ``main.py replay ARGS`` from the repository root, as a user would (``prefix``:
    a command to run it under, e.g. :func:`tests.readonly.read_only_for`'s)."""
    options: dict = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, **kw}
    return subprocess.run(
        [*prefix, sys.executable, "main.py", "replay", *map(str, args)],
        cwd=ROOT,
        env=headless_env(),
        text=True,
        timeout=120,
        **options,
    )


def tree(folder: Path) -> dict[str, bytes] | None:
    """Every file under ``folder`` (relative path -> contents), None if it does not exist."""
    if not folder.exists():
        return None
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def check_matches_sim_core(folder: Path, scene_path: Path) -> dict:
    """result.json and the CSVs equal an in-process run of the scene, float for float."""
    scene = load_scene(scene_path)
    expected = run_scene(scene)
    got = json.loads((folder / "result.json").read_text())
    assert got["scene"] == scene.name
    assert got["model"] == scene.params.to_dict()
    assert got["converged"] == expected.converged
    assert got["final_um"] == {name: pts.tolist() for name, pts in expected.final_points().items()}
    assert len(got["pushes"]) == len(expected.pushes)
    state = expected.state
    for k, (g, e) in enumerate(zip(got["pushes"], expected.pushes)):
        assert g["steps"] == e.steps
        assert g["stationary"] == e.stationary
        assert g["reason"] == e.reason
        flat = [state.robot(s["robot"]).start + s["index"] for s in g["stress"]]
        assert tuple(flat) == e.stress
        assert [
            state.robot(s["robot"]).start + s["index"] for s in g["threshold_points"]
        ] == e.threshold_points
        assert [name for r in state.robots for name in g["roles"][r.name]] == e.role_names()
        with open(folder / f"push-{k + 1:02d}.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert [float(r["x_um"]) for r in rows] == e.final[:, 0].tolist()
        assert [float(r["y_um"]) for r in rows] == e.final[:, 1].tolist()
        assert [float(r["displacement_um"]) for r in rows] == e.displacement_um.tolist()
        assert [r["role"] for r in rows] == e.role_names()
    with open(folder / "final.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["robot"], float(r["x_um"]), float(r["y_um"])) for r in rows] == [
        (name, x, y) for name, pts in expected.final_points().items() for x, y in pts.tolist()
    ]
    return got


def check_png(path: Path) -> pygame.Surface:
    """The PNG decodes, is not blank, and shows the stress-point colour of the renderer."""
    image = pygame.image.load(str(path))
    rgb = np.frombuffer(pygame.image.tobytes(image, "RGB"), dtype=np.uint8).reshape(-1, 3).astype(np.uint32)
    packed = np.unique((rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2])
    assert len(packed) > 15, f"{path.name} looks blank ({len(packed)} colours)"
    r, g, b = ROLE_COLOURS[STRESS]
    assert (r << 16 | g << 8 | b) in packed, f"{path.name} shows no stress point"
    return image


@pytest.mark.slow  # whole replays with figures in subprocesses
def test_replay_fig2a_writes_results_pngs_and_figure(tmp_path):
    out = tmp_path / "out"
    proc = replay(SCENES / "fig2a.json", "--out", out, "--figure")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # not a terminal: no progress line
    assert str(out) in proc.stdout
    got = check_matches_sim_core(out, SCENES / "fig2a.json")
    assert got["pushes"][0]["reason"] == "within_threshold"
    expected = ["result.json", "final.csv", "push-01.csv", "push-01.png", "final.png"]
    figures = ["figure.png", "figure.svg", "figure.pdf", "profile.png", "profile.svg", "profile.pdf"]
    assert sorted(tree(out)) == sorted([*expected, *figures, ".mfcr-outputs.json"])
    for name in ("push-01.png", "final.png"):
        check_png(out / name)
    figure = pygame.image.load(str(out / "figure.png"))
    assert figure.get_width() > 300 and figure.get_height() > 200
    root = ET.parse(out / "figure.svg").getroot()
    assert root.tag.endswith("svg")
    assert "initial shape" in (out / "figure.svg").read_text()  # the legend is there
    assert (out / "figure.pdf").read_bytes().startswith(b"%PDF")
    # No temporary folder left beside the output.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.slow  # whole replays with figures in subprocesses
def test_replay_several_scenes_one_folder_each(tmp_path):
    out = tmp_path / "many"
    scenes = [SCENES / "fig3b.json", SCENES / "fig4b-K.json"]
    proc = replay(*scenes, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == [".mfcr-outputs.json", "fig3b", "fig4b-K"]
    got = check_matches_sim_core(out / "fig3b", scenes[0])
    assert len(got["pushes"]) == 3
    for k in (1, 2, 3):
        check_png(out / "fig3b" / f"push-{k:02d}.png")
    got = check_matches_sim_core(out / "fig4b-K", scenes[1])
    assert sorted(got["final_um"]) == ["left", "right"]
    check_png(out / "fig4b-K" / "final.png")


@pytest.mark.slow  # whole replays with figures in subprocesses
def test_replay_frames_and_gif(tmp_path):
    from PIL import Image

    out = tmp_path / "talk"
    scene = SCENES / "fig2c-rest-15.json"
    proc = replay(scene, "--out", out, "--frames")
    assert proc.returncode == 0, proc.stderr
    steps = run_scene(load_scene(scene)).pushes[0].steps
    frames = sorted((out / "frames").glob("frame-*.png"))
    # the initial state, every time step, then the final state
    assert len(frames) == steps + 2
    first, last = pygame.image.load(str(frames[0])), pygame.image.load(str(frames[-2]))
    assert first.get_size() == last.get_size()
    assert pygame.image.tobytes(first, "RGB") != pygame.image.tobytes(last, "RGB")
    check_png(frames[len(frames) // 2])
    with Image.open(out / "animation.gif") as gif:
        assert gif.n_frames == steps + 2


@pytest.mark.slow  # whole replays with figures in subprocesses
def test_rerun_replaces_old_outputs_and_keeps_other_files(tmp_path):
    out = tmp_path / "out"
    assert replay(SCENES / "fig3b.json", "--out", out).returncode == 0
    (out / "notes.txt").write_text("mine")
    assert replay(SCENES / "fig2a.json", "--out", out).returncode == 0
    names = set(tree(out))
    assert "push-02.csv" not in names and "push-03.png" not in names  # fig3b's extra pushes are gone
    assert (out / "notes.txt").read_text() == "mine"
    check_matches_sim_core(out, SCENES / "fig2a.json")


def test_not_converged_writes_everything_and_exits_1(tmp_path):
    data = json.loads((SCENES / "fig2a.json").read_text())
    data["model"]["max_steps"] = 3
    scene = tmp_path / "short.json"
    scene.write_text(json.dumps(data))
    out = tmp_path / "out"
    proc = replay(scene, "--out", out)
    assert proc.returncode == 1, proc.stderr
    assert "not converged" in proc.stderr and "step limit" in proc.stderr
    got = check_matches_sim_core(out, scene)
    assert got["converged"] is False
    assert got["pushes"][0]["reason"] == "step_limit" and got["pushes"][0]["steps"] == 3
    check_png(out / "final.png")


def _bad_scene(tmp_path: Path, kind: str) -> Path:
    text = (SCENES / "fig2a.json").read_text()
    path = tmp_path / f"{kind}.json"
    if kind == "missing":
        return path
    if kind == "truncated":
        path.write_text(text[: len(text) // 2])
    elif kind == "not-json":
        path.write_text("robot: (10,10)-(150,10)\n")
    elif kind == "version":
        data = json.loads(text)
        data["version"] = 7
        path.write_text(json.dumps(data))
    return path


BAD_SCENES = {
    "missing": "file not found",
    "truncated": "truncated JSON",
    "not-json": "invalid JSON",
    "version": "version: expected 1, got 7",
}


@pytest.fixture(scope="module")
def earlier_replay(tmp_path_factory) -> Path:
    """An output folder holding an earlier replay and a file of the user's."""
    out = tmp_path_factory.mktemp("earlier") / "out"
    assert replay(SCENES / "fig2a.json", "--out", out).returncode == 0
    (out / "notes.txt").write_text("mine")
    return out


def _populated_out(tmp_path: Path, earlier: Path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(earlier, out)
    return out


def _check_error(proc: subprocess.CompletedProcess[str], where: Path | str, expected: str) -> None:
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"error: {where}: "), lines[0]
    assert expected in lines[0], lines[0]


@pytest.mark.parametrize("kind", sorted(BAD_SCENES))
def test_bad_scene_exits_2_and_leaves_output_as_it_was(tmp_path, kind, earlier_replay):
    out = _populated_out(tmp_path, earlier_replay)
    before = tree(out)
    bad = _bad_scene(tmp_path, kind)
    listing = sorted(p.name for p in tmp_path.iterdir())
    # the bad scene comes second: the good first one must not be written either
    proc = replay(SCENES / "fig3b.json", bad, "--out", out, "--figure")
    # A file that is not there is a wrong value on the command line; a file that is, a bad file.
    _check_error(proc, f"command line: SCENE: {str(bad)!r}" if kind == "missing" else bad, BAD_SCENES[kind])
    assert tree(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == listing


def test_output_folder_that_cannot_be_written(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    out = blocker / "out"
    proc = replay(SCENES / "fig2a.json", "--out", out)
    _check_error(proc, out, "--out: expected a folder path")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]
    proc = replay(SCENES / "fig2a.json", "--out", blocker)
    _check_error(proc, blocker, "--out: expected a folder, found a file")
    assert blocker.read_text() == "not a folder"


@pytest.mark.slow  # whole replays with figures in subprocesses
def test_read_only_output_folder(tmp_path, earlier_replay):
    out = _populated_out(tmp_path, earlier_replay)
    before = tree(out)
    with read_only_for(out) as prefix:
        proc = replay(SCENES / "fig2a.json", "--out", out, prefix=prefix)
    _check_error(proc, out, "not writable")
    assert tree(out) == before
    # The same folder, writable again: the replay goes through (the refusal was the folder's).
    assert replay(SCENES / "fig2a.json", "--out", out).returncode == 0


def test_progress_line_only_on_a_terminal(tmp_path):
    pty = pytest.importorskip("pty")
    master, slave = pty.openpty()
    try:
        proc = replay(SCENES / "fig2a.json", "--out", tmp_path / "out", stderr=slave)
        os.close(slave)
        slave = -1
        seen = b""
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:
                break
            if not chunk:
                break
            seen += chunk
    finally:
        if slave >= 0:
            os.close(slave)
        os.close(master)
    assert proc.returncode == 0
    assert b"push(es) done" in seen and b"\r" in seen


@pytest.mark.slow  # whole replays with figures in subprocesses
def test_no_arguments_without_a_screen_replays_fig2a_into_out(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(ROOT / "main.py")],
        cwd=tmp_path,
        env=headless_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "out"
    assert str(out) in proc.stdout  # says where the files are
    check_matches_sim_core(out, SCENES / "fig2a.json")
    assert (out / "figure.svg").exists() and (out / "final.png").exists()


@pytest.mark.parametrize(
    "command",
    [
        ["replay", str(SCENES / "fig3b.json")],
        ["import-track", str(ROOT / "no-track.csv"), "--scene", str(SCENES / "fig3b.json")],
        ["sweep", str(SCENES / "fig2a.json"), "--param", "alpha=0.2:0.5:2"],
        ["plan", "--scene", str(SCENES / "fig4b-P.json"), "--target", "P"],
        ["fit", "--scene", str(SCENES / "fig3b.json"), "--observed", str(ROOT / "no-shape.csv")],
    ],
    ids=lambda c: c[0],
)
def test_empty_out_is_refused_by_every_command(command, tmp_path, monkeypatch, capsys):
    # Path('') is the current folder: an empty --out must not write there.
    import main

    monkeypatch.chdir(tmp_path)
    for out in ("", "  "):
        assert main.main([*command, "--out", out]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: command line: --out: expected") and err.count("\n") == 1
        assert "empty" in err
    assert list(tmp_path.iterdir()) == []


def test_scene_folder_names_keep_unicode_letters_and_stay_safe():
    from dataclasses import replace

    from headless.commands.replay import folder_names

    scene = load_scene(SCENES / "fig3b.json")
    names = ["my scène ü", "../../etc", "..", ".hidden", "a/b\\c", "名前 3", "my scène ü"]
    got = folder_names([replace(scene, name=n) for n in names], ["s.json"] * len(names))
    assert got == ["my_scène_ü", "etc", "s", "hidden", "a_b_c", "名前_3", "my_scène_ü-2"]
