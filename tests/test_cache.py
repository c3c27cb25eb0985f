"""The on-disk cache of compiled NLPs (sbopt.nlp.cache): a second run rebuilds nothing and gives the
same answer, concurrent writers leave whole entries, and it can be turned off.

SECOND METHOD for the answers: the same ranking without the cache (a cold build)."""

import multiprocessing as mp

import pytest
from derivations import strip_times

from sbopt.nlp import cache
from sbopt.nlp.problem import FamilyNLP
from sbopt.ranking import rank
from sbopt.scene import Scene
from sbopt.search import run




@pytest.fixture
def counted_builds(tmp_path, monkeypatch):
    monkeypatch.setenv("SBOPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setitem(cache._STATE, "enabled", None)
    calls = []
    orig = FamilyNLP._build

    def spy(self, *a, **k):
        calls.append(self.family.name)
        return orig(self, *a, **k)

    monkeypatch.setattr(FamilyNLP, "_build", spy)
    return calls


def test_a_second_ranking_rebuilds_nothing_and_agrees(counted_builds, monkeypatch):
    sc = Scene.from_aspect(0.8, mu=0.25, wall_friction=0.1)
    run.clear_solvers()
    first = rank(sc, max_cells=2, max_reflections=2, progress=False).to_dict()
    n_built = len(counted_builds)
    assert n_built > 5
    run.clear_solvers()  # a new process: nothing compiled in memory
    second = rank(sc, max_cells=2, max_reflections=2, progress=False).to_dict()
    assert len(counted_builds) == n_built  # no build on the second run
    assert strip_times(first) == strip_times(second)
    cache.disable()
    run.clear_solvers()
    cold = rank(sc, max_cells=2, max_reflections=2, progress=False).to_dict()
    assert len(counted_builds) > n_built  # off: built again
    assert strip_times(cold) == strip_times(first)


def _writer(args):
    d, payload = args
    import os

    os.environ["SBOPT_CACHE_DIR"] = d
    for _ in range(200):
        cache.store("same-key", payload)
    return True


def test_concurrent_writers_leave_whole_entries(tmp_path, monkeypatch):
    monkeypatch.setenv("SBOPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setitem(cache._STATE, "enabled", None)
    payloads = [bytes([i]) * 200_000 for i in (1, 2)]
    with mp.get_context("fork").Pool(2) as pool:
        assert all(pool.map(_writer, [(str(tmp_path), p) for p in payloads]))
    assert cache.load("same-key") in payloads
    assert not [p for p in cache.directory().iterdir() if p.name.startswith(".tmp-")]


def test_disabled_cache_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv("SBOPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setitem(cache._STATE, "enabled", False)
    cache.store("k", b"x")
    assert cache.load("k") is None and not any(tmp_path.iterdir())
