r"""Band width: the chord of the high-intensity zone across a band.

Definition used here (the paper says only that "the distribution functions
predict a shear band width of about 6.5 particle diameters"): the width of a
band at angle ``alpha`` is the length of a chord of the region ``I > mean(I)``
measured along the band normal ``(-sin alpha, cos alpha)``, taken only through
the points that are admissible for the segment test at ``alpha`` (the whole
segment of length ``l`` along ``alpha`` keeps ``I > mean(I)``). Restricting to
admissible points keeps the chords that cross a band of the ``alpha`` family
at right angles and drops those through the mirror family, the crossings and
isolated noise. Chords cut by the grid edge are not used. Both families
``alpha`` and ``180 - alpha`` are measured, each across its own normal. The
width is the median chord; the chords themselves are returned (their
distribution).

For a velocity jump ``dv`` smoothed by a Gaussian of standard deviation ``w``,
``I(n) = dv^2 / (2 pi w^2) exp(-n^2 / w^2)`` across the band, so the chord is
``2 w sqrt(ln(I_max / mean(I)))``; it depends on the mean, hence on how much of
the box the bands fill. (The full width at half maximum of ``I`` would be
``2 w sqrt(ln 2)``.)

Examples
--------
>>> import numpy as np
>>> x = y = np.linspace(0.0, 1.0, 201)
>>> X, Y = np.meshgrid(x, y)
>>> strip = (np.abs(Y - 0.5) < 0.05).astype(float)[None]   # a horizontal band of width 0.1
>>> w = band_width(strip, x, y, angle_deg=0.0, segment=0.2)
>>> abs(w.width - 0.1) <= 0.01
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sbopt.detection.correlation import DetectionError, check_segment
from sbopt.detection.segment_test import _mask, _offsets, _prepare, _region
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["BandWidth", "band_width", "normal_chords"]


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class BandWidth:
    """``width`` (median chord, units of the grid), ``chords`` (all of them), ``n_snapshots`` used."""

    width: float
    chords: np.ndarray
    n_snapshots: int


def normal_chords(valid: np.ndarray, inside: np.ndarray, x: np.ndarray, y: np.ndarray,
                  angle_deg: float) -> np.ndarray:
    """Lengths of the runs of ``inside`` along lines normal to ``angle_deg``.

    ``valid`` and ``inside`` are boolean ``(ny, nx)`` maps; a run counts only if
    the samples just before and after it are valid and not inside (so runs cut by
    the edge of ``valid`` are dropped). Lines are sampled every ``min(dx, dy) / 2``
    by nearest grid point.
    """
    dx, dy = x[1] - x[0], y[1] - y[0]
    h = 0.5 * min(dx, dy)
    th = math.radians(angle_deg)
    t = np.array([math.cos(th), math.sin(th)])
    nrm = np.array([-math.sin(th), math.cos(th)])
    cx, cy = 0.5 * (x[0] + x[-1]), 0.5 * (y[0] + y[-1])
    diag = math.hypot(x[-1] - x[0], y[-1] - y[0])
    u = np.arange(-diag / 2, diag / 2 + h, 2 * h)  # line offsets along the band
    s = np.arange(-diag / 2, diag / 2 + h, h)  # samples along each normal line
    px = cx + u[:, None] * t[0] + s[None, :] * nrm[0]
    py = cy + u[:, None] * t[1] + s[None, :] * nrm[1]
    ii = np.rint((px - x[0]) / dx).astype(int)
    jj = np.rint((py - y[0]) / dy).astype(int)
    on = (ii >= 0) & (ii < x.size) & (jj >= 0) & (jj < y.size)
    ii, jj = np.clip(ii, 0, x.size - 1), np.clip(jj, 0, y.size - 1)
    code = np.where(on & valid[jj, ii], np.where(inside[jj, ii], 1, 0), -1).astype(np.int8)
    code = np.pad(code, ((0, 0), (1, 1)), constant_values=-1).ravel()
    is_in = (code == 1).astype(np.int8)
    d = np.diff(is_in)
    starts = np.flatnonzero(d == 1) + 1
    ends = np.flatnonzero(d == -1) + 1  # exclusive
    keep = (code[starts - 1] == 0) & (code[ends] == 0)
    return (ends[keep] - starts[keep]) * h


def band_width(intensity: np.ndarray, x, y, angle_deg: float, segment: float,
               max_snapshots: int = 20, mirror: bool = True, mask: str = "nearest") -> BandWidth:
    """Median chord of the admissible high-intensity zone across bands at ``angle_deg``.

    Parameters
    ----------
    intensity : ndarray, shape (ny, nx) or (nt, ny, nx)
    x, y : ndarray
        Uniform grid coordinates.
    angle_deg : float
        The band angle (e.g. the detected one), degrees.
    segment : float
        Segment length of the admissibility test (units of x, y).
    max_snapshots : int
        At most this many snapshots, evenly spaced, are used.
    mirror : bool
        Also measure the mirror family at ``180 - angle_deg``.
    """
    i_all = np.asarray(intensity, dtype=float)
    if i_all.ndim == 2:
        i_all = i_all[None]
    x, y = np.asarray(x, float), np.asarray(y, float)
    dx, dy = x[1] - x[0], y[1] - y[0]
    seg = check_segment(segment, dx, dy, x[-1] - x[0], y[-1] - y[0])
    nt = i_all.shape[0]
    pick = np.unique(np.linspace(0, nt - 1, min(nt, int(max_snapshots))).round().astype(int))
    angles = [float(angle_deg)]
    if mirror and abs(math.fmod(angle_deg, 90.0)) > TOLERANCES.angle_deg:
        angles.append(180.0 - float(angle_deg))
    chords = []
    for t in pick:
        i_arr, thr = _prepare(i_all[t : t + 1], normalize=False)
        above = i_arr > thr
        for ang in angles:
            off = _offsets(math.radians(ang), seg, dx, dy)
            reg = _region(off, y.size, x.size)
            if reg is None:
                continue
            valid = np.zeros((y.size, x.size), dtype=bool)
            valid[reg[0] : reg[1], reg[2] : reg[3]] = True
            adm = np.zeros_like(valid)
            adm[reg[0] : reg[1], reg[2] : reg[3]] = _mask(i_arr, above, off, reg, mask, thr)[0]
            chords.append(normal_chords(valid, adm, x, y, ang))
    allc = np.concatenate(chords) if chords else np.zeros(0)
    if allc.size == 0:
        raise DetectionError(
            f"no complete chord across a band at {angle_deg:g} degrees: no band of that direction found"
        )
    return BandWidth(float(np.median(allc)), allc, int(pick.size))
