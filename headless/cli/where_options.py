"""The ``--workers``, ``--scheduler`` and ``--connect-timeout`` options of sweep and fit."""

from __future__ import annotations

import argparse

from sim_core import NUMBERS, InputError, add_number
from sim_core.execution import CONNECT_TIMEOUT_S, Where

MAX_WORKERS = int(NUMBERS["--workers"].high)


def add_where_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options that say where the model runs go."""
    add_number(
        parser,
        "--workers",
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
    add_number(
        parser,
        "--connect-timeout",
        default=CONNECT_TIMEOUT_S,
        metavar="S",
        help=f"seconds to try to reach the scheduler (default {CONNECT_TIMEOUT_S:g})",
    )


def where_from_args(args: argparse.Namespace) -> Where:
    """The :class:`Where` the options ask for (their numbers were checked while parsing);
    :class:`InputError` for an empty scheduler address."""
    workers = args.workers
    timeout = args.connect_timeout
    scheduler = args.scheduler
    if scheduler is not None:
        scheduler = scheduler.strip()
        if not scheduler:
            raise InputError(
                "command line", "--scheduler", "expected a scheduler address (tcp://HOST:PORT) or 'local'"
            )
    return Where(workers=workers, scheduler=scheduler, connect_timeout_s=timeout)
