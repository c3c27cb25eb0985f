"""The LP layer (:mod:`sbopt.lp`): reference LPs kept as data, replayed against every backend.

The LPs in ``tests/data/reference_lps.npz`` are ones sbopt really solves (realizability LPs of
slip-sign patterns, margin LPs of the enumeration; written by ``benchmarks/make_lp_store.py``).
SECOND METHOD for every one: ``scipy.optimize.linprog(method="highs-ipm")``, an interior-point
solve independent of both backends' code paths. Answers are compared to a tolerance, never bit
for bit.
"""

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from sbopt import lp as lpmod

DATA = Path(__file__).parent / "data" / "reference_lps.npz"


def _stored():
    d = np.load(DATA)
    return [lpmod.LP.from_npz({k: d[f"{i}_{k}"] for k in ("c", "A", "row_lower", "row_upper", "col_lower",
                                                           "col_upper")}) for i in range(int(d["n"]))]


def _linprog(lp):
    m, n = lp.shape
    ub_rows = np.isfinite(lp.row_upper) & (lp.row_lower != lp.row_upper)
    lb_rows = np.isfinite(lp.row_lower) & (lp.row_lower != lp.row_upper)
    eq = lp.row_lower == lp.row_upper
    A_ub = np.vstack([lp.A[ub_rows], -lp.A[lb_rows]])
    b_ub = np.concatenate([lp.row_upper[ub_rows], -lp.row_lower[lb_rows]])
    bounds = [(None if np.isneginf(a) else a, None if np.isposinf(b) else b) for a, b in zip(lp.col_lower, lp.col_upper)]
    return linprog(lp.c, A_ub=A_ub if len(b_ub) else None, b_ub=b_ub if len(b_ub) else None,
                   A_eq=lp.A[eq] if eq.any() else None, b_eq=lp.row_lower[eq] if eq.any() else None,
                   bounds=bounds, method="highs-ipm")


@pytest.mark.parametrize("backend", sorted(lpmod.BACKENDS))
def test_reference_lps_on_every_backend(backend):
    lps = _stored()
    assert len(lps) > 50
    n_opt = n_inf = 0
    for lp in lps:
        ref = _linprog(lp)
        res = lpmod.solve(lp, backends=(backend,))
        if ref.status == 2:
            assert res.status == "infeasible"
            n_inf += 1
        else:
            assert ref.status == 0 and res.status == "optimal"
            scale = max(1.0, abs(ref.fun))
            assert abs(res.objective - ref.fun) <= 1e-6 * scale
            assert lp.violation(res.x) <= lpmod.BACKENDS[backend].feas_tol * 10 * max(1.0, np.abs(lp.row_upper[np.isfinite(lp.row_upper)]).max(initial=1.0))
            n_opt += 1
    assert n_opt > 10 and n_inf > 5  # both outcomes are covered


def test_an_optimal_point_that_violates_the_lp_is_not_accepted(monkeypatch):
    """A backend whose 'optimal' point breaks a row is passed over for the next one (derivation: x = 0
    violates x0 + 2 x1 >= 2 by 2)."""
    lp = lpmod.LP(np.ones(2), np.array([[1.0, 2.0]]), np.array([2.0]), np.array([np.inf]), np.zeros(2),
                  np.full(2, np.inf))
    monkeypatch.setitem(lpmod._SOLVE, "highs", lambda lp: lpmod.LPResult("optimal", np.zeros(2), 0.0, "highs"))
    res = lpmod.solve(lp)
    assert res.backend == "clarabel" and abs(res.objective - 1.0) < 1e-7
    bad = lpmod.solve(lp, backends=("highs",))
    assert bad.status == "error" and "violates" in bad.message


def test_unknown_backend_is_refused():
    lp = lpmod.LP(np.ones(1), np.zeros((0, 1)), np.zeros(0), np.zeros(0), np.zeros(1), np.ones(1))
    with pytest.raises(ValueError, match="unknown LP backend"):
        lpmod.solve(lp, backends=("glpk",))


