r"""The quality verdict of a detection: ``clear``, ``weak``, ``none`` or ``multiple``.

Judged from the folded curve ``C_I``, its bootstrap noise floor (the standard
deviation ``sigma(alpha)`` of ``C_I`` over the replicates, :mod:`.bootstrap`), the
fitted angle and its error:

- the **prominence** of a local maximum is its height above the highest col that
  separates it from a higher point (the topographic prominence, on the curve
  continued by its symmetries, period 180 degrees); the highest peak's col is the
  curve minimum. ``z = prominence / sqrt(sigma_peak^2 + sigma_col^2)``;
- ``none``: no fitted peak, or ``z < Z_NONE`` (indistinguishable from noise);
- ``multiple``: a runner-up peak (farther than ``MIN_SEPARATION_DEG`` from the main
  one) with ``z >= Z_RUNNER_UP`` and at least half the main peak's prominence (the
  bootstrap then jumps between the peaks: the error bar is large);
- ``none``: an angle error above ``ERR_NONE_DEG`` (the replicates find no stable direction);
- ``weak``: ``z < Z_CLEAR``; or the angle error exceeds ``ERR_WEAK_DEG``; or the band
  is wide compared with the segment: the fitted peak's standard deviation exceeds
  ``PEAK_SIGMA_WEAK_DEG`` (measured: 10-17 deg for bands of width <= l / 4, where the
  angle is unbiased; 24 deg at ``w = 0.42 l``, biased by -1 deg; 32 deg at
  ``w = 0.67 l``, biased by -3.4 deg towards 45), or the measured width exceeds
  ``WIDTH_RATIO`` x segment; or the angle sits on a grid direction (0,
  45, 90 degrees, within ``max(2 err, step)``) without strong support (``z <
  2 Z_CLEAR``, or the grid-biased nearest-value mask was used);
- ``clear`` otherwise.

The thresholds are calibrated by ``benchmarks/calibrate_detection.py`` (table in
docs/detection.md).

Examples
--------
>>> import numpy as np
>>> a = np.arange(0.0, 91.0)
>>> v = 1.0 + 5.0 * np.exp(-(a - 60.0) ** 2 / 50.0)
>>> peaks(a, v)[0][:2]
(60.0, 5.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Verdict", "judge", "peaks", "Z_NONE", "Z_RUNNER_UP", "Z_CLEAR", "ERR_WEAK_DEG", "ERR_NONE_DEG",
           "WIDTH_RATIO", "PEAK_SIGMA_WEAK_DEG",
           "MIN_SEPARATION_DEG"]

Z_NONE = 5.0
Z_RUNNER_UP = 3.0
Z_CLEAR = 8.0
ERR_WEAK_DEG = 3.0
ERR_NONE_DEG = 10.0
WIDTH_RATIO = 1.0
PEAK_SIGMA_WEAK_DEG = 20.0
MIN_SEPARATION_DEG = 5.0
GRID_DIRECTIONS = (0.0, 45.0, 90.0)


@dataclass(frozen=True)
class Verdict:
    """``quality``, the reason in words, the main peak's ``z`` and the runner-up (angle, ``z``) or None."""

    quality: str
    reason: str
    z: float
    runner_up_deg: float | None
    runner_up_z: float | None


def _continued(v: np.ndarray) -> np.ndarray:
    """One period (180 degrees) of the folded curve continued by ``C(180 - a) = C(a)``: indices 0..2n-1."""
    return np.concatenate([v, v[-2:0:-1]])


def peaks(angles_deg, values) -> list[tuple[float, float, int, int]]:
    """Local maxima of the folded curve: ``(angle, prominence, index, col index)``, most prominent first."""
    v = np.asarray(values, dtype=float)
    v = np.where(np.isfinite(v), v, -np.inf)
    n = v.size - 1
    c = _continued(v)
    p = c.size
    out = []
    for i in range(n + 1):
        if not (c[i] >= c[(i - 1) % p] and c[i] >= c[(i + 1) % p]) or not np.isfinite(c[i]):
            continue
        if i > 0 and c[i] == c[i - 1]:
            continue  # a plateau counts once
        cols = []
        for sgn in (1, -1):
            lo, k = c[i], i
            for _ in range(p - 1):
                k = (k + sgn) % p
                if c[k] > c[i]:
                    break
                lo = min(lo, c[k])
            else:
                lo = np.min(c)  # the highest peak: its col is the curve minimum
            cols.append(lo)
        col = max(cols)
        ci = int(np.flatnonzero(c == col)[0]) % p
        out.append((float(angles_deg[i]), float(c[i] - col), i, ci if ci <= n else p - ci))
    out.sort(key=lambda t: -t[1])
    return out


