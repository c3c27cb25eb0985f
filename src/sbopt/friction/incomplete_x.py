"""The incomplete X of the paper (frictional walls, flat samples), derived in ``docs/incomplete-x.md``.

The layout: a half X at ``alpha1 = alpha_MC`` on each confining wall (covering the whole
wall), an X of free angle ``alpha2`` in the middle whose arms end on the compressing walls,
and grey regions in between whose structure is unknown. All quantities are normalised:
stresses in units of ``sigma_xx``, dissipation ``e = Edot / (|eps_yy| sigma_xx V)``; the
model depends on the scene only through ``t = tan(beta)``, ``mu`` and ``mu_w``.

The model's equations (unknowns ``alpha2, P1, P2, s``; ``s = sigma_yy / sigma_xx``, the
compressing walls press uniformly):

* wedge (half X) on the left wall, x balance:  ``P1 (1 - mu cot alpha1) = 1``
* middle-X top triangle, y balance:            ``s = P2 (1 + mu tan alpha2)``
* grey region (as a whole), x balance:         ``P2 (1 - mu cot alpha2) = 1 + mu_w s (cot beta - cot alpha2)``
* energy balance of the sample:                ``e = s - 1``

Minimising ``e`` over ``alpha2 in [max(beta, phi), pi/2)`` is a CasADi NLP
(:class:`IncompleteXSolver`, the scene's ``t, mu, mu_w`` are CasADi parameters, one compiled
solver per process). Eliminating ``P2`` gives ``1/s = h(alpha2) - mu_w cot beta`` with
``h(alpha) = (1 - mu cot alpha) / (1 + mu tan alpha) + mu_w cot alpha``, so the optimal
``alpha2`` does not depend on ``beta`` until it reaches ``beta``, where the middle X reaches
the corners and the incomplete X *is* the X (:func:`joining_aspect`).

Examples
--------
>>> r = IncompleteXSolver().solve(0.5, mu=0.226, mu_w=0.12)
>>> bool(r.success), round(r.stress_ratio, 4), round(math.degrees(r.alpha2), 3)
(True, 1.9317, 38.195)
>>> round(float(incomplete_x_stress_ratio(0.5, 0.226, 0.12)), 4)
1.9317
>>> round(joining_aspect(0.226, 0.12), 4)
0.7868
>>> incomplete_x_stress_ratio(1.3, 0.226, 0.12)
Traceback (most recent call last):
...
sbopt.errors.InputError: aspect must lie in (0, tan(alpha_MC)) = (0, 1.25122) for the incomplete X (the half X at alpha_MC must fit on the confining wall), got 1.3
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sbopt import theory
from sbopt.errors import InputError, NumericalError
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = [
    "IncompleteXResult",
    "IncompleteXSolver",
    "incomplete_x_stress_ratio",
    "joining_aspect",
    "locking_aspect",
    "model_at",
]

_HALF_PI = math.pi / 2
_EDGE = TOLERANCES.angle_edge  # alpha2 stays this far inside (0, pi/2): no vertical band
_IPOPT = {  # IPOPT's own options
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.tol": 1e-13,
    "ipopt.constr_viol_tol": 1e-13,
    "ipopt.max_iter": 200,
}


def _number(name: str, value, lo: float = 0.0) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a finite number >= {lo:g}, got {value!r}") from None
    if not math.isfinite(v) or v < lo:
        raise InputError(f"{name} must be a finite number >= {lo:g}, got {value!r}")
    return v


def _check(aspect, mu, mu_w) -> tuple[np.ndarray, float, float]:
    mu = _number("mu", mu)
    mu_w = _number("mu_w", mu_w)
    t = np.asarray(aspect, dtype=float)
    t_max = math.tan(theory.alpha_mc(mu))
    if t.size == 0 or not np.all(np.isfinite(t)) or np.any(t <= 0) or np.any(t >= t_max):
        shown = aspect if np.ndim(aspect) == 0 else list(np.ravel(aspect))
        raise InputError(
            f"aspect must lie in (0, tan(alpha_MC)) = (0, {t_max:.6g}) for the incomplete X "
            f"(the half X at alpha_MC must fit on the confining wall), got {shown}"
        )
    return t, mu, mu_w


def _h(T, mu: float, mu_w: float):
    """``h = (1 - mu / T) / (1 + mu T) + mu_w / T`` with ``T = tan(alpha2)``: ``1/s = h - mu_w cot beta``."""
    return (1.0 - mu / T) / (1.0 + mu * T) + mu_w / T


def _tan_alpha2_star(mu: float, mu_w: float) -> float | None:
    """Maximiser of ``h`` over ``T > 0``, or None when ``h`` decreases (``mu_w >= mu``: the X always wins).

    ``h = (A T - B) / (T (1 + mu T))`` with ``A = 1 + mu mu_w``, ``B = mu - mu_w``;
    ``h' = 0`` is ``A mu T^2 - 2 B mu T - B = 0``.
    """
    A, B = 1.0 + mu * mu_w, mu - mu_w
    if B <= 0 or mu <= 0:
        return None
    return B / A + math.sqrt((B / A) ** 2 + B / (A * mu))


def joining_aspect(mu: float, mu_w: float) -> float | None:
    """``tan(beta)`` at which the incomplete X becomes the X (its middle X reaches the corners).

    It is ``tan(alpha2*)``, the unconstrained optimal angle of the middle X; above it the
    constraint ``alpha2 >= beta`` is active and ``s`` is the X's. None when the incomplete X
    never beats the X (``mu_w >= mu``, or ``tan(alpha2*) <= mu``).

    >>> round(joining_aspect(0.3, 0.0), 6) == round(math.tan(theory.alpha_mc(0.3)), 6)
    True
    """
    mu, mu_w = _number("mu", mu), _number("mu_w", mu_w)
    T = _tan_alpha2_star(mu, mu_w)
    return None if T is None or T <= mu else T


def locking_aspect(mu: float, mu_w: float) -> float:
    """``tan(beta)`` below which the model has no solution (``s`` would diverge: the walls lock).

    With a valid :func:`joining_aspect` ``T*``: ``mu_w / h(T*)``; otherwise the curve is the X,
    realizable for ``tan(beta) > mu``.
    """
    mu, mu_w = _number("mu", mu), _number("mu_w", mu_w)
    T = joining_aspect(mu, mu_w)
    if T is None:
        return mu
    return mu_w / _h(T, mu, mu_w)


def incomplete_x_stress_ratio(aspect, mu: float, mu_w: float):
    """Optimal stress ratio of the incomplete X (closed form of the minimisation), vectorised.

    ``s = 1 / (h(max(T*, t)) - mu_w / t)``, ``t = tan(beta)``, ``T* =`` :func:`joining_aspect`.
    For ``t >= T*`` this is the X's ``s`` (:func:`sbopt.theory.x_stress_ratio`).

    Raises
    ------
    InputError
        outside ``0 < t < tan(alpha_MC)`` or at or below :func:`locking_aspect`.
    """
    t, mu, mu_w = _check(aspect, mu, mu_w)
    T_star = joining_aspect(mu, mu_w)
    T = t if T_star is None else np.maximum(T_star, t)
    lock = locking_aspect(mu, mu_w)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = _h(T, mu, mu_w) - mu_w / t
    if np.any(t <= lock) or np.any(T <= mu) or np.any(inv <= 0):
        raise InputError(
            f"aspect must be > {lock:.6g} for the incomplete X with mu={mu:g}, mu_w={mu_w:g} "
            f"(below, the wall friction locks the sample: no finite stress ratio), got {np.ravel(t).min():g}"
        )
    s = 1.0 / inv
    return float(s) if np.ndim(aspect) == 0 else s


@dataclass(frozen=True)
class ModelState:
    """The model's unknowns and dissipation parts at one ``alpha2`` (normalised by ``sigma_xx``)."""

    alpha1: float
    alpha2: float
    P1: float
    P2: float
    stress_ratio: float
    dissipation: float
    e_middle: float
    e_wall: float
    e_rest: float
    grey_wall_fraction: float


