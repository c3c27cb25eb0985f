"""The X curve (generic machinery) and the incomplete X (docs/incomplete-x.md).

Independent sources named per test: the paper's closed forms (sbopt.theory, or written out
here), the generic evaluator of the X layout, brute-force scans, and identities.
"""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from sbopt import theory
from sbopt.configuration import Configuration
from sbopt.errors import InputError
from sbopt.evaluate import evaluate
from sbopt.families import x_pattern
from sbopt.friction import (
    IncompleteXSolver,
    incomplete_x_stress_ratio,
    joining_aspect,
    locking_aspect,
    model_at,
    x_curve,
    x_curve_minimum,
)
from sbopt.scene import Scene

MU, MU_W = 0.226, 0.12  # the paper's frictional-wall values


def paper_x(t, mu):
    # the paper's Eq. (stressratio) with alpha = beta, written out: 1 + mu (tan^2 + 1) / (tan - mu)
    return 1.0 + mu * (t * t + 1.0) / (t - mu)


def hand_inverse_s(alpha2, t, mu, mu_w):
    # derivation by hand (docs/incomplete-x.md, eliminating P2): 1/s = 1/s_d(alpha2) - mu_w (cot b - cot a2),
    # with s_d the frictionless band's stress ratio from sbopt.theory
    return 1.0 / theory.stress_ratio(alpha2, mu) - mu_w * (1.0 / t - 1.0 / math.tan(alpha2))


def hand_alpha2_star(mu, mu_w):
    # maximiser of 1/s over alpha2 by bounded Brent on the hand formula (independent of the code's quadratic)
    r = minimize_scalar(lambda a: -hand_inverse_s(a, 1.0, mu, mu_w), bounds=(math.atan(mu) + 1e-9, math.pi / 2 - 1e-9),
                        method="bounded", options={"xatol": 1e-12})
    return r.x


# --- the X curve ------------------------------------------------------------------------------------------
def test_x_curve_from_family_solver_equals_paper():
    aspects = [0.35, 0.8, 1.6, 3.0]
    for (t, s) in x_curve(aspects, MU, MU_W, method="nlp"):
        assert s == pytest.approx(paper_x(t, MU), rel=1e-9)
        assert s == pytest.approx(theory.x_stress_ratio(t, MU), rel=1e-9)


def test_x_curve_minimum_at_tan_alpha_mc():
    t_min, s_min = x_curve_minimum(MU, MU_W, bracket=(0.5, 3.0), xatol=1e-6)
    assert t_min == pytest.approx(math.tan(math.pi / 4 + math.atan(MU) / 2), abs=1e-4)  # paper: tan(alpha_MC)
    assert s_min == pytest.approx((MU + math.sqrt(1 + MU * MU)) ** 2, rel=1e-9)  # paper: s at alpha_MC


# --- the incomplete X -------------------------------------------------------------------------------------
def _scan_point(a, t):
    try:
        return model_at(a, t, MU, MU_W).stress_ratio
    except InputError:
        return np.inf


def test_brute_force_scan_equals_casadi_optimum():
    # (d) a scan over alpha2 of the numpy force balance (model_at) and of the hand formula vs IPOPT
    solver = IncompleteXSolver()
    for t in (0.25, 0.45, 0.7):
        res = solver.solve(t, MU, MU_W)
        grid = np.linspace(math.atan(t), math.pi / 2 - 1e-3, 4001)
        s_scan = np.array([_scan_point(a, t) for a in grid])  # inf where the walls lock
        i = int(np.argmin(s_scan))
        assert res.stress_ratio == pytest.approx(s_scan[i], rel=1e-6)
        assert res.stress_ratio <= s_scan[i] * (1 + 1e-12)
        assert res.alpha2 == pytest.approx(grid[i], abs=2 * (grid[1] - grid[0]))
        inv = np.array([hand_inverse_s(a, t, MU, MU_W) for a in grid])
        ok = np.isfinite(s_scan)
        assert np.array_equal(ok, inv > 0)  # the force balance has a solution exactly where 1/s > 0
        assert np.allclose(s_scan[ok], 1.0 / inv[ok], rtol=1e-9)  # s up to 4e4 near the lock


