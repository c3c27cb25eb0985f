"""The global layout LP against the paper's closed forms, derivations written here,
brute force, LP duality and a second method (full set vs member adding, HiGHS vs Clarabel).

Sources: Stegmann, Török, Brendel and Wolf, "Minimal dissipation theory and shear bands in
biaxial tests", Granular Matter (the paper; conventions in ``docs/model-conventions.md``), via
:mod:`sbopt.theory`; the lower bound
``s >= s_min`` by the virtual-work argument of ``docs/layout-lp.md`` (section 4).
"""

import argparse
import json
import math
from itertools import combinations

import numpy as np
import pytest

from sbopt import theory
from sbopt.layout import LayoutInfeasibleError, LayoutInputError, energy_stress_ratio, layout_search
from sbopt.cli.layout import add_parser
from sbopt.layout.convert import band_polylines, layout_to_configuration
from sbopt.layout.grid import Grid
from sbopt.layout.lp import price, solve_lp
from sbopt.scene import Scene

REL = 1e-9


def close(a, b, rel=REL):
    return math.isclose(a, b, rel_tol=rel, abs_tol=rel)


# --- candidates: brute force over all node pairs --------------------------------------------
@pytest.mark.parametrize("nx, ny", [(2, 2), (3, 3), (4, 6), (5, 2)])
def test_candidates_are_all_node_pairs_through_no_node_and_off_the_walls(nx, ny):
    g = Grid.from_box(1.3, 0.7, nx, ny)
    nodes = [(i, j) for j in range(ny) for i in range(nx)]
    expected = set()
    for (i0, j0), (i1, j1) in combinations(nodes, 2):
        # brute force: does the segment contain another node?
        through = any(
            (i, j) not in ((i0, j0), (i1, j1))
            and (i - i0) * (j1 - j0) == (j - j0) * (i1 - i0)
            and min(i0, i1) <= i <= max(i0, i1) and min(j0, j1) <= j <= max(j0, j1)
            for (i, j) in nodes
        )
        on_wall = (i0 == i1 and i0 in (0, nx - 1)) or (j0 == j1 and j0 in (0, ny - 1))
        if not through and not on_wall:
            expected.add(frozenset([(i0, j0), (i1, j1)]))
    c = g.candidates()
    got = {frozenset([tuple(int(v) for v in g.ij(a)), tuple(int(v) for v in g.ij(b))]) for a, b in zip(c.start, c.end)}
    assert got == expected and len(c) == len(expected) == g.n_candidates()
    walls, _ = g.wall_segments()
    assert len(walls) == 2 * (nx - 1) + 2 * (ny - 1)
    assert close(walls.length.sum(), 2 * (1.3 + 0.7))  # the perimeter


# --- the grid of corners: the diagonal (paper, Eq. stressratio) -----------------------------
@pytest.mark.parametrize("aspect", [0.5, 1.0, 1.7, 3.0])
def test_corner_grid_gives_the_diagonal(aspect):
    scene = Scene.from_aspect(aspect, 0.3, strain_rate=2.0)
    r = layout_search(scene, (2, 2))
    assert close(r.stress_ratio, theory.stress_ratio(math.atan(aspect), 0.3))
    assert close(r.dissipation, theory.diagonal_dissipation(math.atan(aspect), 0.3))
    # every optimum here is a diagonal, the X or a blend: total jump |eps| D (conventions:
    # dv = 2 u_y / sin(alpha) for the diagonal, half of it on each X band)
    assert close(sum(abs(b.slip) for b in r.bands), 2.0 * math.hypot(1.0, aspect))
    assert close(energy_stress_ratio(r, scene), r.stress_ratio)


