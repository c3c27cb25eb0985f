"""Branched families, the layout-LP grid candidate and the branched space of the ranking (issue 13).

Independent sources: the evaluator at the optimised layout; the energy identity s_walls = 1 + e; the
layout LP's own mechanism converted and evaluated (a second method for the templates' defaults);
the paper's closed forms (s_min(mu), the X curve); box symmetries (invariance).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from derivations import cli_run
from sbopt import theory
from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.families.branched import TEMPLATES, branched_families, branched_family
from sbopt.families.spec import family_from_spec, family_spec
from sbopt.families.symmetry import transform_bands, verify
from sbopt.nlp import FamilySolver
from sbopt.ranking import rank
from sbopt.scene import Scene

MU, MU_W = 0.226, 0.12


def frictional(t):
    return Scene.from_aspect(t, MU, wall_friction=MU_W)


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_template_symmetries_hold_and_map_the_dissipation(name):
    """INVARIANCE: every derived symmetry maps the layout at theta onto the transformed layout
    (verify), and the evaluator gives the same e for a layout and its image under the transform."""
    fam = branched_family(name)
    sc = frictional(0.7)
    assert {s.transform for s in fam.symmetries} >= {"mirror_x"}
    assert verify(fam, sc.box, seed=3, samples=4) == []
    th = np.asarray(fam.theta0, float)
    cfg = fam.configuration(th, sc.box)
    ev = evaluate(sc, cfg)
    for s in fam.symmetries:
        img = Configuration.from_bands(sc.box, transform_bands(s.transform, fam.bands(th, sc.box),
                                                               sc.box.width, sc.box.height))
        ev2 = evaluate(sc, img)
        assert ev2.realizable == ev.realizable
        if ev.realizable:
            assert ev2.dissipation == pytest.approx(ev.dissipation, rel=1e-9, abs=1e-12)


def test_templates_round_trip_through_their_spec():
    for fam in branched_families():
        again = family_from_spec(json.loads(json.dumps(family_spec(fam))))
        assert again.name == fam.name and again.theta0 == fam.theta0


@pytest.mark.parametrize("aspect,name,domains", [(0.7, "x-half-x", 10), (0.5, "double-half-x", 20)])
def test_template_defaults_are_the_grid_mechanisms_of_the_layout_lp(aspect, name, domains):
    """SECOND METHOD: the templates' defaults were read off the layout LP's 17 x 17 mechanisms; the LP's
    own mechanism, converted and evaluated, has the same domains and the same s as the template."""
    from sbopt.layout.convert import layout_to_configuration
    from sbopt.layout.search import layout_search

    sc = frictional(aspect)
    grid = layout_to_configuration(layout_search(sc, nodes=(17, 17)), sc.box)
    ev_grid = evaluate(sc, grid)
    fam = branched_family(name)
    cfg = fam.configuration(fam.theta0, sc.box)
    ev = evaluate(sc, cfg)
    assert len(cfg.domains) == len(grid.domains) == domains
    assert ev.realizable and ev_grid.realizable
    assert ev.stress_ratio == pytest.approx(ev_grid.stress_ratio, rel=1e-9)


@pytest.mark.parametrize("aspect,name,bound", [(0.7, "x-half-x", 1.6956), (0.5, "double-half-x", 1.8415)])
def test_branched_optimum_meets_the_issue_bounds(aspect, name, bound):
    """ISSUE 13 acceptance (mu = 0.226, mu_w = 0.12): the branched space reaches s <= 1.6956 at
    tan(beta) = 0.7 and <= 1.8415 at 0.5 (the grid mechanisms' values, evaluator-checked). Checked by
    the EVALUATOR at the optimised layout (realizable, same e) and by the ENERGY IDENTITY: the wall
    stress ratio from the force balance equals 1 + e from the dissipation."""
    sc = frictional(aspect)
    res = FamilySolver(branched_family(name)).solve(sc)
    assert res.success and res.topology_preserved
    ev = evaluate(sc, Configuration.from_bands(sc.box, branched_family(name).bands(res.theta, sc.box)))
    assert ev.realizable
    assert ev.dissipation == pytest.approx(res.dissipation, rel=1e-7)
    assert res.stress_ratio_walls == pytest.approx(1.0 + res.dissipation, rel=1e-7)
    assert ev.stress_ratio <= bound
    # and below the paper's X there (the ranking's winner in the paper's space at 0.7)
    if aspect == 0.7:
        assert ev.stress_ratio < float(theory.x_stress_ratio(aspect, MU)) - 1e-3


@pytest.mark.slow
@pytest.mark.xfail(strict=False, reason="the NLP of double-half-x at tan(beta) = 0.7 ends at e = 0.75458 or at the "
                   "X's 0.71042 depending on perturbations of its start of about 1e-11 (docs/frictional-optimum.md)")
def test_double_half_x_at_aspect_0_7_reaches_the_x():
    """A recorded sensitivity of one template's local optimum. On 2026-12-15 (commit 21b5c83) the NLP
    brought this template to the X: e = 0.71042194094, within 1.2e-11 of the X's e. The X's value is the
    paper's closed form, `theory.x_stress_ratio`, 1.710422 here, so the family's minimum within its
    bounds is at most that value. Where the NLP ends flips with changes of its start of about 1e-11:
    HiGHS's presolve setting, and whether the least-norm start forces cost the optimum or the optimum
    plus 1e-11 (it passes with the forces as kept). Not strict: which side a change lands on is not a
    regression of the physics. That changes no ranking, because x-half-x is below both."""
    sc = frictional(0.7)
    res = FamilySolver(branched_family("double-half-x")).solve(sc)
    assert res.success
    assert res.stress_ratio <= float(theory.x_stress_ratio(0.7, MU)) + 1e-8


def test_in_the_paper_space_only_the_x_has_no_wall_slip():
    """The paper's statement, within its class (the EVALUATOR at each ranked configuration's bands,
    tan(beta) = 0.7, lattices up to 2 x 2 and paths up to 2 reflections): every configuration but the X
    slips somewhere along a wall."""
    sc = frictional(0.7)
    r = rank(sc, max_cells=2, max_reflections=2, progress=False, workers=2)
    for c in r.configurations:
        ev = evaluate(sc, Configuration.from_bands(sc.box, c.bands))
        slip = 0.0 if ev.contact_slip is None or not len(ev.contact_slip) else float(np.max(np.abs(ev.contact_slip)))
        if c.family == "X":
            assert slip <= 1e-9
        else:
            assert slip > 1e-6, c.family


def test_x_half_x_has_no_wall_slip_at_its_optimum():
    """The paper: "the X is the only configuration without wall slip" (within its class). The
    EVALUATOR at the branched optimum at tan(beta) = 0.7 finds every wall contact sticking: the
    statement does not hold in the branched space (docs/frictional-optimum.md)."""
    sc = frictional(0.7)
    fam = branched_family("x-half-x")
    res = FamilySolver(fam).solve(sc)
    ev = evaluate(sc, fam.configuration(res.theta, sc.box))
    assert ev.realizable and ev.contact_slip is not None
    assert np.max(np.abs(ev.contact_slip)) <= 1e-9 * sc.box.size


@pytest.mark.parametrize("aspect", [1.25, pytest.param(1.6, marks=pytest.mark.slow)])
def test_x_stays_the_unique_optimum_in_the_branched_space(aspect):
    """ISSUE 13 acceptance: at tan(beta) = 1.25 and 1.6 the X is the unique optimum of the branched
    space too, with a margin, and the grid layout is not below it (branched layouts that collapse onto
    the X, their extra segments not sliding, are its aliases). CLOSED FORM: the paper's X curve.
    (At 1.0 it is not: next test.)"""
    sc = frictional(aspect)
    r = rank(sc, max_cells=2, max_reflections=1, progress=False, workers=2, space="branched")
    best = {r.configurations[i].family for i in r.classes[0].members}
    assert best == {"X"} and r.optimum["unique"] and r.optimum["margin"] > 1e-4
    assert r.optimum["space"] == "branched"
    assert r.classes[0].stress_ratio == pytest.approx(float(theory.x_stress_ratio(aspect, MU)), rel=1e-8)
    g = r.optimum["global_check"]
    assert g["below_best"] is False and g["grid_stress_ratio"] >= r.classes[0].stress_ratio - 1e-9


def test_a_template_whose_bands_coincide_at_its_optimum_stands_for_the_merged_layout():
    """double-half-x at tan(beta) = 1.0: the NLP ends where pairs of its bands coincide exactly, so the
    layout at theta* does not rebuild (a repeated segment). The search once reported it as "the optimum is
    not realizable" and retried it twice. Now the family stands for the merged layout: the EVALUATOR
    finds that layout realizable with the NLP's e, which is the X's (CLOSED FORM of the X curve, whose
    mechanism the merged layout is: its extra segments do not slide). The ranking compares that layout
    (``layout_of``) with the others; at 4x4 / 3 it is an alias of the X."""
    from sbopt.search.identity import layout_of
    from sbopt.search.run import decide

    sc = frictional(1.0)
    fam = branched_family("double-half-x")
    oc = decide(fam, sc)
    assert oc.verdict == "solved" and oc.attempts == 1
    cfg, ev = layout_of(oc.result)
    assert oc.result.configuration is None and cfg is not None
    assert ev.realizable
    x_s = float(theory.x_stress_ratio(1.0, MU))
    assert ev.stress_ratio == pytest.approx(x_s, rel=1e-8)
    assert oc.result.stress_ratio == pytest.approx(x_s, rel=1e-8)
    assert ev.stress_ratio == pytest.approx(ev.stress_ratio_energy, rel=1e-9)  # s_walls = 1 + e
    assert oc.result.to_dict()["realizable"] is True
    # ranked on its own it is an entry itself, drawn from the merged layout's bands
    r = rank(sc, families=[fam], grid=0, workers=1, progress=False)
    entry = r.configurations[0]
    assert entry.realizable and entry.stress_ratio == pytest.approx(x_s, rel=1e-8)
    again = evaluate(sc, Configuration.from_bands(sc.box, entry.bands))
    assert again.stress_ratio == pytest.approx(x_s, rel=1e-8)


def test_a_solver_reused_across_a_sweep_decides_as_a_fresh_one():
    """A sweep keeps each family's compiled NLPs, whose independent rows were chosen at the scene where
    they were made. double-half-x solved at tan(beta) = 0.5 and 0.7 first once ended at 1.0 on a degenerate
    point the evaluator did not confirm (e = 0.7096); a fresh solver reaches the X. Now an unconfirmed
    optimum of a reused problem is solved again with its rows chosen at this start, and the result equals
    the FRESH SOLVER's (a second method) and the X's CLOSED FORM."""
    from sbopt.search.run import SEARCH_OPTIONS, SEARCH_ROUNDS

    fam = branched_family("double-half-x")

    def solver():
        return FamilySolver(fam, options=SEARCH_OPTIONS, check_failed=False, rounds=SEARCH_ROUNDS)

    swept = solver()
    for t in (0.5, 0.7):
        swept.solve(frictional(t))
    res = swept.solve(frictional(1.0))
    fresh = solver().solve(frictional(1.0))
    assert res.realized and fresh.realized
    assert res.stress_ratio == pytest.approx(fresh.stress_ratio, rel=1e-9)
    assert res.stress_ratio == pytest.approx(float(theory.x_stress_ratio(1.0, MU)), rel=1e-8)


def test_at_aspect_one_a_branched_layout_is_below_the_x():
    """Found by this package (issue 13 expected the X to stay unique at tan(beta) = 1.0): the branched
    x-half-x reaches s = 1.58327 against the X's 1.58398 (CLOSED FORM of the X curve), every segment
    sliding and no wall slip. Checked by the EVALUATOR at the optimised layout and by the ENERGY
    IDENTITY s_walls = 1 + e; the margin is 7e-4, far above the NLP's accuracy (1e-9)."""
    sc = frictional(1.0)
    fam = branched_family("x-half-x")
    res = FamilySolver(fam).solve(sc)
    ev = evaluate(sc, fam.configuration(res.theta, sc.box))
    x_s = float(theory.x_stress_ratio(1.0, MU))
    assert ev.realizable and ev.dissipation == pytest.approx(res.dissipation, rel=1e-7)
    assert res.stress_ratio_walls == pytest.approx(1.0 + res.dissipation, rel=1e-7)
    assert x_s - ev.stress_ratio > 5e-4
    slip = np.abs(ev.segment_slip)
    assert slip.min() > 1e-3 * slip.max()  # a mechanism of its own, not the X with idle lenses


