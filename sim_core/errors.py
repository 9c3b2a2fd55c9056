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
        text = f"{where}: {field}: {expected}" if field else f"{where}: {expected}"
        super().__init__(" ".join(text.split()))