def test_undrivable_grid_and_bad_input_raise():
    # paper: a band slides only if alpha > phi; tan(beta) = 0.25 < mu = 0.3 on a 2x2 grid
    with pytest.raises(LayoutInfeasibleError, match="finite stress"):
        layout_search(Scene.from_aspect(0.25, 0.3), (2, 2))
    assert layout_search(Scene.from_aspect(0.25, 0.3), (5, 3)).stress_ratio >= theory.stress_ratio_min(0.3)
    for nodes in [(1, 3), (3, 0), (2.5, 3), "33"]:
        with pytest.raises(LayoutInputError, match="nodes"):
            layout_search(Scene.from_aspect(1.0, 0.3), nodes)
    with pytest.raises(LayoutInputError, match="solver"):
        layout_search(Scene.from_aspect(1.0, 0.3), (3, 3), solver="GLPK")


# --- frictionless walls: bounds and refinement ---------------------------------------------
def lattice_bound(aspect, mu, nx, ny):
    """Best q x r lattice of cell diagonals on the grid (q | nx-1, r | ny-1): paper's
    E_min = E_d(alpha) for any q, r at angle atan((q/r) tan beta)."""
    best = math.inf
    for q in range(1, nx):
        for r in range(1, ny):
            if (nx - 1) % q or (ny - 1) % r:
                continue
            alpha = theory.lattice_angle(q, r, aspect)
            if math.atan(mu) < alpha < math.pi / 2:
                best = min(best, theory.stress_ratio(alpha, mu))
    return best


@pytest.mark.parametrize("aspect", [0.5, 1.0, 2.0])
def test_frictionless_walls_bounded_by_s_min_and_converging(aspect):
    mu = 0.3
    smin = theory.stress_ratio_min(mu)
    previous = math.inf
    errors = []
    for n in (3, 5, 9, 17):  # nested grids: every coarse mechanism is on the finer grid
        r = layout_search(Scene.from_aspect(aspect, mu), (n, n))
        assert r.stress_ratio >= smin * (1 - REL)
        assert r.stress_ratio <= lattice_bound(aspect, mu, n, n) * (1 + REL)
        assert r.stress_ratio <= previous * (1 + REL)
        assert r.stress_ratio_bound <= r.stress_ratio * (1 + REL)
        previous = r.stress_ratio
        errors.append(r.stress_ratio - smin)
    assert errors[-1] < 0.05 * errors[0]


@pytest.mark.parametrize(
    "mu, q, r, nodes",
    [(0.3, 1, 1, (2, 2)), (0.3, 1, 1, (4, 4)), (0.3, 2, 1, (3, 2)), (0.5, 3, 2, (4, 3)), (0.2, 1, 2, (2, 3))],
)
def test_mohr_coulomb_diagonal_or_lattice_reached_exactly(mu, q, r, nodes):
    # tan(beta) = (r/q) tan(alpha_MC): the q x r lattice of cell diagonals is on the grid
    aspect = r / q * math.tan(theory.alpha_mc(mu))
    res = layout_search(Scene.from_aspect(aspect, mu), nodes)
    assert close(res.stress_ratio, theory.stress_ratio_min(mu))
    # equality in the virtual-work bound needs |tau| = mu sigma_n on every active band,
    # which at s_min holds only at alpha_MC
    assert all(close(b.angle_deg, math.degrees(theory.alpha_mc(mu))) for b in res.bands)


# --- frictional walls: the X (paper, section "Frictional walls") ----------------------------
@pytest.mark.parametrize("nodes", [(2, 2), (3, 3), (5, 4)])
def test_frictional_walls_at_mohr_coulomb_aspect_give_the_x(nodes):
    mu, mu_w = 0.226, 0.12
    aspect = math.tan(theory.alpha_mc(mu))
    scene = Scene.from_aspect(aspect, mu, wall_friction=mu_w)
    r = layout_search(scene, nodes)
    assert close(r.stress_ratio, theory.x_stress_ratio(aspect, mu))
    assert r.wall_slips == ()
    lines = {frozenset(p) for p in band_polylines(r)}
    W, H = scene.box.width, scene.box.height
    assert lines == {frozenset([(0.0, 0.0), (W, H)]), frozenset([(W, 0.0), (0.0, H)])}


