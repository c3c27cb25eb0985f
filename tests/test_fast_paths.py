"""The evaluator's and the ranking's fast paths give what the full paths give.

Each test names its second method: the full path that the fast path replaces (the rank and
least-violation LP of every slip-sign pattern, the evaluator at theta* of every NLP result). The LPs
themselves are checked against every backend and scipy in ``tests/test_lp.py``.
"""

import numpy as np
import pytest

from sbopt import evaluate as evaluate_module
from sbopt import statics
from sbopt.arrangement import ConfigurationError
from sbopt.evaluate import evaluate
from sbopt.families import diagonal, lattice, path_family, x_pattern
from sbopt.scene import Scene

SCENES = [Scene.from_aspect(0.6, mu=0.2176), Scene.from_aspect(1.2, mu=0.226, wall_friction=0.12),
          Scene.from_aspect(0.9, mu=0.0, wall_friction=0.1)]

# lattices with g = gcd(q, r) > 1 (g - 1 free velocity modes, up to 2^g - 1 mechanisms), and others
FAMILIES = [lattice(2, 2), lattice(4, 2), lattice(4, 4), lattice(6, 3), lattice(3, 2), x_pattern(),
            path_family(("top",), "BL", "BR"), path_family(("bottom", "right", "top", "left"))]


def _configurations():
    """Every family at its start in every scene; off the uniform cells (distinct hyperplanes, more
    patterns) a few, to keep the test short."""
    rng = np.random.default_rng(7)
    for i, sc in enumerate(SCENES):
        for fam in FAMILIES:
            thetas = [fam.theta0]
            if i == 0 and fam.name in ("lattice 4x2", "lattice 2x2", "lattice 3x2", "path BL-T-BR"):
                thetas.append(fam.random_theta(rng))
            for th in thetas:
                try:
                    yield sc, fam.configuration(th, sc.box)
                except ConfigurationError:
                    continue


def _full_path(monkeypatch):
    """The evaluator as before the fast paths: every pattern's LP with its rank and (unrealizable)
    its least violation."""
    full = statics.realize
    monkeypatch.setattr(evaluate_module, "realize",
                        lambda system, layout, fscale, tol=1e-8, **kw: full(system, layout, fscale, tol))


def _same(ev1, ev2):
    for k, v in ev1.__dict__.items():
        w = ev2.__dict__[k]
        if isinstance(v, np.ndarray) or isinstance(w, np.ndarray):
            assert (v is None and w is None) or np.array_equal(v, w), k
        else:
            assert v == w, k


@pytest.mark.slow
def test_evaluator_fast_path_equals_full_path_on_lattices_with_gcd_above_one(monkeypatch):
    """Lattices with g = gcd(q, r) > 1 have g - 1 free modes and many slip-sign patterns; the evaluator
    computes the rank of the balance and the least violation only for what it reports. SECOND METHOD:
    the full path (every pattern with its rank and least-violation LP); every field of the evaluation
    is identical."""
    configs = list(_configurations())
    fast = [evaluate(sc, cfg) for sc, cfg in configs]
    _full_path(monkeypatch)
    full = [evaluate(sc, cfg) for sc, cfg in configs]
    assert any(ev.kinematic_dof >= 2 and ev.realizable for ev in fast)  # g = 3 and more: examined
    assert any(ev.kinematic_dof >= 1 and not ev.realizable for ev in fast)  # least violation reported
    assert any(ev.statically_determinate is False for ev in fast)
    for ev1, ev2 in zip(fast, full):
        _same(ev1, ev2)


