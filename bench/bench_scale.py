"""Issue 11's slow reproductions: time and peak memory per input size.

    python bench/bench_scale.py [--rows 1000000]

Each case runs ``main.py`` in its own process (so the peak resident memory is
that run's, from ``os.wait4``) on generated inputs in a temporary folder:

- ``import-track`` of a track with N rows (Fig. 2A scene; a slow 1,000 s drag);
- ``plan`` and ``fit`` on Fig. 2A with an N-row target / observed CSV (few evaluations);
- a scene file of about 200 MB (refused by the input-size cap, and, with the cap
  raised, how long a 50 MB one takes to load and replay-check);
- the documented-bound runs (max_steps 1e8 with release_step 1e8, speed 1e-300,
  100,000 points with substeps 1e5): refused up front by the work budget.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import ROOT, describe

FIG2A = ROOT / "assets" / "scenes" / "fig2a.json"


def run(args: list[str], cwd: Path) -> tuple[float, float, int, str]:
    """(seconds, peak MB, exit status, last stderr line) of ``main.py args``."""
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    t0 = time.perf_counter()
    err_path = cwd / "stderr.txt"
    with err_path.open("w") as err:
        proc = subprocess.Popen(
            [sys.executable, str(ROOT / "main.py"), *args],
            cwd=cwd,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=err,
        )
        _, status, usage = os.wait4(proc.pid, 0)
    seconds = time.perf_counter() - t0
    lines = err_path.read_text().strip().splitlines()
    return seconds, usage.ru_maxrss / 1024, os.waitstatus_to_exitcode(status), (lines[-1] if lines else "")


def write_track(path: Path, rows: int) -> None:
    # From the Fig. 2A stress end (150, 10) up 50 um over 1,000 s: slower than the model's 25 um/s.
    with path.open("w") as fh:
        fh.write("time_s,x_um,y_um\n")
        for k in range(rows):
            t = 1000.0 * k / (rows - 1)
            fh.write(f"{t!r},150,{10 + 50 * k / (rows - 1)!r}\n")


def write_shape(path: Path, rows: int) -> None:
    # An arc from (10, 10) bending up to about (140, 60): a shape Fig. 2A's robot can take.
    import math

    with path.open("w") as fh:
        fh.write("x_um,y_um\n")
        for k in range(rows):
            a = 0.6 * k / (rows - 1)
            fh.write(f"{10 + 140 * math.sin(a) / 0.6!r},{10 + 140 * (1 - math.cos(a)) / 0.6!r}\n")


def big_scene(path: Path, megabytes: float) -> None:
    scene = json.loads(FIG2A.read_text())
    waypoints = int(megabytes * 1e6 / 25)
    scene["pushes"][0]["stress"][0]["path_um"] = [
        [150.0 + 1e-6 * k, 60.0 - 1e-6 * k] for k in range(waypoints)
    ]
    path.write_text(json.dumps(scene))


def variant(path: Path, **model: object) -> Path:
    scene = json.loads(FIG2A.read_text())
    release = model.pop("release_step", None)
    scene["model"].update(model)
    if release is not None:
        scene["pushes"][0]["release_step"] = release
    path.write_text(json.dumps(scene))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=1_000_000)
    parser.add_argument("--make", metavar="DIR", help=argparse.SUPPRESS)
    opts = parser.parse_args()
    if opts.make:
        make_inputs(Path(opts.make), opts.rows)
        return
    print(describe())
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        # Inputs are made in another process: a child's peak memory counts its parent's at fork.
        subprocess.run([sys.executable, __file__, "--make", str(tmp), "--rows", str(opts.rows)], check=True)
        print(f"{'case':58} {'s':>7} {'peak MB':>8} exit  last line")
        for name, args in cases(tmp, opts.rows):
            seconds, peak, status, last = run(args, tmp)
            print(f"{name:58} {seconds:7.2f} {peak:8.0f} {status:4}  {last[:110]}", flush=True)


def make_inputs(tmp: Path, rows: int) -> None:
    for n in sorted({rows // 10, rows}):
        write_track(tmp / f"track-{n}.csv", n)
        write_shape(tmp / f"shape-{n}.csv", n)
    big_scene(tmp / "big.json", 200)
    big_scene(tmp / "mid.json", 50)
    variant(tmp / "v1.json", max_steps=10**8, release_step=10**8)
    variant(tmp / "v2.json", speed_um_per_s=1e-300, max_steps=10**8)
    variant(tmp / "v3.json", substeps=100_000, rest_length_um=0.0014)


def cases(tmp: Path, rows: int) -> list[tuple[str, list[str]]]:
    """The runs, by name; fit (hundreds of distances per run) only at the smaller size."""
    out: list[tuple[str, list[str]]] = []
    for n in sorted({rows // 10, rows}):
        track, shape = tmp / f"track-{n}.csv", tmp / f"shape-{n}.csv"
        out += [
            (
                f"import-track, {n:,} rows",
                ["import-track", str(track), "--scene", str(FIG2A), "--out", "t.json"],
            ),
            (
                f"plan, {n:,}-row target, 20 evaluations",
                [
                    "plan",
                    "--scene",
                    str(FIG2A),
                    "--target",
                    str(shape),
                    "--out",
                    "plan",
                    "--evaluations",
                    "20",
                ],
            ),
        ]
        if n == rows // 10:
            out.append(
                (
                    f"fit, {n:,}-row observed, 20 evaluations",
                    [
                        "fit",
                        "--scene",
                        str(FIG2A),
                        "--observed",
                        str(shape),
                        "--out",
                        "fit",
                        "--evaluations",
                        "20",
                    ],
                )
            )
    big, mid = tmp / "big.json", tmp / "mid.json"
    out += [
        (
            f"replay of a {big.stat().st_size / 1e6:.0f} MB scene (cap 100 MB)",
            ["replay", str(big), "--out", "r"],
        ),
        (
            f"load + budget check of a {mid.stat().st_size / 1e6:.0f} MB scene",
            ["--max-work", "1", "replay", str(mid), "--out", "r"],
        ),
        ("max_steps 1e8, release_step 1e8", ["replay", str(tmp / "v1.json"), "--out", "r"]),
        ("speed 1e-300 um/s, max_steps 1e8", ["replay", str(tmp / "v2.json"), "--out", "r"]),
        ("100,000 points, substeps 1e5", ["replay", str(tmp / "v3.json"), "--out", "r"]),
    ]
    return out


if __name__ == "__main__":
    main()
