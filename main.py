"""The one entry point: ``python main.py [COMMAND] ...`` (``--help`` lists the commands).

A shim over :mod:`mfcr_cli`, which holds the table of commands and which the
installed ``mfcr`` command runs too, so both accept the same subcommands.
"""

from __future__ import annotations

import sys

from mfcr_cli import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
