"""Wall-stress time series: a whitespace table with a ``#`` header, read through a column mapping.

A table is whitespace separated; its header is the last line before the data that
starts with ``#`` (``# stage step time eps_yy ...``). A column is named by its header
name or by its 1-based index. ``sbopt simulate`` writes ``walls.txt`` in the layout of
:data:`STANDARD_COLUMNS` (the same as the LAMMPS run in the project's reference data).

Keys of a mapping: ``strain``, ``sxx``, ``syy`` (required); ``step`` (the timestep,
to match dump frames), ``xl``, ``xh``, ``yl``, ``yh`` (wall positions), ``stage``
(optional).

Examples
--------
>>> parse_columns("strain=eps_yy,sxx=10,syy=syy")
{'strain': 'eps_yy', 'sxx': '10', 'syy': 'syy'}
>>> parse_columns("strain=eps_yy")
Traceback (most recent call last):
...
sbopt.errors.InputError: --columns: missing sxx, syy (required: strain, sxx, syy)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sbopt.errors import InputError

__all__ = ["WallSeries", "parse_columns", "read_table", "read_walls", "STANDARD_COLUMNS", "HEADER", "REQUIRED",
           "OPTIONAL"]

HEADER = "stage step time eps_yy eps_xx xl xh yl yh sxx syy ncont_x ncont_y KE"
STANDARD_COLUMNS = {"strain": "eps_yy", "sxx": "sxx", "syy": "syy", "step": "step", "stage": "stage",
                    "xl": "xl", "xh": "xh", "yl": "yl", "yh": "yh"}
REQUIRED = ("strain", "sxx", "syy")
OPTIONAL = ("step", "stage", "xl", "xh", "yl", "yh")


@dataclass(frozen=True)
class WallSeries:
    """One shearing stage: axial strain ``|eps_yy|``, wall stresses, optional timesteps and wall positions."""

    strain: np.ndarray
    sxx: np.ndarray
    syy: np.ndarray
    step: np.ndarray | None = None
    box: np.ndarray | None = None  # (n, 4): xl, xh, yl, yh

    @property
    def ratio(self) -> np.ndarray:
        return self.syy / self.sxx

    def aspect(self, start: int = 0, stop: int | None = None) -> float | None:
        """Mean ``(yh - yl) / (xh - xl)`` over rows ``start:stop`` (None without wall positions)."""
        if self.box is None:
            return None
        b = self.box[start:stop]
        return float(np.mean((b[:, 3] - b[:, 2]) / (b[:, 1] - b[:, 0])))


def parse_columns(text: str) -> dict[str, str]:
    """``"strain=NAME,sxx=NAME,syy=NAME[,step=NAME,...]"`` into a dict; InputError on a bad mapping."""
    out: dict[str, str] = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        key, sep, name = item.partition("=")
        key, name = key.strip(), name.strip()
        if not sep or not name:
            raise InputError(f"--columns: expected KEY=NAME, got {item.strip()!r}")
        if key not in REQUIRED + OPTIONAL:
            raise InputError(f"--columns: unknown key {key!r}; allowed: {', '.join(REQUIRED + OPTIONAL)}")
        if key in out:
            raise InputError(f"--columns: {key} given twice")
        out[key] = name
    missing = [k for k in REQUIRED if k not in out]
    if missing:
        raise InputError(f"--columns: missing {', '.join(missing)} (required: {', '.join(REQUIRED)})")
    if any(k in out for k in ("xl", "xh", "yl", "yh")) and not all(k in out for k in ("xl", "xh", "yl", "yh")):
        raise InputError("--columns: give all of xl, xh, yl, yh or none of them")
    return out


def read_table(path: str | Path) -> tuple[list[str], np.ndarray]:
    """``(header names, data)`` of a whitespace table whose header line starts with ``#``."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    header: list[str] = []
    rows: list[list[float]] = []
    try:
        with open(path, encoding="utf-8") as fh:
            for lineno, line in enumerate(fh, 1):
                t = line.strip()
                if not t:
                    continue
                if t.startswith("#"):
                    if not rows:
                        header = t.lstrip("#").split()
                    continue
                parts = t.split()
                try:
                    rows.append([float(v) for v in parts])
                except ValueError:
                    raise InputError(f"{path}: line {lineno}: not a row of numbers: {t[:60]!r}") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    if not rows:
        raise InputError(f"{path}: no data rows")
    width = len(rows[0])
    for i, r in enumerate(rows):
        if len(r) != width:
            raise InputError(f"{path}: data row {i + 1} has {len(r)} columns, the first has {width} "
                             "(truncated file?)")
    if header and len(header) != width:
        raise InputError(f"{path}: the header names {len(header)} columns, the rows have {width}")
    return header, np.array(rows, dtype=float)


