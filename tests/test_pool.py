"""Problems kept across scenes (sbopt.nlp.pool): reused only where they are the problem a fresh build makes.

Independent source throughout: the same thing done without the pool (``pool.REUSE = False``: every
problem made anew, as a new process does), which the pool must reproduce exactly, number for number.
"""

import numpy as np
import pytest
from derivations import strip_times

from sbopt.families import lattice, mirrored, path_family
from sbopt.nlp import FamilySolver, pool
from sbopt.nlp.problem import FamilyNLP
from sbopt.ranking import rank
from sbopt.scene import Scene


@pytest.fixture
def empty_pool(monkeypatch):
    """An empty pool, and the disk cache off (a problem read from it is never kept: its rows are not known)."""
    from sbopt.nlp import cache

    monkeypatch.setattr(pool, "REUSE", True)
    monkeypatch.setattr(pool, "MAX_VARS", 10**6)  # every size: what is tested is that a reuse is exact
    monkeypatch.setitem(cache._STATE, "enabled", False)
    pool.clear()
    yield
    pool.clear()


def _calls_to(name, family, scene, owner=pool):
    """``(arguments, result)`` of every call to ``owner.<name>`` during a solve of ``family`` from its
    default start in ``scene``."""
    calls = []
    real = getattr(owner, name)

    def spy(*args, **kw):
        out = real(*args, **kw)
        calls.append((args, out))
        return out

    setattr(owner, name, spy)
    try:
        FamilySolver(family).solve(scene)
    finally:
        setattr(owner, name, real)
    return calls


def _problem_at(family, scene):
    """The NLPs a solve of ``family`` in ``scene`` makes, with their pool keys."""
    return [args for args, _ in _calls_to("keep", family, scene)]


def _reused_at(family, scene):
    """The problems a solve of ``family`` in ``scene`` asked for (the arguments of ``FamilySolver._nlp``:
    reference, mechanism, point, reduction) and got from the pool."""
    asked = []
    real = FamilySolver._nlp

    def spy(self, reference, mech, x_ref, p_ref, red, fresh=False):
        before = pool.stats()["hits"]
        out = real(self, reference, mech, x_ref, p_ref, red, fresh)
        if pool.stats()["hits"] > before:
            asked.append((reference, mech, np.array(x_ref), np.array(p_ref), red, out))
        return out

    FamilySolver._nlp = spy
    try:
        FamilySolver(family).solve(scene)
    finally:
        FamilySolver._nlp = real
    return asked


def _same_numbers(f, g, x, p) -> bool:
    u, v = f(x, p), g(x, p)
    u, v = (u if isinstance(u, (tuple, list)) else (u,)), (v if isinstance(v, (tuple, list)) else (v,))
    return len(u) == len(v) and all(np.array_equal(np.asarray(a), np.asarray(b)) for a, b in zip(u, v))


# scene pairs where the second scene's first problem has the rows the first scene's had (which rows the rank
# test chooses depends on the numbers; most pairs differ somewhere)
@pytest.mark.parametrize("family, aspects", [(lattice(2, 1), (0.6, 0.7)),
                                             (path_family(("right",), "BL", "TL"), (0.6, 0.7)),
                                             (mirrored(path_family(("top",), "BL", "BR")), (0.6, 0.7)),
                                             (lattice(3, 2), (1.0, 1.1))], ids=lambda v: getattr(v, "name", str(v)))
def test_a_kept_problem_found_at_another_scene_is_the_problem_made_there(family, aspects, empty_pool):
    """Where the pool returns a problem made at another scene, the problem made anew from what was asked for
    (reference, mechanism, point, reduction) has the same kept rows, bounds and sizes, and its functions give
    the same numbers, bit for bit, at random points (SECOND METHOD: the problem made anew)."""
    a, b = (Scene.from_aspect(t, mu=0.2176) for t in aspects)
    made = _problem_at(family, a)
    reused = _reused_at(family, b)
    assert reused, "no problem reused: the rows chosen at the second scene differ here"
    rng = np.random.default_rng(0)
    for reference, mech, x_ref, p_ref, red, got in reused:
        assert got.built_at(x_ref, p_ref) and any(got.solvers is nlp.solvers for _, nlp in made)
        pool.clear()
        fresh = FamilyNLP(family, reference, mech, x_ref, p_ref, reduction=red)
        assert np.array_equal(fresh.keep, got.keep) and (fresh.n_vars, fresh.n_cons) == (got.n_vars, got.n_cons)
        for name in FamilyNLP._ARRAYS:
            assert np.array_equal(getattr(fresh, name), getattr(got, name)), name
        for _ in range(3):
            x = rng.standard_normal(got.n_vars)
            assert all(_same_numbers(f, g, x, p_ref) for f, g in ((fresh._fg, got._fg), (fresh._g_all, got._g_all),
                                                                  (fresh._aux, got._aux)))


@pytest.mark.parametrize("family", [path_family(("top", "bottom"), "BL", "TR"), lattice(3, 2),
                                    mirrored(path_family(("top", "bottom"), "BL", "TR"))], ids=lambda f: f.name)
