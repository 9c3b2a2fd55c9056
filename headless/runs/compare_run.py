"""``replay --compare``: one scene under several readings and the rod, side by side.

Called by :mod:`headless.commands.replay` (which stays the command module); the
work is :func:`sim_core.studies.compare.compare`, the files
:mod:`headless.reports.compare_out`.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sim_core import InputError
from sim_core.files import MAX_INPUT_MB, parse_json, read_user_text
from sim_core.model import Scene
from sim_core.rod import RodInputError, RodParams, rod_from_dict
from sim_core.studies import compare, parse_readings, rod_for


@dataclass(frozen=True)
class CompareSetup:
    """What every scene of the replay is compared with."""

    readings: tuple[str, ...]
    rod: dict[str, RodParams]


def load_rod_file(path: str, max_mb: float = MAX_INPUT_MB) -> RodParams:
    """Read ``--rod ROD.json`` (an object like ``model.rod``), or a name of
    ``assets/rods/`` such as ``reference``; raise :class:`InputError`."""
    from sim_core.files import resolve_rod_path

    path = str(resolve_rod_path(path))  # a name of assets/rods/, or the list of them
    data = parse_json(read_user_text(path, "a rod parameter file (JSON)", max_mb), path)
    try:
        return rod_from_dict(data)
    except RodInputError as err:
        raise InputError(path, err.field, err.expected) from None


def check_compare(args: argparse.Namespace, scenes: list[Scene]) -> CompareSetup:
    """Validate --compare and --rod against every scene before anything runs."""
    if not args.compare:
        raise InputError("command line", "--rod", "only used with --compare")
    readings = parse_readings(args.compare)
    given = load_rod_file(args.rod, args.max_input_mb) if args.rod else None
    rods = {}
    for scene in scenes:
        rods[scene.source or scene.name] = rod_for(scene, given)
    return CompareSetup(tuple(readings), rods)


def compare_scene(
    scene: Scene,
    folder: Path,
    args: argparse.Namespace,
    setup: CompareSetup,
    progress: Any,
    label: str,
    output: Any,
) -> None:
    """Run the comparison of one scene and write its files into ``folder``."""
    from headless.reports.compare_out import comparison_problems, summary_lines, write_comparison

    progress.update(f"{label}: {', '.join(setup.readings)} and rod", force=True)
    comparison = compare(
        scene,
        setup.readings,
        setup.rod[scene.source or scene.name],
        keep_frames=args.frames,
        engine=args.engine,
    )
    progress.update(f"{label}: writing files", force=True)
    output.files = write_comparison(
        folder, comparison, figure=args.figure, frames=args.frames, exaggeration=args.exaggerate
    )
    output.not_converged = comparison_problems(comparison)
    progress.close()
    for line in summary_lines(comparison):
        print(line)
