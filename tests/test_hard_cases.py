"""Hard cases of issue 8 not covered by test_nlp / test_evaluate / test_ranking.

Already covered elsewhere (not repeated here): very flat and very tall boxes for the diagonal's
NLP with small mu (test_nlp), mu = 2 for the Lambda's NLP and mu -> 0 (test_nlp), vertices running
into corners (test_nlp), 6x4 .. 8x3 lattices with arithmetic vertices (test_evaluate), ties of the
frictionless degeneracy at an exact ratio (test_ranking).

Independent sources used below, named at each assertion:
- T-FORM: the conventions' second closed form ``e_d = mu (T^2 + 1) / (T - mu)``, ``T = tan(alpha)``,
  written out here from the box's actual aspect ratio (not ``sbopt.theory``'s sin/cos form);
- S-MIN: the paper's ``s = (mu + sqrt(1 + mu^2))^2`` for bands at alpha_MC;
- LATTICE: the conventions' lattice angle ``atan((q / r) tan beta)``;
- SUPERPOSITION and RESTRICTION: arguments written out in the docstrings below;
- BRUTE FORCE: the evaluator on a grid of parameters as a second method against the NLP.
"""

import math

import numpy as np
import pytest

from derivations import strip_times
from layouts import cell, diagonal, lattice
from sbopt import theory
from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.families import diagonal as diagonal_family
from sbopt.families import lattice as lattice_family
from sbopt.families import x_pattern
from sbopt.layout import layout_search
from sbopt.nlp import FamilySolver
from sbopt.ranking import generate_families, rank
from sbopt.scene import Scene


def t_form(T, mu):
    """T-FORM: e of a band pattern whose bands all have tan(alpha) = T (frictionless walls)."""
    return mu * (T * T + 1.0) / (T - mu)


def run(scene, bands):
    return evaluate(scene, Configuration.from_bands(scene.box, bands))


def assert_clean(ev):
    """Never a NaN, never a negative force; the stress ratio from the walls equals 1 + e."""
    assert ev.realizable
    for arr in (ev.segment_force, ev.contact_normal_force, ev.velocities, ev.segment_slip):
        assert np.all(np.isfinite(arr))
    assert ev.segment_force.min() >= 0 and ev.contact_normal_force.min() >= 0
    assert math.isfinite(ev.dissipation) and ev.dissipation >= 0
    assert ev.stress_ratio == pytest.approx(ev.stress_ratio_energy, rel=1e-9)


# --------------------------------------------------------------------------- alpha close to phi
@pytest.mark.parametrize("mu", [0.3, 1.0, 2.0])
@pytest.mark.parametrize("d", [1e-6, 1e-7])
def test_band_within_1e6_of_phi(mu, d):
    # the diagonal of a box with beta = phi + d: e ~ mu / (d cos^2 phi ...) is huge but finite.
    # T-FORM from the box's own aspect (t - mu is exact by Sterbenz, so it is well conditioned)
    sc = Scene.from_aspect(math.tan(math.atan(mu) + d), mu=mu)
    t = sc.box.height / sc.box.width
    ev = run(sc, diagonal(sc.box.width, sc.box.height))
    assert_clean(ev)
    assert ev.dissipation == pytest.approx(t_form(t, mu), rel=1e-8)
    assert ev.dissipation > 1e5  # the paper: P = sigma_xx / (1 - mu cot alpha) diverges at phi
    # theory's sin/cos form loses digits to cancellation in sin a - mu cos a (condition ~ eps / d)
    assert theory.diagonal_dissipation(math.atan(t), mu) == pytest.approx(t_form(t, mu), rel=1e-6)


@pytest.mark.parametrize("mu", [0.3, 2.0])
@pytest.mark.parametrize("d", [0.0, -1e-7])
def test_band_at_or_below_phi_is_a_clear_no(mu, d):
    # paper: a segment slides only if alpha > phi. At alpha = phi (to rounding) or below: the theory
    # raises its documented domain error, the evaluator says "not realizable" with a violation > 0
    a = math.atan(mu) + d
    with pytest.raises(theory.TheoryDomainError, match="alpha must lie in"):
        theory.diagonal_dissipation(a if d else math.atan(mu), mu)
    sc = Scene.from_aspect(math.tan(a), mu=mu)
    ev = run(sc, diagonal(sc.box.width, sc.box.height))
    assert ev.admissible and not ev.realizable
    assert ev.dissipation is None and ev.stress_ratio is None and ev.violation > 0


