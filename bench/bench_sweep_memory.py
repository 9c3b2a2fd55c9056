"""Memory stays flat as a sweep grows: peak resident size of 10^4 .. 10^6 variants.

Run from the project folder: ``python bench/bench_sweep_memory.py [--counts 10000 100000 1000000]``.
Each count runs the whole ``main.py sweep`` command on ``bench/scenes/tiny.json``
(a 5-point robot, so 10^6 variants take minutes, not hours) with
``--no-shapes`` (10^6 x 5 points exceed the shapes limit) and
``--engine compiled`` (``auto`` would pick plain for the small sweep and
compiled for the big one, and numba alone adds about 170 MB to a worker), in
a fresh process, and prints the peak resident size of the command's own process and
of its largest worker process (``getrusage``), the wall time and the output's
size. The claim: the 10^6 peak is within 1.5 times the 10^4 peak.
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

SCENE = ROOT / "bench" / "scenes" / "tiny.json"

WRAPPER = """
import json, resource, sys
sys.path.insert(0, {root!r})
import main
rc = main.main({argv!r})
own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
workers = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
print(json.dumps({{"rc": rc, "own_kb": own, "workers_kb": workers}}))
"""


def measure(count: int, out: Path, extra: list[str]) -> dict[str, float]:
    argv = [
        "--max-work",  # 10^6 variants are over the default budget (a minute of work)
        "1e13",
        "sweep",
        str(SCENE),
        "--param",
        f"threshold=0.01:0.3:{count}",
        "--no-shapes",
        "--engine",
        "compiled",
        "--out",
        str(out),
        *extra,
    ]
    code = WRAPPER.format(root=str(ROOT), argv=argv)
    env = dict(os.environ, SDL_VIDEODRIVER="dummy")
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(done.stderr[-2000:])
    info = json.loads(done.stdout.strip().splitlines()[-1])
    if info["rc"] != 0:
        raise SystemExit(f"sweep of {count} variants: exit {info['rc']}: {done.stderr.strip()[-2000:]}")
    size = sum(p.stat().st_size for p in out.iterdir())
    return {
        "wall": wall,
        "own_mb": info["own_kb"] / 1024,
        "workers_mb": info["workers_kb"] / 1024,
        "out_mb": size / 1e6,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("extra", nargs="*", help="more sweep options, e.g. -- --workers 1")
    args = parser.parse_args()
    print(describe())
    print(
        f"\n{'variants':>10} {'wall s':>8} {'peak MB (command)':>18} {'peak MB (worker)':>17} {'files MB':>9}"
    )
    rows = {}
    with tempfile.TemporaryDirectory(prefix="bench-memory-") as tmp:
        for count in args.counts:
            r = measure(count, Path(tmp) / f"out-{count}", args.extra)
            rows[count] = r
            peaks = f"{r['own_mb']:>18.1f} {r['workers_mb']:>17.1f}"
            print(f"{count:>10,} {r['wall']:>8.1f} {peaks} {r['out_mb']:>9.1f}", flush=True)
    small, big = min(rows), max(rows)
    for key in ("own_mb", "workers_mb"):
        ratio = rows[big][key] / rows[small][key]
        print(f"{key}: {big:,} / {small:,} variants = {ratio:.2f} (claim: <= 1.5)")


if __name__ == "__main__":
    main()
