"""Ranking, degeneracy, uniqueness, catalogues (JSON/CSV round trip, process pool and Dask)."""

import csv
import math

import pytest

from sbopt import theory
from sbopt.catalogue import read_catalogue, rebuild, sweep, write_catalogue
from sbopt.evaluate import evaluate
from sbopt.families import lattice
from sbopt.ranking import group_classes, lattice_gap, rank
from sbopt.scene import Scene

MU = 0.3


def test_group_classes_by_hand():
    # tolerance atol + rtol |e_first|: 1 and 1 + 5e-8 together (rtol 1e-7), 1 + 2e-7 not
    assert group_classes([1.0, 1.0 + 5e-8, 1.0 + 2e-7, 3.0], rtol=1e-7, atol=0.0) == [[0, 1], [2], [3]]
    # no drift: a chain of small steps does not merge far-apart values
    vals = [1.0 + k * 0.6e-7 for k in range(5)]
    assert group_classes(vals, rtol=1e-7, atol=0.0) == [[0, 1], [2, 3], [4]]


@pytest.mark.slow
def test_frictionless_exact_ratio_is_degenerate():
    # paper: tan(alpha_MC)/tan(beta) = q/r = 2: the 2x1 and the 4x2 lattice (k = 2), every offset,
    # reach e_d(alpha_MC); the optimum's stress ratio is s_min(mu) (the paper's question (i))
    a = theory.alpha_mc(MU)
    sc = Scene.from_aspect(math.tan(a) / 2, mu=MU)
    r = rank(sc, max_cells=4, max_reflections=1, progress=False)
    best = r.classes[0]
    labels = [r.configurations[i].family for i in best.members]
    assert "lattice 2x1" in labels and "lattice 4x2" in labels
    assert best.dissipation == pytest.approx(theory.diagonal_dissipation(a, MU), rel=1e-9)
    assert best.stress_ratio == pytest.approx(theory.stress_ratio_min(MU), rel=1e-9)
    assert not r.optimum["unique"]
    # every offset: the evaluator at several offsets of the uniform 2x1 lattice gives the same e
    for off in (0.1, 0.3, 0.77):
        ev = evaluate(sc, lattice(2, 1).configuration([0.5, off], sc.box))
        assert ev.dissipation == pytest.approx(theory.diagonal_dissipation(a, MU), rel=1e-9)


def test_frictionless_irrational_ratio_gap_shrinks():
    # tan(alpha_MC)/tan(beta) = sqrt(2): no lattice reaches alpha_MC; the best lattice with q, r <= N
    # is the closed-form minimum over q/r of e_d(atan(q/r tan beta)), which decreases towards e_d(alpha_MC)
    a = theory.alpha_mc(MU)
    t = math.tan(a) / math.sqrt(2)
    sc = Scene.from_aspect(t, mu=MU)
    gaps = lattice_gap(sc, [1, 2, 3])
    ref = theory.diagonal_dissipation(a, MU)
    for g in gaps:
        n = g["max_cells"]
        expect = min(theory.diagonal_dissipation(math.atan(q / k * t), MU)
                     for q in range(1, n + 1) for k in range(1, n + 1) if math.atan(q / k * t) > math.atan(MU))
        assert g["dissipation"] == pytest.approx(expect, rel=1e-8)
        assert g["gap"] > 0
    assert gaps[0]["gap"] >= gaps[1]["gap"] >= gaps[2]["gap"]
    assert gaps[2]["gap"] < 0.01 * ref


@pytest.mark.slow
@pytest.mark.parametrize("t", [1.0, math.tan(theory.alpha_mc(0.226))])
def test_frictional_x_is_unique_optimum(t):
    # paper: mu = 0.226, mu_w = 0.12: the X is the unique optimum around tan(beta) = tan(alpha_MC),
    # with s = s(beta) of the paper
    sc = Scene.from_aspect(t, mu=0.226, wall_friction=0.12)
    r = rank(sc, max_cells=3, max_reflections=2, progress=False)
    assert r.optimum["unique"] and r.optimum["labels"] == ["X"]
    assert r.optimum["margin"] > 1e-3
    assert r.classes[0].stress_ratio == pytest.approx(theory.x_stress_ratio(t, 0.226), rel=1e-9)


