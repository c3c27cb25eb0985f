"""Interior vertices and junctions in layouts and in ``sbopt optimize`` (issue 13, item 1).

Independent sources: the closed forms of :mod:`sbopt.theory` (the X), the box's mirror symmetry
(mirrored starts give mirrored optima), the evaluator at the optimum (a second method for ``e``),
the energy balance (wall stress ratio = 1 + e), plane geometry written here (a point on a segment).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from derivations import cli_run
from sbopt import theory
from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.families.base import CORNER_MARGIN
from sbopt.families.custom import free_vertex_family, place_vertices
from sbopt.geometry import edge_advances
from sbopt.nlp import FamilySolver
from sbopt.scene import Scene
from sbopt.tolerances import DEFAULT as TOL

MU = 0.2176  # the paper's frictionless scene
FRICTIONAL = dict(mu=0.226, wall_friction=0.12)  # the frictional scene


def x_with_free_centre(scene, fx, fy):
    """The X: band 0 from BL through a free interior centre to TR, band 1 from TL through a fixed
    junction at the end of band 0's first segment (the centre itself) to BR."""
    W, H = scene.box.width, scene.box.height
    return [[[0, 0], {"at": [fx * W, fy * H], "free": True}, [W, H]],
            [[0, H], {"on": [0, 0], "at": 1.0, "free": False}, [W, 0]]]


def x_with_top_lens(scene, a, b, c):
    """The X and a third band between a junction on each upper arm, reflected at the top wall."""
    W, H = scene.box.width, scene.box.height
    return [[[0, 0], [W, H]], [[0, H], [W, 0]],
            [{"on": [0, 0], "at": a, "free": True}, {"wall": "top", "at": b * W, "free": True},
             {"on": [1, 0], "at": c, "free": True}]]


def on_segment(p, a, b):
    """Distance of ``p`` from the line a-b (relative to |b - a|) and its fraction along a -> b."""
    d = np.subtract(b, a)
    r = np.subtract(p, a)
    L2 = float(d @ d)
    return abs(float(r[0] * d[1] - r[1] * d[0])) / math.sqrt(L2), float(r @ d) / L2


@pytest.mark.parametrize("aspect", [math.tan(theory.alpha_mc(MU)), 0.7, 1.0])
@pytest.mark.parametrize("start, mirror", [((0.5, 0.4), (0.5, 0.6)), ((0.42, 0.5), (0.58, 0.5))])
def test_x_free_centre_returns_to_the_centre(aspect, start, mirror):
    # closed form: the X of both diagonals has s = 1 + e_d(beta) (theory.x_stress_ratio), which is
    # s_min(mu) at tan(beta) = tan(alpha_MC). The starts lie on a mirror axis of the box (off it,
    # the kinked X is not realizable: 7 independent balance equations, 6 forces); mirror-image
    # starts must give mirror-image optima (the box's symmetry; no symmetry is declared)
    scene = Scene.from_aspect(aspect, MU)
    results = []
    for fx, fy in (start, mirror):
        fam = free_vertex_family(x_with_free_centre(scene, fx, fy), scene.box)
        assert fam.keep_topology and fam.symmetries == ()
        res = FamilySolver(fam).solve(scene)
        assert res.success and res.topology_preserved and res.check.realizable
        results.append(res)
    for res in results:
        assert res.theta == pytest.approx([0.5, 0.5], abs=1e-6)
        assert res.stress_ratio == pytest.approx(float(theory.x_stress_ratio(aspect, MU)), rel=1e-9)
    if aspect == math.tan(theory.alpha_mc(MU)):
        assert results[0].stress_ratio == pytest.approx(float(theory.stress_ratio_min(MU)), rel=1e-9)
    flip = np.array([1.0, 1.0]) - 2 * (np.array(start) != np.array(mirror))  # the mirrored coordinate
    image = np.where(flip < 0, 1.0 - results[0].theta, results[0].theta)
    assert results[1].theta == pytest.approx(image, abs=1e-6)
    assert results[1].stress_ratio == pytest.approx(results[0].stress_ratio, rel=1e-9)


