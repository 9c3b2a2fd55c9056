"""The one error type for bad user input, so every front end reports it the same way."""

from __future__ import annotations


class InputError(Exception):
    """Bad input from a user's file or command line.

    Front ends print ``str(err)`` as a single line and exit with status 2; no
    traceback is shown. The message names where the problem is (file and
    field, or line) and what was expected.
    """

    def __init__(self, where: str, field: str, expected: str) -> None:
        self.where = where
        self.field = field
        self.expected = expected
        text = ": ".join(part for part in (where, field, _cap(expected, MAX_EXPECTED_CHARS)) if part)
        # One printable line whatever the file held (a lone surrogate in a key is shown escaped).
        text = text.encode("utf-8", "backslashreplace").decode("utf-8")
        super().__init__(" ".join(text.split()))

    def __reduce__(self) -> tuple[type[InputError], tuple[str, str, str]]:
        # The three fields, so the error crosses a process boundary (batch workers) intact.
        return (type(self), (self.where, self.field, self.expected))

    def at(self, where: str, prefix: str = "") -> InputError:
        """The same fault reported at ``where`` (a file, an option), its field under ``prefix``."""
        return InputError(where, f"{prefix}{self.field}", self.expected)


class ParamError(InputError, ValueError):
    """A model parameter the model does not accept, raised where it is checked.

    The checker does not know which file or option the value came from, so
    ``where`` is empty (``str`` is ``"field: expected"``) and the caller that
    knows re-raises it with :meth:`InputError.at`. Also a ``ValueError``, so
    code that checks values before using them catches it as one.
    """


MAX_SHOWN_CHARS = 80
"""Longest bad value echoed in an error line (then "...")."""
MAX_EXPECTED_CHARS = 600
"""Longest ``expected`` part of an error line: a safety net for values echoed unshortened."""


def _cap(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[:limit] + "..."


def shown(value: object, limit: int = MAX_SHOWN_CHARS) -> str:
    """``repr(value)`` for an error line: at most ``limit`` characters (then "..."), and
    printable whatever the value (huge integers, lone surrogates)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 256:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    if isinstance(value, str) and len(value) > limit:
        value = value[:limit]
        text = repr(value) + "..."
    else:
        text = repr(value)
    text = text.encode("utf-8", "backslashreplace").decode("utf-8")
    return _cap(text, limit + 5)
