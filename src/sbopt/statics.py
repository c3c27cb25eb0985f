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
expressions; :func:`realize` solves the linear feasibility problem (:mod:`sbopt.lp`) and,
where forces are not unique, returns the balanced forces of least dissipation
(equivalently, least ``sigma_yy``: the energy balance makes the two the same).
:func:`least_norm_forces` picks one point of that set that does not depend on the LP solver: the
one of least Euclidean norm.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable

import numpy as np

from sbopt.configuration import Topology
from sbopt.linear import LinearSystem, is_symbolic
from sbopt.lp import LP
from sbopt.lp import columns_of, first_proof, least_norm
from sbopt.lp import solve as solve_lp
from sbopt.scene import COMPRESSING_WALLS
from sbopt.tolerances import DEFAULT

__all__ = ["ForceLayout", "statics_system", "SlidingStatics", "StaticSolution", "realize", "least_norm_forces",
           "is_determinate", "least_violation"]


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

    vector = bool(K) and (is_symbolic(tangents[0][0]) or is_symbolic(normals[0][0]))
    if vector:
        # CasADi geometry: each formula made for all segments at once (one operation from Python instead of one
        # per segment, each about 13 us with a number in it), with the nodes the scalar formulas below give.
        # Numeric geometry keeps the scalar formulas, whatever mu is: its coefficients then stay numbers
        # wherever they can (a layout whose segments all stick has no mu in them)
        import casadi as ca

        col = ca.vertcat
        mus = mu * ca.DM([float(int(x)) for x in seg_signs])
        neg_nx, neg_ny = -col(*[n[0] for n in normals]), -col(*[n[1] for n in normals])  # -n
        slid_x = neg_nx + mus * col(*[t[0] for t in tangents])  # -n + mu s t
        slid_y = neg_ny + mus * col(*[t[1] for t in tangents])
    for k, (a, b) in enumerate(topo.segments):
        tx, ty = tangents[k][0], tangents[k][1]
        s = int(seg_signs[k])
        if s != 0:
            cx, cy = (slid_x[k], slid_y[k]) if vector else (-normals[k][0] + mu * s * tx, -normals[k][1] + mu * s * ty)
        else:
            cx, cy = (neg_nx[k], neg_ny[k]) if vector else (-normals[k][0], -normals[k][1])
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


class SlidingStatics:
    """The force balance of one layout's mechanisms in which every band segment slides, with frictionless
    walls and numbers (not CasADi): the evaluator's many slip-sign faces of one layout, which differ only
    in the friction directions.

    Made from :func:`statics_system` at every sign +1 and at every sign -1, whose entries sit at the same
    places; a mechanism's system takes each segment's entries from the one of its sign, so its numbers are
    those :func:`statics_system` gives for it (``-n + mu s t`` with ``s = +-1`` is exact either way), and
    the force layout is the same for every such mechanism."""

    def __init__(self, topo: Topology, normals, tangents, contact_lengths, mu, mu_w, sigma_xx):
        K, C = len(topo.segments), len(topo.contacts)
        args = (normals, tangents, contact_lengths)
        self.plus, self.layout = statics_system(topo, *args, np.ones(K, int), np.zeros(C, int), mu, mu_w, sigma_xx,
                                                False)
        self.minus, other = statics_system(topo, *args, -np.ones(K, int), np.zeros(C, int), mu, mu_w, sigma_xx,
                                           False)
        if (other != self.layout or not np.array_equal(self.plus.rows, self.minus.rows)
                or not np.array_equal(self.plus.cols, self.minus.cols)
                or not np.array_equal(self.plus.rhs, self.minus.rhs)):  # pragma: no cover - the builder's contract
            raise RuntimeError("statics: the systems of opposite slip signs differ in structure")
        self._entries = np.flatnonzero(self.plus.cols < K)  # the segments' entries, and their segment
        self._segment = self.plus.cols[self._entries]
        self._plus, self._minus = np.asarray(self.plus.vals, float), np.asarray(self.minus.vals, float)

    def system(self, seg_signs) -> tuple[LinearSystem, ForceLayout]:
        """The balance and force layout of the mechanism with these band slip signs (each +1 or -1)."""
        s = np.asarray(seg_signs)
        vals = self._plus.copy()
        neg = self._entries[s[self._segment] < 0]
        vals[neg] = self._minus[neg]
        return LinearSystem(self.plus.rows, self.plus.cols, vals, self.plus.rhs, self.plus.shape), self.layout


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class StaticSolution:
    """Outcome of :func:`realize`: forces of least ``sigma_yy`` or the least violation."""

    realizable: bool
    forces: np.ndarray | None
    objective: float | None
    violation: float
    status: str
    determinate: bool | None
    #: an infeasible LP's Farkas certificate (:func:`sbopt.lp.proves_infeasible`): HiGHS's, or the one of
    #: ``realize``'s ``certificates`` that proved it; None otherwise
    certificate: np.ndarray | None = field(default=None, repr=False)


