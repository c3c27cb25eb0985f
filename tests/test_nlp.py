"""The CasADi NLP per family, against the paper's closed forms, brute force and the evaluator."""

import math

import numpy as np
import pytest

from sbopt import theory
from sbopt.evaluate import evaluate
from sbopt.families import diagonal, lattice, mirrored, path_family, x_pattern
from sbopt.nlp import FamilySolver
from sbopt.scene import Scene

LAMBDA = path_family(("top",), "BL", "BR")  # corner, one reflection at the top, corner


def _check_against_evaluator(res, scene):
    # each result is checked by the evaluator at theta*: same e, same s, admissible, realizable
    ev = res.check
    assert ev is not None and ev.admissible and ev.realizable
    assert ev.dissipation == pytest.approx(res.dissipation, rel=1e-8, abs=1e-12)
    assert ev.stress_ratio == pytest.approx(res.stress_ratio, rel=1e-8)
    assert res.stress_ratio_walls == pytest.approx(res.stress_ratio, rel=1e-8)  # identity inside the NLP
    assert res.topology_preserved


@pytest.mark.parametrize("mu", [0.05, 0.1, 0.3, 0.8])  # mu = 0: e = 0 everywhere, no angle is selected
@pytest.mark.parametrize("start", [0.15, 0.5, 0.9])
def test_lambda_reaches_alpha_mc(mu, start):
    # tan(beta) = tan(alpha_MC) / 2: the reflection at the midpoint makes both segments alpha_MC,
    # the optimum of e_d (paper); the NLP must find it from any start
    a = theory.alpha_mc(mu)
    sc = Scene.from_aspect(math.tan(a) / 2, mu=mu)
    res = FamilySolver(LAMBDA).solve(sc, theta0=[start])
    assert res.success
    assert np.max(np.abs(res.angles - a)) < 1e-8
    assert res.dissipation == pytest.approx(theory.diagonal_dissipation(a, mu), rel=1e-10, abs=1e-14)
    _check_against_evaluator(res, sc)


@pytest.mark.parametrize("symmetry", ["off", "auto"])
@pytest.mark.parametrize("q, r", [(2, 1), (1, 2), (3, 2), (2, 3)])
def test_lattice_at_exact_ratio_finds_uniform_cells_at_alpha_mc(q, r, symmetry):
    # tan(alpha_MC) / tan(beta) = q / r: the uniform lattice has all bands at alpha_MC (paper)
    mu = 0.3
    a = theory.alpha_mc(mu)
    sc = Scene.from_aspect(math.tan(a) * r / q, mu=mu)
    fam = lattice(q, r)
    # the family is not convex in theta: the default start (uniform) and two random starts
    # "off": the NLP itself must find the uniform cells; "auto": the symmetric optimum, checked
    res = FamilySolver(fam, symmetry=symmetry).solve(sc, multistart=2, seed=3)
    assert res.success
    assert np.max(np.abs(res.angles - a)) < 1e-8
    assert res.value("theta")[: q - 1] == pytest.approx([1 / q] * (q - 1), abs=1e-8)
    assert res.value("theta")[q - 1 : q + r - 2] == pytest.approx([1 / r] * (r - 1), abs=1e-8)
    assert res.dissipation == pytest.approx(theory.diagonal_dissipation(a, mu), rel=1e-9)
    _check_against_evaluator(res, sc)


def test_lattice_with_angle_fixed_by_box_finds_uniform_cells():
    # any aspect ratio: the cells' angle is atan((q/r) tan beta) (conventions) and the best
    # widths are uniform; compare with the closed form at that angle
    sc = Scene.from_aspect(0.9, mu=0.3)
    res = FamilySolver(lattice(3, 2)).solve(sc, theta0=[0.2, 0.5, 0.3, 0.3])
    assert res.success
    assert res.value("theta")[:3] == pytest.approx([1 / 3, 1 / 3, 1 / 2], abs=1e-7)
    assert res.dissipation == pytest.approx(theory.diagonal_dissipation(math.atan(1.5 * 0.9), 0.3), rel=1e-9)


