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
    monkeypatch.setitem(cache._STATE, "enabled", False)
    pool.clear()
    yield
    pool.clear()


def _calls_to(name, family, scene):
    """``(arguments, result)`` of every call to ``pool.<name>`` during a solve of ``family`` from its default
    start in ``scene``."""
    calls = []
    real = getattr(pool, name)

    def spy(*args):
        out = real(*args)
        calls.append((args, out))
        return out

    setattr(pool, name, spy)
    try:
        FamilySolver(family).solve(scene)
    finally:
        setattr(pool, name, real)
    return calls


def _problem_at(family, scene):
    """The NLPs a solve of ``family`` in ``scene`` makes, with their pool keys."""
    return [args for args, _ in _calls_to("keep", family, scene)]


def _found_at(family, scene):
    """The problems the pool returned during a solve of ``family`` in ``scene``, with where they were asked."""
    return [(*args[1:], got) for args, got in _calls_to("find", family, scene) if got is not None]


# scene pairs where the second scene's first problem has the rows the first scene's had (which rows the rank
# test chooses depends on the numbers; most pairs differ somewhere)
@pytest.mark.parametrize("family, aspects", [(lattice(2, 1), (0.6, 0.7)), (path_family(("right",), "BL", "TL"), (0.6, 0.7)),
                                             (mirrored(path_family(("top",), "BL", "BR")), (0.6, 0.7)),
                                             (lattice(3, 2), (1.0, 1.1))], ids=lambda v: getattr(v, "name", str(v)))
def test_a_kept_problem_found_at_another_scene_is_the_problem_made_there(family, aspects, empty_pool):
    """Where the pool returns a problem made at another scene, a problem made anew at the new point has the
    same kept rows, bounds and sizes, and its functions give the same numbers, bit for bit, at random points
    (SECOND METHOD: the problem made anew)."""
    a, b = (Scene.from_aspect(t, mu=0.2176) for t in aspects)
    made = _problem_at(family, a)
    found = _found_at(family, b)
    assert found, "no problem reused: the rows chosen at the second scene differ here"
    rng = np.random.default_rng(0)
    for reference, x_ref, p_ref, got in found:
        assert got.built_at(x_ref, p_ref) and any(got.solvers is nlp.solvers for _, nlp in made)
        pool.clear()
        fresh = FamilyNLP(family, reference, got.mechanism, x_ref, p_ref, reduction=got.reduction)
        assert np.array_equal(fresh.keep, got.keep) and (fresh.n_vars, fresh.n_cons) == (got.n_vars, got.n_cons)
        for name in FamilyNLP._ARRAYS:
            assert np.array_equal(getattr(fresh, name), getattr(got, name)), name
        for _ in range(3):
            x = rng.standard_normal(got.n_vars)
            for f, g in ((fresh._fg, got._fg), (fresh._g_all, got._g_all), (fresh._aux, got._aux)):
                u, v = f(x, p_ref), g(x, p_ref)
                u, v = (u,) if not isinstance(u, (tuple, list)) else u, (v,) if not isinstance(v, (tuple, list)) else v
                assert len(u) == len(v) and all(np.array_equal(np.asarray(a), np.asarray(b)) for a, b in zip(u, v))


def test_a_kept_problem_is_not_reused_where_other_rows_are_chosen(empty_pool, monkeypatch):
    """A kept problem whose rank test chooses other rows at the new point is not returned: the caller then
    makes one (DERIVATION: a problem with other kept rows is another NLP)."""
    family = lattice(2, 1)
    sc = Scene.from_aspect(0.6, mu=0.2176)
    (key, nlp), *_ = _problem_at(family, sc)
    assert pool.find(key, nlp.reference, nlp.x_ref, nlp.p_ref) is not None  # its own point: its own rows
    monkeypatch.setattr(FamilyNLP, "rows_chosen_at", lambda self, x, p: self.keep[:-1])
    assert pool.find(key, nlp.reference, nlp.x_ref, nlp.p_ref) is None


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