def _lp(A: np.ndarray, b: np.ndarray, layout: ForceLayout, force_scale: float,
        system: LinearSystem | None = None) -> LP:
    """The realizability LP in units of ``force_scale``: rows ``A f = b``, then per friction cone
    ``f_T - coef f_N <= const`` and ``-f_T - coef f_N <= const`` (a cone's constant part, the friction a
    lateral wall's given normal force allows, is a force and is scaled too); ``N >= 0`` as column
    bounds; cost: the compressing-wall forces (least ``sigma_yy``). ``system``: the balance ``A`` was
    made from (numeric); the LP then carries its nonzeros column by column (:attr:`sbopt.lp.LP.columns`)."""
    n, m = layout.size, A.shape[0]
    cr, cc, cv, up = [], [], [], []  # the cone rows' entries (row, column, value) and their upper bounds
    for jt, jn, coef, const in layout.cones:
        for sg in (1.0, -1.0):
            k = m + len(up)
            cr.append(k), cc.append(jt), cv.append(sg)
            if jn >= 0:
                cr.append(k), cc.append(jn), cv.append(-float(coef))
            up.append(float(const) / force_scale)
    cr, cc, cv = np.asarray(cr, int), np.asarray(cc, int), np.asarray(cv, float)
    cones = np.zeros((len(up), n))
    np.add.at(cones, (cr - m, cc), cv)
    M = np.vstack([A, cones]) if up else A
    c = np.zeros(n)
    c[layout.n_segments : layout.n_segments + len(layout.comp)] = 1.0
    lower = np.full(n, -np.inf)
    lower[list(layout.nonnegative)] = 0.0
    columns = None
    if isinstance(system, LinearSystem):  # (a stand-in with only matrix() and rhs gets the dense way)
        columns = columns_of(np.concatenate([system.rows, cr]), np.concatenate([system.cols, cc]),
                             np.concatenate([np.asarray(system.vals, float), cv]), M.shape)
    return LP(c, M, np.concatenate([b, np.full(len(up), -np.inf)]), np.concatenate([b, up]), lower,
              np.full(n, np.inf), columns)


def is_determinate(system: LinearSystem, layout: ForceLayout) -> bool:
    """Forces unique: the balance matrix has full column rank (what :func:`realize` reports)."""
    n = layout.size
    return bool(np.linalg.matrix_rank(system.matrix()) == n) if n else True


def realize(system: LinearSystem, layout: ForceLayout, force_scale: float, tol: float = DEFAULT.balance,
            determinacy: bool = True, violation: bool = True,
            certificates: Iterable[np.ndarray] = (), ray: bool = True) -> StaticSolution:
    """Solve the realizability LP: ``A f = b``, ``N >= 0``, friction cones; minimise ``sum N_c``.

    Returns the forces of least compressing-wall force when realizable; otherwise
    the least violation ``min ||A f - b||_1 / force_scale`` under the sign and cone
    conditions. ``force_scale`` (``sigma_xx`` times the box diagonal) makes the
    tolerance ``tol`` (:attr:`sbopt.tolerances.Tolerances.balance`) relative.

    ``determinacy=False`` skips the rank of the balance matrix (``determinate`` is then None;
    :func:`is_determinate` gives it); ``violation=False`` skips the least-violation LP of an
    unrealizable mechanism (``violation`` is then NaN). The evaluator needs both only for the
    mechanism it reports.

    ``certificates``: Farkas certificates of earlier LPs of the same shape (another slip-sign face of
    the layout: a few columns differ). One that proves this LP infeasible
    (:func:`sbopt.lp.proves_infeasible`: no point within ``certificate_gap`` of every row and bound,
    in the LP's units) decides without solving; it comes back as ``certificate``, and so does HiGHS's
    when the LP is solved and infeasible (``ray=False``: not asked of HiGHS, the verdict is the same).
    """
    A = system.matrix()  # dimensionless coefficients; the unknowns are scaled: f = force_scale * x
    b = np.asarray(system.rhs, float) / force_scale
    n = layout.size
    determinate = (bool(np.linalg.matrix_rank(A) == n) if n else True) if determinacy else None
    lp = _lp(A, b, layout, force_scale, system) if n else None
    certificates = list(certificates)
    k = None if lp is None or not certificates else first_proof(lp, certificates)
    proof = None if k is None else certificates[k]
    res = solve_lp(lp, ray=ray) if n and proof is None else None
    if res is not None and res.status == "error":
        raise RuntimeError(f"statics LP: no solver gave an answer ({res.message})")
    status = "optimal" if n == 0 else ("infeasible" if proof is not None else res.status)
    x = np.zeros(0) if n == 0 else (None if res is None else res.x)
    if status == "optimal" and x is not None:
        accepted = _accepted(A, b, x, layout, force_scale, tol, status, determinate)
        if accepted is not None:
            return accepted
    if proof is None and res is not None and res.status == "infeasible":
        proof = res.ray
    least = float("nan") if not violation else least_violation(A, b, layout, force_scale)
    return StaticSolution(False, None, None, least, status, determinate, proof)