def test_a_capped_pass_ending_at_a_realizable_layout_is_solved_again_from_there(monkeypatch):
    """The start [0.2, 0.5, 0.3, 0.3] of lattice 3x2 is not realizable (zero forces to start from); with a cap
    of 80 iterations its pass stops short (measured: at e = 0.8079 where the optimum has 0.8064, and from
    a realizable start the solve takes 347 iterations), at a realizable layout of the same topology: the
    solver solves again from there. Independent source: the closed form at the cells' angle
    atan((q/r) tan beta) and the uniform widths (conventions); the work of both solves is counted."""
    import sbopt.nlp.method as M

    monkeypatch.setattr(M, "UNREALIZABLE_START_ITER", 80)
    sc = Scene.from_aspect(0.9, mu=0.3)
    res = FamilySolver(lattice(3, 2)).solve(sc, theta0=[0.2, 0.5, 0.3, 0.3])
    assert any("the capped pass ended at a realizable layout" in n and "solved again" in n for n in res.notes)
    assert res.success and res.iterations > 80
    assert res.value("theta")[:3] == pytest.approx([1 / 3, 1 / 3, 1 / 2], abs=1e-7)
    assert res.dissipation == pytest.approx(theory.diagonal_dissipation(math.atan(1.5 * 0.9), 0.3), rel=1e-9)


def test_zigzag_finds_equal_spacing_and_beats_brute_force():
    # corner-to-corner zigzag BL -> top -> bottom -> TR with free reflection points:
    # second method: a brute-force scan of the evaluator over the admissible points
    sc = Scene.from_aspect(1.1, mu=0.3)
    fam = path_family(("top", "bottom"), "BL", "TR")
    res = FamilySolver(fam).solve(sc, theta0=[0.2, 0.3])
    assert res.value("theta") == pytest.approx([1 / 3, 2 / 3], abs=1e-7)
    best = np.inf
    for t1 in np.linspace(0.05, 0.95, 19):
        for t2 in np.linspace(0.05, 0.95, 19):
            ev = evaluate(sc, fam.configuration([t1, t2], sc.box))
            if ev.realizable:
                best = min(best, ev.dissipation)
    assert res.dissipation <= best + 1e-12
    # equal spacing: three segments at atan(3 tan beta) (the lattice 3 x 1 angle)
    assert res.dissipation == pytest.approx(theory.diagonal_dissipation(math.atan(3 * 1.1), 0.3), rel=1e-9)


def test_frictional_x_matches_paper_and_families_differ():
    # paper: with wall friction the X keeps e = s(beta) - 1; other families pay for wall slip
    sc = Scene.from_aspect(1.2, mu=0.226, wall_friction=0.12)
    x = FamilySolver(x_pattern()).solve(sc)
    assert x.success
    assert x.dissipation == pytest.approx(theory.x_stress_ratio(1.2, 0.226) - 1, rel=1e-10)
    _check_against_evaluator(x, sc)
    d = FamilySolver(diagonal()).solve(sc)
    cell = FamilySolver(path_family(("bottom", "right", "top", "left"))).solve(sc)
    assert d.dissipation > x.dissipation + 1e-3 and cell.dissipation > x.dissipation + 1e-3


def test_model_only_what_the_scene_needs():
    # no wall-friction variables when mu_w = 0; static friction only where contacts stick
    fl = FamilySolver(x_pattern()).solve(Scene.from_aspect(1.0, mu=0.3))
    fr = FamilySolver(x_pattern()).solve(Scene.from_aspect(1.0, mu=0.3, wall_friction=0.1))
    assert fl.value("T").size == 0
    assert fr.value("T").size == 4  # the X sticks on all four walls
    assert fl.n_vars < fr.n_vars


def test_one_solver_serves_a_sweep_with_warm_start():
    # full parameter space: the NLP itself must find t = 1/2 (the symmetric reduction would fix it)
    solver = FamilySolver(LAMBDA, symmetry="off")
    prev = None
    mu = 0.3
    for t in (0.5, 0.6, 0.7):
        sc = Scene.from_aspect(t, mu=mu)
        prev = solver.solve(sc, warm=prev)
        # optimum of the Lambda: symmetric by the mirror symmetry of the box
        assert prev.value("theta")[0] == pytest.approx(0.5, abs=1e-8)
        assert prev.dissipation == pytest.approx(theory.diagonal_dissipation(math.atan(2 * t), mu), rel=1e-9)
    assert solver.n_compiled == 1  # compiled once


