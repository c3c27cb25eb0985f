"""The X curve and the incomplete-X curve of frictional walls on a grid of aspect ratios."""

from __future__ import annotations

import math

import numpy as np

from sbopt import theory
from sbopt.friction.incomplete_x import IncompleteXSolver, joining_aspect, locking_aspect

__all__ = ["frictional_curves"]


def frictional_curves(mu: float, mu_w: float, aspect_range=(0.3, 3.0), n: int = 60) -> dict:
    """The X curve and the incomplete-X curve (CasADi sweep) on a grid of aspect ratios.

    Returns ``{"x": [(aspect, s)], "incomplete_x": [(aspect, s, alpha2)], "joining_aspect", "locking_aspect"}``.
    The X is taken where it is realizable (``tan(beta) > mu``), the incomplete X on
    ``(locking aspect, tan(alpha_MC))``.
    """
    lo, hi = aspect_range
    grid = np.geomspace(lo, hi, n)
    xs = [(float(t), float(theory.x_stress_ratio(t, mu))) for t in grid if t > mu * 1.02]
    t_max = math.tan(theory.alpha_mc(mu))
    t_lock = locking_aspect(mu, mu_w)
    ts = [t for t in grid if t_lock * 1.02 < t < t_max]
    inc = [(r.aspect, r.stress_ratio, r.alpha2) for r in IncompleteXSolver().sweep(ts, mu, mu_w)]
    return {"x": xs, "incomplete_x": inc, "joining_aspect": joining_aspect(mu, mu_w), "locking_aspect": t_lock}