# --------------------------------------------------------------------------- mu from 0 to 2
@pytest.mark.parametrize("mu", [0.0, 0.25, 0.5, 1.0, 1.5, 2.0])
def test_mu_from_0_to_2_theory_and_evaluator(mu):
    a = theory.alpha_mc(mu)
    assert a == pytest.approx(math.pi / 4 + math.atan(mu) / 2, abs=1e-15)
    # two closed forms of the paper agree: 1 + e_d(alpha_MC) = (mu + sqrt(1 + mu^2))^2 (S-MIN)
    s_min = (mu + math.sqrt(1 + mu * mu)) ** 2
    assert 1 + theory.diagonal_dissipation(a, mu) == pytest.approx(s_min, rel=1e-12)
    assert theory.mu_from_stress_ratio(s_min) == pytest.approx(mu, rel=1e-12, abs=1e-15)
    # the evaluator: the 2x1 lattice at tan(beta) = tan(alpha_MC)/2 has every band at alpha_MC (LATTICE)
    sc = Scene.from_aspect(math.tan(a) / 2, mu=mu)
    ev = run(sc, lattice(sc.box.width, sc.box.height, 2, 1, 0.41))
    assert_clean(ev)
    assert ev.stress_ratio == pytest.approx(s_min, rel=1e-9)
    if mu == 0:
        assert ev.dissipation == 0.0 and ev.stress_ratio == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("mu, mu_w", [(0.0, 0.3), (1.0, 0.5), (2.0, 1.0)])
def test_mu_up_to_2_frictional_x(mu, mu_w):
    # paper (frictional walls): the X does not slip on the walls, so s = 1 + e_d(beta) (T-FORM, T = tan beta)
    t = 1.5 * max(mu, 0.5)
    sc = Scene.from_aspect(t, mu=mu, wall_friction=mu_w)
    ev = run(sc, [[(0.0, 0.0), (sc.box.width, sc.box.height)], [(0.0, sc.box.height), (sc.box.width, 0.0)]])
    assert_clean(ev)
    assert ev.stress_ratio == pytest.approx(1 + t_form(t, mu), rel=1e-9)


# --------------------------------------------------------------------------- tan(beta) 0.02 .. 50
@pytest.mark.parametrize("t, mu, q, r", [(0.02, 0.01, 1, 1), (0.02, 0.01, 5, 1), (0.02, 0.01, 2, 1),
                                         (50.0, 0.3, 1, 1), (50.0, 0.3, 1, 2), (50.0, 2.0, 1, 5)])
def test_extreme_aspect_ratios_evaluator_and_nlp(t, mu, q, r):
    # T-FORM with T = (q / r) tan(beta) (LATTICE): the diagonal (1x1 offset -> the cell) and lattices
    sc = Scene.from_aspect(t, mu=mu)
    T = q / r * sc.box.height / sc.box.width
    ev = run(sc, lattice(sc.box.width, sc.box.height, q, r, 0.37))
    assert_clean(ev)
    assert ev.dissipation == pytest.approx(t_form(T, mu), rel=1e-9)
    fam = diagonal_family() if (q, r) == (1, 1) else lattice_family(q, r)
    res = FamilySolver(fam).solve(sc)
    assert res.success and res.check is not None and res.check.realizable
    assert res.dissipation == pytest.approx(t_form(T, mu), rel=1e-9)
    assert np.max(np.abs(res.angles - math.atan(T))) < 1e-8


