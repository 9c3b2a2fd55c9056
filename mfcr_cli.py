"""The table of commands behind ``python main.py [COMMAND] ...`` and the installed ``mfcr``.

Without a command it opens the sandbox on the Fig. 2A scene, or, where no
screen is found, replays that scene headless into ``out/``. Each command is a
thin call into its package; see ``python main.py --help``. ``main.py`` is a
shim over :func:`main`; ``mfcr`` (pyproject.toml) runs :func:`console`.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import threading

# pygame's banner on stdout would mix into every command's output.
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

# Light on purpose (the rest is imported where used): main.py imports this module before
# anything else, and a signal during the imports is handled from the first line on.
from headless.cli.guard import finish, install_early

__all__ = ["COMMANDS", "build_parser", "console", "finish", "install_early", "main"]

# command -> (module with add_arguments(parser) and run(args) -> int, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "sandbox": ("sandbox.cli", "open the interactive sandbox on a scene"),
    "replay": ("headless.commands.replay", "replay scenes without a screen; write results, PNGs, figures"),
    "import-track": (
        "headless.commands.import_track",
        "turn a tracked stress point (CSV) into a push in a scene",
    ),
    "sweep": ("headless.commands.sweep", "run many variants of a scene over parameter ranges"),
    "plan": ("headless.commands.plan", "plan pushes that shape a robot into a target"),
    "fit": ("headless.commands.fit", "fit model parameters to an observed shape"),
    "loop": ("headless.commands.loop", "shape a robot in closed loop: plan, push, observe, plan again"),
    "trace": ("headless.commands.trace", "trace the filaments of a micrograph into a scene's robots"),
    "track": ("headless.commands.track", "follow the stress point through a video into a track CSV"),
    "synth": ("headless.commands.synth", "film a scene's run as a generated microscope video (test data)"),
    "compare": ("headless.commands.compare", "draw a scene's prediction over its video; distance per frame"),
}


def build_parser(prog: str = "main.py", only: str | None = None) -> argparse.ArgumentParser:
    """The parser with one subcommand per entry of :data:`COMMANDS`.

    With ``only``, just that command's options are loaded: loading a command's
    options imports its module, and some import heavy libraries, so a command
    run pays only for its own (the others still appear in ``--help`` by their
    one-line help).
    """
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Predict and explore the shape of micro-fabricated continuum robots (units: um).",
    )
    from sim_core import VERSION

    parser.add_argument("--version", action="version", version=f"%(prog)s {VERSION}")
    _add_limits(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
        if only is not None and name != only:
            continue
        try:
            importlib.import_module(module).add_arguments(p)
        except ModuleNotFoundError as err:
            if err.name is None or not module.startswith(err.name):
                raise
            p.set_defaults(_missing=True)
    return parser


def _add_limits(parser: argparse.ArgumentParser) -> None:
    """--max-work and --max-input-mb: every command receives them as ``args.max_work`` and
    ``args.max_input_mb`` and passes them to the library calls that check them."""
    from sim_core import add_number
    from sim_core.files import MAX_INPUT_MB
    from sim_core.studies import DEFAULT_MAX_WORK

    add_number(
        parser,
        "--max-work",
        default=DEFAULT_MAX_WORK,
        metavar="N",
        help=f"refuse runs estimated above N visits (steps x points x substeps; default "
        f"{DEFAULT_MAX_WORK:g}, about a minute)",
    )
    add_number(
        parser,
        "--max-input-mb",
        default=MAX_INPUT_MB,
        metavar="MB",
        help=f"largest input file read (default {MAX_INPUT_MB:g} MB)",
    )


def main(argv: list[str] | None = None, prog: str = "main.py") -> int:
    """Run one command (``argv`` without the program name); return the exit status.

    0 / 1 are the command's (1: not converged), 2 bad input or a machine problem
    (a full disk), 3 a bug (traceback in a log file), 130 / 143 SIGINT / SIGTERM.
    """
    argv = sys.argv[1:] if argv is None else argv
    from headless.cli import guard
    from sim_core import InputError

    if threading.current_thread() is threading.main_thread():
        guard.install_signal_handlers()
    try:
        return _dispatch(argv, prog)
    except InputError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as err:
        guard.signal_handled()
        print(guard.interrupted_line(err), file=sys.stderr)
        return guard.exit_status_of(err)
    except OSError as err:
        print(guard.os_error_line(err), file=sys.stderr)
        return guard.EXIT_BAD_INPUT
    except Exception as err:  # a bug: never let it look like a model result (exit 1)
        print(guard.report_bug(err, argv), file=sys.stderr)
        return guard.EXIT_BUG


def _dispatch(argv: list[str], prog: str) -> int:
    from draw.screen import has_screen
    from sim_core.files import DEFAULT_SCENE

    if not argv:
        if has_screen():
            argv = ["sandbox", str(DEFAULT_SCENE)]
        else:
            print("No screen found: replaying the Fig. 2A scene headless into out/ instead.")
            argv = ["replay", str(DEFAULT_SCENE), "--out", "out", "--figure"]
    from headless.cli import argv_hints

    parser = build_parser(prog, only=next((a for a in argv if a in COMMANDS), None))
    options = argv_hints.global_options(parser)
    argv_hints.check_command(argv, list(COMMANDS), options)
    args, extras = parser.parse_known_args(argv)
    if extras:
        misplaced = argv_hints.misplaced_global(extras, options, str(args.command), prog)
        if misplaced is not None:
            raise misplaced
        parser.error(f"unrecognized arguments: {' '.join(extras)}")
    if args.command is None:
        parser.print_help()
        return 2
    if getattr(args, "_missing", False):
        print(f"{prog}: the {args.command!r} command is not available in this build", file=sys.stderr)
        return 2
    from headless.cli import guard

    # The sandbox is interactive: a warning there must not end the user's session.
    with guard.command_policy(strict=args.command != "sandbox"):
        return int(importlib.import_module(args._module).run(args))


def console() -> None:
    """The installed ``mfcr`` command (ends through :func:`headless.cli.guard.finish`)."""
    install_early()
    finish(main(prog="mfcr"))


if __name__ == "__main__":
    sys.exit(main())