def test_force_balances_hold_at_the_optimum():
    # identity: the three balances of docs/incomplete-x.md with the optimum's values
    r = IncompleteXSolver().solve(0.4, MU, MU_W)
    st = r.state
    assert st.alpha1 == pytest.approx(math.pi / 4 + math.atan(MU) / 2)
    assert st.P1 * (1 - MU / math.tan(st.alpha1)) == pytest.approx(1.0, rel=1e-12)
    assert st.stress_ratio == pytest.approx(st.P2 * (1 + MU * math.tan(st.alpha2)), rel=1e-12)
    lhs = st.P2 * (1 - MU / math.tan(st.alpha2))
    assert lhs == pytest.approx(1 + MU_W * st.stress_ratio * (1 / 0.4 - 1 / math.tan(st.alpha2)), rel=1e-12)
    assert st.dissipation == pytest.approx(st.stress_ratio - 1, rel=1e-12)  # energy balance
    assert st.e_middle + st.e_wall + st.e_rest == pytest.approx(st.dissipation, rel=1e-12)


def test_joins_the_x_where_the_middle_x_reaches_the_corners():
    # (a) derived aspect ratio: tan(alpha2*) with alpha2* the maximiser of the hand formula; there
    # alpha2 = beta, the grey parts vanish and s equals the X (paper) and the generic evaluator
    t_c = math.tan(hand_alpha2_star(MU, MU_W))
    assert joining_aspect(MU, MU_W) == pytest.approx(t_c, rel=1e-6)  # Brent on a flat maximum: ~sqrt(eps)
    solver = IncompleteXSolver()
    below, at, above = (solver.solve(t_c * f, MU, MU_W) for f in (0.99, 1.0, 1.01))
    assert not below.joined_x and below.state.grey_wall_fraction > 1e-3
    assert above.joined_x and at.state.grey_wall_fraction == pytest.approx(0.0, abs=1e-6)  # flat optimum at t_c
    for r in (at, above):
        assert r.stress_ratio == pytest.approx(paper_x(r.aspect, MU), rel=1e-9)
        sc = Scene.from_aspect(r.aspect, mu=MU, wall_friction=MU_W)
        ev = evaluate(sc, Configuration.from_bands(sc.box, x_pattern().bands((), sc.box)))
        assert ev.stress_ratio == pytest.approx(r.stress_ratio, rel=1e-9)
    # the curves touch: just below t_c the gap to the X is second order in the distance
    gap = paper_x(below.aspect, MU) - below.stress_ratio
    assert 0 < gap < 1e-3


def test_below_the_x_where_the_x_is_unfavourable():
    # (b) flat boxes, tan(beta) in (mu, t_c): strictly below the X curve (theory.x_stress_ratio)
    t_c = joining_aspect(MU, MU_W)
    aspects = np.linspace(MU + 0.02, 0.97 * t_c, 9)
    s = [r.stress_ratio for r in IncompleteXSolver().sweep(aspects, MU, MU_W)]
    assert np.all(np.array(s) < theory.x_stress_ratio(aspects, MU) - 1e-4)


def test_frictionless_walls_no_wall_term_and_the_paper_constant():
    # (c) mu_w = 0: no wall term, alpha2 = alpha_MC and s is the paper's constant (mu + sqrt(1 + mu^2))^2
    mu = 0.3
    for r in IncompleteXSolver().sweep([0.2, 0.6, 1.1], mu, 0.0):
        assert r.state.e_wall == 0.0
        assert r.alpha2 == pytest.approx(math.pi / 4 + math.atan(mu) / 2, abs=1e-7)
        assert r.stress_ratio == pytest.approx((mu + math.sqrt(1 + mu * mu)) ** 2, rel=1e-10)