def judge(angles_deg, values, sigma, angle_deg: float, err_deg: float, fit_ok: bool, step_deg: float,
          mask: str = "linear", width_ratio: float = float("nan"), peak_sigma_deg: float = float("nan")) -> Verdict:
    """The verdict for a fitted ``angle_deg +- err_deg`` on the folded curve ``values`` (module docstring)."""
    v = np.asarray(values, float)
    sig = np.nan_to_num(np.asarray(sigma, float), nan=np.inf)
    pk = peaks(angles_deg, v)
    if not pk or not fit_ok or not np.isfinite(err_deg):
        return Verdict("none", "no fitted peak", 0.0, None, None)
    main = pk[0]

    def z_of(p):
        s = float(np.hypot(sig[p[2]], sig[p[3]]))
        return p[1] / s if s > 0 else (np.inf if p[1] > 0 else 0.0)

    z = z_of(main)
    ru = [p for p in pk[1:] if abs(p[0] - main[0]) > MIN_SEPARATION_DEG]
    r_deg = r_z = None
    best = max(ru, key=z_of) if ru else None
    if best is not None:
        r_deg, r_z = best[0], float(z_of(best))
    if z < Z_NONE:
        return Verdict("none", f"peak prominence z = {z:.1f} < {Z_NONE:g} noise floors", float(z), r_deg, r_z)
    if best is not None and r_z >= Z_RUNNER_UP and best[1] >= 0.5 * main[1]:
        return Verdict("multiple", f"a second peak at {r_deg:g} deg (z = {r_z:.1f}) beside the main one "
                       f"(z = {z:.1f})", float(z), r_deg, r_z)
    if err_deg > ERR_NONE_DEG:
        return Verdict("none", f"angle error {err_deg:.1f} deg > {ERR_NONE_DEG:g} deg: no stable direction",
                       float(z), r_deg, r_z)
    on_grid = min(abs(angle_deg - g) for g in GRID_DIRECTIONS) <= max(2.0 * err_deg, step_deg)
    if on_grid and (mask == "nearest" or z < 2.0 * Z_CLEAR):
        why = "the nearest-value mask is grid-biased" if mask == "nearest" else f"z = {z:.1f} < {2 * Z_CLEAR:g}"
        return Verdict("weak", f"angle on a grid direction without strong support ({why})", float(z), r_deg, r_z)
    if z < Z_CLEAR:
        return Verdict("weak", f"peak prominence z = {z:.1f} < {Z_CLEAR:g} noise floors", float(z), r_deg, r_z)
    if err_deg > ERR_WEAK_DEG:
        return Verdict("weak", f"angle error {err_deg:.2f} deg > {ERR_WEAK_DEG:g} deg", float(z), r_deg, r_z)
    if np.isfinite(peak_sigma_deg) and peak_sigma_deg > PEAK_SIGMA_WEAK_DEG:
        return Verdict("weak", f"broad peak (std {peak_sigma_deg:.1f} deg > {PEAK_SIGMA_WEAK_DEG:g}): bands wide "
                       "compared with the segment or wandering; the angle is biased towards 45 deg", float(z),
                       r_deg, r_z)
    if np.isfinite(width_ratio) and width_ratio > WIDTH_RATIO:
        return Verdict("weak", f"band width {width_ratio:.2f} x the segment > {WIDTH_RATIO:g} (biased towards "
                       "45 deg: use a longer segment)", float(z), r_deg, r_z)
    return Verdict("clear", f"peak prominence z = {z:.1f}", float(z), r_deg, r_z)
