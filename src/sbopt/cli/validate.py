"""One validator per kind of command-line input, shared by every command.

Each raises :class:`sbopt.errors.InputError` (exit 2) with one line that names the
field or file and the allowed range; the argparse ``type=`` factories turn it into
``argparse.ArgumentTypeError`` so argparse names the flag.

Examples
--------
>>> number("--mu", low=0)("0.25")
0.25
>>> integer("--top", low=1)("0")
Traceback (most recent call last):
...
argparse.ArgumentTypeError: --top must be an integer >= 1, got '0'
>>> check_bands([[[0, 0], [1, 1]]], "bands")
[[(0.0, 0.0), (1.0, 1.0)]]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import stat
import sys
from pathlib import Path
from typing import Any

from sbopt.errors import InputError

__all__ = ["number", "integer", "positive_number", "finite_value", "read_json", "input_file", "output_dir",
           "check_bands", "progress_enabled", "add_figure_args", "write_figure", "MAX_JSON_BYTES", "MAX_JSON_DEPTH"]

#: The largest JSON input read (a layout of 10^5 band vertices is about 4 MB).
MAX_JSON_BYTES = 64 * 2**20
#: The deepest nesting of JSON input accepted (a layout needs 4 levels).
MAX_JSON_DEPTH = 32


def _range_text(low, high, strict_low, strict_high) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if strict_low else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if strict_high else '<='} {high:g}")
    return " and ".join(parts)


def finite_value(name: str, value: Any, low: float | None = None, high: float | None = None,
                 strict_low: bool = False, strict_high: bool = False) -> float:
    """``value`` as a finite float in the range, or an InputError naming ``name`` and the range.

    Booleans and strings are refused (JSON ``true`` or ``"1"`` are not numbers).
    """
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    v = float(value) if ok else math.nan
    if ok and math.isfinite(v):
        if low is not None and (v <= low if strict_low else v < low):
            ok = False
        if high is not None and (v >= high if strict_high else v > high):
            ok = False
    else:
        ok = False
    if not ok:
        rng = _range_text(low, high, strict_low, strict_high)
        raise InputError(f"{name} must be a finite number{' ' + rng if rng else ''}, got {_show(value)}")
    return v


def _show(value: Any) -> str:
    """A value for a message: plain numbers (no ``np.float64(...)``), short text."""
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    if isinstance(value, (int, float)):
        return repr(float(value)) if isinstance(value, float) else str(int(value))
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def number(name: str, low: float | None = None, high: float | None = None, strict_low: bool = False,
           strict_high: bool = False):
    """An argparse ``type=``: a finite float in the range."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = math.nan
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name} must be a finite number"
                                             f"{' ' + _range_text(low, high, strict_low, strict_high) if low is not None or high is not None else ''}"
                                             f", got {text!r}")
        try:
            return finite_value(name, v, low, high, strict_low, strict_high)
        except InputError:
            raise argparse.ArgumentTypeError(f"{name} must be a finite number "
                                             f"{_range_text(low, high, strict_low, strict_high)}, got {text!r}") from None

    return parse


def positive_number(name: str):
    """An argparse ``type=``: a finite float > 0."""
    return number(name, low=0.0, strict_low=True)


def integer(name: str, low: int | None = None, high: int | None = None):
    """An argparse ``type=``: an integer in ``[low, high]``."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or (low is not None and v < low) or (high is not None and v > high):
            rng = " and ".join(p for p in (f">= {low}" if low is not None else "", f"<= {high}" if high is not None else "") if p)
            raise argparse.ArgumentTypeError(f"{name} must be an integer{' ' + rng if rng else ''}, got {text!r}")
        return v

    return parse


def input_file(path: str, what: str = "FILE", max_bytes: int | None = None) -> Path:
    """A readable regular file (not a directory, not stdin or a device) no larger than ``max_bytes``."""
    if path == "-":
        raise InputError(f"{what}: reading from stdin is not supported; give a file path")
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise InputError(f"{what} {path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot read ({exc.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{what} {path}: is a directory, expected a file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{what} {path}: not a regular file (a device, pipe or socket); give a file path")
    if st.st_size == 0:
        raise InputError(f"{what} {path}: the file is empty")
    if max_bytes is not None and st.st_size > max_bytes:
        raise InputError(f"{what} {path}: {st.st_size} bytes, more than the limit of {max_bytes} bytes")
    if not os.access(p, os.R_OK):
        raise InputError(f"{what} {path}: cannot read (permission denied)")
    return p


def _depth(obj: Any, limit: int) -> int:
    """Nesting depth of a JSON value, iteratively (no recursion on hostile input)."""
    deepest, stack = 0, [(obj, 1)]
    while stack:
        o, d = stack.pop()
        if isinstance(o, (list, dict)):
            deepest = max(deepest, d)
            if deepest > limit:
                return deepest
            stack.extend((v, d + 1) for v in (o.values() if isinstance(o, dict) else o))
    return deepest


def read_json(path: str, what: str = "FILE") -> Any:
    """Parse a JSON file: a readable file, valid UTF-8 JSON, finite numbers, nesting <= MAX_JSON_DEPTH."""
    p = input_file(path, what, MAX_JSON_BYTES)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{what} {path}: not a UTF-8 text file") from None
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot read ({exc.strerror})") from None

    def constant(name: str):
        raise InputError(f"{what} {path}: {name} is not a number JSON allows; give finite numbers")

    try:
        data = json.loads(text, parse_constant=constant)
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} {path}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
    except RecursionError:
        raise InputError(f"{what} {path}: JSON nested deeper than {MAX_JSON_DEPTH} levels") from None
    if _depth(data, MAX_JSON_DEPTH) > MAX_JSON_DEPTH:
        raise InputError(f"{what} {path}: JSON nested deeper than {MAX_JSON_DEPTH} levels")
    return data


def output_dir(path: str, what: str = "--out") -> Path:
    """A directory we can write into, created if needed, checked before any work is done."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot create the directory ({exc.strerror})") from None
    if not p.is_dir():
        raise InputError(f"{what} {path}: not a directory")
    probe = p / f".sbopt-write-test-{os.getpid()}"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot write there ({exc.strerror})") from None
    return p


