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
from sbopt.families import lattice, path_family, x_pattern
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