@pytest.mark.parametrize("scene", [Scene.from_aspect(1.0, **FRICTIONAL), Scene.from_aspect(0.6, MU)],
                         ids=["frictional", "frictionless"])
def test_junctions_stay_on_their_bands(scene):
    fam = free_vertex_family(x_with_top_lens(scene, 0.6, 0.5, 0.4), scene.box)
    res = FamilySolver(fam).solve(scene)
    assert res.success and res.topology_preserved
    t = res.theta[[fam.param_names.index("b2v0t"), fam.param_names.index("b2v2t")]]
    assert np.all((t >= CORNER_MARGIN) & (t <= 1 - CORNER_MARGIN))
    bands = fam.bands(res.theta, scene.box)
    for j, host in ((0, 0), (2, 1)):  # plane geometry: each junction on the segment of its host band
        off, frac = on_segment(bands[2][j], bands[host][0], bands[host][1])
        assert off <= 1e-12 and 0 < frac < 1
    ev = evaluate(scene, Configuration.from_bands(scene.box, bands))  # second method, at the optimum
    assert ev.realizable and ev.dissipation == pytest.approx(res.dissipation, rel=1e-7)
    assert res.stress_ratio_walls == pytest.approx(1.0 + res.dissipation, rel=1e-9)  # energy balance


def test_keep_topology_keeps_what_the_bare_nlp_breaks():
    # measured when written: from this start the NLP without the topology constraints ended in a layout
    # of another topology (a junction run through the crossing of the X) with a "stress ratio" of 1.05,
    # far below anything realizable here (the X: theory.x_stress_ratio). Whether the bare NLP strays
    # depends on its path (after the LP layer's presolve change it no longer does from this start), so
    # only this is asserted of it: it never reports a realizable layout of its own topology below the X.
    # With the constraints the topology stays, every segment and wall edge keeps min_length, and the
    # evaluator confirms the optimum.
    scene = Scene.from_aspect(1.0, **FRICTIONAL)
    fam = free_vertex_family(x_with_top_lens(scene, 0.55, 0.5, 0.45), scene.box)
    bare = FamilySolver(replace(fam, keep_topology=False)).solve(scene)
    if bare.topology_preserved and bare.check is not None and bare.check.realizable:
        assert bare.check.stress_ratio >= float(theory.x_stress_ratio(1.0, FRICTIONAL["mu"])) - 1e-6
    res = FamilySolver(fam).solve(scene)
    assert res.success and res.topology_preserved
    nodes = [tuple(p) for p in res.configuration.nodes]
    assert min(edge_advances(res.reference, nodes)) >= TOL.min_length * scene.box.size - 1e-9
    assert res.check.realizable and res.check.dissipation == pytest.approx(res.dissipation, rel=1e-7)
    assert res.stress_ratio <= float(theory.x_stress_ratio(1.0, FRICTIONAL["mu"])) + 1e-9  # the lens can sit still


def _layout_file(tmp_path, scene, bands, name="layout.json"):
    f = tmp_path / name
    f.write_text(json.dumps({"scene": {"width": scene.box.width, "height": scene.box.height, "mu": scene.mu,
                                       "wall_friction": scene.wall_friction}, "bands": bands}))
    return str(f)


def test_optimize_output_round_trips_through_evaluate(tmp_path, capsys):
    # the optimum's bands (points) fed to evaluate: the same layout, the same s (second method); the
    # start fed to evaluate places the junctions where place_vertices puts them
    scene = Scene.from_aspect(1.0, **FRICTIONAL)
    bands = x_with_top_lens(scene, 0.6, 0.5, 0.4)
    code, out, err = cli_run(capsys, "optimize", _layout_file(tmp_path, scene, bands))
    assert code == 0, err
    d = json.loads(out)
    assert d["outcome"] == "ok"
    assert [v.get("on") for v in d["free_vertices"]] == [[0, 0], None, [1, 0]]
    code, out2, err = cli_run(capsys, "evaluate", _layout_file(tmp_path, scene, d["bands"], "optimum.json"))
    assert code == 0, err
    assert json.loads(out2)["stress_ratio"] == pytest.approx(d["stress_ratio"], rel=1e-9)
    code, out3, err = cli_run(capsys, "evaluate", _layout_file(tmp_path, scene, bands, "start.json"))
    start = Configuration.from_bands(scene.box, place_vertices(bands, scene.box))
    assert code == 0 and json.loads(out3)["stress_ratio"] == pytest.approx(evaluate(scene, start).stress_ratio,
                                                                           rel=1e-12)


