r"""The local shear intensity ``I_vg = |grad v|^2`` and its decomposition.

With ``a = dvx/dx``, ``b = dvy/dy``, ``c = dvx/dy``, ``d = dvy/dx`` (central
differences, :func:`numpy.gradient`, one-sided at the grid edges)

``I_vg = a^2 + b^2 + c^2 + d^2``  (the squared Frobenius norm of the gradient).

The paper splits the strain rate ``eps_ij = (d_i v_j + d_j v_i) / 2`` into its
volumetric part ``(div v / 2) delta_ij`` and its deviatoric (shear) part, whose
eigenvalues are ``lambda_pm = pm sqrt(eps^S_xx^2 + eps^S_xy^2)`` with
``eps^S_xx = (a - b) / 2`` and ``eps^S_xy = (c + d) / 2``. Then

``I_vg = 2 lambda^2 + (1/2) (div v)^2 + (1/2) (curl v)^2``,  ``div v = a + b``,
``curl v = d - c``.

Algebraic check: ``2 lambda^2 = ((a - b)^2 + (c + d)^2) / 2``, and
``(1/2)(a + b)^2 + (1/2)(d - c)^2`` adds ``(a^2 + b^2 + c^2 + d^2) / 2 + ab - cd``;
the cross terms ``-ab + cd`` of the first part cancel ``ab - cd``, leaving
``a^2 + b^2 + c^2 + d^2``. The identity therefore holds pointwise, to rounding,
for any discrete gradient (it is tested numerically).

Examples
--------
A simple shear ``vx = g y`` has ``I = g^2`` everywhere, split evenly between the
shear part and the vorticity part:

>>> import numpy as np
>>> from sbopt.detection.fields import VelocityField
>>> x = y = np.linspace(0, 1, 11)
>>> f = VelocityField(x, y, 2.0 * y[:, None] + 0 * x, np.zeros((11, 11)))
>>> p = decompose(f)
>>> float(p.total.mean()), float(p.shear.mean()), float(p.volumetric.mean()), float(p.vorticity.mean())
(4.0, 2.0, 0.0, 2.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import correlate1d

from sbopt.detection.fields import VelocityField

__all__ = ["velocity_gradient", "shear_intensity", "intensity_from_arrays", "IntensityParts", "decompose"]


def _taps(s: float, order: int) -> np.ndarray:
    """Sampled Gaussian of std ``s`` cells (sum 1) or its derivative (exact on linear data)."""
    r = max(1, int(math.ceil(4.0 * s)))
    u = np.arange(-r, r + 1, dtype=float)
    g = np.exp(-0.5 * (u / s) ** 2)
    if order == 0:
        return g / g.sum()
    d = -u * g
    return d / -np.sum(u * d)  # correlation taps: sum_u d(u) * (a + b u) = b


def _gauss_d(v: np.ndarray, h: float, axis: int, kernel: float, dx: float, dy: float) -> np.ndarray:
    """Derivative of Gaussian along ``axis`` (-1: x, -2: y) of arrays ``(..., ny, nx)``."""
    other = -2 if axis == -1 else -1
    s_ax = kernel / (dx if axis == -1 else dy)
    s_ot = kernel / (dy if axis == -1 else dx)
    out = correlate1d(v, _taps(s_ax, 1), axis=axis, mode="nearest")
    return correlate1d(out, _taps(s_ot, 0), axis=other, mode="nearest") / h


def _gradient(vx: np.ndarray, vy: np.ndarray, dx: float, dy: float, kernel: float = 0.0):
    """``(a, b, c, d) = (dvx/dx, dvy/dy, dvx/dy, dvy/dx)`` for arrays ``(..., ny, nx)``.

    ``kernel > 0``: derivatives of a Gaussian of that standard deviation (units of the
    grid; smoothing and differentiation in one isotropic step); ``0``: central differences.
    """
    if kernel > 0:
        return (_gauss_d(vx, dx, -1, kernel, dx, dy), _gauss_d(vy, dy, -2, kernel, dx, dy),
                _gauss_d(vx, dy, -2, kernel, dx, dy), _gauss_d(vy, dx, -1, kernel, dx, dy))
    a = np.gradient(vx, dx, axis=-1)
    c = np.gradient(vx, dy, axis=-2)
    d = np.gradient(vy, dx, axis=-1)
    b = np.gradient(vy, dy, axis=-2)
    return a, b, c, d


def velocity_gradient(field: VelocityField, kernel: float = 0.0):
    """The four gradient components ``(dvx/dx, dvy/dy, dvx/dy, dvy/dx)``, each ``(nt, ny, nx)``."""
    return _gradient(field.vx, field.vy, field.dx, field.dy, kernel)


def intensity_from_arrays(vx: np.ndarray, vy: np.ndarray, dx: float, dy: float,
                          kernel: float = 0.0) -> np.ndarray:
    """``I_vg`` for raw arrays of shape ``(..., ny, nx)`` (no validation; used on chunks).

    ``kernel``: standard deviation of the Gaussian smoothing before differentiation
    (units of the grid, 0 for none); see :mod:`sbopt.detection.smoothing`.
    """
    a, b, c, d = _gradient(vx, vy, dx, dy, kernel)
    out = a * a
    out += b * b
    out += c * c
    out += d * d
    return out


def shear_intensity(field: VelocityField, kernel: float = 0.0) -> np.ndarray:
    """The local shear intensity ``I_vg = |grad v|^2``, shape ``(nt, ny, nx)`` (``kernel``: smoothing)."""
    return intensity_from_arrays(field.vx, field.vy, field.dx, field.dy, kernel)


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class IntensityParts:
    """``total = shear + volumetric + vorticity`` (each ``(nt, ny, nx)``).

    ``shear = 2 lambda^2``, ``volumetric = (div v)^2 / 2``, ``vorticity = (curl v)^2 / 2``.
    """

    total: np.ndarray
    shear: np.ndarray
    volumetric: np.ndarray
    vorticity: np.ndarray


def decompose(field: VelocityField, kernel: float = 0.0) -> IntensityParts:
    """The paper's decomposition of ``I_vg`` (see the module docstring)."""
    a, b, c, d = velocity_gradient(field, kernel)
    total = a * a + b * b + c * c + d * d
    exx_s = 0.5 * (a - b)
    exy_s = 0.5 * (c + d)
    lam2 = exx_s * exx_s + exy_s * exy_s
    return IntensityParts(
        total=total,
        shear=2.0 * lam2,
        volumetric=0.5 * (a + b) ** 2,
        vorticity=0.5 * (d - c) ** 2,
    )
