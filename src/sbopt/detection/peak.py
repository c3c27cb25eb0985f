r"""The band angle: a Gaussian fit to the peak of the folded ``C_I(alpha)``.

As in the paper (Fig. ICorr: "a Gaussian fit to the data for points
``C_I > 500``"), only the top of the peak is fitted: the contiguous points around
the maximum with ``C_I >= base + threshold (max - base)`` (``base`` the smallest
value of the curve, ``threshold = 0.5`` by default), and at least ``min_points``
points (the maximum and its neighbours), with :func:`scipy.optimize.curve_fit`.

The folded curve lives on ``[0, 90]`` degrees; for the fit it is continued by its
symmetries (``C(-a) = C(a)``, ``C(90 + a) = C(90 - a)``) and the model is the
folded Gaussian: ``A sum_k g(alpha - c_k)`` with ``g(u) = exp(-u^2 / (2 s^2))``
over the images ``c_k = +-alpha_0 + 180 m`` of the centre. Far from 0 and 90
degrees this is one Gaussian; near them, a band at 88 degrees and its mirror at
92 degrees merge into one bump at 90 degrees, and the image model still recovers
88 (a single Gaussian would say 90). The centre is folded back into ``[0, 90]``.

Uncertainty. ``angle_err_deg`` is the standard error of ``alpha_0`` from the fit
covariance, scaled by the residuals (``absolute_sigma=False``): it measures how
well the top of the peak fixes its centre, not the spread of band angles in the
sample (that is ``sigma_deg``, the Gaussian's standard deviation) and not the
systematic errors of the method (measured on synthetic fields in
``docs/detection.md``). :func:`jackknife_peak` gives a second, independent
estimate from the scatter between blocks of snapshots.

Examples
--------
>>> import numpy as np
>>> a = np.arange(0.0, 91.0, 1.0)
>>> fit = fit_peak(a, 3.0 * np.exp(-(a - 57.3) ** 2 / (2 * 4.0 ** 2)))
>>> round(fit.angle_deg, 3), round(fit.sigma_deg, 3)
(57.3, 4.0)
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit

from sbopt.detection.correlation import CorrelationCurve, DetectionError
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["PeakFit", "fit_peak", "fit_curve", "jackknife_peak", "fold_angle"]


def fold_angle(a_deg: float) -> float:
    """Fold an angle (degrees) onto ``[0, 90]``: ``a``, ``-a``, ``180 - a`` and ``a + 180`` coincide."""
    a = math.fmod(a_deg, 180.0)
    if a < 0:
        a += 180.0
    return 180.0 - a if a > 90.0 else a


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class PeakFit:
    """Result of :func:`fit_peak` (angles in degrees, folded onto ``[0, 90]``)."""

    angle_deg: float
    angle_err_deg: float
    sigma_deg: float
    amplitude: float
    argmax_deg: float
    n_fit: int
    fit_ok: bool

    def model(self, angles_deg) -> np.ndarray:
        """The fitted folded Gaussian on ``angles_deg`` (``amplitude`` is that of each image)."""
        return _gauss(np.asarray(angles_deg, dtype=float), self.amplitude, self.angle_deg, self.sigma_deg)


def _gauss(a, amp, a0, s):
    out = np.zeros_like(np.asarray(a, dtype=float))
    for m in (-1, 0, 1, 2):
        for c in (a0 + 180.0 * m, -a0 + 180.0 * m):
            out = out + np.exp(-((a - c) ** 2) / (2.0 * s * s))
    return amp * out


def fit_peak(angles_deg, values, threshold: float = 0.5, min_points: int = 5) -> PeakFit:
    """Fit a Gaussian to the top of the folded curve ``values`` on ``angles_deg`` (``[0, 90]``, uniform).

    Raises :class:`DetectionError` if the curve has no positive finite value (no band found).
    """
    a = np.asarray(angles_deg, dtype=float)
    v = np.asarray(values, dtype=float)
    if a.ndim != 1 or v.shape != a.shape or a.size < 3:
        raise DetectionError("fit_peak: angles and values must be 1-d arrays of the same length >= 3")
    if not (0.0 <= threshold < 1.0):
        raise DetectionError(f"threshold must lie in [0, 1), got {threshold!r}")
    step = a[1] - a[0]
    tol = TOLERANCES.angle_deg
    if abs(a[0]) > tol or abs(a[-1] - 90.0) > tol or np.max(np.abs(np.diff(a) - step)) > tol:
        raise DetectionError("fit_peak: angles must be the uniform folded grid from 0 to 90 degrees")
    ok = np.isfinite(v)
    if not ok.any() or np.nanmax(v) <= 0:
        raise DetectionError(
            "no admissible segment at any angle: no band found (try a shorter segment, or check the field)"
        )
    vv = np.where(ok, v, np.nan)
    k = int(np.nanargmax(vv))
    vmax = vv[k]
    base = float(np.nanmin(vv))
    level = base + threshold * (vmax - base)
    n = a.size - 1  # the symmetric continuation has period 2n samples (180 degrees)

    def ext(i: int) -> float:  # value at angle i*step of the continued curve
        j = i % (2 * n)
        return vv[j if j <= n else 2 * n - j]

    lo = hi = k
    while hi - k < n and np.isfinite(ext(hi + 1)) and ext(hi + 1) >= level:
        hi += 1
    while k - lo < n and np.isfinite(ext(lo - 1)) and ext(lo - 1) >= level:
        lo -= 1
    half = max(0, (min_points - 1) // 2)
    lo, hi = min(lo, k - half), max(hi, k + half)
    idx = np.arange(lo, hi + 1)
    xs = idx * step
    ys = np.array([ext(i) for i in idx])
    good = np.isfinite(ys)
    xs, ys = xs[good], ys[good]
    a_k = k * step
    s0 = max(step, 0.25 * (xs[-1] - xs[0]))
    # at 0 or 90 the model is symmetric in alpha_0: start the fit just off the mirror line
    a_start = a_k + 0.25 * step if k == 0 else (a_k - 0.25 * step if k == n else a_k)
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", OptimizeWarning)
            warnings.simplefilter("ignore", RuntimeWarning)  # scipy's covariance of a degenerate fit
            popt, pcov = curve_fit(_gauss, xs, ys, p0=(vmax, a_start, s0), maxfev=5000)
        amp, a0, s = popt
        err = float(np.sqrt(pcov[1, 1])) if np.all(np.isfinite(pcov)) else float("nan")
        fit_ok = bool(xs[0] - step <= a0 <= xs[-1] + step and amp > 0 and np.isfinite(err))
    except (RuntimeError, ValueError):
        fit_ok = False
    if not fit_ok:
        # fall back on the parabola through the maximum and its neighbours
        y0, ym, yp = ext(k), ext(k - 1), ext(k + 1)
        den = ym - 2 * y0 + yp
        shift = 0.5 * (ym - yp) / den if np.isfinite(den) and den < 0 else 0.0
        a0, amp, s, err = a_k + shift * step, float(vmax), float("nan"), step / 2.0
    return PeakFit(
        angle_deg=fold_angle(float(a0)),
        angle_err_deg=float(err),
        sigma_deg=float(abs(s)),
        amplitude=float(amp),
        argmax_deg=float(a_k),
        n_fit=int(xs.size),
        fit_ok=fit_ok,
    )


def fit_curve(curve: CorrelationCurve, **kw) -> PeakFit:
    """:func:`fit_peak` on the folded values of a :class:`CorrelationCurve`."""
    return fit_peak(curve.folded_angles_deg, curve.folded_values, **kw)


def jackknife_peak(curve: CorrelationCurve, **kw) -> tuple[float, float, int]:
    """Leave-one-block-out jackknife of the fitted angle: ``(mean, standard error, n_blocks)``.

    The units left out are the samples if there are several, else the snapshots
    (all tiles of a unit together). Returns NaN for the error with fewer than 2 units.
    """
    units = curve.block_sample if curve.n_samples > 1 else curve.block_snapshot
    uniq, inv = np.unique(units, return_inverse=True)
    nb = uniq.size
    if nb < 2:
        return fit_curve(curve, **kw).angle_deg, float("nan"), nb
    den_all = curve.starts if curve.average == "all" else curve.counts
    fold = curve._fold
    s_tot, d_tot = fold(curve.sums.sum(0)), fold(den_all.sum(0))
    angles = []
    for b in range(nb):
        sel = inv.ravel() == b
        s = s_tot - fold(curve.sums[sel].sum(0))
        d = d_tot - fold(den_all[sel].sum(0))
        with np.errstate(invalid="ignore", divide="ignore"):
            vals = np.where(d > 0, s / np.maximum(d, 1), np.nan)
        angles.append(fit_peak(curve.folded_angles_deg, vals, **kw).angle_deg)
    ang = np.array(angles)
    mean = float(ang.mean())
    se = float(np.sqrt((nb - 1) / nb * np.sum((ang - mean) ** 2)))
    return mean, se, nb