def test_vertices_running_into_corners_are_reported_and_handed_on():
    # hard case: the closed path bottom-right-left-top with frictional walls lowers its
    # dissipation by pushing its vertices into the corners, where its two bands merge into the
    # falling diagonal. The result must say so, and hand on the diagonal, whose e is the
    # derivation in tests/derivations.py (mirror image: same value).
    from derivations import diagonal_with_wall_friction

    sc = Scene.from_aspect(1.4, mu=0.3, wall_friction=0.2)
    e_diag, _ = diagonal_with_wall_friction(1.4, 0.3, 0.2)
    fam = path_family(("bottom", "right", "left", "top"))
    # from the default start (not realizable: the NLP starts from zero forces) IPOPT's path depends
    # on perturbations of 1e-10; whatever it gives must not be a silent wrong success
    first = FamilySolver(fam).solve(sc)
    assert not first.success or (first.degenerate and first.dissipation >= e_diag * (1 - 1e-9))
    # a non-convex hard case: multistart (seeded) finds the corners
    res = FamilySolver(fam).solve(sc, multistart=3, seed=1)
    assert res.success and res.degenerate and any("degenerate boundary" in n for n in res.notes)
    bcfg, bev = res.boundary
    assert len(bcfg.segments) == 1 and len(bcfg.domains) == 2
    assert bev.dissipation == pytest.approx(e_diag, rel=1e-9)
    # the margin keeps the vertices 1e-3 from the corners: the NLP's e is just above the limit
    assert e_diag <= res.dissipation <= e_diag * (1 + 1e-4)


def test_mirrored_family_and_multistart_are_reproducible():
    # a pattern with its mirror image (paper); the same seed gives the same answer
    sc = Scene.from_aspect(0.8, mu=0.2)
    fam = mirrored(path_family(("top", "bottom"), "BL", "TR"))
    r1 = FamilySolver(fam).solve(sc, multistart=2, seed=7)
    r2 = FamilySolver(fam).solve(sc, multistart=2, seed=7)
    assert r1.dissipation == r2.dissipation and np.array_equal(r1.theta, r2.theta)
    assert r1.check is not None and r1.check.realizable
    _check_against_evaluator(r1, sc)


@pytest.mark.parametrize("t", [0.05, 0.2, 5.0, 20.0])
def test_very_flat_and_very_tall_boxes(t):
    # hard case: tan(beta) from 0.05 to 20; the diagonal has the closed form e_d(beta) where realizable
    mu = 0.02
    sc = Scene.from_aspect(t, mu=mu)
    res = FamilySolver(diagonal()).solve(sc)
    assert res.success
    assert res.dissipation == pytest.approx(theory.diagonal_dissipation(math.atan(t), mu), rel=1e-8)


def test_phi_close_to_alpha():
    # hard case: mu large, steep bands: alpha_MC - phi = pi/4 - phi/2 is small
    mu = 2.0
    a = theory.alpha_mc(mu)
    sc = Scene.from_aspect(math.tan(a) / 2, mu=mu)
    res = FamilySolver(LAMBDA).solve(sc, theta0=[0.3])
    assert np.max(np.abs(res.angles - a)) < 1e-8
    assert res.dissipation == pytest.approx(theory.diagonal_dissipation(a, mu), rel=1e-9)


def test_mu_to_zero():
    sc = Scene.from_aspect(0.5, mu=1e-9)
    res = FamilySolver(LAMBDA).solve(sc, theta0=[0.3])
    assert res.success and res.dissipation >= 0 and res.dissipation < 1e-7


def _counting_evaluator(monkeypatch):
    """Count the driver's evaluator calls (the evaluator itself unchanged)."""
    import sbopt.nlp.method as method

    calls = []

    def counted(*a, **kw):
        calls.append(1)
        return evaluate(*a, **kw)

    monkeypatch.setattr(method, "evaluate", counted)
    return calls


def test_a_family_without_parameters_is_evaluated_once(monkeypatch):
    """The X has no parameters: theta* is the start, so the check at theta* is the start's evaluation
    (not repeated). CLOSED FORM: the paper's X curve s(beta) with frictional walls; the EVALUATOR run
    afresh here agrees with the result and with its check."""
    sc = Scene.from_aspect(1.2, mu=0.226, wall_friction=0.12)
    solver = FamilySolver(x_pattern())
    calls = _counting_evaluator(monkeypatch)
    for _ in range(2):  # a first and a second (warm) solve
        calls.clear()
        res = solver.solve(sc)
        assert len(calls) == 1
        assert res.success and res.topology_preserved and not res.degenerate
        assert res.stress_ratio == pytest.approx(float(theory.x_stress_ratio(1.2, 0.226)), rel=1e-10)
        fresh = evaluate(sc, x_pattern().configuration([], sc.box))
        assert res.check.realizable and res.check.dissipation == pytest.approx(fresh.dissipation, rel=1e-12)
        _check_against_evaluator(res, sc)