def _column(path, header: list[str], ncol: int, key: str, name: str) -> int:
    if name in header:
        return header.index(name)
    try:
        k = int(name)
    except ValueError:
        known = ", ".join(header) if header else "none (no '#' header line)"
        raise InputError(f"--columns: {key}={name}: no such column in {path}; header names: {known}; "
                         f"or a 1-based index 1..{ncol}") from None
    if not 1 <= k <= ncol:
        raise InputError(f"--columns: {key}={name}: index out of range 1..{ncol} for {path}")
    return k - 1


def read_walls(path: str | Path, columns: dict[str, str] | None = None, stage: float | None = None) -> WallSeries:
    """Read the shearing stage of a wall table through ``columns`` (default :data:`STANDARD_COLUMNS`).

    With a ``stage`` column, only the rows of stage ``stage`` are kept (default: the last
    stage in the file). The strain is taken as ``|strain|``; it must not decrease, and
    ``sxx`` must be > 0 (compressive positive) on every kept row.
    """
    header, data = read_table(path)
    cols = dict(STANDARD_COLUMNS if columns is None else columns)
    idx = {k: _column(path, header, data.shape[1], k, v) for k, v in cols.items()}
    if "stage" in idx:
        st = data[:, idx["stage"]]
        want = float(st[-1]) if stage is None else float(stage)
        keep = st == want
        if not np.any(keep):
            raise InputError(f"--stage {stage:g}: no rows of that stage in {path}; stages: "
                             f"{sorted(set(st.tolist()))}")
        data = data[keep]
    elif stage is not None:
        raise InputError("--stage needs a stage column in --columns (stage=NAME)")
    strain = np.abs(data[:, idx["strain"]])
    sxx, syy = data[:, idx["sxx"]], data[:, idx["syy"]]
    for key, v in (("strain", strain), ("sxx", sxx), ("syy", syy)):
        if not np.all(np.isfinite(v)):
            raise InputError(f"{path}: column {key}={cols[key]} has NaN/inf values")
    if np.any(np.diff(strain) < 0):
        r = int(np.flatnonzero(np.diff(strain) < 0)[0]) + 2
        raise InputError(f"{path}: the strain column ({cols['strain']}) decreases at kept row {r}: "
                         "is it the axial strain of one shearing stage? (select a stage with stage=NAME)")
    if np.any(sxx <= 0):
        r = int(np.flatnonzero(sxx <= 0)[0]) + 1
        raise InputError(f"{path}: sxx ({cols['sxx']}) must be > 0 (compressive positive) on every row "
                         f"of the shearing stage; kept row {r} has {sxx[r - 1]:g}")
    step = data[:, idx["step"]].astype(np.int64) if "step" in idx else None
    box = np.column_stack([data[:, idx[k]] for k in ("xl", "xh", "yl", "yh")]) if "xl" in idx else None
    if box is not None and (np.any(box[:, 1] <= box[:, 0]) or np.any(box[:, 3] <= box[:, 2])):
        raise InputError(f"{path}: the wall columns must have xl < xh and yl < yh on every row")
    if not math.isfinite(float(strain[-1])) or strain.size < 2:
        raise InputError(f"{path}: the shearing stage needs at least 2 rows")
    return WallSeries(strain, sxx, syy, step, box)
