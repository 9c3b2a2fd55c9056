"""The work budget's estimate against the measured time, per command (issue 20).

    python bench/bench_budget.py [--quick]

For each case the command is run twice, each in its own process: once with
``--max-work 1``, whose one-line refusal states the command's own estimate
(``... about S s ...``: the estimated work over
:data:`sim_core.studies.budget.VISITS_PER_S`), and once with the budget out of
the way, timed inside the process around ``main.main`` (interpreter and
import start-up, about 1 s, left out: the budget prices the run, not the
start). Prints estimate, measured and their ratio; the rule (docs/guarantees.md)
is that every ratio lies within 3x either way for runs of a second or more.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import ROOT, describe

SCENES = ROOT / "assets" / "scenes"
FIG2A = SCENES / "fig2a.json"
ONE = """
import json, sys, time
sys.path.insert(0, {root!r})
import main
argv = json.loads(sys.argv[1])
t0 = time.perf_counter()
status = main.main(argv)
print(json.dumps({{"status": status, "seconds": time.perf_counter() - t0}}))
"""


def child(argv: list[str], cwd: Path) -> tuple[int, float, str]:
    """(status, seconds inside main.main, last stderr line) of one run."""
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    proc = subprocess.run(
        [sys.executable, "-c", ONE.format(root=str(ROOT)), json.dumps(argv)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
    )
    lines = proc.stdout.strip().splitlines()
    err = proc.stderr.strip().splitlines()
    if not lines:
        return proc.returncode, float("nan"), err[-1] if err else ""
    done = json.loads(lines[-1])
    return int(done["status"]), float(done["seconds"]), err[-1] if err else ""


def estimate_s(argv: list[str], cwd: Path) -> float:
    """The command's own estimate, read from its refusal under ``--max-work 1``."""
    status, _, line = child(["--max-work", "1", *argv], cwd)
    found = re.search(r"about ([0-9.e+-]+) s\)", line)
    if status != 2 or not found:
        raise SystemExit(f"no estimate for {argv}: status {status}, {line!r}")
    return float(found.group(1))


def many_pushes(path: Path, pushes: int) -> Path:
    """Fig. 2A with its push repeated ``pushes`` times (back and forth)."""
    data = json.loads(FIG2A.read_text())
    push = data["pushes"][0]
    back = json.loads(json.dumps(push))
    back["stress"][0]["path_um"] = [[150.0, 10.0]]
    data["pushes"] = [push if k % 2 == 0 else back for k in range(pushes)]
    path.write_text(json.dumps(data))
    return path


def slow(path: Path, factor: float) -> Path:
    """Fig. 2A at 1/``factor`` of its speed (``factor`` times the steps)."""
    data = json.loads(FIG2A.read_text())
    data["model"]["speed_um_per_s"] = data["model"].get("speed_um_per_s", 25.0) / factor
    path.write_text(json.dumps(data))
    return path


def shape_csv(path: Path, rows: int) -> Path:
    import math

    with path.open("w") as fh:
        fh.write("x_um,y_um\n")
        for k in range(rows):
            a = 0.6 * k / (rows - 1)
            fh.write(f"{10 + 140 * math.sin(a) / 0.6!r},{10 + 140 * (1 - math.cos(a)) / 0.6!r}\n")
    return path


def cases(tmp: Path, quick: bool) -> list[tuple[str, list[str]]]:
    scale = 1 if quick else 3
    shape = shape_csv(tmp / "shape.csv", 2_000 * scale)
    out: list[tuple[str, list[str]]] = [
        (f"replay {p.stem}", ["replay", str(p), "--out", f"r-{p.stem}"])
        for p in sorted(SCENES.glob("*.json"))
    ][: 4 if quick else None]
    out += [
        (
            f"replay, {100 * scale} pushes",
            ["replay", str(many_pushes(tmp / "m.json", 100 * scale)), "--out", "m"],
        ),
        ("replay --frames, 20x slower", ["replay", str(slow(tmp / "s.json", 20)), "--out", "f", "--frames"]),
        (
            f"sweep, {500 * scale} variants",
            [
                "sweep",
                str(FIG2A),
                "--param",
                f"threshold=0.01:0.3:{500 * scale}",
                "--out",
                "sw",
                "--no-shapes",
            ],
        ),
        (
            "plan, 10 evaluations",
            ["plan", "--scene", str(FIG2A), "--target", str(shape), "--out", "p", "--evaluations", "10"],
        ),
        ("fit, 0 evaluations", ["fit", "--scene", str(FIG2A), "--observed", str(shape), "--out", "fit"]),
        ("synth fig2a to mp4", ["synth", str(FIG2A), "--out", "v.mp4"]),
        ("synth fig2a to a TIFF stack", ["synth", str(FIG2A), "--out", "v.tif"]),
        ("synth fig2a to a folder", ["synth", str(FIG2A), "--out", "vdir"]),
        (
            "compare fig2a with its video",
            ["compare", "v.tif", "--scene", str(FIG2A), "--out", "c", "--origin-um", "0,0"],
        ),
        (
            "track fig2a's end in its video",
            [
                "track",
                "v.tif",
                "--scene",
                str(FIG2A),
                "--point",
                "150,10",
                "--out",
                "t.csv",
                "--origin-um",
                "0,0",
            ],
        ),
    ]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer and smaller cases")
    args = parser.parse_args()
    print(describe())
    print(f"{'case':38} {'estimate s':>11} {'measured s':>11} {'ratio':>7}  status")
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        for label, argv in cases(tmp, args.quick):
            est = estimate_s(argv, tmp)
            status, seconds, line = child(["--max-work", "1e30", *argv], tmp)
            ratio = est / seconds if seconds > 0 else float("nan")
            note = "" if status in (0, 1) else f"  ({line})"
            print(f"{label:38} {est:11.3g} {seconds:11.3g} {ratio:7.2f}  {status}{note}", flush=True)
            time.sleep(0.1)


if __name__ == "__main__":
    main()
