"""Headless commands: replay, exports, figures, imports and batch runs (no window).

Rooms: ``commands/`` one module per command (``add_arguments`` and ``run``),
all on the skeleton of ``cli/`` (help layout, ``--out`` and engine checks,
SDL set-up, exit statuses, progress); ``reports/`` the files a run writes
(figures, exports, snapshots, frames); ``output/`` the staged output folder
and its swap; ``runs/`` the studies a command drives (sweep chunks, the rod
comparison). Nothing imports a command module but the table in mfcr_cli.py.
"""
