r"""The segment angular correlation ``C_I(alpha, l)`` of the shear intensity.

Definition (paper, section "Shear band direction"): a segment ``l`` of length
``l`` at angle ``alpha`` to the x axis is attached at a grid point ``x``; the pair
``(x, x + l)`` counts only if ``I > mean(I)`` all along the segment, and

``C_I(alpha, l) = < I(x) I(x + l) >_{x, I > mean(I)}``.

Choices made here (the paper is silent on them):

- The average is read as the mean over *all* starting points ``x`` (whose
  segment stays on the grid) of ``I(x) I(x + l)`` times the indicator that
  ``I > mean(I)`` all along the segment: pairs that fail the test count as zero
  (``average="all"``, default). The conditional mean over the admissible pairs
  only (``average="admissible"``) is available, but it dips at the band angle:
  a slightly oblique segment fits only in the core of a band, where ``I`` is
  highest. Measured on a Gaussian ridge along the diagonal of the unit square
  (width 0.04, ``l = 0.25``): the conditional mean is 45.8 at 45 degrees and 47.2
  at 40 and 50 degrees, whereas the default peaks at 45 degrees.

- ``mean(I)`` is the mean of ``I`` over the grid of the same snapshot.
- With ``normalize=True`` (default) each snapshot's ``I`` is divided by its own
  mean first, so ``C_I`` is dimensionless and every snapshot has the same weight
  whatever its velocity scale. For one snapshot this only rescales ``C_I``.
- The average over snapshots and samples pools all admissible ``(x, snapshot)``
  pairs: ``C_I = sum(I(x) I(x + l)) / N`` with both sums over all of them.
- The segment is tested at ``n_s = ceil(l / min(dx, dy)) + 1`` equally spaced
  points (about one per grid cell). With ``mask="nearest"`` (default) the test
  uses the nearest grid value at each point; ``mask="linear"`` interpolates
  bilinearly (about four times slower, same peak in the tests). The end value
  ``I(x + l)`` is always bilinear. Starting points whose segment would leave the
  grid are not used.
- Angles ``alpha`` in ``[0, 180)`` degrees cover every line direction
  (``alpha + 180`` is the same segment reversed). The folded curve adds the sums
  and counts of ``alpha`` and ``180 - alpha`` and is given on ``[0, 90]``.

Everything is vectorised over the grid and the snapshots of a chunk: for one
angle, a shift of the whole intensity array by a fixed offset is an array slice.
Memory is bounded by the chunk size (``chunk`` snapshots at a time).

Examples
--------
A single band along the diagonal of the unit square (a Gaussian ridge of ``I``):

>>> import numpy as np
>>> x = y = np.linspace(0.0, 1.0, 101)
>>> X, Y = np.meshgrid(x, y)
>>> ridge = np.exp(-((Y - X) / np.sqrt(2) / 0.04) ** 2)[None]
>>> c = correlation_from_intensity(ridge, x, y, segment=0.25, step_deg=5.0)
>>> float(c.folded_angles_deg[np.nanargmax(c.folded_values)])
45.0
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from sbopt.detection.budget import check_bytes
from sbopt.detection.fields import VelocityField
from sbopt.detection.intensity import intensity_from_arrays
from sbopt.errors import InputError

__all__ = [
    "DetectionError",
    "CorrelationCurve",
    "segment_correlation",
    "correlation_from_intensity",
    "accumulate_correlation",
    "admissible_mask",
    "combine",
    "check_segment",
    "tile_grid",
    "edge_margin",
]


class DetectionError(InputError):
    """Bad detector parameters (segment length, angle step, chunk size...)."""


def check_segment(segment: float, dx: float, dy: float, lx: float, ly: float) -> float:
    """Validate the segment length: ``max(dx, dy) < l < min(Lx, Ly)`` (grid units of the data)."""
    try:
        seg = float(segment)
    except (TypeError, ValueError):
        raise DetectionError(f"segment must be a number, got {segment!r}") from None
    hi = min(lx, ly)
    lo = max(dx, dy)
    if not math.isfinite(seg) or seg <= 0:
        raise DetectionError(f"segment must be a finite length > 0, got {segment!r}")
    if seg >= hi:
        raise DetectionError(
            f"segment must be shorter than the grid span min(Lx, Ly) = {hi:g}, got {seg:g}"
        )
    if seg <= lo:
        raise DetectionError(
            f"segment must be longer than one grid cell max(dx, dy) = {lo:g}, got {seg:g}"
        )
    return seg


def _angles(step_deg: float) -> np.ndarray:
    try:
        step = float(step_deg)
    except (TypeError, ValueError):
        raise DetectionError(f"step_deg must be a number, got {step_deg!r}") from None
    n = 180.0 / step if step > 0 else float("nan")
    if not (math.isfinite(n) and abs(n - round(n)) < 1e-9 and 4 <= round(n) <= 3600):
        raise DetectionError(
            f"step_deg must divide 180 into 4 to 3600 equal steps (e.g. 0.5, 1, 2, 5), got {step_deg!r}"
        )
    return np.arange(int(round(n))) * step


@dataclass(frozen=True)
class CorrelationCurve:
    """Sums and counts of the segment correlation, per angle and per block of snapshots.

    ``sums[b, k]``, ``counts[b, k]`` and ``starts[b, k]`` are the sum of
    ``I(x) I(x + l)`` over the admissible pairs, their number, and the number of
    starting points whose segment stays on the grid, in block ``b`` (a chunk of
    snapshots) at angle ``angles_deg[k]`` (``[0, 180)``, uniform step).
    ``average`` is ``"all"`` (``C = sums / starts``) or ``"admissible"``
    (``C = sums / counts``), see the module docstring.
    """

    angles_deg: np.ndarray
    sums: np.ndarray
    counts: np.ndarray
    starts: np.ndarray
    segment: float
    average: str = "all"
    block_sample: np.ndarray | None = None
    block_snapshot: np.ndarray | None = None
    block_tile: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.average not in ("all", "admissible"):
            raise DetectionError(f"average must be 'all' or 'admissible', got {self.average!r}")
        nb = np.shape(self.sums)[0]
        defaults = {"block_sample": np.zeros(nb, int), "block_snapshot": np.arange(nb), "block_tile": np.zeros(nb, int)}
        for name, default in defaults.items():
            v = getattr(self, name)
            v = default if v is None else np.asarray(v, dtype=int)
            if v.shape != (nb,):
                raise DetectionError(f"CorrelationCurve.{name} must have one label per block ({nb}), got {v.shape}")
            object.__setattr__(self, name, v)

    @property
    def n_samples(self) -> int:
        return int(np.unique(self.block_sample).size)

    @property
    def n_snapshots(self) -> int:
        """Distinct ``(sample, snapshot)`` pairs."""
        return int(np.unique(np.stack([self.block_sample, self.block_snapshot]), axis=1).shape[1])

    @property
    def n_tiles(self) -> int:
        return int(np.unique(self.block_tile).size)

    def _den(self, fold: bool, blocks: bool = False) -> np.ndarray:
        d = self.starts if self.average == "all" else self.counts
        d = d if blocks else d.sum(axis=0)
        return self._fold(d) if fold else d

    @property
    def step_deg(self) -> float:
        return float(self.angles_deg[1] - self.angles_deg[0])

    @property
    def total_sums(self) -> np.ndarray:
        return self.sums.sum(axis=0)

    @property
    def total_counts(self) -> np.ndarray:
        return self.counts.sum(axis=0)

    @property
    def values(self) -> np.ndarray:
        """``C_I`` on ``angles_deg`` (NaN where no pair is admissible)."""
        return _ratio(self.total_sums, self._den(False))

    def _fold(self, a: np.ndarray) -> np.ndarray:
        n = self.angles_deg.size
        half = n // 2
        out = a[..., : half + 1].copy()
        out[..., 1:half] += a[..., n - 1 : half : -1]
        return out

    @property
    def folded_angles_deg(self) -> np.ndarray:
        """``[0, 90]``: ``alpha`` and ``180 - alpha`` together."""
        return self.angles_deg[: self.angles_deg.size // 2 + 1]

    @property
    def folded_sums(self) -> np.ndarray:
        return self._fold(self.total_sums)

    @property
    def folded_counts(self) -> np.ndarray:
        return self._fold(self.total_counts)

    @property
    def folded_values(self) -> np.ndarray:
        return _ratio(self.folded_sums, self._den(True))

    def block_folded_values(self) -> np.ndarray:
        """Folded ``C_I`` of each block, shape ``(n_blocks, n_folded)``."""
        return _ratio(self._fold(self.sums), self._den(True, blocks=True))


def _ratio(s: np.ndarray, n: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, s / np.maximum(n, 1), np.nan)


def combine(curves: Iterable[CorrelationCurve], samples: bool = False) -> CorrelationCurve:
    """Pool several curves with the same angles and segment: the blocks are stacked.

    ``samples=False``: the curves are more snapshots of one sample (their snapshot
    labels are renumbered to stay distinct); ``samples=True``: each curve is a sample
    of its own (an ensemble of runs), labelled ``0, 1, ...`` in order.
    """
    curves = list(curves)
    if not curves:
        raise DetectionError("combine needs at least one correlation curve")
    a0, l0 = curves[0].angles_deg, curves[0].segment
    for c in curves[1:]:
        if (c.angles_deg.shape != a0.shape or not np.allclose(c.angles_deg, a0) or c.segment != l0
                or c.average != curves[0].average):
            raise DetectionError("combine: the curves must share the angles, the segment length and the average")
    smp, snap, off_s, off_t = [], [], 0, 0
    for c in curves:
        if samples:
            smp.append(c.block_sample + off_s)
            snap.append(c.block_snapshot)
            off_s += int(c.block_sample.max()) + 1
        else:
            smp.append(c.block_sample)
            snap.append(c.block_snapshot + off_t)
            off_t += int(c.block_snapshot.max()) + 1
    return CorrelationCurve(
        a0,
        np.concatenate([c.sums for c in curves]),
        np.concatenate([c.counts for c in curves]),
        np.concatenate([c.starts for c in curves]),
        l0,
        curves[0].average,
        np.concatenate(smp),
        np.concatenate(snap),
        np.concatenate([c.block_tile for c in curves]),
    )


# --------------------------------------------------------------------------------------
# geometry of one angle: sample offsets (in grid cells) and the valid start region
@dataclass(frozen=True)
class _Offsets:
    near: tuple  # distinct integer offsets (oy, ox) of the segment's test points
    fine: tuple  # float offsets (oy, ox) of the test points (for the bilinear mask)
    end: tuple  # float offset (oy, ox) of the end point
    lo: tuple  # minimal integer offsets (oy, ox) over all points and bilinear corners
    hi: tuple
    start: tuple = (0.0, 0.0)  # float offset (oy, ox) of the start point (the sub-cell shift)


def _offsets(theta: float, segment: float, dx: float, dy: float, shift=(0.0, 0.0)) -> _Offsets:
    """Test points of one angle; ``shift = (sy, sx)`` (cells, in ``[0, 1)``) moves the whole segment."""
    n_s = int(math.ceil(segment / min(dx, dy))) + 1
    t = np.linspace(0.0, 1.0, n_s)
    ox = shift[1] + t * segment * math.cos(theta) / dx
    oy = shift[0] + t * segment * math.sin(theta) / dy
    # snap round-off so that exact grid offsets stay exact (cos(pi/2) is 6e-17, not 0)
    ox = np.where(np.abs(ox - np.round(ox)) < 1e-9, np.round(ox), ox)
    oy = np.where(np.abs(oy - np.round(oy)) < 1e-9, np.round(oy), oy)
    near = sorted(set(zip(np.rint(oy).astype(int).tolist(), np.rint(ox).astype(int).tolist())))
    fl_y, fl_x = np.floor(oy).astype(int), np.floor(ox).astype(int)
    corners_y = np.concatenate([fl_y, fl_y + (oy > fl_y)])
    corners_x = np.concatenate([fl_x, fl_x + (ox > fl_x)])
    lo = (int(min(corners_y.min(), 0)), int(min(corners_x.min(), 0)))
    hi = (int(max(corners_y.max(), 0)), int(max(corners_x.max(), 0)))
    return _Offsets(tuple(near), tuple(zip(oy.tolist(), ox.tolist())), (float(oy[-1]), float(ox[-1])), lo, hi,
                    (float(oy[0]), float(ox[0])))


def _region(off: _Offsets, ny: int, nx: int):
    """Start indices ``j0:j1, i0:i1`` whose segment stays on the grid (None if empty)."""
    j0, i0 = -off.lo[0], -off.lo[1]
    j1, i1 = ny - off.hi[0], nx - off.hi[1]
    if j1 <= j0 or i1 <= i0:
        return None
    return j0, j1, i0, i1


def _shift(a: np.ndarray, reg, oy: int, ox: int) -> np.ndarray:
    j0, j1, i0, i1 = reg
    return a[..., j0 + oy : j1 + oy, i0 + ox : i1 + ox]


def _bilinear(a: np.ndarray, reg, oy: float, ox: float) -> np.ndarray:
    fy, fx = math.floor(oy), math.floor(ox)
    wy, wx = oy - fy, ox - fx
    out = _shift(a, reg, fy, fx) * ((1 - wy) * (1 - wx))
    if wx > 0:
        out += _shift(a, reg, fy, fx + 1) * ((1 - wy) * wx)
    if wy > 0:
        out += _shift(a, reg, fy + 1, fx) * (wy * (1 - wx))
        if wx > 0:
            out += _shift(a, reg, fy + 1, fx + 1) * (wy * wx)
    return out


#: Test points evaluated on the whole region before the survivors are followed one by one.
DENSE_POINTS = 1


def _spread_order(n: int) -> list[int]:
    """``0, n-1, n/2, n/4, 3n/4, ...``: far-apart points first, so that failing segments drop out early."""
    order, seen = [], set()
    for k in [0, n - 1] + [int(round((n - 1) * (2 * j + 1) / 2**lev)) for lev in range(1, 12)
                           for j in range(2 ** (lev - 1))]:
        if 0 <= k < n and k not in seen:
            seen.add(k)
            order.append(k)
        if len(order) == n:
            break
    return order + [k for k in range(n) if k not in seen]


def _survivors(i_arr, off: _Offsets, reg, thr):
    """The bilinear segment test, sparse after ``DENSE_POINTS`` dense points.

    Returns ``(t, base)``: snapshot index and flat index (into ``i_arr``) of every
    starting point whose segment keeps ``I > thr`` at all test points. The first
    ``DENSE_POINTS`` points (in the order of :func:`_spread_order`) are tested on the
    whole region; the remaining points only at the survivors (a band fills a few per cent of the grid), by gathering the four
    bilinear corners. Same answer as the dense test (tested against a loop). One dense point is the
    fastest (measured on 512 x 512 x 4: 6.6 s with 1, 7.4 s with 2, 8.3 s with 3).
    """
    pts = list(off.fine)
    order = _spread_order(len(pts))
    rest = [pts[k] for k in order[DENSE_POINTS:]]
    order = order[:DENSE_POINTS]
    m = _bilinear(i_arr, reg, *pts[order[0]]) > thr
    for k in order[1:]:
        m &= _bilinear(i_arr, reg, *pts[k]) > thr
    t, jj, ii = np.nonzero(m)
    ms, ny, nx = i_arr.shape
    base = t * (ny * nx) + (jj + reg[0]) * nx + (ii + reg[2])
    flat = i_arr.reshape(-1)
    thr_t = np.broadcast_to(np.asarray(thr).reshape(-1), (ms,))[t] if np.ndim(thr) else thr
    for oy, ox in rest:
        if base.size == 0:
            break
        v = _gather(flat, base, oy, ox, nx)
        keep = v > thr_t
        base, t = base[keep], t[keep]
        if np.ndim(thr_t):
            thr_t = thr_t[keep]
    return t, base


def _gather(flat: np.ndarray, base: np.ndarray, oy: float, ox: float, nx: int) -> np.ndarray:
    """Bilinear values at ``base + (oy, ox)`` cells of a flattened ``(..., ny, nx)`` array."""
    fy, fx = math.floor(oy), math.floor(ox)
    wy, wx = oy - fy, ox - fx
    p = base + (fy * nx + fx)
    out = flat[p] * ((1 - wy) * (1 - wx))
    if wx > 0:
        out += flat[p + 1] * ((1 - wy) * wx)
    if wy > 0:
        out += flat[p + nx] * (wy * (1 - wx))
        if wx > 0:
            out += flat[p + nx + 1] * (wy * wx)
    return out


def _mask(i_arr, above, off, reg, mode, thr):
    if mode == "nearest":
        m = _shift(above, reg, *off.near[0]).copy()
        for oy, ox in off.near[1:]:
            m &= _shift(above, reg, oy, ox)
        return m
    t, base = _survivors(i_arr, off, reg, thr)
    ms, ny, nx = i_arr.shape
    full = np.zeros(i_arr.size, dtype=bool)
    full[base] = True
    return full.reshape(i_arr.shape)[..., reg[0] : reg[1], reg[2] : reg[3]]


def _prepare(i_chunk: np.ndarray, normalize: bool):
    mean = i_chunk.mean(axis=(-2, -1), keepdims=True)
    if normalize:
        with np.errstate(invalid="ignore", divide="ignore"):
            i_chunk = np.where(mean > 0, i_chunk / np.where(mean > 0, mean, 1), 0.0).astype(i_chunk.dtype)
        thr = np.where(mean > 0, 1.0, np.inf).astype(i_chunk.dtype)
    else:
        thr = np.where(mean > 0, mean, np.inf)  # a uniform zero field has no band
    return i_chunk, thr


def admissible_mask(intensity: np.ndarray, dx: float, dy: float, segment: float, angle_deg: float,
                    mask: str = "nearest") -> np.ndarray:
    """Boolean map of the starting points whose segment at ``angle_deg`` keeps ``I > mean(I)``.

    ``intensity`` has shape ``(ny, nx)`` or ``(nt, ny, nx)``; the result has the same shape,
    False where the segment would leave the grid.
    """
    i_arr = np.asarray(intensity, dtype=float)
    i_arr, thr = _prepare(i_arr, normalize=False)
    off = _offsets(math.radians(angle_deg), segment, dx, dy)
    out = np.zeros(i_arr.shape, dtype=bool)
    reg = _region(off, i_arr.shape[-2], i_arr.shape[-1])
    if reg is not None:
        out[..., reg[0] : reg[1], reg[2] : reg[3]] = _mask(i_arr, i_arr > thr, off, reg, mask, thr)
    return out


def tile_grid(lx: float, ly: float, segment: float, max_tiles: int = 8) -> tuple[int, int]:
    """Spatial blocks for the bootstrap: tiles at least ``2 segment`` wide, at most ``max_tiles`` a side."""
    return (int(min(max_tiles, max(1, math.floor(ly / (2.0 * segment))))),
            int(min(max_tiles, max(1, math.floor(lx / (2.0 * segment))))))


def _tile_labels(ny: int, nx: int, tiles) -> np.ndarray:
    ty, tx = tiles
    rows = np.minimum(np.arange(ny) * ty // ny, ty - 1)
    cols = np.minimum(np.arange(nx) * tx // nx, tx - 1)
    return rows[:, None] * tx + cols[None, :]


def _block_sums(val: np.ndarray, m: np.ndarray, lab: np.ndarray | None, nb: int):
    """Per-(snapshot, tile) sums of ``val`` where ``m`` and counts of ``m``; ``lab``: tile labels."""
    if lab is None:
        return (np.sum(val, axis=(-2, -1), where=m, dtype=np.float64),
                np.count_nonzero(m, axis=(-2, -1)).astype(float))
    ntl = nb // m.shape[0]
    full = (np.arange(m.shape[0])[:, None, None] * ntl + lab[None]).ravel()
    mm = m.ravel()
    return (np.bincount(full[mm], weights=val.ravel()[mm].astype(np.float64), minlength=nb),
            np.bincount(full[mm], minlength=nb).astype(float))


def _angle_sums(i_arr, above, thr, off: _Offsets, mask: str, labels, ntl: int):
    """Sums, counts and starting points per (snapshot, tile) block of one angle of one chunk."""
    m_s, ny, nx = i_arr.shape
    nb = m_s * ntl
    zeros = np.zeros(nb)
    reg = _region(off, ny, nx)
    if reg is None:
        return zeros, zeros, zeros
    lab = None if ntl == 1 else labels[reg[0] : reg[1], reg[2] : reg[3]]
    if lab is None:
        starts = np.full(nb, float((reg[1] - reg[0]) * (reg[3] - reg[2])))
    else:
        starts = np.tile(np.bincount(lab.ravel(), minlength=ntl), m_s).astype(float)
    if mask == "nearest":
        m = _mask(i_arr, above, off, reg, mask, thr)
        if not m.any():
            return zeros, zeros, starts
        prod = _bilinear(i_arr, reg, *off.start) * _bilinear(i_arr, reg, *off.end)
        s, n = _block_sums(prod, m, lab, nb)
        return s, n, starts
    t, base = _survivors(i_arr, off, reg, thr)
    if base.size == 0:
        return zeros, zeros, starts
    flat = i_arr.reshape(-1)
    prod = _gather(flat, base, *off.start, nx) * _gather(flat, base, *off.end, nx)
    if lab is None:
        blk = t
    else:
        rem = base - t * (ny * nx)
        blk = t * ntl + labels.reshape(-1)[rem]
    s = np.bincount(blk, weights=prod.astype(np.float64), minlength=nb)
    n = np.bincount(blk, minlength=nb).astype(float)
    return s, n, starts


def accumulate_correlation(chunks: Iterable[np.ndarray], dx: float, dy: float, segment: float,
                           step_deg: float = 1.0, normalize: bool = True, mask: str = "linear",
                           progress: bool | None = None, total: int | None = None,
                           average: str = "all", tiles=(1, 1), dither: bool | None = None,
                           seed=0) -> CorrelationCurve:
    """``C_I`` sums and counts from an iterable of intensity chunks ``(m, ny, nx)``.

    One block of :class:`CorrelationCurve` per snapshot and spatial tile (``tiles =
    (ty, tx)`` tiles of the starting points). ``mask="linear"`` (default) samples ``I``
    by bilinear interpolation along the segment; with ``dither`` (default: on for the
    linear mask) each (snapshot chunk, angle) draws a random sub-cell shift of all its
    segments (``seed``), so that no direction of the pixel lattice is favoured.
    ``mask="nearest"`` is the fast, grid-biased test of nearest grid values.
    ``segment`` is not validated here (see :func:`check_segment`).
    """
    if mask not in ("nearest", "linear"):
        raise DetectionError(f"mask must be 'nearest' or 'linear', got {mask!r}")
    if average not in ("all", "admissible"):
        raise DetectionError(f"average must be 'all' or 'admissible', got {average!r}")
    dither = (mask == "linear") if dither is None else bool(dither)
    if dither and mask != "linear":
        raise DetectionError("dither needs mask='linear' (random sub-cell offsets are interpolated)")
    angles = _angles(step_deg)
    rng = np.random.default_rng(seed)
    base = [_offsets(math.radians(a), segment, dx, dy) for a in angles]
    ntl = int(tiles[0]) * int(tiles[1])
    sums, counts, starts, snap, tile = [], [], [], [], []
    if progress is None:
        progress = sys.stderr.isatty()
    it = chunks
    if progress:
        from tqdm import tqdm

        it = tqdm(chunks, total=total, desc="C_I", unit="chunk", file=sys.stderr)
    t0 = 0
    labels = None
    for chunk in it:
        i_arr = np.asarray(chunk)
        if i_arr.ndim == 2:
            i_arr = i_arr[None]
        i_arr, thr = _prepare(i_arr, normalize)
        above = i_arr > thr if mask == "nearest" else None
        m_s, ny, nx = i_arr.shape
        if ntl > 1 and (labels is None or labels.shape != (ny, nx)):
            labels = _tile_labels(ny, nx, tiles)
        nb = m_s * ntl
        s_blk, n_blk, v_blk = np.zeros((nb, angles.size)), np.zeros((nb, angles.size)), np.zeros((nb, angles.size))
        for k, a in enumerate(angles):
            off = _offsets(math.radians(a), segment, dx, dy, tuple(rng.random(2))) if dither else base[k]
            s_blk[:, k], n_blk[:, k], v_blk[:, k] = _angle_sums(i_arr, above, thr, off, mask, labels, ntl)
        sums.append(s_blk)
        counts.append(n_blk)
        starts.append(v_blk)
        snap.append(np.repeat(np.arange(t0, t0 + m_s), ntl))
        tile.append(np.tile(np.arange(ntl), m_s))
        t0 += m_s
    if not sums:
        raise DetectionError("no snapshots to correlate (empty input)")
    return CorrelationCurve(angles, np.concatenate(sums), np.concatenate(counts), np.concatenate(starts),
                            float(segment), average, None, np.concatenate(snap), np.concatenate(tile))


def _chunk_size(chunk) -> int:
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise DetectionError(f"chunk must be an integer >= 1 (snapshots per block), got {chunk!r}")
    return int(chunk)


def correlation_from_intensity(intensity: np.ndarray, x: np.ndarray, y: np.ndarray, segment: float,
                               step_deg: float = 1.0, chunk: int = 8, **kw) -> CorrelationCurve:
    """``C_I`` of a precomputed intensity ``(nt, ny, nx)`` on the uniform grid ``x``, ``y``."""
    i_arr = np.asarray(intensity)
    if i_arr.ndim == 2:
        i_arr = i_arr[None]
    x, y = np.asarray(x, float), np.asarray(y, float)
    dx, dy = (x[-1] - x[0]) / (x.size - 1), (y[-1] - y[0]) / (y.size - 1)
    seg = check_segment(segment, dx, dy, x[-1] - x[0], y[-1] - y[0])
    c = _chunk_size(chunk)
    check_bytes(12 * 8.0 * min(c, i_arr.shape[0]) * x.size * y.size, "chunk",
                "use fewer snapshots per chunk or a coarser grid")
    gen = (i_arr[s : s + c] for s in range(0, i_arr.shape[0], c))
    return accumulate_correlation(gen, dx, dy, seg, step_deg, total=-(-i_arr.shape[0] // c), **kw)


def edge_margin(kernel: float, dx: float, dy: float) -> tuple[int, int]:
    """Cells ``(my, mx)`` dropped at each edge after differentiation: ``ceil(3 W / h)``, 1 for ``W = 0``.

    Near an edge the smoothing and the differences are one-sided (padded), which makes
    ``I`` anisotropic there: a segment running along the edge layer would favour the
    grid directions.
    """
    if kernel <= 0:
        return 1, 1
    return int(math.ceil(3.0 * kernel / dy)), int(math.ceil(3.0 * kernel / dx))


def segment_correlation(field: VelocityField, segment: float, step_deg: float = 1.0, chunk: int = 8,
                        kernel: float = 0.0, **kw) -> CorrelationCurve:
    """``C_I(alpha, l)`` of a :class:`VelocityField`, intensity computed chunk by chunk.

    Parameters
    ----------
    field : VelocityField
    segment : float
        Segment length ``l`` in the units of ``field.x``; ``max(dx, dy) < l < min(Lx, Ly)``.
    step_deg : float
        Angle step in degrees (must divide 180).
    chunk : int
        Snapshots processed together; bounds the memory (estimated first, refused if it cannot fit).
    kernel : float
        Gaussian smoothing before differentiation (units of the grid, 0: central differences).
    **kw
        ``normalize``, ``mask``, ``progress``, ``average``, ``tiles``, ``dither``, ``seed`` of
        :func:`accumulate_correlation`.
    """
    my, mx = edge_margin(kernel, field.dx, field.dy)
    if field.ny - 2 * my < 3 or field.nx - 2 * mx < 3:
        raise DetectionError(f"kernel {kernel:g} is too wide for the grid: its edge margin ({mx} x {my} cells) "
                             "leaves less than 3 x 3 grid points")
    x0, x1, y0, y1 = field.extent
    seg = check_segment(segment, field.dx, field.dy, x1 - x0 - 2 * mx * field.dx, y1 - y0 - 2 * my * field.dy)
    c = _chunk_size(chunk)
    check_bytes(12 * 8.0 * min(c, field.nt) * field.nx * field.ny, "chunk",
                "use fewer snapshots per chunk or a coarser grid")
    gen = (
        intensity_from_arrays(field.vx[s : s + c], field.vy[s : s + c], field.dx, field.dy, kernel)
        [..., my : field.ny - my, mx : field.nx - mx]
        for s in range(0, field.nt, c)
    )
    return accumulate_correlation(gen, field.dx, field.dy, seg, step_deg, total=-(-field.nt // c), **kw)
