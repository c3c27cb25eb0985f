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
    monkeypatch.setenv("SBOPT_NO_RESULT_CACHE", "1")  # the compiled NLPs alone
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


def test_a_second_ranking_reads_every_outcome_and_solves_nothing(tmp_path, monkeypatch):
    """The outcome cache: the second run calls neither the NLP nor the screens, and its ranking is the
    first's (timings apart); SECOND METHOD: a run with the cache off gives the same ranking."""
    monkeypatch.setenv("SBOPT_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("SBOPT_NO_RESULT_CACHE", raising=False)
    monkeypatch.setitem(cache._STATE, "enabled", None)
    sc = Scene.from_aspect(0.7, mu=0.2176)
    run.clear_solvers()
    first = rank(sc, max_cells=2, max_reflections=2, progress=False)
    decided = []
    orig = run._decide
    monkeypatch.setattr(run, "_decide", lambda *a, **k: decided.append(a[0].name) or orig(*a, **k))
    run.clear_solvers()
    second = rank(sc, max_cells=2, max_reflections=2, progress=False)
    assert decided == []  # every outcome read back
    assert strip_times(first.to_dict()) == strip_times(second.to_dict())
    other = rank(sc, max_cells=2, max_reflections=2, progress=False, seed=1)  # another seed: another key
    assert len(decided) == first.limits["families"]
    assert strip_times(other.to_dict())["configurations"] == strip_times(first.to_dict())["configurations"]
    monkeypatch.setenv("SBOPT_NO_RESULT_CACHE", "1")
    decided.clear()
    cold = rank(sc, max_cells=2, max_reflections=2, progress=False)
    assert len(decided) == first.limits["families"]
    assert strip_times(cold.to_dict()) == strip_times(first.to_dict())


def test_a_damaged_outcome_entry_is_solved_again(tmp_path, monkeypatch):
    monkeypatch.setenv("SBOPT_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("SBOPT_NO_RESULT_CACHE", raising=False)
    monkeypatch.setitem(cache._STATE, "enabled", None)
    from sbopt.families.basic import x_pattern as x_family

    sc = Scene.from_aspect(1.0, mu=0.2176)
    good = run.decide(x_family(), sc)
    for p in cache.directory().iterdir():
        p.write_bytes(b"not a pickle")
    again = run.decide(x_family(), sc)
    assert not again.cached and again.verdict == good.verdict
    assert again.result.dissipation == pytest.approx(good.result.dissipation, rel=1e-12)
    assert run.decide(x_family(), sc).cached  # rewritten whole


@pytest.mark.parametrize("command", ["rank", "catalogue"])
def test_no_cache_flag_writes_nothing(command, tmp_path, monkeypatch, capsys):
    """``--no-cache`` in both commands that search: nothing is read from or written to the cache folder."""
    from pathlib import Path

    from derivations import cli_run

    cache_dir = tmp_path / "cache"
    monkeypatch.setenv("SBOPT_CACHE_DIR", str(cache_dir))
    monkeypatch.delenv("SBOPT_NO_RESULT_CACHE", raising=False)
    monkeypatch.setitem(cache._STATE, "enabled", None)
    run.clear_solvers()
    scene = Path(__file__).resolve().parents[1] / "models" / "scenes" / "paper-frictionless.toml"
    argv = (["rank", "--aspect", "0.8", "--mu", "0.2176"] if command == "rank" else
            ["catalogue", str(scene), "--aspect-range", "0.8:1.0:2", "--out", str(tmp_path / "out"), "--no-figures"])
    code, _, err = cli_run(capsys, *argv, "--max-cells", "1", "--max-reflections", "0", "--workers", "1",
                           "--no-progress", "--no-cache")
    assert code == 0, err
    assert not cache_dir.exists()
    cache.enable()
    code, _, err = cli_run(capsys, *argv, "--max-cells", "1", "--max-reflections", "0", "--workers", "1",
                           "--no-progress")
    assert code == 0, err
    assert any(cache_dir.rglob("*"))  # without the flag the same run stores its NLPs and outcomes
