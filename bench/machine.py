"""Machine details every benchmark prints with its numbers (so a table says where it was measured)."""

from __future__ import annotations

import os
import platform
import shlex
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def cpu_model() -> str:
    """The CPU model name from /proc/cpuinfo (Linux), else what platform knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def describe() -> str:
    """Several lines: command, CPU, cores, OS, Python, numpy and numba versions."""
    import numpy

    try:
        import numba

        numba_version = numba.__version__
    except ImportError:
        numba_version = "not installed"
    command = " ".join(shlex.quote(a) for a in [Path(sys.executable).name, *sys.argv])
    return "\n".join(
        [
            f"command: {command}",
            f"cpu:     {cpu_model()} ({os.cpu_count()} logical cores, {usable_cores()} usable)",
            f"os:      {platform.platform()}",
            f"python:  {platform.python_version()} ({platform.python_implementation()})",
            f"numpy:   {numpy.__version__}; numba: {numba_version}",
        ]
    )