def model_at(alpha2: float, aspect: float, mu: float, mu_w: float) -> ModelState:
    """Solve the model's force balances at a fixed ``alpha2`` (numpy, a 2 x 2 linear solve).

    Unknowns ``(P2, s)``: ``P2 (1 + mu tan a2) - s = 0`` and
    ``P2 (1 - mu cot a2) - mu_w (cot beta - cot a2) s = 1``. Raises InputError where the
    model has no admissible solution (``alpha2 < beta``, ``alpha2 <= phi``, negative forces).

    >>> m = model_at(theory.alpha_mc(0.3), 0.5, 0.3, 0.0)
    >>> round(m.stress_ratio, 10) == round(theory.stress_ratio_min(0.3), 10), m.e_wall
    (True, 0.0)
    """
    (t,), mu, mu_w = np.atleast_1d(_check(aspect, mu, mu_w)[0]), _number("mu", mu), _number("mu_w", mu_w)
    a2 = _number("alpha2", alpha2)
    beta = math.atan(t)
    if not (max(beta, math.atan(mu)) <= a2 < _HALF_PI) or a2 <= math.atan(mu):
        raise InputError(f"alpha2 must lie in [max(beta, phi), pi/2) = [{max(beta, math.atan(mu)):.6g}, {_HALF_PI:.6g}), got {alpha2!r}")
    T = math.tan(a2)
    D = 1.0 / t - 1.0 / T  # cot(beta) - cot(alpha2) = 2 a / Ly >= 0
    M = np.array([[1.0 + mu * T, -1.0], [1.0 - mu / T, -mu_w * D]])
    P2, s = np.linalg.solve(M, [0.0, 1.0])
    if not (np.isfinite(s) and s > 0 and P2 > 0):
        raise InputError(f"no admissible solution at alpha2={a2:.6g}, aspect={t:g}: the wall friction locks the sample")
    a1 = theory.alpha_mc(mu)
    P1 = 1.0 / (1.0 - mu / math.tan(a1))
    e = s - 1.0
    e_mid = mu * P2 * t / math.sin(a2) ** 2
    e_wall = mu_w * s * D / 2.0
    return ModelState(a1, a2, float(P1), float(P2), float(s), float(e), float(e_mid), float(e_wall),
                      float(e - e_mid - e_wall), float(1.0 - t / T))


