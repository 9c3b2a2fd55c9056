"""The one entry point: ``python main.py [COMMAND] ...`` (``--help`` lists the commands).

A shim over :mod:`mfcr_cli`, which holds the table of commands and which the
installed ``mfcr`` command runs too, so both accept the same subcommands.
"""

from __future__ import annotations

from headless import guard

if __name__ == "__main__":
    # First of all: a signal during the imports below ends the process with its status and
    # one line (nothing is written yet), never with a traceback or by the signal itself.
    guard.install_early()

from mfcr_cli import main

__all__ = ["main"]

if __name__ == "__main__":
    # Ends the process itself: exit handlers run with signals noted, never their default
    # action, and the interpreter's teardown (seconds with numba and pygame) is skipped.
    guard.finish(main())