def _vertex(v: Any, where: str):
    if isinstance(v, dict):
        from sbopt.families.custom import vertex_form

        vertex_form(v, where)  # the keys; the values are checked where the layout is placed
        return dict(v)
    if isinstance(v, (list, tuple)) and len(v) == 2:
        return (finite_value(f"{where}[0] (x)", v[0]), finite_value(f"{where}[1] (y)", v[1]))
    raise InputError(f"{where}: a vertex must be [x, y] (two numbers), {{\"wall\": W, \"at\": c}}, "
                     f"{{\"at\": [x, y]}} or {{\"on\": [band, segment], \"at\": t}}, got {_show(v)}")


def check_bands(bands: Any, what: str = "bands") -> list:
    """Band polylines: a list of bands, each a list of >= 2 vertices.

    A vertex is ``[x, y]`` (finite numbers) or one of the forms of :mod:`sbopt.families.custom`
    (a wall vertex, an interior vertex, a junction), kept as a dict whose keys are checked here
    and whose values are checked by :func:`sbopt.families.custom.place_vertices`.
    """
    if not isinstance(bands, list) or not bands:
        raise InputError(f"{what} must be a non-empty list of bands (each a list of vertices), got {_show(bands)}")
    out = []
    for b, band in enumerate(bands):
        where = f"{what}[{b}]"
        if not isinstance(band, list) or len(band) < 2:
            raise InputError(f"{where}: a band must be a list of at least 2 vertices, got {_show(band)}")
        out.append([_vertex(v, f"{where}[{i}]") for i, v in enumerate(band)])
    return out


def family_limits(max_cells: int, max_reflections: int) -> int:
    """``--max-cells`` and ``--max-reflections`` within the ranking's limits (an InputError names the
    flag), checked before any family is built; returns the number of families a ranking solves."""
    from sbopt.search.generate import MAX_CELLS, MAX_REFLECTIONS, check_size

    for flag, v, top in (("--max-cells", max_cells, MAX_CELLS), ("--max-reflections", max_reflections,
                                                                 MAX_REFLECTIONS)):
        if v > top:
            raise InputError(f"{flag} must be <= {top}, got {v}")
    return check_size(max_cells, max_reflections)


def progress_enabled(args) -> bool:
    """A progress bar only on a terminal, and never with ``--no-progress``."""
    return not getattr(args, "no_progress", False) and sys.stderr.isatty()


def add_figure_args(p, what: str = "the figures") -> None:
    """``--out DIR`` and ``--format png|pdf|svg``, the same on every command that draws."""
    p.add_argument("--out", default=None, metavar="DIR",
                   help=f"write {what} into DIR (default: no figures; nothing is written unless asked)")
    p.add_argument("--format", dest="figure_format", choices=("png", "pdf", "svg"), default="png",
                   help="file format of the figures (default png)")


def write_figure(fig, args, stem: str) -> str:
    """Save ``fig`` as ``<--out>/<stem>.<--format>`` and return the path (as text)."""
    out = output_dir(args.out)
    path = out / f"{stem}.{args.figure_format}"
    try:
        fig.savefig(path, dpi=120)
    except (OSError, ValueError) as exc:
        raise InputError(f"--out {args.out}: cannot write {path.name} ({exc})") from None
    return str(path)
