r"""The segment test of ``C_I``: test points of one angle, bilinear sampling, the sparse survivors.

For one angle ``alpha`` a segment of length ``l`` is sampled at ``n_s = ceil(l /
min(dx, dy)) + 1`` equally spaced points; all segments of the grid share the same
offsets (in cells), so a test is an array shift. With a sub-cell shift ``(sy, sx)``
(the dither of :func:`sbopt.detection.correlation.accumulate_correlation`) every
point is interpolated bilinearly. The bilinear test is evaluated densely for the
first ``DENSE_POINTS`` points and then only at the surviving starting points
(:func:`_survivors`); the nearest-value test (``mode="nearest"``) uses whole-cell
shifts of the boolean map ``I > thr``.

Examples
--------
>>> import numpy as np
>>> i = np.zeros((1, 20, 20)); i[0, 10, :] = 5.0          # a horizontal ridge on row 10
>>> m = admissible_mask(i[0], 1.0, 1.0, segment=5.0, angle_deg=0.0)
>>> bool(m[10, 0]), bool(m[10, 16]), bool(m[9, 3])       # the last start would leave the grid
(True, False, False)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["admissible_mask", "DENSE_POINTS"]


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
    ox = np.where(np.abs(ox - np.round(ox)) < TOLERANCES.grid, np.round(ox), ox)
    oy = np.where(np.abs(oy - np.round(oy)) < TOLERANCES.grid, np.round(oy), oy)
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
