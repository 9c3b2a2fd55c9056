""" "Did you mean ...?" for a mistyped name (an option value, a parameter)."""

from __future__ import annotations

import difflib
from collections.abc import Sequence

ALIASES = {"rest_length": "rest_length_um", "rest": "rest_length_um", "speed": "speed_um_per_s",
           "dt": "dt_s", "steps": "max_steps", "a": "alpha", "deadband": "threshold"}  # fmt: skip
"""Names users type for a parameter whose real name carries its unit."""


def did_you_mean(name: str, choices: Sequence[str]) -> str:
    """`` (did you mean 'alpha'?)`` for the closest of ``choices``, or ``""`` if none is close."""
    alias = ALIASES.get(name.strip().lower())
    if alias in choices:
        return f" (did you mean {alias!r}?)"
    close = difflib.get_close_matches(name.strip().lower(), list(choices), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""
