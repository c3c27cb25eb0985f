"""The package's error taxonomy: what the command line turns into exit codes.

``InputError`` (exit 2)
    Bad input: the message names the field (or file) and the allowed range. Every
    module's own input error (``SceneError``, ``ConfigurationError``, ...) derives from it.
``ResourceError`` (exit 2)
    Valid but too large: the estimated memory or work exceeds a limit. The message names
    the limit and how to lower the request or raise the limit (``--max-memory``).
``NumericalError`` (exit 1)
    Valid input that the numerics could not finish (a cap on mechanisms, a solver that
    diverged, a result that is not a finite number).

Outcomes such as "not realizable", "no band found" or "infeasible" are *results*, not
exceptions: they are reported in the JSON with exit code 0, the same in every command.

Examples
--------
>>> issubclass(ResourceError, InputError), issubclass(NumericalError, RuntimeError)
(True, True)
>>> exit_code(InputError("x")), exit_code(NumericalError("y"))
(2, 1)
"""

from __future__ import annotations

__all__ = ["InputError", "ResourceError", "NumericalError", "exit_code"]


class InputError(ValueError):
    """Bad input: the message names the field (or file) and the allowed range (exit code 2)."""


class ResourceError(InputError):
    """A request whose estimated memory or work exceeds a limit (exit code 2); names the limit."""


class NumericalError(RuntimeError):
    """Valid input that the numerics could not finish (exit code 1)."""


def exit_code(exc: BaseException) -> int:
    """The command line's exit code for an exception: 2 for bad input, 1 for a numerical failure."""
    return 2 if isinstance(exc, InputError) else 1
