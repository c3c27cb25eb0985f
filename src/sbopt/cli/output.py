"""The one output path of the command line: the whole text is built before anything is printed.

:func:`render` turns a result into JSON (or a ``--summary`` table) and refuses a
non-finite number, naming where it sits; :func:`emit` writes the finished text and
treats a closed pipe (``sbopt ... | head``) as the reader's choice: nothing more is
written, nothing is printed on stderr, and the exit code is 141 (128 + SIGPIPE, as a
shell reports it).

Examples
--------
>>> render({"a": 1.5, "b": [1, 2]})
'{\\n  "a": 1.5,\\n  "b": [\\n    1,\\n    2\\n  ]\\n}\\n'
>>> render({"s": float("inf")})
Traceback (most recent call last):
...
sbopt.errors.NumericalError: the result holds a non-finite number at s (inf)
"""

from __future__ import annotations

import json
import math
import os
import sys
from typing import Any

from sbopt.errors import NumericalError

__all__ = ["render", "emit", "find_nonfinite", "BROKEN_PIPE"]

BROKEN_PIPE = 141


def find_nonfinite(obj: Any, path: str = "") -> tuple[str, float] | None:
    """The first ``(path, value)`` of a non-finite float in a JSON-able structure, or None."""
    stack = [(obj, path)]
    while stack:
        o, p = stack.pop()
        if isinstance(o, float) and not math.isfinite(o):
            return p or "(top)", o
        if isinstance(o, dict):
            stack.extend((v, f"{p}.{k}" if p else str(k)) for k, v in reversed(list(o.items())))
        elif isinstance(o, (list, tuple)):
            stack.extend((v, f"{p}[{i}]") for i, v in reversed(list(enumerate(o))))
    return None


def _plain(o: Any):
    """numpy scalars and arrays as plain JSON values (a result never prints ``np.float64(...)``)."""
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def render(result: Any, summary: str | None = None) -> str:
    """The complete stdout text: ``summary`` if given, else the JSON of ``result``."""
    if summary is not None:
        return summary if summary.endswith("\n") else summary + "\n"
    try:
        return json.dumps(result, indent=2, allow_nan=False, default=_plain) + "\n"
    except ValueError:
        where = find_nonfinite(json.loads(json.dumps(result, default=_plain)))
        if where is None:  # pragma: no cover - json raised for another reason
            raise
        raise NumericalError(f"the result holds a non-finite number at {where[0]} ({where[1]})") from None


def emit(text: str, stream=None) -> int:
    """Write ``text`` at once; 0, or :data:`BROKEN_PIPE` when the reader has gone."""
    stream = sys.stdout if stream is None else stream
    try:
        stream.write(text)
        stream.flush()
    except BrokenPipeError:
        try:  # no second BrokenPipeError when Python flushes stdout at exit
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, stream.fileno())
        except (OSError, ValueError, AttributeError):
            pass
        return BROKEN_PIPE
    return 0