def test_rank_skips_only_the_checks_of_failed_nlps(monkeypatch):
    """The search's solvers skip the evaluator at theta* where the NLP failed (the ranking drops those
    results unread). SECOND METHOD: the same ranking with solvers that run every check gives the same
    JSON (times aside); a failed result has no check and says why, a successful one is checked."""
    from derivations import strip_times as strip

    from sbopt import ranking
    from sbopt.nlp import FamilySolver
    from sbopt.search import run

    sc = Scene.from_aspect(0.6, mu=0.2176)
    # lattice 1x2 from a start off its uniform cells: its NLP fails there (the retries reach it)
    fams = [lattice(1, 2), lattice(2, 1), lattice(2, 2), x_pattern(), path_family(("top",), "BL", "BR")]
    run.clear_solvers()
    r1 = ranking.rank(sc, families=fams, progress=False)
    lean = run.solvers()
    run.clear_solvers({fam.name: FamilySolver(fam) for fam in fams})  # checks everything
    r2 = ranking.rank(sc, families=fams, progress=False)
    run.clear_solvers()  # the search's own solvers again for the tests that follow
    assert strip(r1.to_dict()) == strip(r2.to_dict())
    n_failed = 0
    # lattice 1x3: screened out of the ranking (no cells steep enough), its NLP fails: the search's
    # solver for it skips the evaluator there
    lean["lattice 1x3"] = run._solver(lattice(1, 3))
    for fam in fams + [lattice(1, 3)]:
        if fam.name not in lean:  # lattice 2x2: a multiple of 1x1, evaluated at its uniform cells
            continue
        for th in [None] + [np.full(fam.n_params, 0.05)] * bool(fam.n_params):
            try:
                res = lean[fam.name].solve(sc, theta0=th)
            except RuntimeError:
                continue
            if res.success:
                assert res.check is not None
            else:
                n_failed += 1
                assert res.check is None and any("evaluator was not run" in n for n in res.notes)
    assert n_failed >= 1


def _written_out_geometry(config, vertices, Lx, Ly):
    """SECOND METHOD: the geometry's crossing and segment formulas written out operation by operation,
    as ``sbopt.geometry`` had them before it called them as CasADi functions."""
    import casadi as ca

    P = []
    for origin in config.node_origin:
        if origin[0] == "corner":
            P.append((origin[1] * Lx, origin[2] * Ly))
        elif origin[0] == "vertex":
            P.append(tuple(vertices[origin[1]][origin[2]]))
        else:
            (b1, v1), (b2, v2) = config.input_segments[origin[1]], config.input_segments[origin[2]]
            p, p2 = vertices[b1][v1], vertices[b1][v1 + 1]
            q, q2 = vertices[b2][v2], vertices[b2][v2 + 1]
            rx, ry = p2[0] - p[0], p2[1] - p[1]
            sx, sy = q2[0] - q[0], q2[1] - q[1]
            t = ((q[0] - p[0]) * sy - (q[1] - p[1]) * sx) / (rx * sy - ry * sx)
            P.append((p[0] + t * rx, p[1] + t * ry))
    out = []
    for s in config.segments:
        u, v = s.nodes
        dx, dy = P[v][0] - P[u][0], P[v][1] - P[u][1]
        L = ca.sqrt(dx * dx + dy * dy)
        out += [dx / L, dy / L, -dy / L, dx / L, L]
    return [c for p in P for c in p] + out


@pytest.mark.parametrize("family", [lattice(3, 2), path_family(("right", "top", "left"), "BL", "BR"),
                                    path_family(("top", "bottom"), "BL", "TR")], ids=lambda f: f.name)
def test_the_symbolic_geometry_is_the_written_out_one_bit_for_bit(family):
    """The NLP's geometry (nodes, tangents, normals, lengths as CasADi expressions of the parameters and
    the box) from the formulas called as CasADi functions gives the numbers of the written-out operations
    exactly, at random parameters and boxes."""
    import casadi as ca

    from sbopt.geometry import geometry
    from sbopt.scene import Box

    th, Lx, Ly = ca.SX.sym("th", family.n_params), ca.SX.sym("Lx"), ca.SX.sym("Ly")
    theta = [th[i] for i in range(family.n_params)]
    ref = family.configuration(family.theta0, Box(1.0, 0.6))
    verts = family.build(theta, Lx, Ly)
    g = geometry(ref, verts, Lx, Ly)
    ours = [c for p in g.nodes for c in p] + [c for k in range(len(g.lengths))
                                               for c in (*g.tangents[k], *g.normals[k], g.lengths[k])]
    ref_exprs = _written_out_geometry(ref, verts, Lx, Ly)
    f = ca.Function("f", [th, Lx, Ly], [ca.vertcat(*[ca.SX(e) for e in ours])])
    r = ca.Function("r", [th, Lx, Ly], [ca.vertcat(*[ca.SX(e) for e in ref_exprs])])
    rng = np.random.default_rng(3)
    lo, hi = np.asarray(family.lower, float), np.asarray(family.upper, float)
    for _ in range(20):
        x = lo + (hi - lo) * rng.uniform(0.2, 0.8, family.n_params)
        a, b = np.asarray(f(x, 1.0, 0.6)).ravel(), np.asarray(r(x, 1.0, 0.6)).ravel()
        Lx_, Ly_ = rng.uniform(0.5, 3.0, 2)
        c, d = np.asarray(f(x, Lx_, Ly_)).ravel(), np.asarray(r(x, Lx_, Ly_)).ravel()
        assert np.array_equal(a, b) and np.array_equal(c, d)


