r"""Smoothing of gridded fields before differentiation, and the default kernel.

The intensity ``I = |grad v|^2`` of a gridded field is computed from derivatives of
Gaussian (:func:`scipy.ndimage.gaussian_filter` with ``order=1``): smoothing by a
Gaussian of standard deviation ``W`` (``kernel``, units of the grid) and the
derivative in one isotropic step. Plain central differences (``np.gradient``,
``kernel = 0``) correlate the intensity of grid-scale noise along the grid axes, so
noise-dominated ``C_I`` peaks at 0, 45 and 90 degrees; the Gaussian derivative does
not (tested: pure noise gives a flat ``C_I``).

**Noise at grid scale.** :func:`noise_level` estimates the standard deviation
``sigma`` of white velocity noise from the residual ``r = v - (mean of the 4
neighbours)``: for white noise ``var(r) = sigma^2 (1 + 4/16) = 1.25 sigma^2``, while a
smooth field gives ``r ~ h^2 lap(v) / 4 ~ 0``. The median absolute residual (over
both components, all snapshots) is robust to the few points on a band:
``sigma = median|r| / (0.6745 sqrt(1.25))``.

**Noise floor of I.** For white noise of std ``sigma`` on a square grid of spacing
``h``, smoothed by a Gaussian of ``s = W / h`` cells, each derivative has variance
``sigma^2 / h^2 * int g'^2 * int g^2 = sigma^2 / (8 pi s^4 h^2)`` (continuum limit,
``int g'(u)^2 du = 1 / (4 sqrt(pi) s^3)``, ``int g(u)^2 du = 1 / (2 sqrt(pi) s)``), so
the mean intensity of the noise is ``E[I_noise] = sigma^2 / (2 pi s^4 h^2)``
(:func:`noise_intensity`, tested against simulated noise).

**Default kernel** (:func:`default_kernel`): the smallest ``s`` of
``2, 3, 4, 6, 8`` cells whose noise floor is at most 10 % of the measured mean
intensity at that kernel, capped at ``segment / 6`` (a kernel wider than that
biases the angle towards 45 degrees, docs/detection.md); 1.5 cells if the cap is
below 2 cells. Below 1.5 cells the sampled Gaussian is not isotropic enough: pure
noise then still prefers 0 and 90 degrees (measured, docs/detection.md).

Examples
--------
>>> import numpy as np
>>> from sbopt.detection.fields import VelocityField
>>> rng = np.random.default_rng(0)
>>> x = y = np.linspace(0.0, 1.0, 128)
>>> f = VelocityField(x, y, 0.1 * rng.standard_normal((128, 128)), 0.1 * rng.standard_normal((128, 128)))
>>> round(noise_level(f), 2)
0.1
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sbopt.detection.fields import FieldError, VelocityField

__all__ = ["KernelChoice", "noise_level", "noise_intensity", "default_kernel", "check_kernel",
           "LADDER_CELLS", "NOISE_FRACTION"]

#: Candidate default kernels, in grid cells.
LADDER_CELLS = (1.5, 2.0, 3.0, 4.0, 6.0, 8.0)
#: The default kernel keeps the noise floor of ``I`` below this fraction of ``mean(I)``.
NOISE_FRACTION = 0.1
_MAD = 0.6744897501960817


@dataclass(frozen=True)
class KernelChoice:
    """The kernel used (units of the grid), how it was chosen, and the noise estimate."""

    kernel: float
    source: str  # "user", "default", "coarse graining"
    noise: float  # estimated white-noise std at grid scale (velocity units), NaN if not estimated
    noise_fraction: float  # estimated noise floor of I / mean(I) at the kernel used (NaN if unknown)


def _residual(v: np.ndarray) -> np.ndarray:
    nb = 0.25 * (v[..., 1:-1, :-2] + v[..., 1:-1, 2:] + v[..., :-2, 1:-1] + v[..., 2:, 1:-1])
    return v[..., 1:-1, 1:-1] - nb


def noise_level(field: VelocityField, max_snapshots: int = 8) -> float:
    """Estimated std of white velocity noise at grid scale (see the module docstring)."""
    pick = np.unique(np.linspace(0, field.nt - 1, min(field.nt, max_snapshots)).round().astype(int))
    r = np.concatenate([_residual(field.vx[pick]).ravel(), _residual(field.vy[pick]).ravel()])
    return float(np.median(np.abs(r)) / (_MAD * math.sqrt(1.25)))


def noise_intensity(sigma: float, kernel: float, h: float) -> float:
    """Mean ``|grad v|^2`` of white noise of std ``sigma`` after a Gaussian of std ``kernel`` (grid ``h``)."""
    s = kernel / h
    return sigma * sigma / (2.0 * math.pi * s**4 * h * h)


def check_kernel(kernel, field: VelocityField, segment: float | None = None) -> float:
    """Validate a user kernel for a gridded field: ``0 <= W < min(Lx, Ly) / 2`` (0: no smoothing)."""
    try:
        w = float(kernel)
    except (TypeError, ValueError):
        raise FieldError(f"--kernel must be a number, got {kernel!r}") from None
    x0, x1, y0, y1 = field.extent
    hi = 0.5 * min(x1 - x0, y1 - y0)
    if not (math.isfinite(w) and 0 <= w < hi):
        raise FieldError(f"--kernel must be a finite length in [0, {hi:g}) (half the grid span), got {kernel!r}")
    if segment is not None and w > 0 and w >= 0.5 * segment:
        raise FieldError(f"--kernel must be shorter than half the segment ({0.5 * segment:g}), got {w:g}")
    return w


def default_kernel(field: VelocityField, segment: float) -> KernelChoice:
    """The default Gaussian kernel of a gridded field (module docstring); ``segment`` caps it."""
    from sbopt.detection.intensity import intensity_from_arrays

    h = max(field.dx, field.dy)
    sigma = noise_level(field)
    pick = np.unique(np.linspace(0, field.nt - 1, min(field.nt, 4)).round().astype(int))
    cap = segment / (6.0 * h)
    s_min = 2.0 if cap >= 2.0 else 1.5
    frac = float("nan")
    s_used = s_min
    for s in LADDER_CELLS:
        if s < s_min:
            continue
        if s > cap and s > s_min:
            break
        s_used = s
        mean_i = float(np.mean(intensity_from_arrays(field.vx[pick], field.vy[pick], field.dx, field.dy,
                                                     kernel=s * h)))
        frac = noise_intensity(sigma, s * h, h) / mean_i if mean_i > 0 else float("inf")
        if frac <= NOISE_FRACTION:
            break
    return KernelChoice(s_used * h, "default", sigma, float(frac))