def test_importing_the_evaluator_does_not_import_cvxpy():
    """cvxpy is the fallback only (its import costs about a second); a subprocess shows what loads."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", "import sbopt.ranking, sys; print('cvxpy' in sys.modules)"],
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == "False"


def test_least_norm_point_of_a_known_optimal_face():
    """DERIVATION: min x0 + x1 + x2 s.t. x0 + x1 + x2 >= 3, x >= 0 has the optimal face
    {x >= 0, sum x = 3}; its point nearest the origin is (1, 1, 1). min x0 s.t. x0 + x1 >= 1,
    x1 <= 2, x >= 0: the face is x0 = 0, 1 <= x1 <= 2, nearest the origin at (0, 1)."""
    inf = np.inf
    lp3 = lpmod.LP(np.ones(3), np.ones((1, 3)), np.array([3.0]), np.array([inf]), np.zeros(3), np.full(3, inf))
    lp2 = lpmod.LP(np.array([1.0, 0.0]), np.array([[1.0, 1.0]]), np.array([1.0]), np.array([inf]), np.zeros(2),
                   np.array([inf, 2.0]))
    for backend in sorted(lpmod.BACKENDS):
        r3 = lpmod.least_norm(lp3, 3.0, backends=(backend,))
        r2 = lpmod.least_norm(lp2, 0.0, backends=(backend,))
        assert r3.status == r2.status == "optimal"
        np.testing.assert_allclose(r3.x, [1.0, 1.0, 1.0], atol=1e-6)
        np.testing.assert_allclose(r2.x, [0.0, 1.0], atol=1e-6)


def test_least_norm_on_the_reference_lps_agrees_across_backends_and_column_orders():
    """The least-norm point of an LP's optimal face is unique (a strictly convex QP), so it does not
    depend on the solver or on the order of the unknowns, where a simplex vertex may. SECOND METHOD:
    Clarabel (the default) against HiGHS's QP solver where HiGHS answers, and Clarabel on the LP with
    its columns reversed. Every answer lies on the optimal face: its cost is linprog's optimum (the
    module's second method above) to the face's slack."""
    checked = by_highs = 0
    for lp in _stored():
        ref = _linprog(lp)
        if ref.status != 0:
            continue
        scale = max(1.0, abs(ref.fun))
        cl = lpmod.least_norm(lp, ref.fun)
        rev = lpmod.LP(lp.c[::-1], lp.A[:, ::-1], lp.row_lower, lp.row_upper, lp.col_lower[::-1], lp.col_upper[::-1])
        cr = lpmod.least_norm(rev, ref.fun)
        assert cl.status == cr.status == "optimal" and cl.backend == "clarabel"
        assert abs(float(lp.c @ cl.x) - ref.fun) <= 1e-8 * scale
        assert lp.violation(cl.x) <= 1e-8 * max(1.0, np.abs(lp.row_upper[np.isfinite(lp.row_upper)]).max(initial=1.0))
        size = max(1.0, float(np.abs(cl.x).max()))
        assert np.abs(cl.x - cr.x[::-1]).max() <= 1e-8 * size
        hi = lpmod.least_norm(lp, ref.fun, backends=("highs",))
        if hi.status == "optimal":
            assert np.abs(hi.x - cl.x).max() <= 1e-6 * size
            by_highs += 1
        checked += 1
    assert checked > 30 and by_highs > 20


def test_farkas_certificates_of_the_reference_lps():
    """Every stored LP that linprog (interior point, a second method) finds infeasible comes back from
    HiGHS with a certificate that :func:`sbopt.lp.proves_infeasible` accepts, and no certificate proves a
    feasible one infeasible (Farkas: a point that meets the rows and bounds, here linprog's optimum,
    keeps the two ranges of ``y . A x`` overlapping for every ``y``). Each infeasible LP's certificate is
    tried on every feasible LP of the same shape, and random multipliers on every feasible LP."""
    lps = _stored()
    rng = np.random.default_rng(0)
    rays, feasible = [], []
    for lp in lps:
        ref = _linprog(lp)
        res = lpmod.solve(lp, backends=("highs",))
        if ref.status == 2:
            assert res.status == "infeasible"
            if res.ray is not None:
                assert lpmod.proves_infeasible(lp, res.ray)
                rays.append(res.ray)
        else:
            feasible.append(lp)
    assert len(rays) > 5 and len(feasible) > 10
    for lp in feasible:
        m = lp.shape[0]
        tries = [y for y in rays if y.shape == (m,)] + [rng.standard_normal(m) for _ in range(20)]
        assert not any(lpmod.proves_infeasible(lp, y) for y in tries)


def test_a_certificate_proves_a_hand_derived_infeasible_lp_and_not_a_loosened_one():
    """``x1 + 2 x2 <= -1`` with ``x >= 0`` is infeasible: ``y = -1`` gives ``r = (-1, -2) <= 0``, so
    ``y . A x = r . x <= 0`` over the bounds, while ``y z >= 1`` over ``z <= -1``: ranges 1 apart (a
    positive ``y`` mirrors it: ``r . x >= 0`` against ``y z <= -y``).
    Loosened to ``x >= -1``, ``x = (-1, 0)`` meets the row, and the same ``y`` proves nothing."""
    A = np.array([[1.0, 2.0]])
    lp = lpmod.LP(np.zeros(2), A, np.array([-np.inf]), np.array([-1.0]), np.zeros(2), np.full(2, np.inf))
    assert lpmod.proves_infeasible(lp, np.array([-1.0])) and lpmod.proves_infeasible(lp, np.array([2.0]))
    assert not lpmod.proves_infeasible(lp, np.array([0.0]))
    loose = lpmod.LP(np.zeros(2), A, np.array([-np.inf]), np.array([-1.0]), np.full(2, -1.0), np.full(2, np.inf))
    assert not lpmod.proves_infeasible(loose, np.array([-1.0]))
    assert lpmod.solve(loose).status == "optimal"
    # a row only 1e-9 out of reach is within the certificate gap: not proved (HiGHS's 1e-7 would accept it)
    near = lpmod.LP(np.zeros(2), A, np.array([-np.inf]), np.array([-1e-9]), np.zeros(2), np.full(2, np.inf))
    assert not lpmod.proves_infeasible(near, np.array([-1.0]))


def test_a_small_real_coefficient_on_an_unbounded_column_is_not_cancelled():
    """``1e5 x1 = 1e5``, ``1e5 x1 - 1e-8 x2 = 0``, ``x2 >= 0``: feasible at ``x = (1, 1e13)`` (a derivation;
    HiGHS agrees). ``y = (1, -1)`` cancels ``x1`` exactly and leaves ``r2 = 1e-8`` on a column without an
    upper bound: a multiplier of a real coefficient, not round-off, so it proves nothing (a threshold
    scaled by the largest entry of the matrix, 1e5, once dropped it and called this LP infeasible)."""
    A = np.array([[1e5, 0.0], [1e5, -1e-8]])
    lp = lpmod.LP(np.zeros(2), A, np.array([1e5, 0.0]), np.array([1e5, 0.0]), np.array([-np.inf, 0.0]),
                  np.full(2, np.inf))
    assert not lpmod.proves_infeasible(lp, np.array([1.0, -1.0]))
    res = lpmod.solve(lp, backends=("highs",))
    assert res.status == "optimal" and res.x[1] == pytest.approx(1e13, rel=1e-6)


def test_column_storage_from_triplets_is_the_dense_matrix_column_by_column():
    """SECOND METHOD: the dense matrix (``numpy.add.at`` of the triplets, as ``LinearSystem.matrix``
    makes it) read column by column with numpy; triplets with repeated places, entries that cancel, and
    exact zeros (left out by both)."""
    rng = np.random.default_rng(3)
    for m, n, k in ((1, 1, 0), (1, 1, 3), (3, 4, 9), (3, 4, 60), (7, 5, 40), (12, 30, 60)):
        rows, cols = rng.integers(0, m, k), rng.integers(0, n, k)
        vals = rng.choice([0.0, 1.0, -1.0, 0.25, -2.5, 1e-300], k) * np.where(rng.random(k) < 0.5, 1.0,
                                                                          rng.standard_normal(k))
        A = np.zeros((m, n))
        np.add.at(A, (rows, cols), vals)
        start, index, value = lpmod.columns_of(rows, cols, vals, (m, n))
        ref_start = np.concatenate([[0], np.cumsum((A != 0).sum(axis=0))])
        ref_index = np.concatenate([np.flatnonzero(A[:, j]) for j in range(n)]).astype(int)
        assert start.tolist() == ref_start.tolist() and index.tolist() == ref_index.tolist()
        assert np.array_equal(value, A.T[A.T != 0])
    # three or more entries at one place: summed from 0 in their order, as numpy.add.at does (0.1 + 0.2 + 0.3
    # is 0.6000000000000001 that way, 0.6 pairwise)
    _, _, value = lpmod.columns_of([0, 0, 0], [0, 0, 0], [0.1, 0.2, 0.3], (1, 1))
    assert value.tolist() == [(0.0 + 0.1 + 0.2) + 0.3]


def test_the_statics_lp_hands_highs_the_columns_its_dense_matrix_has():
    """SECOND METHOD: the HiGHS model made from the LP's dense matrix (``columns`` left out) against the
    one made from the columns the statics builds from its triplets, on a lattice's all-sliding faces."""
    import highspy as hp

    from sbopt.evaluate import evaluate
    from sbopt.families import lattice
    from sbopt.scene import Scene
    from sbopt import statics

    made = []
    real = statics._lp

    def spy(*args, **kwargs):
        lp = real(*args, **kwargs)
        made.append(lp)
        return lp

    sc = Scene.from_aspect(0.6, mu=0.2176)
    fam = lattice(4, 4)
    statics._lp, orig = spy, statics._lp
    try:
        assert evaluate(sc, fam.configuration(np.asarray(fam.theta0, float), sc.box)).realizable
    finally:
        statics._lp = orig
    with_columns = [lp for lp in made if lp.columns is not None]
    assert len(with_columns) >= 3  # the 4x4 lattice's uniform cells: several slip-sign faces
    for lp in with_columns:
        dense = lpmod._highs_lp(hp, lpmod.LP(lp.c, lp.A, lp.row_lower, lp.row_upper, lp.col_lower, lp.col_upper))
        fast = lpmod._highs_lp(hp, lp)
        for attr in ("start_", "index_", "value_"):
            assert np.array_equal(np.asarray(getattr(dense.a_matrix_, attr)), np.asarray(getattr(fast.a_matrix_, attr)))