def test_equal_keys_are_equal_expressions(family):
    """Layouts of one family at random parameters and two scenes whose keys agree (Key.full) give the same
    expressions: the constraints and objective as CasADi functions serialise to the same bytes (DERIVATION:
    what full_problem reads of its reference, module docstring of sbopt.nlp.pool). (The tangent signs in the
    key are a guard: a generated family fixes the direction of every segment, so they do not vary here.)"""
    import casadi as ca

    from sbopt.nlp.problem import Mechanism, full_problem

    rng = np.random.default_rng(3)
    seen = {}
    for k in range(16):
        box = Scene.from_aspect((0.6, 1.3)[k % 2], mu=0.2176).box
        reference = family.configuration(np.asarray(family.random_theta(rng), float), box)
        mech = Mechanism((1,) * len(reference.segments), (0,) * len(reference.contacts), False)
        key = pool.key_of(family, reference, mech, None, 1e-6, {}, "stress")
        fp = full_problem(family, reference, mech, 1e-6)
        data = ca.Function("F", [fp.theta, fp.v, fp.f, fp.p], [fp.G, fp.objective]).serialize()
        assert seen.setdefault(key.full, data) == data
    assert seen


def test_a_kept_problem_is_not_reused_where_other_rows_are_chosen(empty_pool, monkeypatch):
    """A kept problem whose rank test chooses other rows at the new point is not returned: the caller then
    makes one (DERIVATION: a problem with other kept rows is another NLP)."""
    family = lattice(2, 1)
    sc = Scene.from_aspect(0.6, mu=0.2176)
    (key, nlp), *_ = _problem_at(family, sc)
    assert pool.find(key, nlp.reference, nlp.x_ref, nlp.p_ref) is not None  # its own point: its own rows
    monkeypatch.setattr(FamilyNLP, "rows_chosen_at", lambda self, x, p: self.keep[:-1])
    assert pool.find(key, nlp.reference, nlp.x_ref, nlp.p_ref) is None


def test_problems_above_the_size_limit_are_not_kept(empty_pool, monkeypatch):
    """A problem of more than MAX_VARS variables is not kept, nor are its expressions (DERIVATION: the
    limit's definition)."""
    monkeypatch.setattr(pool, "MAX_VARS", 10)
    made = _problem_at(lattice(2, 1), Scene.from_aspect(0.6, mu=0.2176))
    assert made and all(nlp.n_vars > 10 for _, nlp in made)
    assert pool.stats()["kept"] == 0 and not pool._FULL


def test_families_that_keep_their_topology_with_reference_tangents_are_never_kept():
    """Their rows hold the reference's tangents (numbers of the scene), so no key (DERIVATION: module
    docstring of sbopt.nlp.pool)."""
    from sbopt.families.branched import branched_families

    fam = next(f for f in branched_families() if f.keep_topology)
    sc = Scene.from_aspect(0.6, mu=0.2176)
    cfg = fam.configuration(np.asarray(fam.theta0, float), sc.box)
    assert pool.key_of(fam, cfg, None, None, 1e-6, {}, "stress") is None


def test_rankings_with_kept_problems_are_those_without(empty_pool, monkeypatch):
    """A frictional 3x3 / 2 ranking at tan(beta) = 1.0 made after one at 0.8, reusing the problems the pool
    kept from it, is the ranking made with every problem made anew (SECOND METHOD: ``REUSE = False``), and
    the pool was used."""
    def ranked(aspect):
        sc = Scene.from_aspect(aspect, mu=0.226, wall_friction=0.12)
        return strip_times(rank(sc, max_cells=3, max_reflections=2, progress=False, workers=1).to_dict())

    monkeypatch.setattr(pool, "REUSE", False)
    fresh = ranked(1.0)
    monkeypatch.setattr(pool, "REUSE", True)
    ranked(0.8)
    before = pool.stats()["hits"]
    assert ranked(1.0) == fresh
    assert pool.stats()["hits"] > before


def test_the_kept_problems_count_against_the_memory_budget(monkeypatch, empty_pool):
    """Across solve_families calls the memory baseline stays while problems are kept, so what they hold counts
    against SOLVER_MEMORY; once the budget is spent, they are dropped and the baseline is taken again
    (DERIVATION: with the baseline taken afresh at every call the pool grew without bound, measured in
    search/run.py's _fresh_state docstring)."""
    from sbopt.search import run

    fams = [lattice(2, 1), path_family(("right",), "BL", "TL")]
    monkeypatch.setattr(run, "SOLVER_MEMORY", 2**62)
    run.clear_solvers()
    run.solve_families(Scene.from_aspect(0.6, mu=0.2176), fams, workers=1, progress=False)
    baseline, kept = run._BASELINE[0], pool.stats()["kept"]
    assert kept > 0
    run.solve_families(Scene.from_aspect(0.7, mu=0.2176), fams, workers=1, progress=False)
    assert run._BASELINE[0] == baseline and pool.stats()["kept"] >= kept
    monkeypatch.setattr(run, "SOLVER_MEMORY", -1)  # spent whatever the process holds
    run._fresh_state()
    assert pool.stats()["kept"] == 0 and not run._BASELINE
    run.clear_solvers()
