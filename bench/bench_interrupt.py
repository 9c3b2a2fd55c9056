"""How long a sweep takes to stop after Ctrl+C (SIGINT), measured from outside.

    python bench/bench_interrupt.py [DELAY_S ...]

Starts a 60,000-variant sweep of Fig. 2A on two workers, sends SIGINT after
each DELAY_S (default 3, 5, 8 s) and prints the seconds until the process
exited and its exit status.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def once(delay_s: float) -> tuple[float, int]:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, str(ROOT / "main.py"), "--max-work", "1e12",  # over the default budget
               "sweep", str(ROOT / "assets/scenes/fig2a.json"),
               "--param", "threshold=0.01:0.3:20000", "--param", "alpha=0.2:0.5:3",
               "--out", str(Path(tmp) / "out"), "--workers", "2"]  # fmt: skip
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(delay_s)
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=120)
        return time.perf_counter() - t0, proc.returncode


if __name__ == "__main__":
    for delay in [float(a) for a in sys.argv[1:]] or [3.0, 5.0, 8.0]:
        seconds, status = once(delay)
        print(f"SIGINT after {delay:g} s: exited in {seconds:.2f} s, status {status}")