@pytest.mark.parametrize("factor", [0.85, 1.15])
def test_frictional_walls_near_mohr_coulomb_aspect_give_the_x(factor):
    mu, mu_w = 0.226, 0.12
    aspect = factor * math.tan(theory.alpha_mc(mu))
    scene = Scene.from_aspect(aspect, mu, wall_friction=mu_w)
    r = layout_search(scene, (5, 5))
    # bounds: the X is on every grid; wall friction only adds dissipation
    frictionless = layout_search(Scene.from_aspect(aspect, mu), (5, 5))
    assert theory.stress_ratio_min(mu) * (1 - REL) <= frictionless.stress_ratio <= r.stress_ratio * (1 + REL)
    # paper, section "Frictional walls": near tan(beta) = tan(alpha_MC) the X (no wall slip) is selected
    assert close(r.stress_ratio, theory.x_stress_ratio(aspect, mu))
    assert r.wall_slips == () and len(band_polylines(r)) == 2


# --- second methods and identities --------------------------------------------------------
CASES = [(1.0, 0.3, 0.0), (0.5, 0.3, 0.0), (0.7, 0.226, 0.12), (1.6, 0.5, 0.3)]


@pytest.mark.parametrize("aspect, mu, mu_w", CASES)
def test_member_adding_equals_full_candidate_set(aspect, mu, mu_w):
    scene = Scene.from_aspect(aspect, mu, wall_friction=mu_w)
    full = layout_search(scene, (9, 9), full=True)
    ma = layout_search(scene, (9, 9), initial_step=1)
    assert ma.candidates < full.candidates == Grid.from_box(1, 1, 9, 9).n_candidates()
    assert close(ma.stress_ratio, full.stress_ratio, 1e-8)
    assert ma.stress_ratio_bound <= full.stress_ratio * (1 + 1e-8)
    assert ma.stress_ratio_bound >= full.stress_ratio * (1 - 1e-7)
    for r in (ma, full):  # identity: the energy balance recomputed from the returned slips
        assert close(energy_stress_ratio(r, scene), r.stress_ratio, 1e-8)


def test_highs_and_clarabel_agree():
    scene = Scene.from_aspect(0.8, 0.3, wall_friction=0.1)
    a = layout_search(scene, (6, 5), full=True, solver="HIGHS")
    b = layout_search(scene, (6, 5), full=True, solver="CLARABEL")
    assert close(a.stress_ratio, b.stress_ratio, 1e-7)


def test_lp_duals_satisfy_complementary_slackness():
    g = Grid.from_box(1.0, 0.6, 7, 5)
    cand = g.candidates()
    sol = solve_lp(g, cand, 0.3, 0.1, vertex=True)
    assert close(sol.lam, sol.stress_ratio, 1e-8)  # strong duality
    viol = price(sol.y, sol.lam, cand, 0.3)
    assert viol.max() <= 1e-6  # dual feasibility of every column
    active = np.abs(sol.slip) > 1e-7
    assert active.any() and np.all(np.abs(viol[active]) <= 1e-6)  # tight where slipping


