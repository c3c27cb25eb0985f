"""The package's error types. Every input error is a ``ValueError`` whose message names the field."""

from __future__ import annotations

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad input: the message names the field (or file) and the allowed range.

    The command line turns every ``InputError`` into one line on stderr and exit code 2.
    """
