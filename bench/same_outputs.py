"""Check that a change kept the replay outputs: result.json and CSVs byte-identical.

Replays every scene of ``assets/scenes/`` with ``main.py replay`` in two trees
and compares, per scene, ``result.json`` and every ``*.csv`` byte for byte
(PNGs and figures are not compared: they depend on fonts and library versions,
not on the model). The scenes replayed are this tree's, given to both sides by
absolute path, so a commit that changed no scene compares like with like.

    .venv/bin/python bench/same_outputs.py --before cf47b3c        # a commit vs this tree
    .venv/bin/python bench/same_outputs.py --before A --after B    # two commits
    .venv/bin/python bench/same_outputs.py --dirs OUT_A OUT_B      # two finished output folders

A commit is exported with ``git archive`` into a temporary folder (no worktree
is registered, nothing in the repository changes). Exit status: 0 identical,
1 some file differs or is missing on one side, 2 a replay failed.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import ROOT, describe

COMPARED = ("result.json", "*.csv")


def export_commit(rev: str, dest: Path) -> Path:
    """The tree of commit ``rev`` written into ``dest`` (via ``git archive``)."""
    dest.mkdir(parents=True)
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", rev], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest


def replay_all(tree: Path, scenes: list[Path], out: Path, engine: str) -> None:
    """``main.py replay`` of every scene, run in ``tree``, into ``out`` (one folder per scene)."""
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy", PYTHONHASHSEED="0")
    cmd = [sys.executable, "main.py", "replay", *map(str, scenes), "--out", str(out), "--engine", engine]
    done = subprocess.run(cmd, cwd=tree, env=env, capture_output=True, text=True)
    if done.returncode not in (0, 1):  # 1: a push hit the step limit; its files are still written
        raise SystemExit(f"replay failed in {tree} (exit {done.returncode}):\n{done.stderr.strip()}")


def compared_files(folder: Path) -> set[Path]:
    """Paths (relative to ``folder``) of every compared file below it."""
    return {p.relative_to(folder) for pattern in COMPARED for p in folder.rglob(pattern)}


def compare(a: Path, b: Path) -> tuple[int, list[str]]:
    """(files that are identical, one line per difference) between output folders ``a`` and ``b``."""
    files_a, files_b = compared_files(a), compared_files(b)
    problems = [f"only in {a}: {p}" for p in sorted(files_a - files_b)]
    problems += [f"only in {b}: {p}" for p in sorted(files_b - files_a)]
    same = 0
    for p in sorted(files_a & files_b):
        if (a / p).read_bytes() == (b / p).read_bytes():
            same += 1
        else:
            problems.append(f"differs: {p}")
    return same, problems


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", metavar="REV", help="commit to compare against (e.g. cf47b3c)")
    parser.add_argument("--after", metavar="REV", help="second commit (default: this working tree)")
    parser.add_argument("--dirs", nargs=2, type=Path, metavar=("A", "B"), help="compare two output folders")
    parser.add_argument("--engine", default="auto", help="relaxation engine for both replays (default auto)")
    args = parser.parse_args()
    print(describe())
    with tempfile.TemporaryDirectory(prefix="same-outputs-") as d:
        tmp = Path(d)
        if args.dirs:
            a, b = args.dirs
        elif args.before:
            scenes = sorted((ROOT / "assets" / "scenes").glob("*.json"))
            before = export_commit(args.before, tmp / "before")
            after = export_commit(args.after, tmp / "after") if args.after else ROOT
            a, b = tmp / "out-before", tmp / "out-after"
            replay_all(before, scenes, a, args.engine)
            replay_all(after, scenes, b, args.engine)
            print(f"{len(scenes)} scenes replayed: {args.before} vs {args.after or 'working tree'}")
        else:
            parser.error("give --before REV (and optionally --after REV) or --dirs A B")
        same, problems = compare(a, b)
    for line in problems:
        print(line)
    print(f"{same} files byte-identical (result.json and CSVs), {len(problems)} difference(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
