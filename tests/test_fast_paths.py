"""The evaluator's and the ranking's fast paths give what the full paths give.

Each test names its second method: the full path that the fast path replaces (cvxpy's
canonicalisation of the realizability LP, the rank and least-violation LP of every slip-sign
pattern, the evaluator at theta* of every NLP result).
"""

import functools

import numpy as np

from sbopt import evaluate as evaluate_module
from sbopt import statics
from sbopt.arrangement import ConfigurationError
from sbopt.evaluate import evaluate
from sbopt.families import lattice, path_family, x_pattern
from sbopt.scene import Scene

SCENES = [Scene.from_aspect(0.6, mu=0.2176), Scene.from_aspect(1.2, mu=0.226, wall_friction=0.12),
          Scene.from_aspect(0.9, mu=0.0, wall_friction=0.1)]

# lattices with g = gcd(q, r) > 1 (g - 1 free velocity modes, up to 2^g - 1 mechanisms), and others
FAMILIES = [lattice(2, 2), lattice(4, 2), lattice(4, 4), lattice(6, 3), lattice(3, 2), x_pattern(),
            path_family(("top",), "BL", "BR"), path_family(("bottom", "right", "top", "left"))]


def _configurations():
    """Every family at its start in every scene; off the uniform cells (distinct hyperplanes, more
    patterns) a few, to keep the test short."""
    rng = np.random.default_rng(7)
    for i, sc in enumerate(SCENES):
        for fam in FAMILIES:
            thetas = [fam.theta0]
            if i == 0 and fam.name in ("lattice 4x2", "lattice 2x2", "lattice 3x2", "path BL-T-BR"):
                thetas.append(fam.random_theta(rng))
            for th in thetas:
                try:
                    yield sc, fam.configuration(th, sc.box)
                except ConfigurationError:
                    continue


def _full_path(monkeypatch):
    """The evaluator as before the fast paths: every pattern's LP through cvxpy, with its rank and
    (unrealizable) its least violation."""
    monkeypatch.setattr(statics, "_highs_direct", lambda *a: None)
    full = statics.realize
    monkeypatch.setattr(evaluate_module, "realize",
                        lambda system, layout, fscale, tol=1e-8, **kw: full(system, layout, fscale, tol))


@functools.lru_cache(maxsize=None)
def _all_lps():
    return [lp for sc, cfg in _configurations() for lp in _lps(sc, cfg)]


def _lps(scene, config):
    """The realizability LP of every slip-sign pattern the evaluator examines."""
    out = []
    orig = evaluate_module.realize

    def spy(system, layout, fscale, tol=1e-8, **kw):
        out.append((system.matrix(), np.asarray(system.rhs, float) / fscale, layout))
        return orig(system, layout, fscale, tol, **kw)

    evaluate_module.realize = spy
    try:
        evaluate(scene, config)
    finally:
        evaluate_module.realize = orig
    return out


def test_highs_model_is_cvxpys_canonical_data():
    """SECOND METHOD: cvxpy's own canonicalisation (``Problem.get_problem_data(solver="HIGHS")``) of
    the LP as :func:`statics.realize` states it: the model passed to HiGHS directly is the same, entry
    by entry (cost, sparsity, values, row bounds, number of equalities), so HiGHS answers the same."""
    import cvxpy as cp

    n_lps = n_cones = 0
    for A, b, layout in _all_lps():
        if True:
            f = cp.Variable(layout.size)
            comp = [layout.n_segments + i for i in range(len(layout.comp))]
            prob = cp.Problem(cp.Minimize(cp.sum(f[comp]) if comp else cp.Constant(0.0)),
                              statics._cone_constraints(f, layout, 1.7) + [A @ f == b])
            data, _, _ = prob.get_problem_data(solver="HIGHS")
            c, M, u, n_eq = statics._highs_data(A, b, layout, 1.7)
            ref = data["A"].tocsc()
            assert np.array_equal(data["c"], c)
            assert np.array_equal(ref.indptr, M.indptr) and np.array_equal(ref.indices, M.indices)
            assert np.array_equal(ref.data, M.data)
            assert np.array_equal(data["b"], u) and data["dims"].zero == n_eq
            assert data["lower_bounds"] is None and data["upper_bounds"] is None
            n_lps += 1
            n_cones += bool(layout.cones)
    assert n_lps > 50 and n_cones > 10  # static friction (cones) is covered