@pytest.mark.parametrize("aspect", [0.6, pytest.param(1.3, marks=pytest.mark.slow)])
def test_frictionless_nothing_below_s_min_in_the_branched_space(aspect):
    """CLOSED FORM: s_min(mu) bounds every layout with frictionless walls (the paper). Nothing in the
    branched space is below it by more than 1e-9; branched layouts that reach it join the degenerate
    best class."""
    mu = 0.2176
    sc = Scene.from_aspect(aspect, mu)
    s_min = float(theory.stress_ratio_min(mu))
    r = rank(sc, max_cells=2, max_reflections=1, progress=False, workers=2, space="branched")
    assert all(c.stress_ratio >= s_min - 1e-9 for c in r.configurations)
    for c in r.configurations:
        if abs(c.stress_ratio - s_min) <= 1e-9 * s_min:
            assert c.class_id == 0
    g = r.optimum["global_check"]
    assert g["lp_stress_ratio"] >= s_min - 1e-9 and g["grid_stress_ratio"] >= s_min - 1e-9


def test_ranked_bands_feed_back_into_evaluate(tmp_path, capsys):
    """Every ranked configuration carries its bands in the layout JSON form: `sbopt evaluate` on them
    gives the ranking's s (the EVALUATOR, through the command line)."""
    sc = frictional(0.7)
    r = rank(sc, families=[branched_family("x-half-x")], progress=False, grid=0)
    c = r.configurations[0]
    path = tmp_path / "best.json"
    path.write_text(json.dumps(c.layout(sc)))
    code, out, err = cli_run(capsys, "evaluate", str(path))
    assert code == 0, err
    assert json.loads(out)["stress_ratio"] == pytest.approx(c.stress_ratio, rel=1e-7)