def test_breaking_check_does_not_evaluate_a_candidate_that_is_not_lower(monkeypatch):
    """The Lambda path from its symmetric start t = 1/2 at tan(beta) = tan(alpha_MC)/2: the symmetric
    optimum is the minimum (CLOSED FORM: both segments at alpha_MC, e = e_d(alpha_MC)); the
    symmetry-breaking check's candidate is not lower, so it is not evaluated. On the fixed points of the
    mirror the Lambda has no free parameter: the optimum is the start, evaluated once (before: 3 calls)."""
    mu = 0.3
    a = theory.alpha_mc(mu)
    sc = Scene.from_aspect(math.tan(a) / 2, mu=mu)
    calls = _counting_evaluator(monkeypatch)
    res = FamilySolver(LAMBDA).solve(sc)
    assert res.symmetry == ("mirror_x",) and res.symmetry_check == "stable" and len(calls) == 1
    assert any("perturbed start gave e = " in n and "not lower" in n for n in res.notes)
    assert res.theta == pytest.approx([0.5], abs=1e-9)
    assert res.dissipation == pytest.approx(theory.diagonal_dissipation(a, mu), rel=1e-10)
    _check_against_evaluator(res, sc)


def test_an_unmoved_start_that_is_not_realizable_keeps_its_least_violation():
    """The driver's start evaluation skips the least violation; a result whose theta* is the start (no
    parameters) still reports it, equal to the evaluator's own (second method: a full evaluation)."""
    from sbopt.nlp.method import optimize

    sc = Scene.from_aspect(0.2, mu=0.5)  # tan(beta) < mu: no band can slide
    fam = diagonal()
    res = optimize(fam, sc)
    full = evaluate(sc, fam.configuration(fam.theta0, sc.box))
    assert not res.check.realizable and res.check.violation == pytest.approx(full.violation, rel=1e-12)
    assert full.violation > 0


def test_a_restoration_cap_reaches_ipopt():
    """``max_resto_iter`` is IPOPT's cap on successive restoration-phase iterations. Independent source:
    ``x1^2 + x2^2 + 1 = 0`` has no real solution (derivation: the left side is at least 1), so IPOPT
    must restore feasibility; without the cap it ends by detecting local infeasibility, and with a cap
    of 0 the first restoration iteration ends the pass (IPOPT maps that to Maximum_Iterations_Exceeded),
    long before the iteration cap."""
    import casadi as ca

    from sbopt.nlp.solver import CompiledSolvers

    x = ca.SX.sym("x", 2)
    prob = {"x": x, "p": ca.SX.sym("p", 0), "f": ca.sumsqr(x), "g": ca.vertcat(ca.sumsqr(x) + 1, x[0] - x[1])}
    cs = CompiledSolvers(prob, "infeasible_toy")
    args = (np.array([1.0, 2.0]), [], np.full(2, -np.inf), np.full(2, np.inf), np.zeros(2), np.zeros(2))
    _, free = cs.solve(*args, rounds=1, max_iter=200)
    _, capped = cs.solve(*args, rounds=1, max_iter=200, max_resto_iter=0)
    assert free["return_status"] == "Infeasible_Problem_Detected"
    assert capped["return_status"] == "Maximum_Iterations_Exceeded" and capped["iter_count"] < 200


def test_a_start_that_is_not_realizable_gets_one_capped_pass(monkeypatch):
    """A start whose mechanism no force layout realizes gets one IPOPT pass, with both caps handed to
    the solver (the iteration cap and the restoration cap), and a failed result names the cap that
    ended it: fewer iterations than the iteration cap mean the restoration cap did."""
    from sbopt.nlp import method
    from sbopt.nlp.problem import FamilyNLP

    calls = []
    orig = FamilyNLP.solve

    def spy(self, scene, x0, rounds=3, polish=True, max_iter=None, max_resto_iter=None, exact_first=False):
        calls.append((rounds, max_iter, max_resto_iter))
        return orig(self, scene, x0, rounds, polish, max_iter, max_resto_iter, exact_first)

    monkeypatch.setattr(FamilyNLP, "solve", spy)
    sc = Scene.from_aspect(0.6, mu=0.2176)
    fam = mirrored(path_family(("right", "left", "top"), "BL", "BR"))
    start = evaluate(sc, fam.configuration(fam.theta0, sc.box))
    assert not start.realizable  # the premise: the default start is not realizable
    res = FamilySolver(fam, check_failed=False).solve(sc)
    assert calls[0] == (1, method.UNREALIZABLE_START_ITER, method.UNREALIZABLE_START_RESTO)
    if res.status == "Maximum_Iterations_Exceeded":
        cap = "restoration iterations" if res.iterations < method.UNREALIZABLE_START_ITER else "iterations (the cap"
        assert any(cap in n for n in res.notes), res.notes


