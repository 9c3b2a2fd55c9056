"""Shipped files by name: ``fig2a`` for ``assets/scenes/fig2a.json``, ``reference`` for a rod,
``P`` for a target.

A value that names an existing path is that path, whatever the assets hold,
so a user's own ``fig2a.json`` in the working folder wins. Otherwise a bare
name (no folder in it) is looked up in the asset folder, with or without its
suffix. A value that is neither is one line listing the names there are.
"""

from __future__ import annotations

from pathlib import Path

from sim_core.errors import InputError, shown

from .assets import RODS_DIR, SCENES_DIR
from .userfile import MAX_INPUT_MB, check_user_file

PATH_SHOWN_CHARS = 240
"""A file name given on the command line is echoed whole up to this length: its end (the file's
own name) is the part a user needs to see, and a cut at 80 characters hid it in deep folders."""

OPTION_WHERE = "command line"
"""Where an option's value is reported wrong (the prefix of every option error)."""


def shipped_names(folder: Path, suffix: str) -> list[str]:
    """The names (file stems) of ``folder``'s ``*suffix`` files, sorted."""
    return sorted(p.stem for p in folder.glob(f"*{suffix}") if p.is_file())


def resolve_named(value: str | Path, folder: Path, suffix: str, option: str, kind: str) -> Path:
    """``value`` as a path, else ``folder / value`` (``suffix`` added when missing).

    Raises :class:`InputError` (``command line: option: 'value': file not found; expected
    kind or one of ...``) when neither exists.
    """
    text = str(value)
    path = Path(text)
    # An empty value is no path ("" would be the working folder); a dangling link is the
    # user's own file, and its reader says what is wrong with it.
    if text and (path.exists() or path.is_symlink()):
        return path
    if text and "/" not in text and "\\" not in text and text not in (".", ".."):
        named = folder / (text if text.endswith(suffix) else text + suffix)
        if named.is_file():
            return named
    known = ", ".join(shipped_names(folder, suffix)) or f"none: {folder} holds no {suffix} file"
    # The option's value is at fault, not a file's content: the "command line: OPTION:" prefix
    # every option error has, then the value as typed.
    raise InputError(
        OPTION_WHERE,
        option,
        f"{shown(text, PATH_SHOWN_CHARS)}: file not found; expected {kind} or one of {known}",
    )


def check_option_file(value: str | Path, option: str, kind: str, max_mb: float = MAX_INPUT_MB) -> Path:
    """``value`` as a path to a regular file of at most ``max_mb`` MB; otherwise an
    :class:`InputError` in the option style (``command line: --observed: 'x': a folder ...``)."""
    try:
        check_user_file(value, kind, "", max_mb)
    except InputError as err:
        given = shown(str(value), PATH_SHOWN_CHARS)
        raise InputError(OPTION_WHERE, option, f"{given}: {err.expected}") from None
    return Path(value)


def resolve_scene_path(value: str | Path, option: str = "SCENE") -> Path:
    """A scene file: ``value`` itself or a shipped scene's name (``fig2a``, ``fig3c.json``)."""
    return resolve_named(value, SCENES_DIR, ".json", option, "a scene file (JSON)")


def resolve_rod_path(value: str | Path, option: str = "--rod") -> Path:
    """A rod parameter file: ``value`` itself or a name of ``assets/rods/`` (``reference``)."""
    return resolve_named(value, RODS_DIR, ".json", option, "a rod parameter file (JSON)")