# --------------------------------------------------------------------------- q and r up to 50
@pytest.mark.slow
@pytest.mark.parametrize("q, r", [(50, 1), (1, 50), (12, 10), (20, 19)])
def test_lattices_up_to_50_cells(q, r):
    # LATTICE + T-FORM; a box slightly off the exact ratio so that the angle is not alpha_MC.
    # 20x19 (380 cells, 1520 segments) takes ~5 s; 30x29 ~1 min (measured, docs/benchmarks/report.md)
    mu = 0.3
    sc = Scene.from_aspect(math.tan(theory.alpha_mc(mu)) * r / q * 1.07, mu=mu, width=0.7)
    ev = run(sc, lattice(sc.box.width, sc.box.height, q, r, 0.37))
    assert_clean(ev)
    T = q / r * sc.box.height / sc.box.width
    assert ev.dissipation == pytest.approx(t_form(T, mu), rel=1e-8)


@pytest.mark.parametrize("q", [2, 3, 4])
def test_square_lattice_free_modes_and_the_mechanism_cap(q):
    """SUPERPOSITION: the bands of a q x q lattice form q separate closed loops (billiard paths at
    equal slopes). The field of each loop alone solves the kinematics, so every affine combination
    sum lam_k v_k (sum lam_k = 1) does: q - 1 free modes. Loop k slips with lam_k s_k, so the sign
    patterns are the sign vectors of (lam_1 .. lam_q) with sum 1 and no zero: all but the all-negative
    one, 2^q - 1 mechanisms. Each has every band at the lattice angle (T-FORM).

    The cost doubles with every loop: measured 4 s (6x6, 63 mechanisms), 21 s (8x8, 255), 285 s
    (10x10, 1023); a 20x20 or the issue's 50x50 lattice exceeds the documented cap of 4096 slip-sign
    patterns (docs/conventions-and-decisions.md), and the evaluator raises a clear error instead
    of guessing (the 20x20 after 48 s). The cap is exercised here with a small max_mechanisms.
    """
    mu = 0.3
    sc = Scene.from_aspect(1.07 * math.tan(theory.alpha_mc(mu)), mu=mu)
    cfg = Configuration.from_bands(sc.box, lattice(sc.box.width, sc.box.height, q, q, 0.37))
    ev = evaluate(sc, cfg)
    assert_clean(ev)
    assert ev.kinematic_dof == q - 1 and ev.mechanisms_examined == 2 ** q - 1
    assert ev.dissipation == pytest.approx(t_form(sc.box.height / sc.box.width, mu), rel=1e-9)
    if 2 ** q - 1 > 4:
        with pytest.raises(RuntimeError, match="more than 4 slip-sign patterns"):
            evaluate(sc, cfg, max_mechanisms=4)


# --------------------------------------------------------------------------- exact ties
def test_exact_ties_land_in_one_class_in_any_order():
    # paper/conventions: the diagonal, the X, the elementary cell and the 2x2 lattice all have
    # e = e_d(beta) exactly (T-FORM, T = tan beta); the 2x1 lattice has T = 2 tan beta. Four different
    # layouts with equal e: one class, whatever the order in which the families come
    sc = Scene.from_aspect(1.3, mu=0.3)
    fams = [diagonal_family(), x_pattern(), lattice_family(1, 1), lattice_family(2, 2), lattice_family(2, 1)]
    r1 = rank(sc, families=fams, progress=False)
    r2 = rank(sc, families=fams[::-1], progress=False)
    for r in (r1, r2):
        assert len(r.classes) == 2
        c0 = {r.configurations[i].family for i in r.classes[0].members}
        assert c0 == {"diagonal", "X", "lattice 1x1", "lattice 2x2"}
        assert r.classes[0].dissipation == pytest.approx(t_form(1.3, 0.3), rel=1e-9)
        assert [r.configurations[i].family for i in r.classes[1].members] == ["lattice 2x1"]
        assert r.classes[1].dissipation == pytest.approx(t_form(2.6, 0.3), rel=1e-9)
        assert not r.optimum["unique"] and r.optimum["margin"] == pytest.approx(
            t_form(2.6, 0.3) - t_form(1.3, 0.3), rel=1e-8)
    assert [c.family for c in r1.configurations] == [c.family for c in r2.configurations]