X = [[[0, 0], [1, 1]], [[0, 1], [1, 0]]]
TOP = {"wall": "top", "at": 0.5, "free": True}


@pytest.mark.parametrize("command", ["evaluate", "optimize"])
@pytest.mark.parametrize("bands, where, word", [
    (X + [[{"on": [5, 0], "at": 0.5}, TOP, {"on": [1, 0], "at": 0.3}]], "bands[2][0]", "names band 5"),
    (X + [[{"on": [0, 1], "at": 0.5}, TOP, {"on": [1, 0], "at": 0.3}]], "bands[2][0]", "segment 1"),
    (X + [[{"on": [0, 0], "at": 1.5}, TOP, {"on": [1, 0], "at": 0.3}]], "bands[2][0].at", "[0, 1]"),
    (X + [[{"on": [0, 0], "at": 0.7}, TOP, {"on": [1, 0], "at": -0.1}]], "bands[2][2].at", "[0, 1]"),
    (X + [[{"on": ["a", 0], "at": 0.7}, TOP, {"on": [1, 0], "at": 0.3}]], "bands[2][0].on", "two integers"),
    ([[[0, 0], {"at": [1.5, 0.5], "free": True}, [1, 1]], [[0, 1], [1, 0]]], "bands[0][1].at", "strictly inside"),
    ([[[0, 0], {"at": [0.0, 0.5], "free": True}, [1, 1]], [[0, 1], [1, 0]]], "bands[0][1].at", "strictly inside"),
    ([[[0, 0], {"at": [0.5, 0.5], "fre": True}, [1, 1]], [[0, 1], [1, 0]]], "bands[0][1]", "unknown key"),
    (X + [[{"on": [0, 0], "at": 0.7, "wall": "top"}, TOP, [1, 1]]], "bands[2][0]", "unknown key"),
    (X + [[{"on": [0, 0], "at": 0.7, "free": 1}, TOP, {"on": [1, 0], "at": 0.3}]], "bands[2][0].free", "true or false"),
    (X + [[{"on": [3, 0], "at": 0.7}, TOP, {"on": [1, 0], "at": 0.3}],
          [{"on": [2, 0], "at": 0.5}, {"wall": "bottom", "at": 0.5}, [1, 0]]], "bands[", "cyclic"),
    ([[[0, 0], {"on": [0, 0], "at": 0.5}, [1, 1]], [[0, 1], [1, 0]]], "bands[0][1]", "cyclic"),
])
def test_bad_vertices_exit_2_naming_the_vertex(command, bands, where, word, tmp_path, capsys):
    scene = Scene.from_aspect(1.0, **FRICTIONAL)
    code, out, err = cli_run(capsys, command, _layout_file(tmp_path, scene, bands))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert where in err and word in err, err


@pytest.mark.parametrize("vertex, word", [
    ({"at": [0.0005, 0.5], "free": True}, "of the box from the walls"),
    ({"on": [0, 0], "at": 0.0, "free": True}, "of the segment from its ends"),
])
def test_optimize_refuses_free_vertices_at_their_bounds(vertex, word, tmp_path, capsys):
    # the NLP's bounds keep a free vertex CORNER_MARGIN inside its range: refused, never moved
    scene = Scene.from_aspect(1.0, **FRICTIONAL)
    bands = [[[0, 0], [1, 1]], [[0, 1], vertex, [1, 0]]] if "on" not in vertex else \
        X + [[vertex, TOP, {"on": [1, 0], "at": 0.3}]]
    code, out, err = cli_run(capsys, "optimize", _layout_file(tmp_path, scene, bands))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "bands[" in err and word in err, err