def test_the_reduced_nlp_is_the_full_one_on_the_fixed_points(monkeypatch):
    """Lattice 3x2 from its uniform start, frictionless walls (tan(beta) = 0.6): its NLP on the fixed points
    of its symmetries and the full NLP of the symmetry-breaking check are made from one set of
    expressions (built once: a spy counts the builds). IDENTITY of the reduction: at random points the
    reduced NLP's objective and rows equal the full NLP's at the expanded parameters
    ``theta = matrix @ th + offset`` (same v and f), followed by the dependent parameters themselves
    (their own bounds as rows); the reduced solution is a feasible point of the full NLP."""
    import sbopt.nlp.method as method
    from sbopt.nlp.problem import FamilyNLP, full_problem, scene_parameters

    builds = []
    monkeypatch.setattr(method, "full_problem", lambda *a, **k: builds.append(a[0].name) or full_problem(*a, **k))
    monkeypatch.setenv("SBOPT_NO_CACHE", "1")
    method.pool.clear()  # nothing kept from another test's solve
    fam = lattice(3, 2)
    sc = Scene.from_aspect(0.6, mu=0.2176)
    solver = FamilySolver(fam)
    res = solver.solve(sc)
    assert res.success and res.symmetry and res.symmetry_check == "stable"
    assert builds == [fam.name]  # the reduced NLP and the check's full one: one build
    nlps = list(solver._nlps.values())
    red_nlp = next(n for n in nlps if n.reduction is not None)
    full_nlp = next(n for n in nlps if n.reduction is None)
    red = red_nlp.reduction
    T = np.asarray(red.matrix, float).reshape(fam.n_params, red.n_free)
    p = scene_parameters(sc)
    rng = np.random.default_rng(3)
    n_rest = red_nlp.n_vars - red.n_free
    for _ in range(5):
        th = rng.uniform(0.2, 0.4, red.n_free)
        rest = rng.standard_normal(n_rest)
        theta = T @ th + np.asarray(red.offset, float)
        g_red = np.asarray(red_nlp._g_all(np.concatenate([th, rest]), p)).ravel()
        g_full = np.asarray(full_nlp._g_all(np.concatenate([theta, rest]), p)).ravel()
        dependent = [theta[i] for i in red.dependent]
        assert len(g_red) == len(g_full) + len(dependent)
        np.testing.assert_allclose(g_red, np.concatenate([g_full, dependent]), rtol=1e-13, atol=1e-13)
        f_red = float(red_nlp._fg(np.concatenate([th, rest]), p)[0])
        f_full = float(full_nlp._fg(np.concatenate([theta, rest]), p)[0])
        assert f_red == pytest.approx(f_full, rel=1e-13, abs=1e-13)
    x_red = res.x if len(res.x) == red_nlp.n_vars else None  # the symmetric optimum (the check kept it)
    assert x_red is not None and len(red.dependent) > 0
    x_full = np.concatenate([T @ x_red[: red.n_free] + np.asarray(red.offset, float), x_red[red.n_free:]])
    g = np.asarray(full_nlp._g_all(x_full, p)).ravel()
    assert np.max(np.concatenate([full_nlp._lbg_all - g, g - full_nlp._ubg_all])) <= 1e-9
    assert isinstance(red_nlp, FamilyNLP) and solver._full is None  # the expressions do not outlive the solve