# --------------------------------------------------------------------------- a band through a vertex
def _through_vertex_layouts(Lx, Ly):
    """(name, A, B, domains, segments): band B passes exactly through a vertex of band A.

    - the diagonal through the vertex (Lx/2, Ly/2) shared by the two cells of the 2x1 lattice
      (a = 0.5). Counted by hand: the lattice has 8 domains; the diagonal crosses the left cell's
      lower-left side at (Lx/6, Ly/6) and the right cell's upper-right side at (5Lx/6, 5Ly/6) and
      splits the two corner triangles and the two cells: 12 domains; 8 + 2 lattice segments and
      4 diagonal pieces: 14 segments.
    - the Lambda BL-T-BR reflecting at (Lx/2, Ly), the top vertex of the elementary cell (a = 0.5):
      the cell's 5 domains, the two lower corner triangles split, the cell split in three: 9 domains;
      4 + 2 cell segments and 2 x 2 Lambda pieces: 10 segments.
    """
    return [
        ("diagonal through the 2x1 lattice's shared vertex", lattice(Lx, Ly, 2, 1, 0.5), [[(0.0, 0.0), (Lx, Ly)]],
         12, 14),
        ("Lambda reflecting at the cell's top vertex", [cell(0.0, 0.0, Lx, Ly, 0.5)],
         [[(0.0, 0.0), (Lx / 2, Ly), (Lx, 0.0)]], 9, 10),
    ]


@pytest.mark.parametrize("t, mu", [(1.2, 0.3), (0.9, 0.2), (2.0, 0.3)])
@pytest.mark.parametrize("k", [0, 1])
def test_band_through_a_vertex_of_another(t, mu, k):
    """The arrangement nodes the shared vertex; the union is admissible but not realizable.

    SUPERPOSITION: the kinematic equations are affine with the same right-hand side (the walls), so
    every affine combination lam v_A + (1 - lam) v_B of the fields of A and B solves them: the union
    is admissible with at least one free mode; the slips are lam s_A on A's pieces and (1 - lam) s_B
    on B's, so the sign pattern changes only at lam = 0 and lam = 1: three mechanisms.
    RESTRICTION: merging the union's domains back into A's (or B's) domains cancels the forces on the
    other band's pieces (action and reaction), so a balanced force system of the union is one of A
    and one of B with the same wall forces. For lam in (0, 1) both keep their slip directions; A and B
    alone are statically determinate with frictionless walls, so sigma_yy would be both
    1 + e_d(alpha_A) and 1 + e_d(alpha_B), which differ (T-FORM, different angles). For lam outside
    [0, 1] one of them slips backwards: its friction then does negative work, so the wall power
    V |eps| (sigma_yy - sigma_xx) would be negative for one restriction and positive for the other.
    So no mechanism is realizable.
    """
    sc = Scene.from_aspect(t, mu=mu)
    Lx, Ly = sc.box.width, sc.box.height
    name, A, B, n_dom, n_seg = _through_vertex_layouts(Lx, Ly)[k]
    cfg = Configuration.from_bands(sc.box, A + B)
    assert len(cfg.domains) == n_dom and len(cfg.segments) == n_seg
    ev = evaluate(sc, cfg)
    assert ev.admissible and ev.kinematic_dof >= 1 and ev.mechanisms_examined == 3
    for part in (A, B):  # the premises: each alone is realizable and statically determinate
        e_part = run(sc, part)
        assert e_part.realizable and e_part.statically_determinate
    angles = {round(s.alpha, 12) for s in cfg.segments}
    assert len(angles) == 2  # two different band angles: the RESTRICTION argument applies
    assert not ev.realizable and ev.violation > 0
    assert ev.dissipation is None and ev.stress_ratio is None