def test_catalogue_round_trip_and_rebuild(tmp_path):
    sc = Scene.from_aspect(1.0, mu=MU, wall_friction=0.1)
    cat = sweep(sc, [0.9, 1.3], max_cells=2, max_reflections=1, workers=1, progress=False)
    paths = write_catalogue(cat, tmp_path)
    back = read_catalogue(tmp_path)
    assert back.to_dict() == cat.to_dict()
    for r in back.rankings:
        for c in r.configurations[:3]:
            # the entry rebuilds its layout; the evaluator gives the stored e (second method)
            ev = evaluate(r.scene, rebuild(c, r.scene))
            assert ev.dissipation == pytest.approx(c.dissipation, rel=1e-7)
    with open(paths["csv"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == sum(len(r.configurations) for r in cat.rankings)
    assert float(rows[0]["dissipation"]) == cat.rankings[0].configurations[0].dissipation
    for key in ("stress_ratio", "classes", "optimum"):
        assert paths[key].exists() and paths[key].stat().st_size > 1000


def test_a_catalogue_of_schema_1_without_bands_is_read_and_rebuilt(tmp_path):
    """Files written before configurations carried their bands (schema /1) still read; their layouts
    are rebuilt from the family spec, and the evaluator gives the stored e (second method)."""
    import json

    sc = Scene.from_aspect(1.0, mu=MU, wall_friction=0.1)
    cat = sweep(sc, [1.1], max_cells=1, max_reflections=1, workers=1, progress=False)
    d = cat.to_dict()
    d["schema"] = "sbopt.catalogue/1"
    for r in d["rankings"]:
        for c in r["configurations"]:
            del c["bands"]
    (tmp_path / "catalogue.json").write_text(json.dumps(d))
    back = read_catalogue(tmp_path)
    for r in back.rankings:
        for c in r.configurations:
            assert c.bands == ()
            assert evaluate(r.scene, rebuild(c, r.scene)).dissipation == pytest.approx(c.dissipation, rel=1e-7)


def test_process_pool_and_dask_give_the_serial_answer():
    distributed = pytest.importorskip("dask.distributed")
    sc = Scene.from_aspect(1.0, mu=MU)
    args = dict(max_cells=1, max_reflections=0, progress=False)
    serial = sweep(sc, [0.8, 1.1], workers=1, **args)
    pool = sweep(sc, [0.8, 1.1], workers=2, **args)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        dask = sweep(sc, [0.8, 1.1], scheduler=cl.scheduler_address, **args)
    for other in (pool, dask):
        for a, b in zip(serial.rankings, other.rankings):
            assert [c.dissipation for c in a.configurations] == [c.dissipation for c in b.configurations]


def test_the_order_within_a_class_does_not_follow_round_off(monkeypatch):
    """Invariance: entries whose e are equal to the class tolerance are listed by family name, whatever
    their last digits. The search's e are nudged by a few ulps in the reverse order of the names (as
    another machine or BLAS thread count can leave them); the ranking's order must be the one without
    the nudge, and in each class by name."""
    import dataclasses

    from sbopt import ranking as rk

    a = theory.alpha_mc(MU)
    sc = Scene.from_aspect(math.tan(a) / 2, mu=MU)   # degenerate: the 2x1 and 4x2 lattices and more tie
    real = rk.solve_families

    def nudged(scene, fams, **kw):
        outs = real(scene, fams, **kw)
        names = sorted((o.family for o in outs if o.verdict == "solved"), reverse=True)
        up = {n: 1.0 + 4e-16 * k for k, n in enumerate(names)}   # the last name lowest
        return [dataclasses.replace(o, result=dataclasses.replace(
                    o.result, dissipation=o.result.dissipation * up[o.family])) if o.verdict == "solved" else o
                for o in outs]

    plain = rank(sc, max_cells=4, max_reflections=1, progress=False)
    monkeypatch.setattr(rk, "solve_families", nudged)
    shifted = rank(sc, max_cells=4, max_reflections=1, progress=False)
    assert [c.family for c in shifted.configurations] == [c.family for c in plain.configurations]
    assert [c.aliases for c in shifted.configurations] == [c.aliases for c in plain.configurations]
    for cls in plain.classes:
        names = [plain.configurations[i].family for i in cls.members]
        assert names == sorted(names)
    assert len(plain.classes[0].members) > 1   # the case this test is for: a class of several entries
