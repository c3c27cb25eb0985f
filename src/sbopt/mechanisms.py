"""Mechanisms of a layout whose velocities are not unique: the slip-sign patterns.

With free kinematic modes the velocities are ``v = v0 + Z t``. Every band slip and
every wall slip is affine in ``t``; the sign of each fixes the direction of its
friction force, so the statics is linear once the signs are fixed. The hyperplanes
``slip = 0`` cut t-space into faces; :func:`sign_patterns` returns one velocity
field per face (bands slip with a definite sign; wall contacts may also not slip,
which is where static friction acts, e.g. the X with frictional walls).

Within one face the balanced forces do no work on the free modes, so the
dissipation depends only on the face, not on the point chosen in it.

Faces are enumerated depth first, each partial pattern checked by a small LP
(:mod:`sbopt.lp`, HiGHS) that maximises the margin of the strict inequalities. A child whose
new row the parent's optimal point keeps with at least the parent's margin has that point as its
own optimum, so its LP is not run (about a third of the LPs of a ranking's evaluations).

:func:`faces` returns the faces with the margin LP's point of each (every slip of the face at
least that margin away from zero: its signs are the face's) and computes the *central* point, the
one nearest ``v0``, only for the faces asked for (:meth:`Faces.central`, one LP each): the
evaluator needs only the signs of every face and the velocities of the one it reports.
:func:`sign_patterns` is every face's central point.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from sbopt.lp import LP
from sbopt.lp import solve as solve_lp
from sbopt.tolerances import DEFAULT, TINY, Tolerances

__all__ = ["sign_patterns", "faces", "Faces", "slip_signs"]

#: numpy.isclose's default relative tolerance, which the hyperplane comparison has always used.
_ALLCLOSE_RTOL = 1e-5


def _linprog(c, A_ub, b_ub, A_eq, b_eq, bounds):
    """``min c x`` with ``A_ub x <= b_ub``, ``A_eq x = b_eq`` and box ``bounds`` (``None`` for no bound),
    through :func:`sbopt.lp.solve`. Returns ``(x, fun)`` when optimal, else None."""
    n = len(c)
    A_ub = np.zeros((0, n)) if A_ub is None else np.asarray(A_ub, float)
    b_ub = np.zeros(0) if b_ub is None else np.asarray(b_ub, float)
    A_eq = np.zeros((0, n)) if A_eq is None else np.asarray(A_eq, float)
    b_eq = np.zeros(0) if b_eq is None else np.asarray(b_eq, float)
    bnd = np.array([[-np.inf if lo is None else lo, np.inf if hi is None else hi] for lo, hi in bounds], float)
    lp = LP(np.asarray(c, float), np.vstack((A_ub, A_eq)), np.concatenate((np.full(len(b_ub), -np.inf), b_eq)),
            np.concatenate((b_ub, b_eq)), bnd[:, 0].copy(), bnd[:, 1].copy())
    res = solve_lp(lp)
    return (res.x, res.objective) if res.status == "optimal" else None


def _feasible(G, c, signs, bound, scale):
    """Max margin s: sign_i (c_i + G_i t) >= s (sign != 0), c_i + G_i t = 0 (sign = 0)."""
    m = G.shape[1]
    A_ub, b_ub, A_eq, b_eq = [], [], [], []
    for i, s in enumerate(signs):
        if s == 0:
            A_eq.append(np.append(G[i], 0.0))
            b_eq.append(-c[i])
        else:
            A_ub.append(np.append(-s * G[i], 1.0))
            b_ub.append(s * c[i])
    cost = np.zeros(m + 1)
    cost[-1] = -1.0
    res = _linprog(
        cost,
        np.array(A_ub) if A_ub else None,
        np.array(b_ub) if b_ub else None,
        np.array(A_eq) if A_eq else None,
        np.array(b_eq) if b_eq else None,
        [(-bound, bound)] * m + [(None, scale)],
    )
    if res is None:
        return None
    return res[0][:m], -res[1]


class _MarginLP:
    """The margin LP of :func:`_feasible` for a growing prefix of sign choices, kept in one HiGHS model:
    :meth:`push` adds the row of the next choice and solves, warm-started from the last basis (a row
    more is a few dual simplex steps, not a solve from scratch); :meth:`pop` removes it. An answer
    that is neither optimal nor infeasible, or an optimal point that violates its rows, is computed
    again from scratch by :func:`_feasible` (the LP layer, with its own checks and fallback), so
    the verdicts are those of :func:`_feasible`."""

    def __init__(self, G, c, bound, scale):
        import highspy as hp

        from sbopt.lp import _silence_banner

        _silence_banner()
        self.hp, self.G, self.c, self.bound, self.scale = hp, G, c, bound, scale
        m = G.shape[1]
        h = hp.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("log_to_console", False)
        h.setOptionValue("presolve", "off")
        inf = hp.kHighsInf
        lower = np.append(np.full(m, -bound), -inf)
        upper = np.append(np.full(m, bound), scale)
        h.addVars(m + 1, lower, upper)
        h.changeColCost(m, -1.0)
        self.h, self.m, self.signs = h, m, []
        # the rows HiGHS is given, made once: ``-s g_k`` and the margin's column for a strict sign s, ``g_k``
        # for a zero one; and the signs so far as an array (``_holds`` reads them on every answer)
        self._index = (np.arange(m, dtype=np.int32), np.arange(m + 1, dtype=np.int32))
        ones = np.ones((G.shape[0], 1))
        self._rows = {1: np.hstack([-G, ones]), -1: np.hstack([G, ones])}
        self._sg = np.zeros(G.shape[0])
        # the LP layer's feasibility scale: max(1, |finite bounds|)
        self.tol = DEFAULT.lp_feasibility * max(1.0, bound, scale, float(np.max(np.abs(c), initial=0.0)))

    def push(self, s: int, parent=None):
        """Add the row of sign ``s`` for the next hyperplane and return ``(t, margin)`` or None.

        ``parent``: the ``(t, margin)`` of the prefix without this row. When its point keeps the new
        row with at least its margin, it is optimal for the longer prefix too (a row more can only
        lower the largest margin, and that point keeps it), so it is the answer and HiGHS is not run.
        """
        k, m, hp = len(self.signs), self.m, self.hp
        g, ck = self.G[k], self.c[k]
        if s == 0:
            self.h.addRow(-ck, -ck, m, self._index[0], g)
        else:
            self.h.addRow(-hp.kHighsInf, s * ck, m + 1, self._index[1], self._rows[s][k])
        self.signs.append(s)
        self._sg[k] = s
        if parent is not None and s != 0 and s * (ck + float(np.dot(g, parent[0]))) >= parent[1]:
            return parent
        self.h.run()
        st = self.h.getModelStatus()
        if st == hp.HighsModelStatus.kInfeasible:
            return None
        if st == hp.HighsModelStatus.kOptimal:
            x = np.array(self.h.getSolution().col_value, float)
            t, margin = x[:m], x[m]
            if self._holds(t, margin):
                return t, margin
        return _feasible(self.G[: k + 1], self.c[: k + 1], self.signs, self.bound, self.scale)

    def _holds(self, t, margin) -> bool:
        k = len(self.signs)
        if not (math.isfinite(margin) and np.isfinite(t).all()):
            return False
        if not (margin <= self.scale + self.tol and np.abs(t).max(initial=0.0) <= self.bound + self.tol):
            return False
        r = self.c[:k] + self.G[:k] @ t
        sg = self._sg[:k]
        # equalities |r| <= tol; strict rows sign * r - margin >= -tol, i.e. -(sign * r - margin) <= tol
        short = np.where(sg == 0, np.abs(r), -(sg * r - margin))
        return bool(short.max(initial=-np.inf) <= self.tol)

    def pop(self) -> None:
        k = len(self.signs) - 1
        self.h.deleteRows(1, np.array([k], dtype=np.int32))
        self.signs.pop()
        self._sg[k] = 0.0


def _central(G, c, signs, margin, bound):
    """The point of least |t|_1 in the face, with the strict slips at least ``margin``."""
    m = G.shape[1]
    A_ub, b_ub, A_eq, b_eq = [], [], [], []
    for i, s in enumerate(signs):
        row = np.concatenate([G[i], -G[i]])
        if s == 0:
            A_eq.append(row)
            b_eq.append(-c[i])
        else:
            A_ub.append(-s * row)
            b_ub.append(s * c[i] - margin)
    res = _linprog(
        np.ones(2 * m),
        np.array(A_ub) if A_ub else None,
        np.array(b_ub) if b_ub else None,
        np.array(A_eq) if A_eq else None,
        np.array(b_eq) if b_eq else None,
        [(0, bound)] * (2 * m),
    )
    return None if res is None else res[0][:m] - res[0][m:]


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class Faces:
    """The faces of a slip-sign arrangement (:func:`faces`): one sign pattern each, in the order of the
    depth-first enumeration.

    ``points[i]`` is a velocity field inside face ``i`` whose slips keep the face's largest margin (the
    margin LP's optimum); :meth:`slips` gives the slips whose signs are the face's (the rows the free
    modes do not change read at ``v0``). :meth:`central` gives the face's reported velocity field, the
    one nearest ``v0``, whose signs are checked to be the same.
    """

    v0: np.ndarray
    Z: np.ndarray
    points: tuple  # one velocity vector per face
    D: np.ndarray | None = None
    W: np.ndarray | None = None
    zero_tol: float = 0.0
    _free: tuple = (None, None)  # the rows of D and of W that the free modes change
    _G: np.ndarray | None = None  # the distinct hyperplanes, in the enumeration's unit
    _c: np.ndarray | None = None
    _prefixes: tuple = ()  # each face's signs on the distinct hyperplanes
    _optima: tuple = ()  # each face's margin LP optimum (t, margin), in the enumeration's unit
    _scale: float = 1.0
    _bound: float = 1.0
    _unit: float = 1.0  # the enumeration's velocity unit (t = _unit * t')

    def __len__(self) -> int:
        return len(self.points)

    def _slips_at(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = []
        for M, free in zip((self.D, self.W), self._free):
            if M is None:
                out.append(np.zeros(0))
                continue
            x = M @ v
            if free is not None:
                x = np.where(free, x, M @ self.v0)
            out.append(x)
        return out[0], out[1]

    def slips(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """The band slips and wall slips that give face ``i`` its signs: at ``points[i]`` for the rows
        the free modes change, at ``v0`` for the others (which the free modes change by round-off only,
        and a margin point far from ``v0`` could push past the zero tolerance)."""
        return self._slips_at(self.points[i])

    def central(self, i: int) -> np.ndarray:
        """Face ``i``'s point nearest ``v0`` (least ``|t|_1``) whose slips keep half the face's largest
        margin, so velocities stay of the order of the wall velocities (one LP). Where that LP gives no
        answer, or its point's slip signs are not the face's (a face whose largest margin is within
        twice the zero slip), the margin LP's point ``points[i]``; ``v0`` itself without free modes."""
        if self._G is None:
            return self.points[i]
        t_best, margin = self._optima[i]
        t = _central(self._G, self._c, list(self._prefixes[i]), min(margin, self._scale) / 2, self._bound)
        if t is None:
            return self.points[i]
        v = self._unit * (self.v0 / self._unit + self.Z @ t)
        if any(not np.array_equal(slip_signs(a, self.zero_tol), slip_signs(b, self.zero_tol))
               for a, b in zip(self._slips_at(v), self.slips(i))):
            return self.points[i]
        return v


