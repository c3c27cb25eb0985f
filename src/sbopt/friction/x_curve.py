"""The X's stress-ratio curve ``s(beta)`` computed by the generic machinery (not the closed form).

:func:`x_curve` runs :class:`sbopt.nlp.FamilySolver` on :func:`sbopt.families.x_pattern`
(or the evaluator, ``method="evaluate"``) for each aspect ratio in a scene with wall
friction ``mu_w``; :func:`x_curve_minimum` locates the curve's minimum numerically.
The X has no wall slip, so ``mu_w`` does no work: the paper's (and
:func:`sbopt.theory.x_stress_ratio`'s) ``s(beta) = 1 + e_d(beta)`` is the check.

Examples
--------
>>> curve = x_curve([1.0], mu=0.226, mu_w=0.12, method="evaluate")
>>> round(curve[0][1], 6)
1.583979
"""

from __future__ import annotations

from scipy.optimize import minimize_scalar

from sbopt.configuration import Configuration
from sbopt.errors import InputError
from sbopt.evaluate import evaluate
from sbopt.families import x_pattern
from sbopt.scene import Scene

__all__ = ["x_curve", "x_curve_minimum"]


def _x_stress_ratio(aspect: float, mu: float, mu_w: float, method: str, solver=None) -> float:
    scene = Scene.from_aspect(aspect, mu=mu, wall_friction=mu_w)
    if method == "nlp":
        res = solver.solve(scene)
        if not res.success:
            raise InputError(f"X at aspect={aspect:g}: the NLP failed ({res.status})")
        return float(res.stress_ratio)
    if method == "evaluate":
        box = scene.box
        ev = evaluate(scene, Configuration.from_bands(box, x_pattern().bands((), box)))
        if not ev.realizable:
            raise InputError(f"the X is not realizable at aspect={aspect:g} (needs tan(beta) > mu = {mu:g})")
        return float(ev.stress_ratio)
    raise InputError(f"method must be 'nlp' or 'evaluate', got {method!r}")


def x_curve(aspects, mu: float, mu_w: float = 0.0, method: str = "nlp") -> list[tuple[float, float]]:
    """``[(aspect, s), ...]``: the X's stress ratio over ``aspects`` from the generic machinery.

    Parameters
    ----------
    aspects : iterable of float
        ``tan(beta) = Ly / Lx`` values (each ``> mu``: the X must be realizable).
    mu, mu_w : float
        Bulk and wall friction.
    method : {"nlp", "evaluate"}
        ``FamilySolver(x_pattern())`` (default) or the evaluator of the X layout.
    """
    solver = None
    if method == "nlp":
        from sbopt.nlp import FamilySolver

        solver = FamilySolver(x_pattern())
    return [(float(t), _x_stress_ratio(float(t), mu, mu_w, method, solver)) for t in aspects]


def x_curve_minimum(mu: float, mu_w: float = 0.0, bracket: tuple[float, float] = (0.5, 3.0), xatol: float = 1e-5) -> tuple[float, float]:
    """``(aspect, s)`` at the minimum of the X curve, by bounded Brent search on the evaluator.

    ``xatol`` is scipy's own stopping option of the search (``minimize_scalar``), not a tolerance of sbopt.
    """
    lo, hi = bracket
    if not (mu < lo < hi):
        raise InputError(f"bracket must satisfy mu < lo < hi, got mu={mu!r}, bracket={bracket!r}")
    r = minimize_scalar(lambda t: _x_stress_ratio(float(t), mu, mu_w, "evaluate"), bounds=(lo, hi),
                        method="bounded", options={"xatol": xatol})
    return float(r.x), float(r.fun)
