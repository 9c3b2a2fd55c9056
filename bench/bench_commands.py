"""Whole commands as a user waits for them: each run in a fresh process, against its target.

Run from the project folder: ``python bench/bench_commands.py [--runs 5] [--only NAME]``.
Each command runs once untimed (numba's disk cache, Python's bytecode cache
and the OS file cache warm, as on a user's second run), then ``--runs`` times;
the table gives min / median / max wall time next to the target, and the
median CPU time (user + system, the command and its workers). On a shared
machine compare the medians; the CPU time is what an idle core would need.

Python's bytecode cache: this project's shared environment sets
``PYTHONDONTWRITEBYTECODE=1``, which makes every start compile the project's
sources again (about 30 ms). A user's install writes the cache, so the runs
here drop that variable and keep the bytecode in a temporary folder
(``PYTHONPYCACHEPREFIX``); ``--no-bytecode-cache`` measures as the
environment is.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from machine import ROOT, describe


@dataclass(frozen=True)
class Command:
    name: str
    args: tuple[str, ...]
    target_s: float
    note: str = ""
    prepare: Callable[[Path, dict[str, str]], None] | None = None
    """Writes the command's input files into the temporary folder first (untimed)."""


def rod_fig3b_shape(tmp: Path, env: dict[str, str]) -> None:
    """{tmp}/rod-fig3b/final.csv: the Fig. 3B scene's final shape under the reference rod."""
    scene = json.loads((SCENES / "fig3b.json").read_text())
    scene["model"]["reading"] = "rod"
    scene["model"]["rod"] = json.loads((ROOT / "assets" / "rods" / "reference.json").read_text())
    path = tmp / "fig3b-rod.json"
    path.write_text(json.dumps(scene))
    argv = [sys.executable, str(ROOT / "main.py"), "replay", str(path), "--out", str(tmp / "rod-fig3b")]
    subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, check=True)


def fig2a_rows(tmp: Path, env: dict[str, str], rows: int = 100_000) -> None:
    """{tmp}/fig2a-rows.csv: Fig. 2A's own prediction given as ``rows`` rows (bench_fit_rows.py's curve)."""
    import numpy as np
    from bench_fit_rows import dense

    from sim_core.files import load_scene
    from sim_core.model import run_scene

    scene = load_scene(SCENES / "fig2a.json")
    shape = next(iter(run_scene(scene, engine="plain").final_points().values()))
    np.savetxt(tmp / "fig2a-rows.csv", dense(shape, rows), delimiter=",", header="x_um,y_um", comments="")


SCENES = ROOT / "assets" / "scenes"
COMMANDS = (
    Command("replay fig2a", ("replay", str(SCENES / "fig2a.json"), "--out", "{out}"), 0.35),
    Command(
        "replay 2,000 points, 6 pushes",
        ("replay", str(ROOT / "bench" / "scenes" / "long-robot-2000.json"), "--out", "{out}"),
        0.8,
    ),
    Command(
        "sweep 1,000 thresholds (figure incl.)",
        ("sweep", str(SCENES / "fig2a.json"), "--param", "threshold=0.05:0.3:1000", "--out", "{out}"),
        0.8,
    ),
    Command(
        "sweep 100,000 thresholds, --no-shapes (figures incl.)",
        (
            "sweep", str(SCENES / "fig2a.json"), "--param", "threshold=0.05:0.3:100000", "--no-shapes",
            "--out", "{out}",
        ),
        10.0,
    ),
    Command(
        "plan P", ("plan", "--scene", str(SCENES / "fig4b-P.json"), "--target", "P", "--out", "{out}"), 1.0
    ),
    Command(
        "plan U", ("plan", "--scene", str(SCENES / "fig4b-U.json"), "--target", "U", "--out", "{out}"), 1.0
    ),
    Command(
        "plan K", ("plan", "--scene", str(SCENES / "fig4b-K.json"), "--target", "K", "--out", "{out}"), 1.0
    ),
    Command(
        "fit fig3b to the rod's shape",
        (
            "fit",
            "--scene",
            str(SCENES / "fig3b.json"),
            "--observed",
            "{tmp}/rod-fig3b/final.csv",
            "--out",
            "{out}",
        ),
        2.0,
        prepare=rod_fig3b_shape,
    ),
    Command(
        "fit fig2a to 10^5 observed rows",
        (
            "fit",
            "--scene",
            str(SCENES / "fig2a.json"),
            "--observed",
            "{tmp}/fig2a-rows.csv",
            "--out",
            "{out}",
        ),
        3.0,
        prepare=fig2a_rows,
    ),
    Command(
        "sandbox --frames 1 (warm)",
        ("sandbox", str(SCENES / "fig2a.json"), "--frames", "1", "--state-file", "{tmp}/state.json"),
        0.6,
    ),
)


def timed_runs(cmd: Command, runs: int, env: dict[str, str], tmp: Path) -> tuple[list[float], list[float]]:
    """Wall times and CPU times (user + system, the command and its workers) of ``runs``
    runs after one untimed run, s."""
    out = tmp / "out"
    argv = [sys.executable, str(ROOT / "main.py"), *(a.format(out=out, tmp=tmp) for a in cmd.args)]
    times, cpus = [], []
    for k in range(runs + 1):
        shutil.rmtree(out, ignore_errors=True)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        done = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True)
        elapsed = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        if done.returncode != 0:
            raise SystemExit(f"{cmd.name}: exit {done.returncode}: {done.stderr.strip()[-500:]}")
        if k:
            times.append(elapsed)
            cpus.append(cpu)
    return times, cpus


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--only", action="append", help="run only commands whose name contains this")
    parser.add_argument("--no-bytecode-cache", action="store_true", help="keep PYTHONDONTWRITEBYTECODE")
    args = parser.parse_args()
    print(describe())
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load:    {load:.2f} (1-minute average at the start; other jobs share the cores)\n")
    print(f"{'command':<40} {'min':>6} {'median':>7} {'max':>6}  {'target':>6}        {'cpu s':>6}")
    with tempfile.TemporaryDirectory(prefix="bench-commands-") as name:
        tmp = Path(name)
        env = dict(os.environ, SDL_VIDEODRIVER="dummy")
        if not args.no_bytecode_cache:
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            env["PYTHONPYCACHEPREFIX"] = str(tmp / "pycache")
        for cmd in COMMANDS:
            if args.only and not any(o in cmd.name for o in args.only):
                continue
            if cmd.prepare is not None:
                cmd.prepare(tmp, env)
            times, cpus = timed_runs(cmd, args.runs, env, tmp)
            med = statistics.median(times)
            verdict = "ok" if med <= cmd.target_s else "OVER"
            spread = f"{min(times):6.2f} {med:7.2f} {max(times):6.2f}"
            cpu = statistics.median(cpus)
            print(f"{cmd.name:<40} {spread}  {cmd.target_s:6.2f}  {verdict:<4}  {cpu:6.2f}", flush=True)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"\nload at the end: {load:.2f}; times in s, whole process, {args.runs} runs each; cpu s: median")
    print("user + system time of the command and its worker processes (less sensitive to other jobs)")


if __name__ == "__main__":
    main()
