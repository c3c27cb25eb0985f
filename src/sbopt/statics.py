"""Statics of a layout: the force balance of every domain, and its realizability LP.

Unknown forces ``f`` (conventions, "Statics"):

* ``N_k >= 0`` the normal force on band segment ``k``. On domain ``a`` (right of
  the segment) it acts as ``N_k (-n + mu s_k t)``, on ``b`` as the opposite, where
  ``s_k`` is the sign of the slip ``dv_k = (v_b - v_a) . t``: Coulomb friction
  ``mu N_k`` opposing the relative slip. A segment that does not slip
  (``s_k = 0``) carries static friction ``T t`` with ``|T| <= mu N_k`` instead.
* ``N_c >= 0`` the normal force of a compressing wall on each domain touching it.
* Static friction ``T_c`` on wall contacts that do not slip (``|T_c| <= mu_w N_c``);
  slipping contacts carry ``mu_w N_c`` opposing the slip. None of these exist when
  ``mu_w = 0``: the model only has what the scene needs.

Confining walls press with the prescribed ``sigma_xx`` times the contact length.

:func:`statics_system` assembles the balance once for numbers or CasADi
expressions; :func:`realize` solves the linear feasibility problem with cvxpy and,
where forces are not unique, returns the balanced forces of least dissipation
(equivalently, least ``sigma_yy``: the energy balance makes the two the same).
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from sbopt.configuration import Topology
from sbopt.linear import LinearSystem
from sbopt.scene import COMPRESSING_WALLS

__all__ = ["ForceLayout", "statics_system", "StaticSolution", "realize", "is_determinate", "least_violation",
           "LP_SOLVER"]

def _silence_highs_banner() -> None:
    """HiGHS prints a copyright banner on stdout when its first instance is made; make it
    once with stdout pointed at /dev/null, so that the JSON the CLI prints stays clean."""
    import os
    import sys

    try:
        import highspy
    except ImportError:  # pragma: no cover
        return
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)


_silence_highs_banner()

#: cvxpy solver for the realizability LP (HiGHS: exact simplex/IPM answers for small LPs, fast).
LP_SOLVER = "HIGHS"


@dataclass(frozen=True)
class ForceLayout:
    """Where each unknown force sits in ``f``.

    ``f = [N_0 .. N_{K-1}, N_c for c in comp, T for s in static]``; ``static`` names
    what each friction variable belongs to (``("segment", k)`` or ``("contact", c)``)
    and ``cones`` holds ``(i_T, i_N, coef, const)``: ``|f[i_T]| <= coef f[i_N] + const``.
    """

    n_segments: int
    comp: tuple[int, ...]
    static: tuple[tuple[str, int], ...]
    cones: tuple[tuple[int, int, object, object], ...]

    @property
    def size(self) -> int:
        return self.n_segments + len(self.comp) + len(self.static)

    @property
    def nonnegative(self) -> tuple[int, ...]:
        return tuple(range(self.n_segments + len(self.comp)))

    def comp_index(self, c: int) -> int:
        return self.n_segments + self.comp.index(c)


def statics_system(
    topo: Topology,
    normals,
    tangents,
    contact_lengths,
    seg_signs,
    contact_signs,
    mu,
    mu_w,
    sigma_xx,
    wall_friction: bool,
) -> tuple[LinearSystem, ForceLayout]:
    """Force balance ``A f = b`` (rows ``2d, 2d+1`` for domain ``d``) and the force layout.

    Geometry and ``mu``, ``mu_w``, ``sigma_xx`` may be CasADi expressions; the sign
    vectors are integers fixed by the mechanism (or the family's topology).
    ``wall_friction=False`` leaves out every wall-friction term and variable.
    """
    K = len(topo.segments)
    comp = tuple(c for c, (_, w) in enumerate(topo.contacts) if w in COMPRESSING_WALLS)
    static: list[tuple[str, int]] = []
    cones: list[tuple[int, int, object, object]] = []
    entries: list[tuple[int, int, object]] = []
    rhs: list[object] = [0.0] * (2 * topo.n_domains)
    n_base = K + len(comp)

    def new_static(kind: str, idx: int) -> int:
        static.append((kind, idx))
        return n_base + len(static) - 1

    for k, (a, b) in enumerate(topo.segments):
        nx_, ny_ = normals[k][0], normals[k][1]
        tx, ty = tangents[k][0], tangents[k][1]
        s = int(seg_signs[k])
        if s != 0:
            cx, cy = -nx_ + mu * s * tx, -ny_ + mu * s * ty
        else:
            cx, cy = -nx_, -ny_
            j = new_static("segment", k)
            entries += [(2 * a, j, tx), (2 * a + 1, j, ty), (2 * b, j, -tx), (2 * b + 1, j, -ty)]
            cones.append((j, k, mu, 0.0))
        entries += [(2 * a, k, cx), (2 * a + 1, k, cy), (2 * b, k, -cx), (2 * b + 1, k, -cy)]

    for c, (d, wall) in enumerate(topo.contacts):
        s = int(contact_signs[c]) if wall_friction else 0
        if wall in COMPRESSING_WALLS:
            j = n_base - len(comp) + comp.index(c)
            entries.append((2 * d + 1, j, 1.0 if wall == "bottom" else -1.0))
            if wall_friction:
                if s != 0:
                    entries.append((2 * d, j, -mu_w * s))
                else:
                    jt = new_static("contact", c)
                    entries.append((2 * d, jt, 1.0))
                    cones.append((jt, j, mu_w, 0.0))
        else:
            F = sigma_xx * contact_lengths[c]
            rhs[2 * d] = rhs[2 * d] - (F if wall == "left" else -F)
            if wall_friction:
                if s != 0:
                    rhs[2 * d + 1] = rhs[2 * d + 1] + mu_w * s * F
                else:
                    jt = new_static("contact", c)
                    entries.append((2 * d + 1, jt, 1.0))
                    cones.append((jt, -1, 0.0, mu_w * F))
    layout = ForceLayout(K, comp, tuple(static), tuple(cones))
    return LinearSystem.from_entries(entries, rhs, (2 * topo.n_domains, layout.size)), layout


@dataclass(frozen=True)
class StaticSolution:
    """Outcome of :func:`realize`: forces of least ``sigma_yy`` or the least violation."""

    realizable: bool
    forces: np.ndarray | None
    objective: float | None
    violation: float
    status: str
    determinate: bool | None


def _cone_constraints(f, layout: ForceLayout, force_scale: float = 1.0):
    """Signs and friction cones for unknowns ``f`` in units of ``force_scale`` (a cone's constant
    part, the friction a lateral wall's given normal force allows, is a force and is scaled too)."""
    cons = []
    if layout.nonnegative:
        cons.append(f[list(layout.nonnegative)] >= 0)
    for jt, jn, coef, const in layout.cones:
        bound = float(const) / force_scale + (float(coef) * f[jn] if jn >= 0 else 0.0)
        cons += [f[jt] <= bound, -f[jt] <= bound]
    return cons


def _solve(prob) -> None:
    """HiGHS, then Clarabel. HiGHS can end with status UNKNOWN on a badly scaled LP, which cvxpy
    reports as ``ValueError: Cannot unpack invalid solution`` (not a ``SolverError``); that must not
    escape as an unexplained crash of a whole ranking, nor be read as "not realizable". If both
    solvers fail, a RuntimeError says so (the NLP driver then counts the family as failed)."""
    errors = []
    for solver in (LP_SOLVER, "CLARABEL"):
        try:
            prob.solve(solver=solver)
            return
        except (cp.error.SolverError, ValueError) as exc:
            errors.append(f"{solver}: {str(exc).splitlines()[0][:120]}")
    raise RuntimeError("statics LP: no solver gave an answer (" + "; ".join(errors) + ")")


def _highs_data(A: np.ndarray, b: np.ndarray, layout: ForceLayout, force_scale: float = 1.0):
    """The realizability LP exactly as cvxpy hands it to HiGHS (``cvxpy.reductions.solvers.
    conic_solvers.highs_conif``): cost ``c``; rows ``A f = b`` first, then ``-f_i <= 0`` for the
    nonnegative forces, then ``f_T - coef f_N <= const`` and ``-f_T - coef f_N <= const`` per cone, in
    the order of :func:`_cone_constraints`; all columns free. A test compares it with cvxpy's
    ``get_problem_data`` entry by entry, so HiGHS sees the same model either way."""
    import scipy.sparse as sp

    n = layout.size
    rows, cols, vals, ub = [], [], [], []
    r = 0
    for i in layout.nonnegative:
        rows.append(r), cols.append(i), vals.append(-1.0), ub.append(0.0)
        r += 1
    for jt, jn, coef, const in layout.cones:
        for sg in (1.0, -1.0):
            rows.append(r), cols.append(jt), vals.append(sg)
            if jn >= 0:
                rows.append(r), cols.append(jn), vals.append(-float(coef))
            ub.append(float(const) / force_scale)
            r += 1
    G = sp.csc_matrix((vals, (rows, cols)), shape=(r, n))
    M = sp.vstack([sp.csc_matrix(A), G]).tocsc()
    M.eliminate_zeros()
    M.sort_indices()
    c = np.zeros(n)
    c[layout.n_segments : layout.n_segments + len(layout.comp)] = 1.0
    return c, M, np.concatenate([b, np.asarray(ub, float)]), len(b)


def _highs_direct(A: np.ndarray, b: np.ndarray, layout: ForceLayout, force_scale: float = 1.0):
    """Solve the realizability LP with highspy on :func:`_highs_data`, as cvxpy would (same model,
    default options, console log off) but without cvxpy's canonicalisation. Returns ``(status, x,
    objective)`` with status ``"optimal"`` or ``"infeasible"``, or None for any other outcome
    (the caller then takes the cvxpy route, with its Clarabel fallback)."""
    import highspy as hp

    c, M, u, n_eq = _highs_data(A, b, layout, force_scale)
    inf = hp.kHighsInf
    model = hp.HighsModel()
    lp = model.lp_
    lp.num_col_, lp.num_row_ = M.shape[1], M.shape[0]
    lp.offset_ = 0
    lp.col_cost_ = c
    lp.row_lower_ = np.concatenate([u[:n_eq], -inf * np.ones(M.shape[0] - n_eq)])
    lp.row_upper_ = u
    lp.a_matrix_.format_ = hp.MatrixFormat.kColwise
    lp.a_matrix_.start_ = M.indptr
    lp.a_matrix_.index_ = M.indices
    lp.a_matrix_.value_ = M.data
    lp.col_lower_ = np.full(M.shape[1], -inf)
    lp.col_upper_ = np.full(M.shape[1], inf)
    solver = hp.Highs()
    solver.setOptionValue("log_to_console", False)
    solver.passModel(model)
    try:
        solver.run()
    except ValueError:  # pragma: no cover - cvxpy turns this into a SolverError
        return None
    status = solver.getModelStatus().name
    if status == "kOptimal":
        x = np.array(solver.getSolution().col_value)
        # cvxpy's problem value is its objective evaluated at the solution: sum_c N_c
        return "optimal", x, float(np.sum(x[layout.n_segments : layout.n_segments + len(layout.comp)]))
    if status == "kInfeasible":
        return "infeasible", None, None
    return None


def is_determinate(system: LinearSystem, layout: ForceLayout) -> bool:
    """Forces unique: the balance matrix has full column rank (what :func:`realize` reports)."""
    n = layout.size
    return bool(np.linalg.matrix_rank(system.matrix()) == n) if n else True


def realize(system: LinearSystem, layout: ForceLayout, force_scale: float, tol: float = 1e-8,
            determinacy: bool = True, violation: bool = True) -> StaticSolution:
    """Solve the realizability LP: ``A f = b``, ``N >= 0``, friction cones; minimise ``sum N_c``.

    Returns the forces of least compressing-wall force when realizable; otherwise
    the least violation ``min ||A f - b||_1 / force_scale`` under the sign and cone
    conditions. ``force_scale`` (``sigma_xx`` times the box diagonal) makes the
    tolerances relative.

    ``determinacy=False`` skips the rank of the balance matrix (``determinate`` is then None;
    :func:`is_determinate` gives it); ``violation=False`` skips the least-violation LP of an
    unrealizable mechanism (``violation`` is then NaN). The evaluator needs both only for the
    mechanism it reports.
    """
    A = system.matrix()  # dimensionless coefficients; the unknowns are scaled: f = force_scale * x
    b = np.asarray(system.rhs, float) / force_scale
    n = layout.size
    determinate = (bool(np.linalg.matrix_rank(A) == n) if n else True) if determinacy else None
    direct = _highs_direct(A, b, layout, force_scale) if n else None
    if direct is not None:
        status, x, value = direct
    else:
        f = cp.Variable(n)
        cons = _cone_constraints(f, layout, force_scale)
        comp = [layout.n_segments + i for i in range(len(layout.comp))]
        obj = cp.sum(f[comp]) if comp else cp.Constant(0.0)
        prob = cp.Problem(cp.Minimize(obj), cons + [A @ f == b])
        _solve(prob)
        status = prob.status
        x = np.asarray(f.value, float) if prob.status == cp.OPTIMAL and f.value is not None else None
        value = prob.value
    if status == cp.OPTIMAL and x is not None:
        viol = float(np.max(np.abs(A @ x - b))) if len(b) else 0.0
        nn = list(layout.nonnegative)
        if viol <= tol and (not nn or x[nn].min() >= -tol):
            if nn:
                x[nn] = np.maximum(x[nn], 0.0)
            return StaticSolution(True, x * force_scale, float(value) * force_scale, 0.0, status, determinate)
    if not violation:
        return StaticSolution(False, None, None, float("nan"), status, determinate)
    return StaticSolution(False, None, None, least_violation(A, b, layout, force_scale), status, determinate)


def least_violation(A: np.ndarray, b: np.ndarray, layout: ForceLayout, force_scale: float = 1.0) -> float:
    """``min ||A g - b||_1`` under the sign and cone conditions (``A``, ``b`` scaled as in :func:`realize`)."""
    g = cp.Variable(layout.size)
    prob2 = cp.Problem(cp.Minimize(cp.norm1(A @ g - b)), _cone_constraints(g, layout, force_scale))
    _solve(prob2)
    return float(prob2.value) if prob2.value is not None else float("inf")
