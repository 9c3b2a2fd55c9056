"""A sweep's two figures (overlay.png and summary.png): matplotlib's import, the drawing and the
PNG writing, in a fresh process each run, as the ``sweep`` command pays them.

Run from the project folder: ``python bench/bench_figures.py [--runs 5] [--root DIR]``.
``--root`` measures another checkout of the project (say, an older commit unpacked with
``git archive``) with the same script, so the two rows compare like with like. The
variants are run before the clock starts (twelve thresholds of Fig. 2A, the overlay's
most lines); the clock covers ``import`` of the figure modules (matplotlib or pygame with
them), building both figures and writing both PNGs. Reported: min / median / max wall time,
the median CPU time of the child (import and drawing apart), and the CPU time of each part
in the order the sweep pays them: the summary's import and drawing, then the overlay's (an
import already paid by the summary is not paid again).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import ROOT, describe

CHILD = r"""
import json, os, resource, sys, time
sys.path.insert(0, sys.argv[1])
out = sys.argv[2]
from sim_core.files import load_scene
from sim_core.studies import param_variants, run_variant
scene = load_scene(os.path.join(sys.argv[1], "assets", "scenes", "fig2a.json"))
grid = [{"threshold": 0.01 + 0.29 * k / 11} for k in range(12)]
variants = param_variants(scene, grid)
finals = [run_variant(v, engine="plain").final for v in variants]
initial = {r.name: scene.initial_state().points(r.name).copy() for r in scene.initial_state().robots}
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
marks = [("start", time.perf_counter(), cpu())]
def mark(name):
    marks.append((name, time.perf_counter(), cpu()))
from headless.reports.sweep_summary import write_summary
mark("summary_import")
write_summary(os.path.join(out, "summary.png"), variants, finals, grid, ["threshold"])
mark("summary_draw")
from headless.reports.sweep_figure import overlay_figure, save_overlay
mark("overlay_import")
fig = overlay_figure(initial, finals, grid, ["threshold"], "fig2a: threshold")
save_overlay(os.path.join(out, "overlay.png"), fig)
mark("overlay_draw")
row = {name: t - marks[k][1] for k, (name, t, _) in enumerate(marks[1:])}
row.update({name + "_cpu": c - marks[k][2] for k, (name, _, c) in enumerate(marks[1:])})
row["import_s"] = row["summary_import"] + row["overlay_import"]
row["draw_s"] = row["summary_draw"] + row["overlay_draw"]
row["import_cpu_s"] = row["summary_import_cpu"] + row["overlay_import_cpu"]
row["draw_cpu_s"] = row["summary_draw_cpu"] + row["overlay_draw_cpu"]
row["cpu_s"] = row["import_cpu_s"] + row["draw_cpu_s"]
print(json.dumps(row))
"""


def run_once(root: Path) -> dict[str, float]:
    import json

    with tempfile.TemporaryDirectory() as out:
        env = {"SDL_VIDEODRIVER": "dummy", "PATH": "/usr/bin:/bin"}
        argv = [sys.executable, "-c", CHILD, str(root), out]
        done = subprocess.run(argv, capture_output=True, text=True, check=True, env=env)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--root", type=Path, default=ROOT, help="the checkout to measure (default: this one)")
    args = parser.parse_args()
    print(describe())
    run_once(args.root)  # bytecode and OS file caches warm, as on a user's second run
    rows = [run_once(args.root) for _ in range(args.runs)]
    total = sorted(r["import_s"] + r["draw_s"] for r in rows)
    med = statistics.median
    print(f"checkout {args.root}")
    imported, drawn = med(r["import_s"] for r in rows), med(r["draw_s"] for r in rows)
    whole = f"{total[0]:.3f} / {med(total):.3f} / {total[-1]:.3f} s"
    cpu = {k: med(r[k] for r in rows) for k in ("cpu_s", "import_cpu_s", "draw_cpu_s")}
    print(f"import {imported:.3f} s, draw+write {drawn:.3f} s (median); whole {whole} (min/median/max)")
    print(f"CPU (median): {cpu['cpu_s']:.3f} s = import {cpu['import_cpu_s']:.3f} s + draw+write "
          f"{cpu['draw_cpu_s']:.3f} s")  # fmt: skip
    parts = ("summary_import", "summary_draw", "overlay_import", "overlay_draw")
    print("CPU per part (median, in this order): " + ", ".join(
        f"{p.replace('_', ' ')} {med(r[p + '_cpu'] for r in rows):.3f} s" for p in parts))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
