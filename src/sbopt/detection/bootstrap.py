r"""Error bars of ``C_I`` and of the fitted angle: a hierarchical block bootstrap.

The blocks of a :class:`~sbopt.detection.correlation.CorrelationCurve` are labelled
``(sample, snapshot, tile)``: the runs of an ensemble, the snapshots of a run, and
spatial tiles of the starting points (at least two segment lengths wide, so that
neighbouring tiles share few segments). One bootstrap replicate resamples with
replacement, level by level: the samples (if more than one), then the snapshots
of each chosen sample, then the tiles of each chosen snapshot. A block's weight is
the product of the times it was drawn at each level; the replicate's curve is
``sum_b w_b sums_b / sum_b w_b den_b`` (folded), and its peak is fitted like the data.

The angle error is the standard deviation of the replicates' fitted angles. A
resampling captures the statistical scatter (noise, the band's wandering between
snapshots and samples), not the systematic error of the method; the calibration
table in docs/detection.md measures how often the reported bar covers the truth.

Examples
--------
>>> import numpy as np
>>> from sbopt.detection.correlation import correlation_from_intensity
>>> x = y = np.linspace(0.0, 1.0, 81)
>>> X, Y = np.meshgrid(x, y)
>>> rng = np.random.default_rng(1)
>>> ridge = np.exp(-((Y - X) / np.sqrt(2) / 0.03) ** 2) + 0.3 * rng.random((4, 81, 81))
>>> c = correlation_from_intensity(ridge, x, y, 0.2, step_deg=2.0, tiles=(2, 2))
>>> b = bootstrap(c, n_boot=50, seed=0)
>>> b.angles_deg.shape, bool(abs(np.median(b.angles_deg) - 45.0) < 2.0)
((50,), True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.detection.correlation import CorrelationCurve, DetectionError
from sbopt.detection.peak import fit_peak
from sbopt.tolerances import TINY

__all__ = ["Bootstrap", "bootstrap", "block_weights"]


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class Bootstrap:
    """Replicates: fitted angles ``(n_boot,)`` (NaN where no peak) and folded curves ``(n_boot, n_folded)``."""

    angles_deg: np.ndarray
    values: np.ndarray
    levels: tuple  # the resampled levels, e.g. ("snapshot", "tile")

    @property
    def angle_err_deg(self) -> float:
        a = self.angles_deg[np.isfinite(self.angles_deg)]
        return float(np.std(a, ddof=1)) if a.size >= 2 else float("nan")

    @property
    def value_err(self) -> np.ndarray:
        """Standard deviation of ``C_I`` at each folded angle over the replicates."""
        with np.errstate(invalid="ignore"):
            return np.nanstd(self.values, axis=0, ddof=1)

    @property
    def shape_err(self) -> np.ndarray:
        """Standard deviation of the *shape* ``C_I / mean_alpha(C_I)`` at each folded angle.

        Resampling tiles of a field with one band changes the level of ``C_I`` (how many
        tiles hold the band) but not its shape; the shape's scatter is the noise floor
        against which the verdict judges a peak.
        """
        with np.errstate(invalid="ignore", divide="ignore"):
            shp = self.values / np.nanmean(self.values, axis=1, keepdims=True)
            return np.nanstd(shp, axis=0, ddof=1)


def _draw(groups: np.ndarray, n_boot: int, rng) -> np.ndarray:
    """Counts ``(n_boot, n_units)`` of units drawn with replacement within each group."""
    out = np.zeros((n_boot, groups.size))
    for g in np.unique(groups):
        idx = np.flatnonzero(groups == g)
        out[:, idx] = rng.multinomial(idx.size, np.full(idx.size, 1.0 / idx.size), size=n_boot)
    return out


def block_weights(curve: CorrelationCurve, n_boot: int, seed=0) -> tuple[np.ndarray, tuple]:
    """Weights ``(n_boot, n_blocks)`` of the hierarchical bootstrap and the levels resampled."""
    rng = np.random.default_rng(seed)
    smp, snp, til = curve.block_sample, curve.block_snapshot, curve.block_tile
    w = np.ones((n_boot, smp.size))
    levels = []
    # level 1: samples
    us, inv_s = np.unique(smp, return_inverse=True)
    if us.size > 1:
        w *= _draw(np.zeros(us.size, int), n_boot, rng)[:, inv_s]
        levels.append("sample")
    # level 2: snapshots within a sample
    pairs, inv_p = np.unique(np.stack([smp, snp], 1), axis=0, return_inverse=True)
    inv_p = inv_p.ravel()
    if pairs.shape[0] > us.size:
        w *= _draw(np.unique(pairs[:, 0], return_inverse=True)[1].ravel(), n_boot, rng)[:, inv_p]
        levels.append("snapshot")
    # level 3: tiles within a snapshot
    if np.unique(til).size > 1:
        w *= _draw(inv_p, n_boot, rng)
        levels.append("tile")
    return w, tuple(levels)


def bootstrap(curve: CorrelationCurve, n_boot: int = 200, seed=0, threshold: float = 0.5) -> Bootstrap:
    """Hierarchical block bootstrap of the folded curve and its fitted angle (module docstring)."""
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 2:
        raise DetectionError(f"n_boot must be an integer >= 2, got {n_boot!r}")
    w, levels = block_weights(curve, int(n_boot), seed)
    den = curve.starts if curve.average == "all" else curve.counts
    s = w @ curve._fold(curve.sums)
    d = w @ curve._fold(den)
    with np.errstate(invalid="ignore", divide="ignore"):
        vals = np.where(d > 0, s / np.maximum(d, TINY), np.nan)
    ang = np.full(int(n_boot), np.nan)
    for b in range(int(n_boot)):
        try:
            ang[b] = fit_peak(curve.folded_angles_deg, vals[b], threshold=threshold).angle_deg
        except DetectionError:
            pass
    return Bootstrap(ang, vals, levels)
