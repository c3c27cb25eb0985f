"""Grid nodes, candidate bands and wall segments of the layout search.

The nodes are an ``nx x ny`` uniform grid of the box, boundary included; node
``(i, j)`` sits at ``(i Lx / (nx - 1), j Ly / (ny - 1))`` and has the flat index
``k = j * nx + i``. A candidate band joins two nodes whose integer step
``(di, dj)`` has ``gcd(|di|, |dj|) = 1`` (the segment passes through no other
node) and does not lie along a wall. Each candidate is stored once, oriented
``from -> to`` with ``di > 0`` or ``di == 0, dj > 0``.

Wall segments join neighbouring boundary nodes and are oriented counter-clockwise
around the box (bottom ``+x``, right ``+y``, top ``-x``, left ``-y``), so that the
sample lies on their left.

Examples
--------
>>> g = Grid.from_box(1.0, 1.0, 3, 3)
>>> g.n_nodes, len(g.wall_segments()[0])
(9, 8)
>>> len(g.candidates())   # 36 node pairs, minus 8 through a node, minus 8 along a wall
20
>>> len(g.candidates(max_step=1)), g.n_candidates()
(12, 20)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sbopt.errors import InputError

__all__ = ["LayoutInputError", "Grid", "Segments", "WALL_CODES"]

#: Wall of a wall segment, coded 0..3 in the package's order ``bottom, right, top, left``.
WALL_CODES = ("bottom", "right", "top", "left")


class LayoutInputError(InputError):
    """Bad input to the layout search; the message names the field and its allowed range."""


@dataclass(frozen=True)
class Segments:
    """A set of straight segments between grid nodes (arrays of equal length).

    ``start``/``end`` are flat node indices; ``tangent`` the unit vectors from start
    to end (shape ``(n, 2)``); ``length`` the lengths; ``sin2``/``cos2`` the squared
    sine/cosine of the angle to the x axis, so that ``sigma_n = sigma_xx sin2 +
    sigma_yy cos2``.
    """

    start: np.ndarray
    end: np.ndarray
    tangent: np.ndarray
    length: np.ndarray

    def __len__(self) -> int:
        return int(self.start.shape[0])

    @property
    def sin2(self) -> np.ndarray:
        return self.tangent[:, 1] ** 2

    @property
    def cos2(self) -> np.ndarray:
        return self.tangent[:, 0] ** 2

    def take(self, index: np.ndarray) -> "Segments":
        return Segments(self.start[index], self.end[index], self.tangent[index], self.length[index])


def _check_nodes(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < 2:
        raise LayoutInputError(f"{name} must be an integer >= 2, got {value!r}")
    if int(value) > 401:
        raise LayoutInputError(f"{name} must be an integer <= 401, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Grid:
    """The uniform ``nx x ny`` node grid of a ``width x height`` box."""

    width: float
    height: float
    nx: int
    ny: int

    @classmethod
    def from_box(cls, width: float, height: float, nx: int, ny: int) -> "Grid":
        nx = _check_nodes("nodes.nx", nx)
        ny = _check_nodes("nodes.ny", ny)
        for name, v in (("box.width", width), ("box.height", height)):
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v > 0):
                raise LayoutInputError(f"{name} must be a finite number > 0, got {v!r}")
        return cls(float(width), float(height), nx, ny)

    # -- nodes -------------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return self.nx * self.ny

    @property
    def hx(self) -> float:
        return self.width / (self.nx - 1)

    @property
    def hy(self) -> float:
        return self.height / (self.ny - 1)

    def index(self, i, j):
        """Flat index of node ``(i, j)``."""
        return np.asarray(j) * self.nx + np.asarray(i)

    def ij(self, k):
        """Grid indices ``(i, j)`` of flat node index ``k``."""
        k = np.asarray(k)
        return k % self.nx, k // self.nx

    def xy(self, k) -> np.ndarray:
        """Coordinates of the nodes ``k`` (shape ``(..., 2)``); boundary nodes are exact."""
        i, j = self.ij(k)
        x = np.where(i == self.nx - 1, self.width, i * self.hx)
        y = np.where(j == self.ny - 1, self.height, j * self.hy)
        return np.stack([x, y], axis=-1).astype(float)

    def corners(self) -> np.ndarray:
        """Flat indices of the corners in the order bottom-left, bottom-right, top-right, top-left."""
        return np.array(
            [self.index(0, 0), self.index(self.nx - 1, 0), self.index(self.nx - 1, self.ny - 1), self.index(0, self.ny - 1)]
        )

    # -- segments ----------------------------------------------------------------------
    def _segments(self, start: np.ndarray, end: np.ndarray) -> Segments:
        d = self.xy(end) - self.xy(start)
        length = np.hypot(d[:, 0], d[:, 1])
        return Segments(start.astype(np.int64), end.astype(np.int64), d / length[:, None], length)

    def directions(self, max_step: int | None = None) -> np.ndarray:
        """Primitive integer steps ``(di, dj)`` (gcd 1, ``di > 0`` or ``di == 0 < dj``) with
        ``max(|di|, |dj|) <= max_step`` (all that fit in the grid if ``None``)."""
        mi, mj = self.nx - 1, self.ny - 1
        if max_step is not None:
            mi, mj = min(mi, max_step), min(mj, max_step)
        di, dj = np.meshgrid(np.arange(0, mi + 1), np.arange(-mj, mj + 1), indexing="ij")
        di, dj = di.ravel(), dj.ravel()
        keep = (np.gcd(di, np.abs(dj)) == 1) & ((di > 0) | (dj > 0))
        return np.stack([di[keep], dj[keep]], axis=1)

    def candidates(self, max_step: int | None = None) -> Segments:
        """All candidate bands (or those with ``max(|di|, |dj|) <= max_step``), in a fixed order."""
        starts, ends = [], []
        for di, dj in self.directions(max_step):
            i0 = np.arange(0, self.nx - di)
            j0 = np.arange(max(0, -dj), self.ny - max(0, dj))
            if i0.size == 0 or j0.size == 0:
                continue
            ii, jj = np.meshgrid(i0, j0, indexing="ij")
            ii, jj = ii.ravel(), jj.ravel()
            if di == 0:  # vertical: not on the left or right wall
                keep = (ii > 0) & (ii < self.nx - 1)
                ii, jj = ii[keep], jj[keep]
            elif dj == 0:  # horizontal: not on the bottom or top wall
                keep = (jj > 0) & (jj < self.ny - 1)
                ii, jj = ii[keep], jj[keep]
            starts.append(self.index(ii, jj))
            ends.append(self.index(ii + di, jj + dj))
        if not starts:
            empty = np.zeros(0, dtype=np.int64)
            return Segments(empty, empty, np.zeros((0, 2)), np.zeros(0))
        return self._segments(np.concatenate(starts), np.concatenate(ends))

    def n_candidates(self) -> int:
        """Size of the full candidate set, counted without building it."""
        n = 0
        for di, dj in self.directions():
            n_i, n_j = self.nx - di, self.ny - abs(dj)
            if di == 0:
                n_i = self.nx - 2
            if dj == 0:
                n_j = self.ny - 2
            n += max(n_i, 0) * max(n_j, 0)
        return int(n)

    def wall_segments(self) -> tuple[Segments, np.ndarray]:
        """The ``2 (nx - 1) + 2 (ny - 1)`` wall segments, counter-clockwise, and their wall codes."""
        nx, ny = self.nx, self.ny
        i = np.arange(nx - 1)
        j = np.arange(ny - 1)
        start = np.concatenate(
            [self.index(i, 0), self.index(nx - 1, j), self.index(nx - 1 - i, ny - 1), self.index(0, ny - 1 - j)]
        )
        end = np.concatenate(
            [self.index(i + 1, 0), self.index(nx - 1, j + 1), self.index(nx - 2 - i, ny - 1), self.index(0, ny - 2 - j)]
        )
        code = np.repeat(np.arange(4), [nx - 1, ny - 1, nx - 1, ny - 1])
        return self._segments(start, end), code
