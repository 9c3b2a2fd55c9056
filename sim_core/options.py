"""Every numeric command-line option of every front end, with its type and range, in one table.

A value is checked while the command line is parsed, so a bad one is refused
before anything is read or run, in the same one-line form as a bad scene field
(``error: command line: --fps: expected a number >= 0.001 and <= 10000, got
1e-308``, exit 2). The ranges are chosen so that every accepted value runs and
gives a meaningful output: no overflow, no warning, no empty file. The headless
commands and the sandbox both declare their numeric options through
:func:`add_number`; it only validates numbers, so it lives in the model's
package (which both front ends may import) and pulls in nothing but argparse.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from typing import Any

from sim_core.errors import InputError, shown

WHERE = "command line"


@dataclass(frozen=True)
class Number:
    """One numeric option: whole or real, its closed range ``[low, high]`` (``low_open``: ``> low``).

    Called on the option's text (argparse's ``type``) it returns the value or
    raises :class:`InputError`, which argparse does not catch, so the command's
    usual one-line error and exit status 2 follow.
    """

    option: str
    low: float
    high: float
    whole: bool = False
    low_open: bool = False
    unit: str = ""
    choices: tuple[int, ...] = ()
    """If given, only these values (a whole-number option with a few meaningful values)."""

    def expected(self) -> str:
        """The accepted values in words, e.g. ``a number > 0 and <= 1e+06``."""
        if self.choices:
            return "one of " + ", ".join(str(c) for c in self.choices)
        kind = "a whole number" if self.whole else "a number"
        lo, hi = (f"{int(v)}" if self.whole else f"{v:g}" for v in (self.low, self.high))
        low = f"> {lo}" if self.low_open else f">= {lo}"
        unit = f" ({self.unit})" if self.unit else ""
        return f"{kind} {low} and <= {hi}{unit}"

    def __call__(self, text: str) -> float | int:
        value = self._parse(text)
        ok = (value > self.low if self.low_open else value >= self.low) and value <= self.high
        ok = ok and (not self.choices or value in self.choices)
        if not ok:
            raise InputError(WHERE, self.option, f"expected {self.expected()}, got {_text(text)}")
        return value

    def _parse(self, text: str) -> float | int:
        value: float | int
        try:
            value = int(text.strip(), 10) if self.whole else float(text)
        except ValueError:  # also int("9" * 5000): beyond Python's digit limit
            raise InputError(WHERE, self.option, f"expected {self.expected()}, got {_text(text)}") from None
        if not self.whole and not math.isfinite(value):
            raise InputError(WHERE, self.option, f"expected {self.expected()}, got {_text(text)}")
        return value


def _text(text: str) -> str:
    """The refused value as typed, without quotes (shortened, printable): ``got 1e-308``."""
    r = shown(text, 40)
    dots = r.endswith("...")
    core = r[:-3] if dots else r
    return core[1:-1] + ("..." if dots else "")


def _n(option: str, low: float, high: float, **kw: Any) -> tuple[str, Number]:
    return option, Number(option, low, high, **kw)


MAX_SEED = 2**32 - 1 - 100_000
"""Largest noise seed: frame k of a video (at most 100,000) uses seed + k, which must fit numpy's 32 bits."""

NUMBERS: dict[str, Number] = dict(
    [
        # limits every command takes (mfcr_cli)
        _n("--max-work", 1.0, 1e18, unit="visits"),
        _n("--max-input-mb", 1e-6, 1e6, unit="MB"),
        # time and frame rate of videos (compare, track, synth)
        _n("--fps", 0.001, 10_000.0, unit="frames per s"),
        _n("--start-s", 0.0, 1e6, unit="s"),
        _n("--hold-s", 0.0, 3600.0, unit="s"),
        # pixels and micrometres (trace, track, compare, synth, sandbox)
        _n("--um-per-px", 1e-3, 1e3, unit="um per pixel"),
        _n("--margin-um", 0.0, 1e4, unit="um"),
        _n("--segment-um", 1e-3, 1e6, unit="um"),
        _n("--tolerance", 0.0, 100.0, unit="% of the robot's length"),
        _n("--noise", 0.0, 1.0, unit="share of full scale"),
        _n("--min-length-px", 1e-3, 1e6, unit="px"),
        _n("--rest-length-um", 1e-3, 1e6, unit="um"),
        _n("--scale-bar-um", 1e-3, 1e9, unit="um"),
        _n("--min-quality", -1.0, 1.0),
        _n("--exaggerate", 0.01, 100.0),
        _n("--scale", 0.25, 8.0),
        # counts
        _n("--trace-every", 1, 1_000_000, whole=True),
        _n("--frame", 0, 10_000_000, whole=True),
        _n("--start-frame", 0, 10_000_000, whole=True),
        _n("--shapes-every", 1, 1_000_000, whole=True),
        _n("--pick", 1, 100_000, whole=True),
        _n("--pushes", 1, 100, whole=True),
        _n("--rounds", 1, 1000, whole=True),
        _n("--waypoints", 1, 1000, whole=True),
        _n("--evaluations", 0, 1_000_000, whole=True),
        _n("--plan-evaluations", 0, 1_000_000, whole=True),
        _n("--frames", 1, 10_000_000, whole=True),
        _n("--seed", 0, MAX_SEED, whole=True),
        _n("--bits", 8, 16, whole=True, choices=(8, 16)),
        _n("--workers", 1, 1024, whole=True),
        _n("--connect-timeout", 0.1, 3600.0, unit="s"),
    ]
)
"""Option -> its type and range, for every command that has the option (the same meaning everywhere)."""


def number(option: str) -> Number:
    """The declared type and range of ``option`` (KeyError for an undeclared one: declare it above)."""
    return NUMBERS[option]


def add_number(parser: argparse.ArgumentParser | Any, option: str, **kwargs: Any) -> argparse.Action:
    """``parser.add_argument(option, type=<its Number>, **kwargs)``; the range is appended to the help."""
    spec = number(option)
    help_text = kwargs.pop("help", None)
    if help_text is not None and help_text is not argparse.SUPPRESS:
        help_text = f"{help_text} [{spec.expected().removeprefix('a ')}]".replace("%", "%%")
    action: argparse.Action = parser.add_argument(option, type=spec, help=help_text, **kwargs)
    return action


def parse_size(text: str, option: str = "--size", low: tuple[int, int] = (640, 480)) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` in px, each from ``low`` to 16384 (a window or frame size)."""
    expected = f"WIDTHxHEIGHT in px from {low[0]}x{low[1]} to 16384x16384, e.g. 1280x780"
    try:
        w, h = (int(v, 10) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(WHERE, option, f"expected {expected}, got {_text(text)}") from None
    if not (low[0] <= w <= 16384 and low[1] <= h <= 16384):
        raise InputError(WHERE, option, f"expected {expected}, got {_text(text)}")
    return w, h