# --- kinematics: the velocity field rebuilt by integrating jumps along paths ------------------
def velocity(result, scene, p, path):
    """Velocity at p reached from the bottom wall body along x = p.x ("up") or from the
    left wall body along y = p.y ("right"), adding every jump crossed."""
    W, H, rate = scene.box.width, scene.box.height, scene.loading.strain_rate
    ux, uy = W * rate / 2, H * rate / 2
    if path == "up":
        v = np.array([0.0, uy])
        a, b = np.array([p[0], 0.0]), np.asarray(p, float)
        for w in result.wall_slips:
            if w.wall == "bottom" and min(w.start[0], w.end[0]) < p[0] < max(w.start[0], w.end[0]):
                v += w.slip * np.array([1.0, 0.0])
    else:
        v = np.array([-ux, 0.0])
        a, b = np.array([0.0, p[1]]), np.asarray(p, float)
        for w in result.wall_slips:
            if w.wall == "left" and min(w.start[1], w.end[1]) < p[1] < max(w.start[1], w.end[1]):
                v += w.slip * np.array([0.0, -1.0])
    d = b - a
    for band in result.bands:
        s0, s1 = np.array(band.start), np.array(band.end)
        t = (s1 - s0) / np.linalg.norm(s1 - s0)
        m = np.array([[d[0], -(s1 - s0)[0]], [d[1], -(s1 - s0)[1]]])
        if abs(np.linalg.det(m)) < 1e-14:
            continue
        lam, mu_ = np.linalg.solve(m, s0 - a)
        if 0 < lam < 1 and 0 < mu_ < 1:
            left = np.array([-t[1], t[0]])  # crossing towards the band's left side adds v_left - v_right
            v += np.sign(left @ d) * band.slip * t
    return v


@pytest.mark.parametrize("aspect, mu, mu_w, nodes", [(1.0, 0.3, 0.0, (9, 9)), (0.5, 0.3, 0.12, (9, 5)), (1.7, 0.4, 0.0, (7, 11))])
def test_slips_build_a_rigid_block_field_that_follows_the_walls(aspect, mu, mu_w, nodes):
    scene = Scene.from_aspect(aspect, mu, wall_friction=mu_w, strain_rate=0.5)
    r = layout_search(scene, nodes)
    W, H, rate = scene.box.width, scene.box.height, scene.loading.strain_rate
    rng = np.random.default_rng(seed=20240607)
    eps = 1e-9
    for x, y in rng.uniform(0.0, 1.0, size=(40, 2)) * [W, H]:
        assert np.allclose(velocity(r, scene, (x, y), "up"), velocity(r, scene, (x, y), "right"), atol=1e-9)
        assert close(velocity(r, scene, (x, H - eps), "up")[1], -H * rate / 2)       # top wall
        assert close(velocity(r, scene, (W - eps, y), "right")[0], W * rate / 2)     # right wall
        assert close(velocity(r, scene, (x, eps), "right")[1], H * rate / 2)         # bottom wall
        assert close(velocity(r, scene, (eps, y), "up")[0], -W * rate / 2)           # left wall


# --- conversion, evaluator, CLI ---------------------------------------------------------------
def test_collinear_segments_merge_into_lines():
    mu = 0.226
    r = layout_search(Scene.from_aspect(math.tan(theory.alpha_mc(mu)), mu, wall_friction=0.12), (5, 5))
    assert len(r.bands) == 8 and sorted(len(p) for p in band_polylines(r)) == [2, 2]


@pytest.mark.parametrize(
    "aspect, mu, mu_w, nodes",
    [(0.8, 0.3, 0.0, (2, 2)), (math.tan(theory.alpha_mc(0.226)), 0.226, 0.12, (3, 3)), (0.5, 0.3, 0.0, (3, 2))],
)
def test_lp_mechanism_evaluates_to_the_same_dissipation(aspect, mu, mu_w, nodes):
    pytest.importorskip("sbopt.evaluate")
    from sbopt.evaluate import evaluate

    scene = Scene.from_aspect(aspect, mu, wall_friction=mu_w)
    r = layout_search(scene, nodes)
    ev = evaluate(scene, layout_to_configuration(r, scene.box))
    assert ev.admissible and ev.realizable
    assert close(ev.dissipation, r.dissipation, 1e-8)
    assert close(ev.stress_ratio, r.stress_ratio, 1e-8)  # the evaluator's wall forces


def cli(argv):
    parser = argparse.ArgumentParser(prog="sbopt")
    add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["layout", *argv])
    return args.func(args)