# --------------------------------------------------------------------------- nothing realizable
def test_scene_where_no_family_is_realizable():
    # tan(beta) = 0.05, mu = 2: the ranking returns no classes and says so; no exception, no NaN.
    # BRUTE FORCE as the second method: the evaluator on a grid of every family's parameters
    # finds no realizable layout either
    sc = Scene.from_aspect(0.05, mu=2.0)
    r = rank(sc, max_cells=2, max_reflections=1, progress=False)
    assert r.configurations == () and r.classes == ()
    counts = r.outcome_counts()
    assert counts["optimal"] == counts["alias"] == 0
    assert sum(counts.values()) == r.limits["families"] == len(generate_families(2, 1))
    assert r.optimum["class"] is None and "no realizable optimum" in r.optimum["note"]
    d = r.to_dict()
    assert d["configurations"] == [] and d["optimum"]["margin"] is None
    from sbopt.arrangement import ConfigurationError

    for fam in generate_families(2, 1):
        grids = [np.linspace(lo, hi, 4) for lo, hi in zip(fam.lower, fam.upper)]
        pts = np.array(np.meshgrid(*grids)).reshape(fam.n_params, -1).T if fam.n_params else [[]]
        for th in pts:
            if not all(lo <= float(g) <= hi for g, lo, hi in fam.constraints(list(th))):
                continue
            try:
                ev = evaluate(sc, fam.configuration(th, sc.box))
            except ConfigurationError:
                continue
            assert not ev.realizable and ev.dissipation is None, (fam.name, th)


# --------------------------------------------------------------------------- reproducibility
def test_repeated_runs_with_the_same_seed_are_identical(monkeypatch):
    from sbopt.search import run

    sc = Scene.from_aspect(0.8, mu=0.25, wall_friction=0.1)
    fam = lattice_family(3, 2)
    a = FamilySolver(fam).solve(sc, multistart=3, seed=5)
    b = FamilySolver(fam).solve(sc, multistart=3, seed=5)
    assert np.array_equal(a.x, b.x) and a.dissipation == b.dissipation
    run.clear_solvers()
    r1 = rank(sc, max_cells=2, max_reflections=1, progress=False).to_dict()
    run.clear_solvers()  # the second run loads every compiled NLP from the disk cache
    r2 = rank(sc, max_cells=2, max_reflections=1, progress=False).to_dict()
    assert strip_times(r1) == strip_times(r2)
    l1 = layout_search(sc, (9, 9))
    l2 = layout_search(sc, (9, 9))
    assert l1.stress_ratio == l2.stress_ratio and l1.bands == l2.bands


# --------------------------------------------------------------------------- a solver failure
def test_statics_lp_where_highs_ends_with_status_unknown():
    """Regression: `sbopt rank --max-cells 8 --max-reflections 6` (tan(beta) = 0.6, mu = 0.2176) crashed
    in the 4x8 lattice: one mechanism's force-balance LP (stored in tests/data, 154 x 190) made HiGHS end
    with status UNKNOWN through cvxpy, which raises ValueError, not SolverError, so the Clarabel fallback
    was skipped and the whole ranking died. Now Clarabel answers. SECOND METHOD: scipy's linprog (HiGHS
    dual simplex and IPM, called directly) finds the same LP infeasible, so "not realizable" is right."""
    from scipy.optimize import linprog

    from sbopt.statics import ForceLayout, realize

    d = np.load(__import__("pathlib").Path(__file__).parent / "data" / "statics_highs_unknown.npz")
    A, b, fscale = d["A"], d["b"], float(d["fscale"])
    layout = ForceLayout(int(d["n_segments"]), tuple(int(c) for c in d["comp"]),
                         tuple(("segment" if k == 0 else "contact", int(i)) for k, i in d["static"]),
                         tuple((int(t), int(n), float(c), float(k)) for t, n, c, k in d["cones"]))

    class System:
        rhs = list(b * fscale)

        @staticmethod
        def matrix():
            return A

    sol = realize(System(), layout, fscale)
    assert not sol.realizable and sol.forces is None and sol.violation > 0.1
    n = layout.size
    rows = []
    for jt, jn, coef, const in layout.cones:
        for sg in (1.0, -1.0):
            row = np.zeros(n)
            row[jt] = sg
            if jn >= 0:
                row[jn] = -coef
            rows.append((row, const))
    bounds = [(0, None) if i < layout.n_segments + len(layout.comp) else (None, None) for i in range(n)]
    for method in ("highs-ds", "highs-ipm"):
        r = linprog(np.zeros(n), A_ub=np.array([r for r, _ in rows]), b_ub=[c for _, c in rows], A_eq=A, b_eq=b,
                    bounds=bounds, method=method)
        assert r.status == 2  # infeasible
