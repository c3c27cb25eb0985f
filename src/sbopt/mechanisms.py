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
(scipy's HiGHS, called as ``linprog(method="highs")`` calls it: :func:`_linprog`) that maximises
the margin of the strict inequalities.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sign_patterns"]

_HIGHS_OPTIONS = None


def _highs_options():
    """The options ``linprog(method="highs")`` passes to HiGHS (scipy 1.17 ``_linprog_highs``: presolve
    on, no debug output, no log, dual simplex strategy), built once."""
    global _HIGHS_OPTIONS
    if _HIGHS_OPTIONS is None:
        import scipy.optimize._highspy._core as _h

        opts = _h.HighsOptions()
        opts.presolve = "on"
        opts.highs_debug_level = _h.HighsDebugLevel.kHighsDebugLevelNone
        opts.log_to_console = False
        opts.output_flag = False
        opts.simplex_strategy = _h.simplex_constants.SimplexStrategy.kSimplexStrategyDual
        _HIGHS_OPTIONS = opts
    return _HIGHS_OPTIONS


def _linprog(c, A_ub, b_ub, A_eq, b_eq, bounds):
    """``scipy.optimize.linprog(c, A_ub, b_ub, A_eq, b_eq, bounds, method="highs")`` without its per-call
    overhead (input cleaning, option checks, dual bookkeeping): the same model (rows ``A_ub`` then
    ``A_eq``, infinities as ``kHighsInf``) and the same options go to scipy's own HiGHS, and the solution
    passes the same validity check (``_check_result``). Returns ``(x, fun)`` where linprog's status is 0,
    else None. A test compares it with linprog on the enumeration's LPs."""
    import scipy.optimize._highspy._core as _h
    from scipy.optimize._linprog_util import _check_result
    from scipy.sparse import csc_array

    n = len(c)
    A_ub = np.zeros((0, n)) if A_ub is None else np.asarray(A_ub, float)
    b_ub = np.zeros(0) if b_ub is None else np.asarray(b_ub, float)
    A_eq = np.zeros((0, n)) if A_eq is None else np.asarray(A_eq, float)
    b_eq = np.zeros(0) if b_eq is None else np.asarray(b_eq, float)
    bnd = np.array([[-np.inf if lo is None else lo, np.inf if hi is None else hi] for lo, hi in bounds], float)
    lb, ub = bnd.T.copy()
    lhs = np.concatenate((-np.ones_like(b_ub) * np.inf, b_eq))
    rhs = np.concatenate((b_ub, b_eq))
    A = csc_array(np.vstack((A_ub, A_eq)))
    for x in (lhs, rhs, lb, ub):
        infs = np.isinf(x)
        x[infs] = np.sign(x[infs]) * _h.kHighsInf
    lp = _h.HighsLp()
    lp.num_col_, lp.num_row_ = n, len(rhs)
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = n, len(rhs)
    lp.a_matrix_.format_ = _h.MatrixFormat.kColwise
    lp.col_cost_, lp.col_lower_, lp.col_upper_ = np.asarray(c, float), lb, ub
    lp.row_lower_, lp.row_upper_ = lhs, rhs
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = A.indptr, A.indices, A.data
    highs = _h._Highs()
    if highs.passOptions(_highs_options()) == _h.HighsStatus.kError:  # pragma: no cover
        return None
    if highs.passModel(lp) == _h.HighsStatus.kError or highs.run() == _h.HighsStatus.kError:  # pragma: no cover
        return None
    if highs.getModelStatus() != _h.HighsModelStatus.kOptimal:
        return None
    sol = highs.getSolution()
    x = np.array(sol.col_value)
    fun = highs.getInfo().objective_function_value
    slack = rhs - sol.row_value
    status, _ = _check_result(x, fun, 0, np.array(slack[: len(b_ub)]), np.array(slack[len(b_ub):]), bnd, 1e-9,
                              "", None)
    return (x, fun) if status == 0 else None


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


def sign_patterns(v0, Z, D, W, zero_tol: float, max_patterns: int = 4096) -> list[np.ndarray]:
    """One velocity field per face of the slip-sign arrangement.

    Parameters
    ----------
    v0, Z : particular solution and null-space basis of the kinematics.
    D, W : band-slip and wall-slip operators (rows); ``W`` may have no rows.
    zero_tol : a slip below this is zero (velocity units).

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
    v0 = np.asarray(v0, float)
    if Z.shape[1] == 0:
        return [v0]
    rows, allowed = [], []
    for M, options in ((D, (1, -1)), (W, (1, 0, -1))):
        if M.shape[0] == 0:
            continue
        G = M @ Z
        c = M @ v0
        for i in range(M.shape[0]):
            if np.linalg.norm(G[i]) > 1e-12 * max(1.0, np.linalg.norm(M[i])):
                rows.append((G[i], c[i]))
                allowed.append(options)
    if not rows:
        return [v0]
    # identical hyperplanes (the segments of one straight band often share their slip) are one
    # hyperplane; proportional ones with the opposite orientation too
    uniq, uniq_allowed = [], []
    for (g, c0), opts in zip(rows, allowed):
        scale_ = np.linalg.norm(g)
        gn, cn = g / scale_, c0 / scale_
        for j, (h, d) in enumerate(uniq):
            for sgn in (1.0, -1.0):
                if np.allclose(sgn * gn, h, atol=1e-10) and abs(sgn * cn - d) <= 1e-10 * max(1.0, abs(d)):
                    uniq_allowed[j] = tuple(o for o in uniq_allowed[j] if sgn * o in opts) or uniq_allowed[j]
                    break
            else:
                continue
            break
        else:
            uniq.append((gn, cn))
            uniq_allowed.append(opts)
    allowed = uniq_allowed
    rows = uniq
    G = np.array([r[0] for r in rows])
    c = np.array([r[1] for r in rows])
    scale = max(zero_tol * 1e9, np.max(np.abs(c)), 1e-300)
    bound = 1e3 * scale
    out: list[np.ndarray] = []

    def dfs(prefix: list[int], r) -> None:
        # ``r`` is the margin LP of ``prefix``, solved by the caller when it checked the prefix
        if len(out) >= max_patterns:
            return
        k = len(prefix)
        if k == len(rows):
            t = _central(G, c, prefix, min(r[1], scale) / 2, bound)
            out.append(v0 + Z @ (r[0] if t is None else t))
            return
        for s in allowed[k]:
            trial = prefix + [s]
            rt = _feasible(G[: k + 1], c[: k + 1], trial, bound, scale)
            if rt is None:
                continue
            strict = any(x != 0 for x in trial)
            if strict and rt[1] <= zero_tol:
                continue
            dfs(trial, rt)

    dfs([], None)
    if len(out) >= max_patterns:
        raise RuntimeError(
            f"more than {max_patterns} slip-sign patterns: the layout has too many free velocity modes"
        )
    return out or [v0]