@dataclass(frozen=True)
class IncompleteXResult:
    """The optimum of the incomplete X at one aspect ratio (see :class:`ModelState` for the parts)."""

    aspect: float
    mu: float
    mu_w: float
    success: bool
    status: str
    iterations: int
    joined_x: bool
    state: ModelState

    @property
    def alpha2(self) -> float:
        return self.state.alpha2

    @property
    def stress_ratio(self) -> float:
        return self.state.stress_ratio

    @property
    def dissipation(self) -> float:
        return self.state.dissipation

    def to_dict(self) -> dict:
        d = {k: getattr(self.state, k) for k in ModelState.__dataclass_fields__}
        d.update(aspect=self.aspect, mu=self.mu, mu_w=self.mu_w, success=self.success, status=self.status,
                 iterations=self.iterations, joined_x=self.joined_x, alpha2_deg=math.degrees(self.alpha2))
        return d


def _build_solver():
    x = ca.SX.sym("x", 4)  # alpha2, P1, P2, s
    p = ca.SX.sym("p", 3)  # t, mu, mu_w
    a2, P1, P2, s = x[0], x[1], x[2], x[3]
    t, mu, mu_w = p[0], p[1], p[2]
    a1 = math.pi / 4 + ca.atan(mu) / 2
    g = ca.vertcat(
        P1 * (1 - mu / ca.tan(a1)) - 1,  # wedge, x balance (sigma_xx = 1)
        s - P2 * (1 + mu * ca.tan(a2)),  # middle-X triangle, y balance, uniform wall stress
        P2 * (1 - mu / ca.tan(a2)) - 1 - mu_w * s * (1 / t - 1 / ca.tan(a2)),  # grey region, x balance
        a2 - ca.atan(t),  # the middle X ends on the compressing walls (alpha2 >= beta)
        a2 - ca.atan(mu),  # its bands can slide (alpha2 > phi)
    )
    return ca.nlpsol("incomplete_x", "ipopt", {"x": x, "p": p, "f": s - 1, "g": g}, _IPOPT)


