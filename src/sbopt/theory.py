"""The paper's closed forms, in one place. They serve as checks, never as shortcuts.

All angles are in radians; ``alpha`` is the angle between the y axis and a band's
normal (equal to the band's angle to the x axis, in ``(0, pi/2]``). Functions take
scalars or numpy arrays and raise :class:`TheoryDomainError` outside their domain
(never NaN, never a negative pressure).

Examples
--------
>>> round(stress_ratio_min(0.213), 4)
1.5263
>>> round(mu_from_stress_ratio(1.54), 4)
0.2176
>>> import math
>>> round(math.degrees(alpha_mc(mu_from_stress_ratio(1.54))), 2)
51.14

The paper quotes ``mu = 0.213`` for ``s = 1.54``; its own formula gives 0.2176
(``docs/conventions-and-decisions.md`` records this).
>>> diagonal_dissipation(0.1, 0.2)
Traceback (most recent call last):
...
sbopt.theory.TheoryDomainError: alpha must lie in (phi, pi/2] = (0.19739555984988078, 1.5707963267948966], got 0.1
"""

from __future__ import annotations

import math

import numpy as np

from sbopt.errors import InputError
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = [
    "TheoryDomainError",
    "phi",
    "alpha_mc",
    "normal_stress",
    "diagonal_dissipation",
    "stress_ratio",
    "stress_ratio_min",
    "mu_from_stress_ratio",
    "lattice_angle",
    "x_stress_ratio",
]


class TheoryDomainError(InputError):
    """A closed form was asked for outside its domain of validity."""


def _out(x: np.ndarray):
    return float(x) if np.ndim(x) == 0 else x


def _mu(mu) -> np.ndarray:
    m = np.asarray(mu, dtype=float)
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise TheoryDomainError(f"mu must be a finite number >= 0, got {mu!r}")
    return m


def _alpha(alpha, mu) -> tuple[np.ndarray, np.ndarray]:
    m = _mu(mu)
    a = np.asarray(alpha, dtype=float)
    p = np.arctan(m)
    if not np.all(np.isfinite(a)) or np.any(a <= p) or np.any(a > math.pi / 2 + TOLERANCES.float_rounding):
        lo = float(np.max(p)) if np.ndim(p) else float(p)
        raise TheoryDomainError(f"alpha must lie in (phi, pi/2] = ({lo}, {math.pi / 2}], got {alpha!r}")
    return a, m


def phi(mu):
    """Internal friction angle ``phi = atan(mu)``."""
    return _out(np.arctan(_mu(mu)))


def alpha_mc(mu):
    """Mohr-Coulomb angle ``alpha_MC = pi/4 + phi/2``: the minimiser of :func:`diagonal_dissipation`."""
    return _out(math.pi / 4 + np.arctan(_mu(mu)) / 2)


def normal_stress(alpha, mu, sigma_xx=1.0):
    """Normal stress on a band at ``alpha`` (frictionless walls), ``P = sigma_xx / (1 - mu cot alpha)``."""
    a, m = _alpha(alpha, mu)
    sxx = np.asarray(sigma_xx, dtype=float)
    if not np.all(np.isfinite(sxx)) or np.any(sxx <= 0):
        raise TheoryDomainError(f"sigma_xx must be a finite number > 0, got {sigma_xx!r}")
    return _out(sxx / (1.0 - m * np.cos(a) / np.sin(a)))


def diagonal_dissipation(alpha, mu):
    """Normalised dissipation of a band at ``alpha``: ``e_d = mu (tan^2 a + 1) / (tan a - mu)``.

    Written as ``mu / (cos a sin a (1 - mu cot a)) = mu / (cos a (sin a - mu cos a))``
    so that ``alpha = pi/2`` is handled (it diverges there only through ``cos a = 0``,
    which is reported as a domain error).
    """
    a, m = _alpha(alpha, mu)
    c = np.cos(a)
    if np.any(c <= TOLERANCES.roundoff):
        raise TheoryDomainError("alpha = pi/2 (a vertical band) has unbounded dissipation")
    return _out(m / (c * (np.sin(a) - m * c)))


def stress_ratio(alpha, mu):
    """``s(alpha) = 1 + e_d(alpha)``: the stress ratio of a band pattern at ``alpha`` (Eq. stressratio)."""
    return _out(1.0 + np.asarray(diagonal_dissipation(alpha, mu)))


def stress_ratio_min(mu):
    """The optimum's stress ratio ``s = (mu + sqrt(1 + mu^2))^2 = s(alpha_MC)``."""
    m = _mu(mu)
    with np.errstate(over="ignore"):  # s overflows to inf above mu ~ 1e154; callers check finiteness
        return _out((m + np.hypot(1.0, m)) ** 2)


def mu_from_stress_ratio(s):
    """Inverse of :func:`stress_ratio_min`, for ``s >= 1``.

    ``mu = tan(asin((s - 1) / (s + 1)))`` written without its cancellation: with
    ``sqrt(s) = mu + sqrt(1 + mu^2)`` and ``1 / sqrt(s) = sqrt(1 + mu^2) - mu``,
    ``mu = (sqrt(s) - 1 / sqrt(s)) / 2 = (s - 1) / (2 sqrt(s))``, exact to rounding for every s.

    >>> mu_from_stress_ratio(1e17) == (1e17 - 1) / (2 * 1e17 ** 0.5)
    True
    """
    s_ = np.asarray(s, dtype=float)
    if not np.all(np.isfinite(s_)) or np.any(s_ < 1):
        raise TheoryDomainError(f"stress ratio must be a finite number >= 1, got {s!r}")
    return _out((s_ - 1.0) / (2.0 * np.sqrt(s_)))


def lattice_angle(q: int, r: int, aspect):
    """Band angle of a q x r lattice in a box of aspect ``tan(beta)``: ``atan((q / r) tan beta)``."""
    if int(q) != q or int(r) != r or q < 1 or r < 1:
        raise TheoryDomainError(f"q and r must be integers >= 1, got q={q!r}, r={r!r}")
    t = np.asarray(aspect, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(t <= 0):
        raise TheoryDomainError(f"aspect must be a finite number > 0, got {aspect!r}")
    return _out(np.arctan(q / r * t))


def x_stress_ratio(aspect, mu):
    """Stress ratio of the X (both diagonals) for any wall friction: ``s(beta)``, ``tan(beta) = aspect``.

    The X has no wall slip, so wall friction does no work and its stress ratio is the
    diagonal's ``1 + e_d(beta)`` (paper, section on frictional walls).
    """
    t = np.asarray(aspect, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(t <= 0):
        raise TheoryDomainError(f"aspect must be a finite number > 0, got {aspect!r}")
    return stress_ratio(np.arctan(t), mu)