def test_optimum_of_another_topology_is_exit_1(tmp_path, capsys):
    # a start with a vertical segment (junction at x = 0.3, the top vertex above it): the optimum tilts
    # it, so its slope sign, part of the topology, changes (measured). A numerical outcome: exit 1
    scene = Scene.from_aspect(0.6, MU)
    W = scene.box.width
    bands = [[[0, 0], [W, scene.box.height]],
             [{"on": [0, 0], "at": 0.3, "free": True}, {"wall": "top", "at": 0.3 * W, "free": True},
              {"on": [0, 0], "at": 0.7, "free": True}]]
    code, out, err = cli_run(capsys, "optimize", _layout_file(tmp_path, scene, bands))
    assert code == 1 and out == "" and len(err.strip().splitlines()) == 1 and "topology" in err, err
    assert "bands[1][0] -> bands[1][1]" in err, err  # by construction the start's one vertical segment


def test_layout_vertices_frees_every_vertex_once():
    # by construction: band 0 a Lambda with its apex inside the box, band 1 ending on band 0's first
    # segment at its midpoint (a T-junction), band 2 starting at the apex (a point band 0 owns)
    from sbopt.layout.polish import layout_vertices
    from sbopt.scene import Box

    box = Box(1.0, 1.0)
    lay = layout_vertices([[(0, 0), (0.5, 0.5), (1, 0)], [(0.25, 0.25), (0, 0.6), (0, 1)],
                           [(0.5, 0.5), (1.0, 0.8), (1, 1)]], box)
    assert lay[0] == [[0.0, 0.0], {"at": [0.5, 0.5], "free": True}, [1.0, 0.0]]
    assert lay[1][0] == {"on": [0, 0], "at": 0.5, "free": True}
    assert lay[1][1] == {"wall": "left", "at": 0.6, "free": True}
    assert lay[2][0] == {"on": [0, 1], "at": 0.0, "free": False}  # the start of band 0's segment 1: its apex
    assert lay[2][1] == {"wall": "right", "at": 0.8, "free": True}
    fam = free_vertex_family(lay, box)
    assert fam.keep_topology and fam.n_params == 2 + 1 + 1 + 1
    moved = fam.bands([0.4, 0.6, 0.5, 0.6, 0.8], box)
    assert moved[2][0] == pytest.approx(moved[0][1])  # the shared point stays shared


@pytest.mark.slow
def test_lp_mechanism_with_interior_vertices_polished():
    # the measurement: at tan(beta) = 0.7 (mu = 0.226, mu_w = 0.12) a branched grid layout is
    # realizable at s = 1.6956 (13 x 13 grid). The 9 x 9 LP mechanism has interior vertices and
    # junctions; polished with all of them free it must be realizable for the evaluator, above
    # s_min(mu), not above the LP layout's own s (the NLP starts there), within the 1.6956,
    # with the energy identity s_walls = 1 + e
    from sbopt.layout.convert import layout_to_configuration
    from sbopt.layout.polish import polish
    from sbopt.layout.search import layout_search

    scene = Scene.from_aspect(0.7, **FRICTIONAL)
    r = layout_search(scene, nodes=(9, 9))
    start = evaluate(scene, layout_to_configuration(r, scene.box))
    p = polish(r, scene)
    assert p.success and p.topology_preserved and p.check.realizable
    assert p.check.dissipation == pytest.approx(p.dissipation, rel=1e-7)
    assert float(theory.stress_ratio_min(FRICTIONAL["mu"])) - 1e-12 <= p.stress_ratio <= start.stress_ratio + 1e-9
    assert p.stress_ratio <= 1.6956
    assert p.stress_ratio_walls == pytest.approx(1.0 + p.dissipation, rel=1e-9)
