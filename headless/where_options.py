"""The ``--workers``, ``--scheduler`` and ``--connect-timeout`` options of sweep and fit."""

from __future__ import annotations

import argparse
import math

from sim_core import InputError
from sim_core.execution import CONNECT_TIMEOUT_S, Where

MAX_WORKERS = 1024


def add_where_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options that say where the model runs go."""
    parser.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes, or the LocalCluster's size with --scheduler local "
        "(default: all usable cores)",
    )
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster: a scheduler address such as tcp://10.0.0.5:8786, or 'local' for a "
        "Dask LocalCluster on this machine (see docs/cluster.md); results are identical either way",
    )
    parser.add_argument(
        "--connect-timeout",
        type=float,
        default=CONNECT_TIMEOUT_S,
        metavar="S",
        help=f"seconds to try to reach the scheduler (default {CONNECT_TIMEOUT_S:g})",
    )


def where_from_args(args: argparse.Namespace) -> Where:
    """The :class:`Where` the options ask for; :class:`InputError` for a bad value."""
    workers = args.workers
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise InputError("--workers", "", f"expected a whole number from 1 to {MAX_WORKERS}, got {workers}")
    timeout = args.connect_timeout
    if not (math.isfinite(timeout) and 0 < timeout <= 3600):
        raise InputError("--connect-timeout", "", f"expected seconds > 0 and <= 3600, got {timeout:g}")
    scheduler = args.scheduler
    if scheduler is not None:
        scheduler = scheduler.strip()
        if not scheduler:
            raise InputError("--scheduler", "", "expected a scheduler address (tcp://HOST:PORT) or 'local'")
    return Where(workers=workers, scheduler=scheduler, connect_timeout_s=timeout)
