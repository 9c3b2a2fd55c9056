"""What argparse alone would say badly about a command line: a misspelt command, a global option
placed after the command.

Both are checked before or after argparse's own parse, on the tokens as typed, and turned into
the one-line ``command line: ...`` error every option error has (exit 2), with the fix in it.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from sim_core import InputError

from .suggest import did_you_mean

WHERE = "command line"


def global_options(parser: argparse.ArgumentParser) -> dict[str, bool]:
    """The top-level parser's option strings -> whether each takes a value (``--max-work N``)."""
    found: dict[str, bool] = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            continue
        for option in action.option_strings:
            found[option] = action.nargs != 0
    return found


def command_index(argv: Sequence[str], options: dict[str, bool]) -> int | None:
    """Where the command word is in ``argv``: the first token that is neither a global option
    nor a global option's value (``None`` when there is no such token)."""
    i = 0
    while i < len(argv):
        token = argv[i]
        if not token.startswith("-") or token == "-":
            return i
        name, eq, _ = token.partition("=")
        # argparse takes an unambiguous prefix of an option (``--max-w``) for the option
        known = [o for o in options if o.startswith(name)] if name.startswith("--") else [name]
        takes_value = len(known) == 1 and options.get(known[0], False)
        i += 2 if takes_value and not eq else 1
    return None


def check_command(argv: Sequence[str], commands: Sequence[str], options: dict[str, bool]) -> None:
    """Raise :class:`InputError` naming the commands (and the likeliest one) when the command
    word of ``argv`` is not one of ``commands``."""
    i = command_index(argv, options)
    if i is None or argv[i] in commands:
        return
    word = argv[i]
    raise InputError(
        WHERE,
        "COMMAND",
        f"expected one of {', '.join(commands)}, got {word[:80]!r}{did_you_mean(word, commands)}",
    )


def misplaced_global(
    extras: Sequence[str], options: dict[str, bool], command: str, prog: str
) -> InputError | None:
    """The error for the first global option among ``extras`` (what the command's parser could
    not place), saying it goes before the command; ``None`` when there is none."""
    for k, token in enumerate(extras):
        name, eq, _ = token.partition("=")
        if name not in options or name in ("-h", "--help"):
            continue
        value = token if eq or not options[name] else " ".join(extras[k : k + 2])
        return InputError(
            WHERE, name, f"a global option: give it before the command ({prog} {value} {command} ...)"
        )
    return None