def test_a_polish_afterwards_is_the_polished_solve():
    """``CompiledSolvers.polish`` on an unpolished result gives the point and iteration count of the
    polished solve from the same start (second method: ``solve(..., polish=True)``, which runs the same
    passes and then the same polish); a result whose last pass did not converge is left as it is."""
    import casadi as ca

    from sbopt.nlp.solver import CompiledSolvers

    x = ca.SX.sym("x", 2)
    prob = {"x": x, "p": ca.SX.sym("p", 0), "f": (x[0] - 1) ** 2 + (x[1] - 2) ** 4 + x[0] * x[1],
            "g": x[0] + x[1]}
    cs = CompiledSolvers(prob, "polish_toy")
    args = (np.array([3.0, -1.0]), [], np.full(2, -5.0), np.full(2, 5.0), np.array([-1.0]), np.array([4.0]))
    xa, sa = cs.solve(*args, rounds=2, polish=True)
    xr, sr = cs.solve(*args, rounds=2, polish=False)
    xb, sb = cs.polish(xr, *args[1:], sr)
    assert sr["return_status"] == "Solve_Succeeded" and sr["rounds"] == 1  # the quasi-Newton pass converged
    assert sb["iter_count"] > sr["iter_count"]  # the polish ran
    assert np.array_equal(xa, xb) and sa["iter_count"] == sb["iter_count"]
    xc, sc = cs.solve(*args, rounds=1, polish=False, max_iter=1)
    assert sc["return_status"] != "Solve_Succeeded"
    xd, sd = cs.polish(xc, *args[1:], sc)
    assert np.array_equal(xc, xd) and sd["iter_count"] == sc["iter_count"]


def test_an_exact_hessian_first_pass_reaches_the_same_minimum_and_is_not_polished_again():
    """``exact_first``: the passes start with the exact Hessian. SECOND METHOD: the quasi-Newton-first
    solve from the same start (both converge to the one minimum of this strictly convex toy, whose
    stationarity ``2(x0 - 1) + x1 = 0``, ``4(x1 - 2)^3 + x0 = 0`` the test checks too); a converged
    exact-Hessian pass is not polished (the polish is the exact-Hessian pass it already is)."""
    import casadi as ca

    from sbopt.nlp.solver import CompiledSolvers

    x = ca.SX.sym("x", 2)
    prob = {"x": x, "p": ca.SX.sym("p", 0), "f": (x[0] - 1) ** 2 + (x[1] - 2) ** 4 + x[0] * x[1],
            "g": x[0] + x[1]}
    cs = CompiledSolvers(prob, "exact_first_toy")
    args = (np.array([3.0, -1.0]), [], np.full(2, -5.0), np.full(2, 5.0), np.array([-1.0]), np.array([4.0]))
    xq, sq = cs.solve(*args, rounds=2)
    xe, se = cs.solve(*args, rounds=2, exact_first=True)
    assert se["return_status"] == "Solve_Succeeded" and se["rounds"] == 1 and se["exact_last"]
    assert not sq["exact_last"] and sq["rounds"] == 1  # quasi-Newton converged, then polished
    assert xe == pytest.approx(xq, abs=1e-8)
    assert 2 * (xe[0] - 1) + xe[1] == pytest.approx(0.0, abs=1e-8)
    assert 4 * (xe[1] - 2) ** 3 + xe[0] == pytest.approx(0.0, abs=1e-8)
    xp, sp = cs.polish(xe, *args[1:], se)
    assert np.array_equal(xp, xe) and sp["iter_count"] == se["iter_count"]


def test_the_breaking_check_of_a_big_nlp_starts_with_the_exact_hessian(monkeypatch):
    """An 8x9 lattice (637 variables at tan(beta) = 0.6, mu = 0.2176; at least ``EXACT_CHECK_VARS``): its
    check's first pass is an exact-Hessian one, and the check finds the symmetric optimum stable.
    INDEPENDENT SOURCE: the optimum is at the uniform cells (the paper's lattice, whose band angle
    ``atan(q/r tan(beta))`` is fixed by the box), checked against the evaluator."""
    import inspect

    from sbopt.families import lattice
    from sbopt.nlp import method
    from sbopt.nlp.solver import CompiledSolvers

    seen = []
    real = CompiledSolvers.solve

    def spy(self, *args, **kwargs):
        a = inspect.signature(real).bind(self, *args, **kwargs)
        a.apply_defaults()
        seen.append((a.arguments["polish"], a.arguments["exact_first"], len(a.arguments["x0"])))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(CompiledSolvers, "solve", spy)
    sc = Scene.from_aspect(0.6, mu=0.2176)
    res = FamilySolver(lattice(8, 9)).solve(sc)
    checks = [s for s in seen if not s[0]]
    assert res.symmetry_check == "stable" and len(checks) == 1
    assert checks[0][2] >= method.EXACT_CHECK_VARS and checks[0][1]
    assert res.theta[:-1] == pytest.approx([1 / 8] * 7 + [1 / 9] * 8, abs=1e-7)
    _check_against_evaluator(res, sc)
