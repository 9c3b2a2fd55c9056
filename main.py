"""The one entry point: ``python main.py [COMMAND] ...`` (``--help`` lists the commands).

A shim over :mod:`mfcr_cli`, which holds the table of commands and which the
installed ``mfcr`` command runs too, so both accept the same subcommands.
"""

from __future__ import annotations

import os
import sys

from mfcr_cli import main

__all__ = ["main"]

if __name__ == "__main__":
    status = main()
    if status in (130, 143):
        # Stopped by a signal: every cleanup has run; skip the interpreter's teardown
        # (seconds with numba and pygame loaded) so the process ends within the second.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)