_SOLVER = None


class IncompleteXSolver:
    """Minimise the incomplete X's dissipation over ``alpha2`` (CasADi/IPOPT, compiled once).

    :meth:`solve` takes ``(aspect, mu, mu_w)`` as CasADi parameters; :meth:`sweep` walks a
    list of aspect ratios, warm-starting each solve from its neighbour's optimum.
    """

    def __init__(self) -> None:
        global _SOLVER
        if _SOLVER is None:
            _SOLVER = _build_solver()
        self._solver = _SOLVER

    def solve(self, aspect: float, mu: float, mu_w: float, x0=None) -> IncompleteXResult:
        """The optimum at one aspect ratio; ``x0 = (alpha2, P1, P2, s)`` warm start (optional)."""
        (t,), mu, mu_w = np.atleast_1d(_check(aspect, mu, mu_w)[0]), _number("mu", mu), _number("mu_w", mu_w)
        t = float(t)
        lock = locking_aspect(mu, mu_w)
        if t <= lock:
            incomplete_x_stress_ratio(t, mu, mu_w)  # raises the locking error
        beta, phi = math.atan(t), math.atan(mu)
        if x0 is None:
            x0 = self._start(t, mu, mu_w)
        sol = self._solver(x0=x0, p=[t, mu, mu_w], lbx=[_EDGE, 0, 0, 0], ubx=[_HALF_PI - _EDGE, ca.inf, ca.inf, ca.inf],
                           lbg=[0, 0, 0, 0, TOLERANCES.strict], ubg=[0, 0, 0, ca.inf, ca.inf])
        stats = self._solver.stats()
        xs = np.asarray(sol["x"]).ravel()
        ok = bool(stats["success"]) and bool(np.all(np.isfinite(xs)))
        if not ok:
            raise NumericalError(f"incomplete X: IPOPT did not converge at aspect={t:g} ({stats['return_status']})")
        a2 = max(float(xs[0]), beta)  # the bound alpha2 >= beta holds to 1e-13; clip the rounding
        state = model_at(a2, t, mu, mu_w)  # forces and dissipation parts at the optimum (same equations)
        rel = abs(state.stress_ratio - xs[3]) / xs[3]
        if rel > TOLERANCES.model_agreement:
            raise NumericalError(f"incomplete X: NLP and force balance disagree at aspect={t:g} (rel {rel:.2e})")
        joined = a2 - beta < TOLERANCES.at_bound
        return IncompleteXResult(t, mu, mu_w, ok, str(stats["return_status"]), int(stats["iter_count"]), joined, state)

    @staticmethod
    def _start(t: float, mu: float, mu_w: float) -> list[float]:
        """A feasible start: the first of alpha_MC, the middle of [beta, alpha_MC], beta (+) that balances."""
        beta, a_mc = max(math.atan(t), math.atan(mu)), theory.alpha_mc(mu)
        for a in (a_mc, (beta + a_mc) / 2, beta + 1e-6):  # start points (not tolerances)
            a = min(max(a, beta + TOLERANCES.strict), _HALF_PI - 0.01)
            try:
                st = model_at(a, t, mu, mu_w)
            except InputError:
                continue
            return [a, st.P1, st.P2, st.stress_ratio]
        return [beta + 1e-6, 1.0, 1.0, 1.0]  # a start point

    def sweep(self, aspects, mu: float, mu_w: float) -> list[IncompleteXResult]:
        """:meth:`solve` over ``aspects`` in the given order, each warm-started from the previous optimum."""
        out: list[IncompleteXResult] = []
        x0 = None
        for t in np.ravel(np.asarray(aspects, dtype=float)):
            r = self.solve(float(t), mu, mu_w, x0=x0)
            st = r.state
            x0 = [max(st.alpha2, math.atan(t) + TOLERANCES.strict), st.P1, st.P2, st.stress_ratio]
            out.append(r)
        return out