def test_command_json_and_plot(tmp_path):
    out = cli(["--aspect", "0.5", "--mu", "0.3", "--wall-friction", "0.12", "--nodes", "5", "3",
               "--out", str(tmp_path)])
    json.dumps(out, allow_nan=False)
    assert set(out) >= {"stress_ratio", "dissipation", "bands", "lp"}
    assert set(out["lp"]) >= {"candidates", "rounds", "solver", "time_s"}
    assert all(set(b) >= {"from", "to", "slip", "angle_deg"} for b in out["bands"])
    assert close(out["dissipation"], out["stress_ratio"] - 1.0)  # conventions: s = 1 + e
    assert out["figures"] == [str(tmp_path / "layout.png")]
    assert (tmp_path / "layout.png").read_bytes()[:4] == b"\x89PNG"
    full = cli(["--aspect", "0.5", "--mu", "0.3", "--wall-friction", "0.12", "--nodes", "5", "3", "--full"])
    assert close(full["stress_ratio"], out["stress_ratio"], 1e-8)


@pytest.mark.parametrize(
    "argv, field",
    [
        (["--aspect", "0", "--mu", "0.3", "--nodes", "3", "3"], "--aspect"),
        (["--aspect", "nan", "--mu", "0.3", "--nodes", "3", "3"], "--aspect"),
        (["--aspect", "1", "--mu", "-0.1", "--nodes", "3", "3"], "--mu"),
        (["--aspect", "1", "--mu", "0.3", "--wall-friction", "-1", "--nodes", "3", "3"], "--wall-friction"),
        (["--aspect", "1", "--mu", "0.3", "--nodes", "1", "3"], "--nodes"),
        (["--aspect", "1", "--mu", "0.3", "--nodes", "3", "3", "--max-rounds", "0"], "--max-rounds"),
    ],
)
def test_command_bad_input_names_the_field(argv, field, capsys):
    from sbopt.cli import main

    assert main(["layout", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and field in err


def test_member_adding_lengthens_an_undrivable_start_set():
    # cells 1/4 x 1/20: steps (1, <=2) are at <= 26.6 deg = phi(0.5) or flatter, so the short
    # start set holds no drivable mechanism; the full set does (second method: full set)
    scene = Scene.from_aspect(1.0, 0.5)
    ma = layout_search(scene, (5, 21), initial_step=1)
    full = layout_search(scene, (5, 21), full=True)
    assert math.isinf(ma.rounds[0].stress_ratio)
    assert close(ma.stress_ratio, full.stress_ratio, 1e-8)
    json.dumps(ma.to_dict(), allow_nan=False)


@pytest.mark.parametrize("t", [1.4, pytest.param(0.9, marks=pytest.mark.xfail(
    strict=True, reason="known discrepancy (issue 16 hygiene, reported): the 5x5 LP mechanism at tan(beta) = 0.9, "
                        "converted to a layout, is not realizable for the evaluator (no balanced forces inside the "
                        "friction cones) although the LP drives it at s = 1.8219"))])
def test_lp_mechanism_polished_by_the_nlp(t):
    # issue 6: the LP's active bands are a start for the NLP, which moves the wall vertices off
    # the grid. Checks: the LP layout is realizable (evaluator), the polished one too, never below
    # the paper's bound s_min(mu), and not worse than the LP layout.
    from sbopt.evaluate import evaluate as _evaluate
    from sbopt.layout.convert import layout_to_configuration
    from sbopt.layout.polish import polish

    mu = 0.3
    sc = Scene.from_aspect(t, mu)
    r = layout_search(sc, nodes=(5, 5))
    ev = _evaluate(sc, layout_to_configuration(r, sc.box))
    assert ev.realizable  # the LP's mechanism, converted, is a realizable layout
    p = polish(r, sc)
    assert p.success and p.check is not None and p.check.realizable
    assert p.stress_ratio >= theory.stress_ratio_min(mu) - 1e-12
    assert p.stress_ratio <= ev.stress_ratio + 1e-9