def test_paper_space_global_check_flags_the_branched_winner():
    """In the paper's space a grid is a check only: at tan(beta) = 0.7 the 11 x 11 grid layout (the
    EVALUATOR's s) is below the X (the CLOSED FORM of the X curve, 1.7104): the check says so, the note
    says the paper-class optimum is not the global one, and the grid layout is not ranked."""
    sc = frictional(0.7)
    x_s = float(theory.x_stress_ratio(0.7, MU))
    r = rank(sc, max_cells=1, max_reflections=0, progress=False, workers=1, grid=11)
    g = r.optimum["global_check"]
    assert r.optimum["space"] == "paper"
    assert g["grid_stress_ratio"] < x_s and g["below_best"] is True
    assert "not the global one" in r.optimum["note"]
    assert all(not c.family.startswith("layout-lp") for c in r.configurations)


@pytest.mark.parametrize("argv,needle", [(["--space", "wide"], "--space"), (["--grid", "1"], "--grid"),
                                         (["--grid", "99"], "--grid")])
def test_rank_space_and_grid_flags_refuse_bad_values(capsys, argv, needle):
    code, out, err = cli_run(capsys, "rank", "--aspect", "0.7", "--mu", "0.226", *argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err


def test_a_ranking_won_by_the_grid_layout_is_drawn_from_its_bands(tmp_path, capsys):
    """A layout-lp entry has no family to rebuild from its spec: `sbopt plot` draws it from its bands,
    and the drawn layout is the one ranked (the EVALUATOR at the bands gives the ranked s)."""
    from sbopt.catalogue import rebuild
    from sbopt.families import x_pattern

    sc = frictional(0.7)
    r = rank(sc, families=[x_pattern()], progress=False, space="branched", grid=9)
    best = r.configurations[0]
    assert best.family == "layout-lp 9x9"   # the grid layout beats the X at 0.7 (closed form 1.7104)
    assert best.stress_ratio < float(theory.x_stress_ratio(0.7, MU))
    # to 1e-7: the bands are the arrangement's snapped vertices (within 1e-9 of the box), and s moves
    # by a few times that
    assert evaluate(sc, rebuild(best, sc)).stress_ratio == pytest.approx(best.stress_ratio, rel=1e-7)
    path = tmp_path / "rank.json"
    path.write_text(json.dumps(r.to_dict()))
    code, out, err = cli_run(capsys, "plot", str(path), "--out", str(tmp_path))
    assert code == 0, err
    assert json.loads(out)["figures"]


def test_a_grid_layout_that_reproduces_a_family_is_its_alias_and_keeps_it_unique():
    """At tan(beta) = 0.7 the polished 11 x 11 grid layout reproduces x-half-x's optimum (39 domains with
    slivers against 10; the EVALUATOR's s agree within the class tolerance): it is the family's alias,
    and the optimum stays unique."""
    from sbopt.families import x_pattern

    sc = frictional(0.7)
    r = rank(sc, families=[x_pattern(), branched_family("x-half-x")], progress=False, space="branched", grid=11)
    best = r.configurations[0]
    assert best.family == "branched x-half-x" and r.optimum["unique"]
    assert "layout-lp 11x11" in best.aliases
    assert r.optimum["global_check"]["below_best"] is False


def test_an_undecided_global_check_says_so():
    """A grid mechanism the evaluator cannot check leaves the check undecided (None) with its reason,
    never a silent False."""
    from sbopt.search.grid import global_check
    from sbopt.search.run import Outcome

    oc = Outcome("layout-lp 41x41", "solver_failed", "lp=1.69; the 41 x 41 grid mechanism was not converted (x)")
    g = global_check(oc, 1.71, 1e-7, 1e-10)
    assert g["below_best"] is None and g["lp_stress_ratio"] == 1.69 and "not converted" in g["reason"]


@pytest.mark.slow
def test_the_polished_grid_layout_at_2_28_is_stable_under_round_off():
    """At tan(beta) = 2.28 the polish of the 11 x 11 grid layout can end where two or more vertices meet,
    and whether they do changed with a 2e-16 change of the aspect ratio on one machine (they met at
    2.2800000000000002 and not at 2.28) and with neither on another: round-off decides it. The candidate
    is the layout the EVALUATOR checked either way: both aspect ratios give the same s to 1e-7 (the two
    problems differ by round-off), both below the unpolished grid layout, the ranked bands fed back to the
    evaluator give that s, its wall forces give it too (s = 1 + e), and the note says that vertices met
    exactly when the polished arrangement is not the grid layout's (isomorphism, checked here)."""
    from sbopt.layout.polish import layout_family
    from sbopt.layout.search import layout_search
    from sbopt.search.grid import grid_outcome

    values = []
    for t in (2.28, 2.2800000000000002):
        sc = frictional(t)
        oc, _ = grid_outcome(sc, 11)
        grid = float(dict(p.split("=") for p in oc.reason.split("; "))["grid"])
        assert oc.result.status.startswith("polished grid layout")
        assert oc.result.stress_ratio < grid - 1e-3
        met = any("vertices met" in n for n in oc.result.notes)
        fam = layout_family(layout_search(sc, nodes=(11, 11)), sc)
        assert met == (not oc.result.configuration.is_isomorphic(fam.configuration(fam.theta0, sc.box)))
        ev = evaluate(sc, Configuration.from_bands(sc.box, oc.result.configuration.bands))
        assert ev.stress_ratio_energy == pytest.approx(oc.result.stress_ratio, rel=1e-12)
        assert ev.stress_ratio == pytest.approx(ev.stress_ratio_energy, rel=1e-8)  # s_walls = 1 + e
        values.append(oc.result.stress_ratio)
    assert values[0] == pytest.approx(values[1], rel=1e-7)


def test_a_polish_whose_vertices_met_is_still_the_candidate_the_evaluator_checked(monkeypatch):
    """The branch of the grid candidate where the polished vertices met (the arrangement is not the grid
    layout's: measured at tan(beta) = 2.28 on one machine, round-off decides it). A spy marks the polish's
    topology as changed; the candidate must still be the layout the EVALUATOR checked at the polished
    vertices (its s from the ranked bands, s = 1 + e from its wall forces), with a note that says the
    vertices met and how many domains the new arrangement has."""
    from dataclasses import replace

    import sbopt.search.grid as grid_mod

    real = grid_mod.FamilySolver

    class Spy(real):
        def solve(self, scene, **kw):
            return replace(super().solve(scene, **kw), topology_preserved=False)

    monkeypatch.setattr(grid_mod, "FamilySolver", Spy)
    sc = frictional(0.7)
    oc, _ = grid_mod.grid_outcome(sc, 9)
    assert oc.result.status.startswith("polished grid layout")
    note = next(n for n in oc.result.notes if "vertices met" in n)
    assert f"{len(oc.result.configuration.domains)} domains" in note
    ev = evaluate(sc, Configuration.from_bands(sc.box, oc.result.configuration.bands))
    assert ev.stress_ratio_energy == pytest.approx(oc.result.stress_ratio, rel=1e-12)
    assert ev.stress_ratio == pytest.approx(ev.stress_ratio_energy, rel=1e-8)  # s_walls = 1 + e
