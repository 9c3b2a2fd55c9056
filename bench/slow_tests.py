"""Write the list of the fast tier's long tests (``tests/slow_tests.txt``) from measured times.

    SDL_VIDEODRIVER=dummy .venv/bin/python -m pytest -q -n 2 -m "not slow" --durations=0 > dur.log
    python bench/slow_tests.py dur.log [--over 0.5]

Every test whose setup, call and teardown together took more than ``--over``
seconds (default 0.5) is listed, added to those already listed; the test
suite's conftest marks each listed test ``slow``, so ``-m "not slow"`` (the
fast tier, docs/testing.md) leaves it out and the whole suite still runs it.
A test decorated ``@pytest.mark.slow`` by hand needs no line here.
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIST = ROOT / "tests" / "slow_tests.txt"
HEADER = (
    "# Tests the fast tier leaves out, measured with --durations=0 (bench/slow_tests.py);\n"
    "# one pytest node id a line. tests/conftest.py marks each of them slow.\n"
)
LINE = re.compile(r"^([\d.]+)s (?:call|setup|teardown)\s+(\S+)")


def measured(log: Path) -> dict[str, float]:
    """Seconds per test node id, setup, call and teardown added, from a pytest durations log."""
    seconds: dict[str, float] = defaultdict(float)
    for line in log.read_text(encoding="utf-8", errors="replace").splitlines():
        m = LINE.match(line)
        if m:
            seconds[m.group(2)] += float(m.group(1))
    return seconds


def listed() -> set[str]:
    """The node ids already in the list."""
    if not LIST.exists():
        return set()
    lines = LIST.read_text(encoding="utf-8").splitlines()
    return {line.strip() for line in lines if line.strip() and not line.startswith("#")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("log", type=Path, help="output of pytest --durations=0")
    parser.add_argument("--over", type=float, default=0.5, help="seconds above which a test is slow")
    args = parser.parse_args()
    slow = {node for node, s in measured(args.log).items() if s > args.over} | listed()
    LIST.write_text(HEADER + "".join(f"{node}\n" for node in sorted(slow)), encoding="utf-8")
    print(f"{LIST.relative_to(ROOT)}: {len(slow)} tests over {args.over:g} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
