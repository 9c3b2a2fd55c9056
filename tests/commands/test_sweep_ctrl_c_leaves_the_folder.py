"""Ctrl+C during a sweep: it stops at once (the workers are ended) and the folder stays as it was.

How soon is measured by ``bench/bench_interrupt.py`` (not timed here); this
test only requires that it stops long before the sweep could have finished.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import ROOT, SCENES


def _wait_for_workers(pid: int, limit_s: float = 60.0) -> None:
    """Until the sweep has started its worker processes (Linux: /proc), however loaded the machine."""
    children = Path(f"/proc/{pid}/task/{pid}/children")
    if not children.exists():
        pytest.skip("needs Linux's /proc to see the workers start")
    end = time.monotonic() + limit_s
    while time.monotonic() < end and len(children.read_text().split()) < 2:
        time.sleep(0.05)


def test_interrupted_sweep_leaves_the_folder_as_it_was(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("kept")
    # 60,000 variants on two workers: about a minute of work.
    cmd = [sys.executable, str(ROOT / "main.py"), "--max-work", "1e12", "sweep", str(SCENES / "fig2a.json"),
           "--param", "threshold=0.01:0.3:20000", "--param", "alpha=0.2:0.5:3", "--out", str(out),
           "--workers", "2"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_for_workers(proc.pid)
    time.sleep(0.5)  # the pool busy with its chunks
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and err.strip().splitlines()[-1].startswith("interrupted"), err
    assert "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["mine.txt"] and (out / "mine.txt").read_text() == "kept"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging folder left beside it