def least_norm_forces(system: LinearSystem, layout: ForceLayout, force_scale: float,
                      solution: StaticSolution, tol: float = DEFAULT.balance) -> StaticSolution | None:
    """Of the balanced forces of least ``sigma_yy`` (``solution``, realizable, from :func:`realize`), the
    ones of least Euclidean norm in units of ``force_scale``.

    When the statics is indeterminate the LP has a whole face of optimal forces, and a simplex method
    returns one of its vertices: which one depends on the solver, its options and the order of the
    unknowns. The least-norm point of that face is unique (:func:`sbopt.lp.least_norm`), so forces
    reported, or handed to the NLP as its start, are the same whatever the LP backend. Returns None when
    no backend gives a point that balances to ``tol`` (relative, as in :func:`realize`); the caller
    then keeps ``solution``.
    """
    A = system.matrix()
    b = np.asarray(system.rhs, float) / force_scale
    res = least_norm(_lp(A, b, layout, force_scale), solution.objective / force_scale)
    if res.status != "optimal":
        return None
    return _accepted(A, b, res.x, layout, force_scale, tol, solution.status, solution.determinate)


def _accepted(A: np.ndarray, b: np.ndarray, x: np.ndarray, layout: ForceLayout, force_scale: float, tol: float,
              status: str, determinate: bool | None) -> StaticSolution | None:
    """The realizable solution with forces ``force_scale * x`` when ``x`` balances ``A x = b`` to ``tol``
    with ``N >= -tol`` (the normal forces then clipped to ``N >= 0``), else None: the one acceptance test
    of the LP's vertex (:func:`realize`) and of the least-norm point (:func:`least_norm_forces`)."""
    viol = float(np.max(np.abs(A @ x - b))) if len(b) else 0.0
    nn = list(layout.nonnegative)
    if not (viol <= tol and (not nn or x[nn].min() >= -tol)):  # NaN fails too
        return None
    if nn:
        x[nn] = np.maximum(x[nn], 0.0)
    value = float(np.sum(x[layout.n_segments : layout.n_segments + len(layout.comp)]))
    return StaticSolution(True, x * force_scale, value * force_scale, 0.0, status, determinate)


def least_violation(A: np.ndarray, b: np.ndarray, layout: ForceLayout, force_scale: float = 1.0) -> float:
    """``min ||A g - b||_1`` under the sign and cone conditions (``A``, ``b`` scaled as in :func:`realize`):
    the LP of :func:`_lp` with the balance rows relaxed by residuals ``-r <= A g - b <= r``."""
    base = _lp(A, b, layout, force_scale)
    m, n = A.shape
    k = len(base.row_lower) - m  # cone rows
    I = np.eye(m)
    M = np.block([[A, -I], [A, I], [base.A[m:], np.zeros((k, m))]])
    lp = LP(np.concatenate([np.zeros(n), np.ones(m)]), M,
            np.concatenate([np.full(m, -np.inf), b, base.row_lower[m:]]),
            np.concatenate([b, np.full(m, np.inf), base.row_upper[m:]]),
            np.concatenate([base.col_lower, np.zeros(m)]), np.concatenate([base.col_upper, np.full(m, np.inf)]))
    res = solve_lp(lp)
    return float(res.objective) if res.status == "optimal" else float("inf")