def slip_signs(x: np.ndarray, tol: float) -> np.ndarray:
    """Sign of each slip (-1, 0, +1); a slip of magnitude <= ``tol`` counts as zero."""
    return np.where(np.abs(x) <= tol, 0, np.sign(x)).astype(int)


#: A sampled point proves its face only when every hyperplane is at least this far from it (times the
#: arrangement's scale, and at least this much absolutely; :func:`_surely_more_faces`): far above the
#: margin test of the enumeration (``zero_tol``, 1e-8 of the velocity scale), the LP layer's 1e-9 relative
#: and HiGHS's 1e-7 absolute tolerances, so the enumeration keeps that face.
FACE_PROOF_CLEARANCE = 1e-4
#: :func:`_surely_more_faces` looks around this many vertices of the arrangement (seeded draws of ``d`` of
#: its hyperplanes), at ``FACE_PROOF_AROUND`` points each, ``FACE_PROOF_STEP`` times the scale away in the
#: hyperplanes' own coordinates; then at ``FACE_PROOF_POINTS`` points per radius of ``FACE_PROOF_RADII``.
FACE_PROOF_VERTICES = 400
FACE_PROOF_AROUND = 512
FACE_PROOF_STEP = 1e-3
FACE_PROOF_POINTS = 50000
FACE_PROOF_RADII = (0.5, 2.0, 10.0, 100.0, 900.0)
#: Hyperplane values (points times hyperplanes) per batch of the proof's ball stage: 8 MB an array, about
#: 30 MB with its temporaries.
FACE_PROOF_VALUES = 1_000_000