def _symbolic_configuration(family):
    """A family's reference layout at its start and its geometry as CasADi expressions of the parameters."""
    import casadi as ca

    from sbopt.geometry import geometry
    from sbopt.scene import Box

    th, Lx, Ly = ca.SX.sym("th", family.n_params), ca.SX.sym("Lx"), ca.SX.sym("Ly")
    ref = family.configuration(family.theta0, Box(1.0, 0.6))
    g = geometry(ref, family.build([th[i] for i in range(family.n_params)], Lx, Ly), Lx, Ly)
    return th, Lx, Ly, ref, g


def test_the_statics_of_numeric_geometry_stays_numeric_with_a_symbolic_mu():
    """Numbers where the statics has only numbers: with every segment sticking (no mu in the balance) and
    numeric geometry, the balance is a numeric system even when mu is a CasADi symbol (its matrix exists),
    the same numbers as with a numeric mu."""
    import casadi as ca

    from sbopt.statics import statics_system

    sc = Scene.from_aspect(0.6, mu=0.2176)
    cfg = lattice(2, 1).configuration(lattice(2, 1).theta0, sc.box)
    topo = cfg.topology
    K, C = len(topo.segments), len(topo.contacts)
    args = (topo, cfg.normals, cfg.tangents, cfg.contact_lengths, np.zeros(K, int), np.zeros(C, int))
    sym, _ = statics_system(*args, ca.SX.sym("mu"), 0.0, 1.0, False)
    num, _ = statics_system(*args, 0.2176, 0.0, 1.0, False)
    assert not sym.symbolic
    assert np.array_equal(sym.matrix(), num.matrix()) and np.array_equal(sym.rhs, num.rhs)


@pytest.mark.parametrize("family", [lattice(3, 2), path_family(("right", "top", "left"), "BL", "BR"), x_pattern(),
                                    diagonal()], ids=lambda f: f.name)
def test_the_symbolic_statics_is_the_numeric_one_bit_for_bit(family):
    """SECOND METHOD: the statics assembled from numbers (the scalar formulas, operation by operation) at
    the same geometry. The CasADi statics makes its friction terms for all segments at once; evaluated,
    every coefficient and right-hand side is the numeric one exactly, for slip signs with zeros (static
    friction variables) and frictional wall contacts, and the force layout is the same."""
    import casadi as ca

    from sbopt.statics import statics_system

    th, Lx, Ly, ref, g = _symbolic_configuration(family)
    mu, mu_w, sxx = ca.SX.sym("mu"), ca.SX.sym("mu_w"), ca.SX.sym("sxx")
    topo = ref.topology
    rng = np.random.default_rng(5)
    lo, hi = np.asarray(family.lower, float), np.asarray(family.upper, float)
    geo_f = ca.Function("geo", [th, Lx, Ly], [ca.vertcat(*[ca.SX(c) for k in range(len(g.lengths))
                                                           for c in (*g.tangents[k], *g.normals[k])],
                                               *[ca.SX(c) for c in g.contact_lengths])])
    K, C = len(topo.segments), len(topo.contacts)
    for trial in range(6):
        seg_s = rng.choice([-1, 0, 1], K) if trial % 2 else rng.choice([-1, 1], K)
        con_s = rng.choice([-1, 0, 1], C)
        fr = trial >= 2
        sym, lay = statics_system(topo, g.normals, g.tangents, g.contact_lengths, seg_s, con_s, mu, mu_w, sxx, fr)
        F = ca.Function("F", [th, Lx, Ly, mu, mu_w, sxx], [ca.SX(sym.vals), ca.SX(sym.rhs)])
        x = lo + (hi - lo) * rng.uniform(0.2, 0.8, family.n_params) if family.n_params else np.zeros(0)
        box, scene = rng.uniform(0.5, 3.0, 2), (0.2176, 0.12, 1.7)
        nums = np.asarray(geo_f(x, *box)).ravel()
        tn = [(nums[4 * k], nums[4 * k + 1]) for k in range(K)]
        nn = [(nums[4 * k + 2], nums[4 * k + 3]) for k in range(K)]
        cl = list(nums[4 * K:])
        num, lay2 = statics_system(topo, nn, tn, cl, seg_s, con_s, *scene, fr)
        vals, rhs = (np.asarray(v).ravel() for v in F(x, *box, *scene))
        assert (lay.n_segments, lay.comp, lay.static) == (lay2.n_segments, lay2.comp, lay2.static)
        assert [c[:2] for c in lay.cones] == [c[:2] for c in lay2.cones]  # (their coefficients: mu, mu_w)
        assert np.array_equal(sym.rows, num.rows) and np.array_equal(sym.cols, num.cols)
        assert np.array_equal(vals, np.asarray(num.vals, float)) and np.array_equal(rhs, np.asarray(num.rhs, float))