def test_realize_direct_equals_realize_through_cvxpy(monkeypatch):
    """SECOND METHOD: the same LP solved through cvxpy (canonicalisation, HiGHS, Clarabel fallback):
    realizable, status, objective and forces are identical, not merely close."""
    cases = _all_lps()

    class System:
        def __init__(self, A, rhs):
            self._A, self.rhs = A, rhs

        def matrix(self):
            return self._A

    fast = [statics.realize(System(A, b), layout, 1.0) for A, b, layout in cases]
    monkeypatch.setattr(statics, "_highs_direct", lambda *a: None)
    full = [statics.realize(System(A, b), layout, 1.0) for A, b, layout in cases]
    assert sum(s.realizable for s in fast) > 10 and sum(not s.realizable for s in fast) > 10
    for s1, s2 in zip(fast, full):
        assert (s1.realizable, s1.status, s1.objective, s1.determinate) == (s2.realizable, s2.status, s2.objective,
                                                                           s2.determinate)
        assert s1.violation == s2.violation
        assert (s1.forces is None and s2.forces is None) or np.array_equal(s1.forces, s2.forces)


def _same(ev1, ev2):
    for k, v in ev1.__dict__.items():
        w = ev2.__dict__[k]
        if isinstance(v, np.ndarray) or isinstance(w, np.ndarray):
            assert (v is None and w is None) or np.array_equal(v, w), k
        else:
            assert v == w, k


def test_evaluator_fast_path_equals_full_path_on_lattices_with_gcd_above_one(monkeypatch):
    """Lattices with g = gcd(q, r) > 1 have g - 1 free modes and many slip-sign patterns; the evaluator
    now solves each pattern's LP with HiGHS directly, and computes the rank of the balance and the least
    violation only for what it reports. SECOND METHOD: the full path (every pattern through cvxpy, with
    its rank and least-violation LP); every field of the evaluation is identical."""
    configs = list(_configurations())
    fast = [evaluate(sc, cfg) for sc, cfg in configs]
    _full_path(monkeypatch)
    full = [evaluate(sc, cfg) for sc, cfg in configs]
    assert any(ev.kinematic_dof >= 2 and ev.realizable for ev in fast)  # g = 3 and more: examined
    assert any(ev.kinematic_dof >= 1 and not ev.realizable for ev in fast)  # least violation reported
    assert any(ev.statically_determinate is False for ev in fast)
    for ev1, ev2 in zip(fast, full):
        _same(ev1, ev2)


def test_rank_skips_only_the_checks_of_failed_nlps():
    """The ranking's solvers skip the evaluator at theta* where the NLP failed (the ranking drops those
    results unread). SECOND METHOD: the same ranking with solvers that run every check gives the same
    JSON (times aside); a failed result has no check and says why, a successful one is checked."""
    from test_hard_cases import _strip_times as strip

    from sbopt import ranking
    from sbopt.nlp import FamilySolver

    sc = Scene.from_aspect(0.6, mu=0.2176)

    # lattice 1x3: its NLP fails in this scene (IPOPT: infeasible); the others succeed
    fams = [lattice(1, 3), lattice(2, 1), lattice(2, 2), x_pattern(), path_family(("top",), "BL", "BR")]
    ranking._SOLVERS.clear()
    r1 = ranking.rank(sc, families=fams, progress=False)
    assert r1.failed >= 1
    lean = dict(ranking._SOLVERS)
    ranking._SOLVERS.clear()
    for fam in fams:
        ranking._SOLVERS[fam.name] = FamilySolver(fam)  # checks everything
    r2 = ranking.rank(sc, families=fams, progress=False)
    ranking._SOLVERS.clear()
    assert strip(r1.to_dict()) == strip(r2.to_dict())
    n_failed = 0
    for fam in fams:
        try:
            res = lean[fam.name].solve(sc)
        except RuntimeError:
            continue
        if res.success:
            assert res.check is not None
        else:
            n_failed += 1
            assert res.check is None and any("evaluator was not run" in n for n in res.notes)
    assert n_failed >= 1


def test_slip_sign_lps_equal_linprog():
    """The slip-sign enumeration's LPs (margin and central point) go to scipy's HiGHS without
    ``linprog``'s per-call overhead. SECOND METHOD: ``scipy.optimize.linprog(method="highs")`` on each of
    those LPs: the same solution and objective, bit for bit, and the same failures."""
    from scipy.optimize import linprog

    from sbopt import mechanisms

    calls = []
    orig = mechanisms._linprog

    def spy(*args):
        calls.append(args)
        return orig(*args)

    mechanisms._linprog = spy
    try:
        rng = np.random.default_rng(3)
        for sc in SCENES[:2]:
            for fam in (lattice(4, 2), lattice(6, 3), lattice(2, 2), x_pattern()):
                for th in (fam.theta0, fam.random_theta(rng)):
                    try:
                        evaluate(sc, fam.configuration(th, sc.box))
                    except ConfigurationError:
                        continue
    finally:
        mechanisms._linprog = orig
    assert len(calls) > 100
    n_failed = 0
    for c, A_ub, b_ub, A_eq, b_eq, bounds in calls:
        mine = orig(c, A_ub, b_ub, A_eq, b_eq, bounds)
        ref = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs")
        if ref.status != 0:
            n_failed += 1
            assert mine is None
        else:
            assert mine is not None and np.array_equal(mine[0], ref.x) and mine[1] == ref.fun
    assert n_failed >= 1
