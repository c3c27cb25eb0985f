"""Gridded velocity fields: the validated input of the shear-band detector.

A :class:`VelocityField` holds the grid coordinates ``x`` (shape ``(nx,)``) and
``y`` (shape ``(ny,)``) and the velocity components ``vx``, ``vy``, always stored
with a snapshot axis, shape ``(nt, ny, nx)``. The grid must be strictly increasing
and uniform (the detector uses finite differences and shifts by whole cells), the
values finite, and ``nt >= 1``.

Examples
--------
>>> import numpy as np
>>> x = np.linspace(0.0, 1.0, 5); y = np.linspace(0.0, 2.0, 9)
>>> f = VelocityField(x, y, np.zeros((9, 5)), np.ones((9, 5)))
>>> f.nt, f.ny, f.nx, f.dx, f.dy
(1, 9, 5, 0.25, 0.25)
>>> VelocityField(x, y, np.zeros((9, 5)), np.ones((9, 4)))
Traceback (most recent call last):
...
sbopt.detection.fields.FieldError: field.vy must have the shape of field.vx (1, 9, 5), got (1, 9, 4)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sbopt.errors import InputError
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["FieldError", "VelocityField", "load_field_npz", "save_field_npz", "is_grid_npz"]

#: Relative tolerance on the spacing of a "uniform" grid (:attr:`sbopt.tolerances.Tolerances.uniform_grid`).
UNIFORM_RTOL = TOLERANCES.uniform_grid


class FieldError(InputError):
    """An invalid velocity field; the message names the field and the allowed range."""


def _axis(name: str, a) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim != 1:
        raise FieldError(f"field.{name} must be a 1-d array of grid coordinates, got shape {a.shape}")
    if a.size < 3:
        raise FieldError(f"field.{name} must have at least 3 grid points, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise FieldError(f"field.{name} must be finite (no NaN or inf)")
    d = np.diff(a)
    if np.any(d <= 0):
        raise FieldError(f"field.{name} must be strictly increasing")
    h = (a[-1] - a[0]) / (a.size - 1)
    if np.max(np.abs(d - h)) > UNIFORM_RTOL * h:
        raise FieldError(
            f"field.{name} must be a uniform grid (spacings equal within relative {UNIFORM_RTOL}); "
            f"spacings range from {d.min()!r} to {d.max()!r}"
        )
    return a


def _values(name: str, v, ny: int, nx: int) -> np.ndarray:
    v = np.asarray(v)
    if v.dtype.kind not in "fiu":
        raise FieldError(f"field.{name} must be a real numeric array, got dtype {v.dtype}")
    if v.dtype.kind != "f":
        v = v.astype(float)
    if v.ndim == 2:
        v = v[np.newaxis]
    if v.ndim != 3:
        raise FieldError(f"field.{name} must have shape (ny, nx) or (nt, ny, nx), got {v.shape}")
    if v.shape[0] == 0:
        raise FieldError(f"field.{name} has no snapshots (nt = 0); at least 1 is needed")
    if v.shape[1:] != (ny, nx):
        raise FieldError(
            f"field.{name} must have shape (ny, nx) = ({ny}, {nx}) in its last two axes "
            f"(ny = len(field.y), nx = len(field.x)), got {v.shape[1:]}"
        )
    bad = ~np.isfinite(v)
    if bad.any():
        t, j, i = np.argwhere(bad)[0]
        raise FieldError(
            f"field.{name} must be finite; found {int(bad.sum())} NaN/inf value(s), the first at "
            f"snapshot {t}, row (y index) {j}, column (x index) {i}"
        )
    return v


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class VelocityField:
    """A gridded 2-d velocity field with a snapshot axis.

    Parameters
    ----------
    x, y : array_like
        Uniform, strictly increasing grid coordinates, shapes ``(nx,)`` and ``(ny,)``.
    vx, vy : array_like
        Velocity components, shape ``(ny, nx)`` (one snapshot) or ``(nt, ny, nx)``;
        stored as ``(nt, ny, nx)``. Row ``j`` is ``y[j]``, column ``i`` is ``x[i]``.
    """

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray

    def __post_init__(self) -> None:
        x = _axis("x", self.x)
        y = _axis("y", self.y)
        vx = _values("vx", self.vx, y.size, x.size)
        vy = np.asarray(self.vy)
        if vy.ndim == 2:
            vy = vy[np.newaxis]
        if vy.shape != vx.shape:
            raise FieldError(f"field.vy must have the shape of field.vx {vx.shape}, got {vy.shape}")
        vy = _values("vy", vy, y.size, x.size)
        for name, val in (("x", x), ("y", y), ("vx", vx), ("vy", vy)):
            object.__setattr__(self, name, val)

    @property
    def nt(self) -> int:
        return int(self.vx.shape[0])

    @property
    def ny(self) -> int:
        return int(self.y.size)

    @property
    def nx(self) -> int:
        return int(self.x.size)

    @property
    def dx(self) -> float:
        return float((self.x[-1] - self.x[0]) / (self.x.size - 1))

    @property
    def dy(self) -> float:
        return float((self.y[-1] - self.y[0]) / (self.y.size - 1))

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x[0], x[-1], y[0], y[-1])``: the span of the grid points."""
        return float(self.x[0]), float(self.x[-1]), float(self.y[0]), float(self.y[-1])

    def snapshots(self, index) -> "VelocityField":
        """A field with a subset of the snapshots (an int, a slice or an index array)."""
        idx = np.atleast_1d(np.arange(self.nt)[index])
        if idx.size == 0:
            raise FieldError(f"snapshot selection {index!r} is empty; the field has {self.nt} snapshot(s)")
        return VelocityField(self.x, self.y, self.vx[idx], self.vy[idx])


def is_grid_npz(data) -> bool:
    """True if an opened ``.npz`` holds a gridded field (``x``, ``y`` 1-d and ``vx`` at least 2-d)."""
    keys = set(data.files)
    if not {"x", "y", "vx", "vy"} <= keys:
        return False
    return np.ndim(data["x"]) == 1 and np.ndim(data["y"]) == 1 and np.ndim(data["vx"]) >= 2


def load_field_npz(path: str | Path) -> VelocityField:
    """Read a gridded field from an ``.npz`` with arrays ``x``, ``y``, ``vx``, ``vy``.

    ``vx`` and ``vy`` have shape ``(ny, nx)`` or ``(nt, ny, nx)``.
    """
    path = Path(path)
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise FieldError(f"{path}: cannot read as .npz ({exc})") from None
    with data:
        missing = [k for k in ("x", "y", "vx", "vy") if k not in data.files]
        if missing:
            raise FieldError(f"{path}: a gridded field .npz needs arrays x, y, vx, vy; missing {missing}")
        return VelocityField(data["x"], data["y"], data["vx"], data["vy"])


def save_field_npz(path: str | Path, field: VelocityField) -> None:
    """Write ``field`` in the format :func:`load_field_npz` reads."""
    np.savez_compressed(path, x=field.x, y=field.y, vx=field.vx, vy=field.vy)
