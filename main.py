"""The one entry point: ``python main.py [COMMAND] ...`` (``--help`` lists the commands).

A shim over :mod:`mfcr_cli`, which holds the table of commands and which the
installed ``mfcr`` command runs too, so both accept the same subcommands.
"""

from __future__ import annotations

from mfcr_cli import finish, install_early, main

__all__ = ["main"]

if __name__ == "__main__":
    # mfcr_cli imports little: from here on a signal ends the process with its status and
    # one line, never a traceback or death by the signal (headless/cli/guard.py).
    install_early()
    # finish ends the process itself: exit handlers run with signals noted, and the
    # interpreter's teardown (seconds with numba and pygame) is skipped.
    finish(main())
