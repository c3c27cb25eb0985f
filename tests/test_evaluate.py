"""The evaluator against the paper's closed forms, derivations written here, and identities."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from derivations import diagonal_with_wall_friction
from layouts import cell, diagonal, lattice, x_pattern
from sbopt import theory
from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.scene import Scene

FAST = settings(max_examples=25, deadline=None)


def run(scene, bands):
    return evaluate(scene, Configuration.from_bands(scene.box, bands))


def _realizable_aspect(mu, lo=1.05, hi=6.0):
    """Aspect ratios for which a band at beta can slide: tan(beta) > mu (paper: alpha > phi)."""
    return st.floats(min_value=lo, max_value=hi).map(lambda f: f * max(mu, 0.05))


@FAST
@given(st.floats(0.0, 1.5), st.data())
def test_diagonal_matches_e_d(mu, data):
    # paper Eq. (dissiprate): e = e_d(beta) for the diagonal, frictionless walls
    t = data.draw(_realizable_aspect(mu))
    sc = Scene.from_aspect(t, mu=mu)
    for rising in (True, False):  # mirror image: same value
        ev = run(sc, diagonal(sc.box.width, sc.box.height, rising))
        assert ev.admissible and ev.realizable
        assert ev.dissipation == pytest.approx(theory.diagonal_dissipation(math.atan(t), mu), rel=1e-9, abs=1e-12)
        # identity: stress ratio from the wall forces equals 1 + e (energy balance)
        assert ev.stress_ratio == pytest.approx(ev.stress_ratio_energy, rel=1e-9)


@FAST
@given(st.floats(0.0, 1.5), st.floats(0.05, 0.95), st.data())
def test_elementary_cell_degenerate_with_diagonal(mu, a, data):
    # paper: the elementary cell has the diagonal's dissipation for every reflection point
    t = data.draw(_realizable_aspect(mu))
    sc = Scene.from_aspect(t, mu=mu, width=1.3)
    ev = run(sc, [cell(0.0, 0.0, sc.box.width, sc.box.height, a)])
    assert ev.admissible and ev.realizable and ev.kinematic_dof == 0
    assert ev.dissipation == pytest.approx(theory.diagonal_dissipation(math.atan(t), mu), rel=1e-9, abs=1e-12)
    assert ev.stress_ratio == pytest.approx(ev.stress_ratio_energy, rel=1e-9)


@settings(max_examples=15, deadline=None)
@given(st.integers(1, 6), st.integers(1, 6), st.floats(0.0, 1.0), st.floats(0.1, 0.9), st.data())
def test_lattice_matches_e_d_of_lattice_angle(q, r, mu, a, data):
    # conventions: a q x r lattice of mirrored cells has angle atan((q/r) tan beta), e = e_d(that angle)
    t = data.draw(_realizable_aspect(mu * r / q, lo=1.1, hi=5.0))
    sc = Scene.from_aspect(t, mu=mu)
    alpha = math.atan(q / r * t)
    assume(alpha <= math.radians(88))
    ev = run(sc, lattice(sc.box.width, sc.box.height, q, r, a))
    assert ev.admissible and ev.realizable
    assert ev.dissipation == pytest.approx(theory.diagonal_dissipation(alpha, mu), rel=1e-8, abs=1e-12)
    assert ev.stress_ratio == pytest.approx(ev.stress_ratio_energy, rel=1e-8)


@pytest.mark.parametrize("q, r", [(6, 4), (7, 5), (8, 3), (5, 8)])
def test_large_lattices_with_arithmetic_vertices(q, r):
    # conventions: lattices of many cells, odd and even q and r, vertices from arithmetic
    mu = 0.3
    t = math.tan(theory.alpha_mc(mu)) * r / q  # lattice angle = alpha_MC: the optimum
    sc = Scene.from_aspect(t, mu=mu, width=0.7)
    ev = run(sc, lattice(sc.box.width, sc.box.height, q, r, 0.37))
    assert ev.realizable
    assert ev.stress_ratio == pytest.approx(theory.stress_ratio_min(mu), rel=1e-8)


@FAST
@given(st.floats(0.0, 1.5), st.floats(0.01, 0.5), st.data())
def test_x_no_wall_slip_and_paper_stress_ratio(mu, mu_w, data):
    # paper (frictional walls): the X has no slip at the walls, so s = s(beta) for any mu_w
    t = data.draw(_realizable_aspect(mu, lo=1.1, hi=4.0))
    sc = Scene.from_aspect(t, mu=mu, wall_friction=mu_w)
    ev = run(sc, x_pattern(sc.box.width, sc.box.height))
    assert ev.realizable
    assert np.max(np.abs(ev.contact_slip)) <= 1e-9 * sc.loading.strain_rate * sc.box.size
    assert ev.stress_ratio == pytest.approx(theory.x_stress_ratio(t, mu), rel=1e-9)
    assert ev.stress_ratio_energy == pytest.approx(ev.stress_ratio, rel=1e-9)


def test_x_frictionless_walls_is_degenerate_in_its_free_mode():
    # frictionless walls: the X's rotation-like free mode costs nothing (walls do no work
    # tangentially), and its stress ratio is still s(beta)
    sc = Scene.from_aspect(1.3, mu=0.3)
    ev = run(sc, x_pattern(1.0, 1.3))
    assert ev.kinematic_dof == 1 and ev.mechanisms_examined >= 1
    assert ev.stress_ratio == pytest.approx(theory.x_stress_ratio(1.3, 0.3), rel=1e-9)


@pytest.mark.parametrize("t, mu, mw", [(1.0, 0.226, 0.12), (1.7, 0.5, 0.3), (0.8, 0.1, 0.05)])
def test_diagonal_with_wall_friction(t, mu, mw):
    sc = Scene.from_aspect(t, mu=mu, wall_friction=mw)
    ev = run(sc, diagonal(1.0, t))
    e, s = diagonal_with_wall_friction(t, mu, mw)
    assert ev.dissipation == pytest.approx(e, rel=1e-9)
    assert ev.stress_ratio == pytest.approx(s, rel=1e-9)
    assert ev.stress_ratio_energy == pytest.approx(s, rel=1e-9)
    # and more than with frictionless walls
    assert ev.dissipation > theory.diagonal_dissipation(math.atan(t), mu)


def test_broken_cell_is_not_admissible():
    # a quadrilateral whose sides are not parallel to the diagonals: the inner domain would need
    # four normal conditions with two unknowns (conventions, kinematics)
    sc = Scene.from_aspect(1.0, mu=0.2)
    ev = run(sc, [[(0.3, 0.0), (1.0, 0.5), (0.6, 1.0), (0.0, 0.3), (0.3, 0.0)]])
    assert not ev.admissible and not ev.realizable
    assert ev.kinematic_residual > 1e-3
    assert ev.dissipation is None and ev.stress_ratio is None


def test_steep_friction_is_not_realizable():
    # paper: P = sigma_xx / (1 - mu cot alpha) < 0 when alpha < phi: no compressive solution
    sc = Scene.from_aspect(0.2, mu=0.5)  # beta = atan(0.2) < phi = atan(0.5)
    ev = run(sc, diagonal(1.0, 0.2))
    assert ev.admissible and not ev.realizable
    assert ev.violation > 0
    assert ev.dissipation is None


def test_skipping_the_least_violation_changes_nothing_else():
    """``least_violation=False`` leaves ``violation`` None where the layout is not realizable and every
    other field of the summary as the full evaluation gives it (second method: the full one), on layouts
    with one slip-sign face (with several, the full evaluation reports the face of least violation:
    ``test_an_unrealizable_layout_reports_its_face_of_least_violation``)."""
    sc = Scene.from_aspect(0.2, mu=0.5)
    for bands in (diagonal(1.0, 0.2), x_pattern(1.0, 0.2)):
        cfg = Configuration.from_bands(sc.box, bands)
        full, lean = evaluate(sc, cfg), evaluate(sc, cfg, least_violation=False)
        assert not full.realizable and full.violation > 0 and lean.violation is None
        a, b = full.to_dict(), lean.to_dict()
        a.pop("violation"), b.pop("violation")
        assert a == b
    sc = Scene.from_aspect(1.4, mu=0.3)  # realizable: both are the same evaluation
    cfg = Configuration.from_bands(sc.box, x_pattern(1.0, 1.4))
    assert evaluate(sc, cfg).to_dict() == evaluate(sc, cfg, least_violation=False).to_dict()


def test_scaling_invariance():
    # e and s are dimensionless: scaling the box, sigma_xx and the strain rate changes nothing
    base = run(Scene.from_aspect(1.4, mu=0.3), lattice(1.0, 1.4, 2, 3, 0.4))
    sc = Scene.from_aspect(1.4, mu=0.3, sigma_xx=7.0, strain_rate=0.01, width=13.0)
    big = run(sc, lattice(13.0, 13.0 * 1.4, 2, 3, 0.4))
    assert big.dissipation == pytest.approx(base.dissipation, rel=1e-9)
    assert big.sigma_yy == pytest.approx(7.0 * base.sigma_yy, rel=1e-9)


def test_results_have_no_nan_and_nonnegative_forces():
    sc = Scene.from_aspect(1.1, mu=0.4, wall_friction=0.2)
    ev = run(sc, lattice(1.0, 1.1, 2, 1, 0.25))
    # a 2x1 lattice that the frictional walls let slide (the 3x2 lattice here is not realizable, and
    # the old form of this test, 'if ev.realizable', asserted nothing)
    assert ev.realizable
    assert np.all(np.isfinite(ev.segment_force)) and ev.segment_force.min() >= 0
    assert ev.contact_normal_force.min() >= 0


def _zigzag_pair(Lx, Ly, t1, t2):
    """A corner-to-corner zigzag BL -> top at t1 -> bottom at t2 -> TR and its mirror image about x = Lx/2."""
    band = [(0.0, 0.0), (t1 * Lx, Ly), (t2 * Lx, 0.0), (Lx, Ly)]
    return [band, [(Lx - x, y) for x, y in band]]


def test_scaling_invariance_with_wall_friction():
    """Dimensional analysis: e does not change when the box, sigma_xx and the strain rate are scaled,
    with frictional walls too. This layout has lateral contacts that stick (static friction bounded by
    mu_w sigma_xx times the contact length), so the bound must scale with the forces."""
    base_sc = Scene.from_aspect(1.0, mu=0.5, wall_friction=0.3)
    base = run(base_sc, _zigzag_pair(1.0, 1.0, 0.18125974, 0.74269631))
    sc = Scene.from_aspect(1.0, mu=0.5, wall_friction=0.3, sigma_xx=7.0, strain_rate=0.01, width=13.0)
    big = run(sc, _zigzag_pair(13.0, 13.0, 0.18125974, 0.74269631))
    assert base.realizable and big.realizable
    assert big.dissipation == pytest.approx(base.dissipation, rel=1e-9)
    assert big.sigma_yy == pytest.approx(7.0 * base.sigma_yy, rel=1e-9)


@pytest.mark.parametrize("aspect, width", [(1.0, 1.0), (0.6, 3.0), (2.0, 0.3)])
def test_static_friction_stays_in_its_cone_on_every_contact(aspect, width):
    """Conventions (Coulomb): a wall contact's friction is at most mu_w times its normal force (equal when it
    slides). Regression: the LP once bounded a sticking lateral contact's friction by mu_w F in units of
    sigma_xx times the box diagonal, i.e. too loosely (or too tightly) by that factor."""
    sc = Scene.from_aspect(aspect, mu=0.5, wall_friction=0.3, width=width)
    Lx, Ly = sc.box.width, sc.box.height
    checked = 0
    for t1, t2 in ((0.18125974, 0.74269631), (0.25, 0.6), (0.3, 0.8)):
        ev = run(sc, _zigzag_pair(Lx, Ly, t1, t2))
        if not ev.realizable:
            continue
        checked += 1
        T, N = np.abs(ev.contact_friction), ev.contact_normal_force
        assert np.all(T <= 0.3 * N + 1e-9 * sc.sigma_xx * sc.box.size)
    assert checked > 0


def _forces_by_midpoint(scene, bands):
    cfg = Configuration.from_bands(scene.box, bands)
    ev = evaluate(scene, cfg)
    return ev, {(round((s.p[0] + s.q[0]) / 2, 9), round((s.p[1] + s.q[1]) / 2, 9)): N
                for s, N in zip(cfg.segments, ev.segment_force)}


@pytest.mark.parametrize("aspect", [0.6, 1.0, 1.6])
@pytest.mark.parametrize("shape", ["x", "lattice 2x2"])
def test_indeterminate_forces_are_invariant_under_the_box_symmetries_and_relabelling(aspect, shape):
    """With frictional walls the X and the 2x2 lattice are statically indeterminate: a face of forces
    has the least sigma_yy. INVARIANCE: the evaluator reports that face's least-norm point, which is
    unique, so the mirror images and the half turn of the layout carry the mirrored forces, and listing
    the bands in another order changes nothing (a simplex vertex of the face broke the X's mirror
    symmetry by 7 to 27 %, measured before the least-norm point)."""
    from sbopt.box import transform_point
    from sbopt.families.symmetry import transform_bands

    sc = Scene.from_aspect(aspect, 0.226, wall_friction=0.12)
    Lx, Ly = sc.box.width, sc.box.height
    bands = x_pattern(Lx, Ly) if shape == "x" else lattice(Lx, Ly, 2, 2)
    ev, forces = _forces_by_midpoint(sc, bands)
    assert ev.realizable and ev.statically_determinate is False
    scale = max(forces.values())
    for transform in ("mirror_x", "mirror_y", "half_turn"):
        ev_t, forces_t = _forces_by_midpoint(sc, transform_bands(transform, bands, Lx, Ly))
        assert ev_t.dissipation == pytest.approx(ev.dissipation, rel=1e-9)
        for (mx, my), N in forces.items():
            px, py = transform_point(transform, mx, my, Lx, Ly)
            assert forces_t[(round(px, 9), round(py, 9))] == pytest.approx(N, abs=1e-9 * scale)
    _, forces_r = _forces_by_midpoint(sc, bands[::-1])
    for key, N in forces.items():
        assert forces_r[key] == pytest.approx(N, abs=1e-9 * scale)


@pytest.mark.parametrize("mu_w, name", [
    (0.0, "lattice 4x4"), (0.0, "path BL-R-T-L-BR + mirror"), (0.12, "X"), (0.12, "path BL-T-B-T-BR + mirror"),
    (0.12, "path BL-R-T-L-BR + mirror"), (0.12, "lattice 3x3"),
])
def test_farkas_certificates_change_nothing_the_evaluator_reports(monkeypatch, mu_w, name):
    """The evaluator decides many unrealizable slip-sign faces by a Farkas certificate of an earlier face
    (``sbopt.evaluate.CERTIFICATES``) instead of solving their statics LP. The second method: every LP
    solved (``CERTIFICATES = 0``). Both must report the same layout verdict, mechanism, velocities, e and
    least violation; these starts of the 4x4 / 3 ranking have 11 to 73 faces, realizable or not, with
    frictionless and frictional walls, and certificates decide 1 to 56 of them."""
    import sbopt.evaluate as ev_mod
    from sbopt.search.generate import generate_families

    sc = Scene.from_aspect(0.6, mu=0.2176 if mu_w == 0 else 0.226, wall_friction=mu_w)
    fam = {f.name: f for f in generate_families(4, 3)}[name]
    cfg = fam.configuration(np.asarray(fam.theta0), sc.box)
    a = evaluate(sc, cfg)
    monkeypatch.setattr(ev_mod, "CERTIFICATES", 0)
    b = evaluate(sc, cfg)
    assert a.realizable == b.realizable and a.mechanisms_examined == b.mechanisms_examined > 1
    assert a.segment_signs == b.segment_signs and a.contact_signs == b.contact_signs
    assert np.allclose(a.velocities, b.velocities, rtol=0, atol=1e-12)
    if a.realizable:
        assert a.dissipation == pytest.approx(b.dissipation, rel=1e-12, abs=1e-15)
        assert np.allclose(a.segment_force, b.segment_force, rtol=1e-9, atol=1e-12)
    else:
        assert a.violation == pytest.approx(b.violation, rel=1e-9, abs=1e-12)


def test_asking_fewer_certificates_changes_nothing_the_evaluator_reports(monkeypatch):
    """The evaluator stops asking HiGHS for certificates, and trying the kept ones, where they do not pay
    (``RAY_WARMUP``): on a 7 x 7 lattice at its uniform cells (127 faces, one realizable) it asks fewer
    and tries them on fewer faces than when it always does, and both report what the second method
    reports, every LP solved (``CERTIFICATES = 0``): the verdict, the mechanism, the velocities and e."""
    import sbopt.evaluate as ev_mod
    import sbopt.lp as lp_mod
    import sbopt.statics as statics_mod
    from sbopt.families import lattice as lattice_family

    sc = Scene.from_aspect(0.6, mu=0.2176)
    fam = lattice_family(7, 7)
    cfg = fam.configuration(np.array([1 / 7] * 12 + [0.5]), sc.box)
    asked, tried = [], []
    real, real_proof = lp_mod._dual_ray, statics_mod.first_proof
    monkeypatch.setattr(lp_mod, "_dual_ray", lambda h, lp: asked.append(1) or real(h, lp))
    monkeypatch.setattr(statics_mod, "first_proof", lambda lp, c: tried.append(1) or real_proof(lp, c))
    runs = {}
    for name, warmup, certs in (("policy", ev_mod.RAY_WARMUP, 4), ("always", 10**9, 4), ("none", 0, 0)):
        monkeypatch.setattr(ev_mod, "RAY_WARMUP", warmup)
        monkeypatch.setattr(ev_mod, "CERTIFICATES", certs)
        asked.clear(), tried.clear()
        runs[name] = (evaluate(sc, cfg), len(asked), len(tried))
    assert runs["none"][1] == runs["none"][2] == 0
    assert 0 < runs["policy"][1] < runs["always"][1] and 0 < runs["policy"][2] < runs["always"][2]
    b = runs["none"][0]
    assert b.realizable and b.mechanisms_examined > 100
    for a, _, _ in (runs["policy"], runs["always"]):
        assert a.realizable == b.realizable and a.mechanisms_examined == b.mechanisms_examined
        assert a.segment_signs == b.segment_signs and a.contact_signs == b.contact_signs
        assert np.allclose(a.velocities, b.velocities, rtol=0, atol=1e-12)
        assert a.dissipation == pytest.approx(b.dissipation, rel=1e-12, abs=1e-15)


def test_sliding_statics_gives_the_builders_systems():
    """Second method: `statics.SlidingStatics` (made once per layout, a mechanism's entries picked by sign)
    against `statics_system` built for each mechanism; the same matrix and right-hand side to the last bit
    for random slip signs, on a mirror pair's start (56 segments) and a lattice."""
    from sbopt.families import lattice as lattice_family
    from sbopt.search.generate import generate_families
    from sbopt.statics import SlidingStatics, statics_system

    sc = Scene.from_aspect(0.6, mu=0.2176)
    fams = {f.name: f for f in generate_families(6, 6)}
    rng = np.random.default_rng(3)
    for fam in (fams["path BL-T-R-B-T-L-B-TR + mirror"], lattice_family(3, 4)):
        cfg = fam.configuration(np.asarray(fam.theta0), sc.box)
        topo = cfg.topology
        K, C = len(topo.segments), len(topo.contacts)
        sliding = SlidingStatics(topo, cfg.normals, cfg.tangents, cfg.contact_lengths, sc.mu, 0.0, sc.sigma_xx)
        for _ in range(5):
            s = rng.choice([-1, 1], size=K)
            a, la = sliding.system(s)
            b, lb = statics_system(topo, cfg.normals, cfg.tangents, cfg.contact_lengths, s, np.zeros(C, int), sc.mu,
                                   0.0, sc.sigma_xx, False)
            assert la == lb
            assert np.array_equal(a.matrix(), b.matrix()) and np.array_equal(a.rhs, b.rhs)


def _faces_by_hand(scene, cfg):
    """Every slip-sign face of ``cfg`` with its statics violation, enumerated here face by face (the
    second method: the evaluator keeps only the least)."""
    from sbopt.kinematics import kinematic_system, slip_system, solve_kinematics
    from sbopt.mechanisms import faces, slip_signs
    from sbopt.statics import least_violation, statics_system
    from sbopt.tolerances import DEFAULT as tol

    topo = cfg.topology
    vscale, fscale = scene.loading.strain_rate * scene.box.size, scene.sigma_xx * scene.box.size
    kin = solve_kinematics(kinematic_system(topo, cfg.normals, scene.u_x, scene.u_y), vscale, tol.kinematics)
    D = slip_system(topo, cfg.tangents).matrix()
    zero = vscale * tol.slip_sign
    fs = faces(kin.v0, kin.null, D, np.zeros((0, D.shape[1])), zero, 4096, tolerances=tol)
    out = []
    for i in range(len(fs)):
        signs = slip_signs(fs.slips(i)[0], zero)
        system, layout = statics_system(topo, cfg.normals, cfg.tangents, cfg.contact_lengths, signs,
                                        np.zeros(len(topo.contacts), int), scene.mu, 0.0, scene.sigma_xx, False)
        rhs = np.asarray(system.rhs, float) / fscale
        out.append((tuple(int(s) for s in signs), least_violation(system.matrix(), rhs, layout, fscale)))
    return out


def test_an_unrealizable_layout_reports_its_face_of_least_violation():
    """A layout with several slip-sign faces, none realizable (a mirror pair's default start, one free
    mode, 3 faces): the evaluator reports the least violation and the signs of the face attaining it,
    as a face-by-face enumeration here finds them; ``least_violation=False`` and a cap below the face
    count report the first face without a violation, a cap at the count is the full evaluation."""
    from sbopt.families import mirrored, path_family

    sc = Scene.from_aspect(0.6, mu=0.2176)
    fam = mirrored(path_family(("right", "top"), "BL", "BL"))
    cfg = fam.configuration(np.asarray(fam.theta0, float), sc.box)
    by_hand = _faces_by_hand(sc, cfg)
    assert len(by_hand) > 1
    viols = [v for _, v in by_hand]
    k = int(np.argmin(viols))
    assert viols[k] < min(v for i, v in enumerate(viols) if i != k)  # a strict least: the choice is unambiguous
    full = evaluate(sc, cfg)
    assert not full.realizable and full.mechanisms_examined == len(by_hand)
    assert full.violation == pytest.approx(viols[k], rel=1e-9)
    assert full.segment_signs == by_hand[k][0]
    for lean in (evaluate(sc, cfg, least_violation=False), evaluate(sc, cfg, least_violation=len(by_hand) - 1)):
        assert lean.violation is None and lean.segment_signs == by_hand[0][0]
    capped = evaluate(sc, cfg, least_violation=len(by_hand))
    assert capped.to_dict() == full.to_dict() and capped.segment_signs == full.segment_signs
    for same in (True, np.True_):  # booleans are not caps: True is every face, not one
        assert evaluate(sc, cfg, least_violation=same).segment_signs == full.segment_signs
    for none in (None, 0, 1):
        ev = evaluate(sc, cfg, least_violation=none)
        assert ev.violation is None and ev.segment_signs == by_hand[0][0]