def _written_out_segment_rows(reference, geo, mechanism, dv, f, mu, angle_margin):
    """SECOND METHOD: the NLP's per-segment rows, dissipation and angles written out segment by segment, as
    ``sbopt.nlp.problem.full_problem`` had them before it made each formula for all segments at once."""
    import casadi as ca

    rows, lo, hi = [], [], []
    for k, s in enumerate(mechanism.segment_signs):
        if s != 0:
            ty, tx = geo.tangents[k][1], geo.tangents[k][0]
            sy = float(np.sign(reference.tangents[k][1]) or 1.0)
            sx = float(np.sign(reference.tangents[k][0]) or 1.0)
            rows += [s * dv[k], sy * ty - mu * sx * tx]
            lo += [0.0, angle_margin]
            hi += [ca.inf, ca.inf]
        else:
            rows.append(dv[k])
            lo.append(0.0)
            hi.append(0.0)
    edot = 0.0
    for k, s in enumerate(mechanism.segment_signs):
        if s != 0:
            edot = edot + mu * f[k] * s * dv[k]
    angles = ca.vertcat(*[ca.atan2(ca.fabs(t[1]), ca.fabs(t[0])) for t in geo.tangents])
    return ca.vertcat(*rows), lo, hi, edot, angles


@pytest.mark.parametrize("family", [lattice(3, 2), path_family(("right", "top", "left"), "BL", "BR"), diagonal()],
                         ids=lambda f: f.name)
def test_the_nlp_segment_rows_are_the_written_out_ones_bit_for_bit(family):
    """The NLP's slip-sign and steepness rows, its dissipation and its angles, made for all segments at
    once, are the written-out formulas' numbers exactly (rows, bounds, and the rows' Jacobian), for slip
    signs all sliding, with zeros, and all sticking (the diagonal: one segment, where CasADi's empty
    selections of a 1 x 1 column are 1 x 0); the rows sit in the same order (IPOPT's iterates depend on it)."""
    import casadi as ca

    from sbopt.geometry import geometry
    from sbopt.kinematics import slip_system
    from sbopt.nlp.problem import Mechanism, full_problem
    from sbopt.tolerances import DEFAULT

    ref = family.configuration(family.theta0, Scene.from_aspect(0.6, mu=0.2176).box)
    K, C = len(ref.segments), len(ref.topology.contacts)
    rng = np.random.default_rng(11)
    for seg_s in (tuple(int(x) for x in rng.choice([-1, 1], K)), tuple(int(x) for x in rng.choice([-1, 0, 1], K)),
                  (0,) * K):
        mech = Mechanism(seg_s, (0,) * C, False)
        fp = full_problem(family, ref, mech)
        mu, Lx, Ly = fp.p[0], fp.p[3], fp.p[4]
        geo = geometry(ref, family.build([fp.theta[i] for i in range(family.n_params)], Lx, Ly), Lx, Ly)
        dv = slip_system(ref.topology, geo.tangents).residual(fp.v)
        rows, lo, hi, edot, angles = _written_out_segment_rows(ref, geo, mech, dv, fp.f, mu, DEFAULT.angle_margin)
        n_kin = C + K  # the kinematic rows come first, then the statics' 2 per domain, then these
        start = n_kin + 2 * ref.topology.n_domains
        ours = fp.G[start:start + rows.shape[0]]
        assert np.array_equal(fp.lbg[start:start + rows.shape[0]], lo)
        assert np.array_equal(fp.ubg[start:start + rows.shape[0]], hi)
        x = ca.vertcat(fp.theta, fp.v, fp.f)
        e_ref = edot / (fp.p[2] * Lx * Ly)
        F = ca.Function("F", [x, fp.p], [ours, ca.jacobian(ours, x), fp.e, fp.angles])
        R = ca.Function("R", [x, fp.p], [rows, ca.jacobian(rows, x), e_ref, angles])
        for _ in range(5):
            n_th = family.n_params
            xv = np.concatenate([rng.uniform(0.2, 0.8, n_th), rng.uniform(-1, 1, x.shape[0] - n_th)])
            pv = np.array([0.2176, 0.0, 1.0, *rng.uniform(0.5, 3.0, 2)])
            for a, b in zip(F(xv, pv), R(xv, pv)):
                assert np.array_equal(np.asarray(ca.DM(a).full()), np.asarray(ca.DM(b).full()))