def test_sweep_warm_start_equals_cold_solves_and_closed_form():
    aspects = np.linspace(0.2, 1.2, 6)
    solver = IncompleteXSolver()
    warm = [r.stress_ratio for r in solver.sweep(aspects, MU, MU_W)]
    cold = [solver.solve(t, MU, MU_W).stress_ratio for t in aspects]
    hand = [1.0 / hand_inverse_s(max(hand_alpha2_star(MU, MU_W), math.atan(t)), t, MU, MU_W) for t in aspects]
    assert warm == pytest.approx(cold, rel=1e-9)
    assert warm == pytest.approx(hand, rel=1e-8)
    assert incomplete_x_stress_ratio(aspects, MU, MU_W) == pytest.approx(hand, rel=1e-10)


@pytest.mark.parametrize("mu, mu_w", [(0.1, 0.05), (0.226, 0.12), (0.5, 0.2), (0.5, 0.6)])
def test_unresolved_dissipation_is_nonnegative(mu, mu_w):
    # consistency: the part of e the model does not resolve (half-X and grey bands) is >= 0, and 0 on the X
    lock = locking_aspect(mu, mu_w)
    t_max = math.tan(theory.alpha_mc(mu))
    compared = 0
    for t in np.linspace(lock * 1.05 + 1e-3, t_max * 0.99, 7):
        r = IncompleteXSolver().solve(t, mu, mu_w)
        assert r.state.e_rest >= -1e-10
        if t > mu:  # where the X exists, the incomplete X is not above it
            assert r.stress_ratio <= theory.x_stress_ratio(t, mu) * (1 + 1e-9)
            compared += 1
        if r.joined_x:
            assert r.state.e_rest == pytest.approx(0.0, abs=1e-9)
    assert compared > 0


def test_strong_wall_friction_never_beats_the_x():
    # hand: with mu_w >= mu the middle X's 1/s decreases in alpha2 (docs), so alpha2 = beta: the X
    assert joining_aspect(0.2, 0.25) is None
    r = IncompleteXSolver().solve(0.5, 0.2, 0.25)
    assert r.joined_x and r.stress_ratio == pytest.approx(paper_x(0.5, 0.2), rel=1e-9)


@pytest.mark.parametrize("aspect", [1.3, 0.0, -0.5, float("nan"), 0.1])
def test_outside_the_domain_raises(aspect):
    # tan(alpha_MC(0.226)) = 1.2512 (the half X must fit); below the locking aspect 0.158 the walls lock
    with pytest.raises(InputError, match="aspect"):
        incomplete_x_stress_ratio(aspect, MU, MU_W)
    with pytest.raises(InputError, match="aspect"):
        IncompleteXSolver().solve(aspect, MU, MU_W)


def test_locking_aspect_is_where_s_diverges():
    # hand: 1/s -> 0 at t_lock = mu_w / max(1/s + mu_w cot beta); just above, s is large and finite
    t_lock = MU_W / hand_inverse_s(hand_alpha2_star(MU, MU_W), 1e300, MU, MU_W)
    assert locking_aspect(MU, MU_W) == pytest.approx(t_lock, rel=1e-9)
    assert incomplete_x_stress_ratio(t_lock * 1.001, MU, MU_W) > 100


def test_bad_parameters_raise():
    with pytest.raises(InputError, match="mu_w"):
        incomplete_x_stress_ratio(0.5, MU, -0.1)
    with pytest.raises(InputError, match="alpha2"):
        model_at(0.2, 0.5, MU, MU_W)  # alpha2 < beta = 26.6 deg


def test_figure_accepts_the_rankings_best(tmp_path):
    from sbopt.plot.friction import frictional_curve_figure, frictional_curves

    c = frictional_curves(MU, MU_W, (0.3, 2.0), 8)
    assert all(s < theory.x_stress_ratio(t, MU) + 1e-9 for t, s, _ in c["incomplete_x"])
    best = [(0.5, 1.9, "lattice 2x1"), (1.2, 1.57, "X")]
    p = frictional_curve_figure(tmp_path / "f.png", MU, MU_W, best=best, curves=c)
    assert p.stat().st_size > 1000
