"""The one skeleton every headless command stands on.

A command module (``headless/commands/<name>.py``) has two functions:
``add_arguments(parser)`` declares its options and ``run(args) -> int`` does
the work on the parsed options. What every command shares is here, once:

- the parser's help layout (:func:`describe`: the description as written,
  an epilog below the options),
- ``--out`` and ``--engine`` (:func:`add_out`, :func:`add_engine`) and their
  checks before anything is read (:func:`begin`), including SDL's dummy
  drivers for commands that draw,
- the limits: :mod:`mfcr_cli` parses ``--max-work`` and ``--max-input-mb``
  for every command into ``args.max_work`` and ``args.max_input_mb``, and a
  command passes them down to the readers and budget checks that enforce them.

Numeric options are declared through :func:`sim_core.add_number` (their type
and range sit in one table, :data:`sim_core.NUMBERS`), so a bad value is
refused while parsing. Parsing itself, the error-to-exit-status mapping
(:mod:`headless.cli.guard`) and progress (:mod:`headless.cli.progress`) run
in :mod:`mfcr_cli`, the table of commands, for every command alike; the
output folder swap is :func:`headless.output.staging.staged_dir`.
"""

from __future__ import annotations

import argparse

from headless.cli.headless_env import use_headless_sdl
from headless.cli.options import check_engine
from headless.output.staging import check_out_given


def describe(parser: argparse.ArgumentParser, epilog: str) -> None:
    """The help shows ``epilog`` (hand-wrapped text: files, exit statuses) below the options."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = epilog


def add_out(parser: argparse.ArgumentParser, metavar: str = "DIR", help: str | None = None) -> None:
    """The required ``--out``: an output folder by default, or a file (``metavar``)."""
    parser.add_argument(
        "--out", required=True, metavar=metavar, help=help or "output folder (created if missing)"
    )


def add_engine(parser: argparse.ArgumentParser, help: str = "relaxation engine (default auto)") -> None:
    """``--engine auto|plain|compiled``, checked by :func:`begin`."""
    parser.add_argument("--engine", default="auto", help=help)


def begin(
    args: argparse.Namespace, *, out_what: str = "a folder path", sdl: bool = False, engine: bool = False
) -> None:
    """The checks every command makes first: ``--out`` is not empty; with ``sdl`` SDL is told
    to use its dummy drivers before pygame starts; with ``engine`` the engine is known."""
    check_out_given(args.out, what=out_what)
    if sdl:
        use_headless_sdl()
    if engine:
        check_engine(args.engine)

