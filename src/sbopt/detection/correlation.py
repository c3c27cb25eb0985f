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
  points (about one per grid cell), :mod:`sbopt.detection.segment_test`. Default
  (``mask="linear"``): ``I`` interpolated bilinearly at each point, all segments of
  one (chunk, angle) shifted by a random sub-cell offset (``dither``, ``seed``) so
  that no lattice direction is sampled on the nodes. ``mask="nearest"``: the
  nearest grid value, fast but grid-biased. Starting points whose segment would
  leave the grid are not used.
- The sums are kept per block: snapshot and spatial tile of the starting point
  (``tiles``), the units of :mod:`sbopt.detection.bootstrap`.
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
from sbopt.detection.segment_test import (  # noqa: F401 (admissible_mask: public here too)
    _bilinear,
    _gather,
    _mask,
    _offsets,
    _Offsets,
    _prepare,
    _region,
    _survivors,
    admissible_mask,
)
from sbopt.errors import InputError
from sbopt.tolerances import DEFAULT as TOLERANCES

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
    if not (math.isfinite(n) and abs(n - round(n)) < TOLERANCES.grid and 4 <= round(n) <= 3600):
        raise DetectionError(
            f"step_deg must divide 180 into 4 to 3600 equal steps (e.g. 0.5, 1, 2, 5), got {step_deg!r}"
        )
    return np.arange(int(round(n))) * step


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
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