@pytest.mark.parametrize("family, walls", [(lattice(3, 2), 0.0), (path_family(("top", "bottom"), "BL", "TR"), 0.0),
                                           (x_pattern(), 0.12)], ids=["lattice 3x2", "path", "X, frictional walls"])
def test_the_constraint_jacobian_handed_to_ipopt_is_casadis_own(family, walls, monkeypatch):
    """A built NLP hands IPOPT the kept rows of the Jacobian it made for the rank test, instead of having
    CasADi differentiate the kept rows again. Second method: the constraint Jacobian CasADi's own
    ``nlpsol`` makes for the same problem (same sparsity, the same numbers to 8 ulps of their scale, at the
    solution and at random points), for the reduced (symmetric) NLP, the symmetry-breaking check's full
    NLP, a path and frictional walls; and the lattice's solve reaches its closed-form e."""
    import casadi as ca

    from sbopt import theory
    from sbopt.nlp import FamilySolver
    from sbopt.nlp import cache as nlp_cache
    from sbopt.nlp.solver import IPOPT_OPTIONS, LBFGS

    monkeypatch.setitem(nlp_cache._STATE, "enabled", False)  # every NLP built here, none read back
    scene = Scene.from_aspect(1.0 if walls else 0.6, mu=0.226 if walls else 0.2176, wall_friction=walls)
    solver = FamilySolver(family)
    res = solver.solve(scene)
    assert res.success
    if family.kind == "lattice":  # closed form: uniform cells, bands at atan((q / r) tan(beta)) (the paper)
        s = theory.stress_ratio(theory.lattice_angle(3, 2, scene.box.aspect), scene.mu)
        assert res.dissipation == pytest.approx(s - 1.0, abs=1e-10)
    rng = np.random.default_rng(5)
    nlps = list(solver._nlps.values())
    assert nlps and not any(n.cached for n in nlps)
    for nlp in nlps:
        given = nlp.solvers._derivatives["jac_g"]
        own = ca.nlpsol("own", "ipopt", nlp.solvers.problem,
                        {**IPOPT_OPTIONS, **LBFGS}).get_function("nlp_jac_g")
        points = [res.x] if len(res.x) == nlp.n_vars else []
        points += [rng.uniform(0.2, 0.8, nlp.n_vars) for _ in range(3)]
        for x in points:
            a, b = given(x, nlp.p_ref), own(x, nlp.p_ref)
            for u, v in zip(a, b):
                assert u.sparsity() == v.sparsity()
                u, v = np.asarray(u.nonzeros()), np.asarray(v.nonzeros())
                # round-off of the same expressions' AD: a few units in the last place of the Jacobian's scale
                # (bit-for-bit equal when measured, 51, 320 and 97 NLPs of three rankings; not demanded: the
                # order CasADi differentiates in is its own)
                scale = max(1.0, np.max(np.abs(v), initial=0.0))
                assert np.all(np.abs(u - v) <= 8 * np.spacing(scale))