def _surely_more_faces(G, c, allowed, bound: float, scale: float, max_patterns: int) -> bool:
    """True when at least ``max_patterns`` faces of the arrangement ``G t + c`` (every sign strict) are
    proved by points, so that :func:`faces`' enumeration would end with its "more than" error; False
    proves nothing (the enumeration then decides).

    A point ``t`` inside the enumeration's box (``|t| <= bound``) at which every ``|g_k t + c_k|`` exceeds
    ``FACE_PROOF_CLEARANCE * scale`` lies in the face of its signs, whose margin LP then has at least that
    optimum, as has every prefix of its signs: the enumeration reaches it. Distinct sign vectors are
    distinct faces. The points are seeded (the same every run). Only arrangements that can have that many
    faces are sampled: ``K`` hyperplanes in ``R^d`` make at most ``sum_{i <= d} C(K, i)`` regions
    (Buck's bound), and only where no sign may be zero (frictionless walls: band slips are never zero).
    The points are drawn around vertices of the arrangement first (where 2^d faces meet), then in balls
    about the origin. Measured at 8x8 / 6 (tan(beta) = 0.6, mu = 0.2176): 3 starts have more than 4096
    faces (16 to 24 hyperplanes in 7 dimensions); all 3 are proved around 91 to 181 vertices in about
    0.01 s each, against 0.7 to 1.7 s of enumeration (the balls alone proved 2, in 0.1 s each). The gate
    uses the rank of the hyperplanes' normals (Buck's bound holds in their span), so that parallel or
    coincident hyperplanes do not open it; a proof that fails costs about 0.1 s at 16 hyperplanes in 7
    dimensions and up to about 1 s at 200 in 20, and stops early when a radius finds no new face."""
    if any(0 in a for a in allowed):
        return False
    K, d = G.shape
    r = int(np.linalg.matrix_rank(G))  # the arrangement is one in R^r times a flat factor
    if sum(math.comb(K, i) for i in range(min(r, K) + 1)) < max_patterns:
        return False
    rng = np.random.default_rng(0)
    clearance = FACE_PROOF_CLEARANCE * max(scale, 1.0)  # and never below 1e-4: HiGHS's tolerances are 1e-7
    seen: set[bytes] = set()

    def proved(points) -> bool:
        points = points[np.max(np.abs(points), axis=1) <= bound]
        val = points @ G.T + c
        ok = np.min(np.abs(val), axis=1) > clearance
        seen.update(map(bytes, np.packbits(val[ok] > 0, axis=1)))
        return len(seen) >= max_patterns

    # around vertices: d hyperplanes through a point cut its neighbourhood into 2^d faces, one per sign
    # vector of those d, reached by stepping to G_S t = w for w of those signs (the other hyperplanes
    # may cut them further; only the clearance test decides what counts)
    if d <= K:
        for _ in range(FACE_PROOF_VERTICES):
            S = rng.choice(K, size=d, replace=False)
            GS = G[S]
            if np.linalg.cond(GS) > 1.0 / FACE_PROOF_CLEARANCE**2:
                continue
            vertex = np.linalg.solve(GS, -c[S])
            w = rng.choice([-1.0, 1.0], size=(FACE_PROOF_AROUND, d)) * rng.uniform(0.3, 1.0, (FACE_PROOF_AROUND, d))
            if proved(vertex + FACE_PROOF_STEP * scale * np.linalg.solve(GS, w.T).T):
                return True
    batch = max(1, min(FACE_PROOF_POINTS, FACE_PROOF_VALUES // K))  # at most FACE_PROOF_VALUES values at once
    for radius in FACE_PROOF_RADII:
        before = len(seen)
        for start in range(0, FACE_PROOF_POINTS, batch):
            n = min(batch, FACE_PROOF_POINTS - start)
            u = rng.standard_normal((n, d))
            u *= (radius * scale / np.linalg.norm(u, axis=1))[:, None] * rng.random((n, 1)) ** (1.0 / d)
            if proved(u):
                return True
        if len(seen) == before:  # a whole radius found no new face: give up (time only; the enumeration decides)
            return False
    return False


def faces(v0, Z, D, W, zero_tol: float, max_patterns: int = 4096, tolerances: Tolerances = DEFAULT) -> Faces:
    """The faces of the slip-sign arrangement of ``v = v0 + Z t`` (arguments as :func:`sign_patterns`),
    each with the margin LP's point; the central points are computed on demand (:class:`Faces`)."""
    v0 = np.asarray(v0, float)
    D, W = np.asarray(D, float), np.asarray(W, float)
    if Z.shape[1] == 0:
        return Faces(v0, Z, (v0,), D, W, zero_tol)
    # velocities far from 1 (a box 1e-150 wide) are enumerated in a unit of their own, a power of two
    # (exact): the hyperplanes' offsets are compared, and HiGHS works, with absolute tolerances
    unit = _unit_of(zero_tol, tolerances.slip_sign)
    v0_user, zero_user, v0, zero_tol = v0, zero_tol, v0 / unit, zero_tol / unit
    rows, allowed, free = [], [], []
    for M, options in ((D, (1, -1)), (W, (1, 0, -1))):
        G = M @ Z
        c = M @ v0
        mask = np.zeros(M.shape[0], bool)
        for i in range(M.shape[0]):
            if np.linalg.norm(G[i]) > tolerances.roundoff * max(1.0, np.linalg.norm(M[i])):
                rows.append((G[i], c[i]))
                allowed.append(options)
                mask[i] = True
        free.append(mask)
    if not rows:
        return Faces(v0_user, Z, (v0_user,), D, W, zero_user)
    # identical hyperplanes (the segments of one straight band often share their slip) are one
    # hyperplane; proportional ones with the opposite orientation too
    G, c, allowed = _distinct_hyperplanes(rows, allowed, tolerances.hyperplane)
    scale = max(zero_tol * 1e9, np.max(np.abs(c)), TINY)
    bound = 1e3 * scale
    too_many = RuntimeError(f"more than {max_patterns} slip-sign patterns: the layout has too many free "
                            "velocity modes")
    if _surely_more_faces(G, c, allowed, bound, scale, max_patterns):
        raise too_many
    leaves: list[tuple[list[int], tuple]] = []  # (pattern, its margin LP's point and margin)
    margin_lp = _MarginLP(G, c, bound, scale)

    def dfs(prefix: list[int], r, strict: bool) -> None:
        # ``r`` is the margin LP of ``prefix``, solved by the caller when it checked the prefix;
        # ``strict``: some sign of ``prefix`` is not zero
        if len(leaves) >= max_patterns:
            return
        k = len(prefix)
        if k == len(allowed):
            leaves.append((list(prefix), r))
            return
        for s in allowed[k]:
            rt = margin_lp.push(s, r)  # the margin LP of prefix + [s] (as _feasible would solve it)
            try:
                if rt is None:
                    continue
                if (strict or s != 0) and rt[1] <= zero_tol:
                    continue
                prefix.append(s)
                try:
                    dfs(prefix, rt, strict or s != 0)
                finally:
                    prefix.pop()
            finally:
                margin_lp.pop()

    dfs([], None, False)
    if len(leaves) >= max_patterns:
        raise too_many
    if not leaves:
        return Faces(v0_user, Z, (v0_user,), D, W, zero_user)
    return Faces(v0_user, Z, tuple(unit * (v0 + Z @ r[0]) for _, r in leaves), D=D, W=W, zero_tol=zero_user,
                 _free=tuple(free), _G=G, _c=c, _prefixes=tuple(tuple(p) for p, _ in leaves),
                 _optima=tuple(r for _, r in leaves), _scale=float(scale), _bound=float(bound), _unit=unit)


#: Velocity scales within this factor of 1 (either way) are enumerated as they are (:func:`_unit_of`).
ORDINARY_SCALE = 1e6


def _unit_of(zero_tol: float, slip_sign: float = DEFAULT.slip_sign) -> float:
    """1 for the velocity scales of ordinary boxes, within :data:`ORDINARY_SCALE` of 1 either way (the
    zero slip ``zero_tol`` is ``slip_sign`` times that scale), else the power of two nearest that scale."""
    v = float(zero_tol) / float(slip_sign)
    if not np.isfinite(v) or v <= 0.0 or 1.0 / ORDINARY_SCALE <= v <= ORDINARY_SCALE:
        return 1.0
    return math.ldexp(1.0, int(np.clip(round(math.log2(v)), -1000, 1000)))


def sign_patterns(v0, Z, D, W, zero_tol: float, max_patterns: int = 4096,
                  tolerances: Tolerances = DEFAULT) -> list[np.ndarray]:
    """One velocity field per face of the slip-sign arrangement: every face's central point (:func:`faces`).

    Parameters
    ----------
    v0, Z : particular solution and null-space basis of the kinematics.
    D, W : band-slip and wall-slip operators (rows); ``W`` may have no rows.
    zero_tol : a slip below this is zero (velocity units).
    max_patterns : more faces than this raise ``RuntimeError`` (after the margin LPs, before any
        central point is computed).
    tolerances : ``roundoff`` (a row the free modes do not change, relative to its norm) and
        ``hyperplane`` (two slip hyperplanes that are one).

    Returns
    -------
    list of velocity vectors ``v0 + Z t``, one per face (just ``[v0]`` without free modes);
    the point of each face is the one nearest ``v0`` (least ``|t|_1``) whose slips keep half
    the face's largest margin, so velocities stay of the order of the wall velocities.

    Examples
    --------
    One free mode, one band whose slip is ``t``: two faces, slip > 0 and slip < 0.

    >>> vs = sign_patterns(np.zeros(1), np.eye(1), np.eye(1), np.zeros((0, 1)), 1e-12)
    >>> sorted(float(np.sign(v[0])) for v in vs)
    [-1.0, 1.0]
    """
    fs = faces(v0, Z, D, W, zero_tol, max_patterns, tolerances)
    return [fs.central(i) for i in range(len(fs))]


def _distinct_hyperplanes(rows, allowed, hyp: float):
    """The distinct hyperplanes among ``rows`` (``(g, c)``: ``c + g t = 0``), normalised, each with the
    sign options of all the rows that are it, in the order of first appearance.

    Two rows are one hyperplane when their normalised ``(g, c)`` agree, with the same or the opposite
    orientation: ``g`` as by ``numpy.allclose(atol=hyp)`` and ``c`` to ``hyp`` relative. A row joins
    the first earlier hyperplane it matches, with its own orientation tried first.
    """
    uniq_g: list[np.ndarray] = []
    uniq_c: list[float] = []
    uniq_allowed: list[tuple] = []
    for (g, c0), opts in zip(rows, allowed):
        scale_ = np.linalg.norm(g)
        gn, cn = g / scale_, c0 / scale_
        j_match, sgn_match = None, 0.0
        if uniq_g:
            H = np.asarray(uniq_g)
            d = np.asarray(uniq_c)
            tol_c = hyp * np.maximum(1.0, np.abs(d))
            # row by row numpy.allclose (all of isclose, its default rtol), for all earlier hyperplanes at once;
            # isclose's own test written out (the same numbers for finite ones, without its checks for inf)
            near = hyp + _ALLCLOSE_RTOL * np.abs(H)
            ok = {sgn: np.all(np.abs(sgn * gn - H) <= near, axis=1) & (np.abs(sgn * cn - d) <= tol_c)
                  for sgn in (1.0, -1.0)}
            hits = np.flatnonzero(ok[1.0] | ok[-1.0])
            if hits.size:
                j_match = int(hits[0])
                sgn_match = 1.0 if ok[1.0][j_match] else -1.0
        if j_match is None:
            uniq_g.append(gn)
            uniq_c.append(cn)
            uniq_allowed.append(opts)
        else:
            merged = tuple(o for o in uniq_allowed[j_match] if sgn_match * o in opts)
            uniq_allowed[j_match] = merged or uniq_allowed[j_match]
    return np.array(uniq_g), np.array(uniq_c), uniq_allowed
