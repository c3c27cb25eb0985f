"""Symmetries of the families and the NLP reduced to their fixed points (issue 3).

Independent sources: the box transforms applied directly to the band polylines (the
declared affine maps of theta must reproduce them), a count of the free parameters
derived below for q x r lattices, the full-space NLP (``symmetry="off"``) as a second
method for the reduced one, and the paper's closed forms.
"""

import math

import numpy as np
import pytest

from sbopt import theory
from sbopt.errors import InputError
from sbopt.families import lattice, mirrored, path_family, x_pattern
from sbopt.families.custom import free_vertex_family
from sbopt.families.symmetry import Symmetry, group, reduction, verify
from sbopt.nlp import FamilySolver
from sbopt.ranking import generate_families
from sbopt.scene import Box, Scene

BOXES = (Box(1.0, 1.0), Box(2.3, 0.7))


def test_every_declared_symmetry_maps_the_layout_as_the_transform_does():
    """Invariance: the layout at A theta + b equals the transformed layout at theta (bands mapped directly)."""
    fams = generate_families(max_cells=4, max_reflections=4)
    failures = [msg for f in fams for box in BOXES for msg in verify(f, box, seed=3)]
    assert failures == []
    assert sum(bool(f.symmetries) for f in fams) > len(fams) // 2  # most families have some symmetry


def test_verify_rejects_a_wrong_declaration():
    """The check can fail: a 3x2 lattice's mirror_x with the offset a kept (it must become 1 - a, q odd)."""
    fam = lattice(3, 2)
    good = next(s for s in fam.symmetries if s.transform == "mirror_x")
    A = np.array(good.matrix)
    b = np.array(good.offset)
    A[-1, -1], b[-1] = 1.0, 0.0
    wrong = Symmetry("mirror_x", tuple(map(tuple, A)), tuple(b))
    from dataclasses import replace

    assert verify(replace(fam, symmetries=(wrong,)), Box(1.0, 1.0), seed=1)


@pytest.mark.parametrize("q, r", [(1, 1), (2, 1), (3, 2), (2, 2), (3, 3), (4, 3), (5, 4)])
def test_lattice_group_and_free_parameters(q, r):
    """Derivation: on the fixed points of the box group the widths are a palindrome summing to 1
    (ceil(q/2) - 1 free values), likewise the heights, and the offset a is free only when q and r
    are both even (an odd count of reversed cells sends a to 1 - a, so a = 1/2)."""
    fam = lattice(q, r)
    maps = group(fam.symmetries, fam.n_params)
    # identity, two mirrors, half turn; on the 1 x 1 cell the half turn maps every a to itself
    assert len(maps) == (2 if q == r == 1 else 4)
    red = reduction(fam.symmetries, fam.n_params, fam.theta0)
    expected = (math.ceil(q / 2) - 1) + (math.ceil(r / 2) - 1) + (q % 2 == 0 and r % 2 == 0)
    n_free = fam.n_params if red is None else red.n_free
    assert n_free == expected
    if red is not None:
        rng = np.random.default_rng(0)
        for _ in range(5):
            th = red.expand(rng.random(red.n_free))
            for A, b in maps:
                np.testing.assert_allclose(A @ th + b, th, atol=1e-12)
        np.testing.assert_allclose(red.expand(red.restrict(fam.theta0)), fam.theta0, atol=1e-12)


def test_half_turn_is_the_composition_of_the_mirrors():
    """Group law: applying mirror_y then mirror_x equals the declared half turn (paths and lattices)."""
    for fam in (lattice(3, 2), path_family(("bottom", "right", "top", "left"))):
        s = {x.transform: x for x in fam.symmetries}
        th = fam.random_theta(np.random.default_rng(2))
        np.testing.assert_allclose(s["mirror_x"].apply(s["mirror_y"].apply(th)), s["half_turn"].apply(th), atol=1e-12)


def test_path_symmetries_follow_from_the_wall_sequence():
    """A zigzag BL-T-B-T-BR reads the same under mirror_x (read backwards), not under mirror_y (its corners
    move to the top); the elementary cell B-R-T-L is symmetric under the whole group; a BL-T-BR path and its
    mirror image inherit mirror_x at every theta."""
    zig = path_family(("top", "bottom", "top"), "BL", "BR")
    assert [s.transform for s in zig.symmetries] == ["mirror_x"]
    cell = path_family(("bottom", "right", "top", "left"))
    assert {s.transform for s in cell.symmetries} == {"mirror_x", "mirror_y", "half_turn"}
    assert {s.transform for s in x_pattern().symmetries} == {"mirror_x", "mirror_y", "half_turn"}
    pair = mirrored(path_family(("top",), "BL", "BR"))
    own = pair.symmetries[0]
    assert own.transform == "mirror_x" and np.allclose(own.apply([0.3]), [0.3])


def test_custom_layout_symmetries_are_detected():
    """A layout read from a file: the zigzag with three free vertices is found symmetric under mirror_x
    (t1 <-> 1 - t3), exactly as the generator's path family declares it."""
    box = Box(2.0, 1.0)
    bands = [[[0, 0], {"wall": "top", "at": 0.7, "free": True}, {"wall": "bottom", "at": 1.0, "free": True},
              {"wall": "top", "at": 1.3, "free": True}, [2, 0]]]
    fam = free_vertex_family(bands, box)
    zig = path_family(("top", "bottom", "top"), "BL", "BR")
    assert [(s.transform, s.matrix, s.offset) for s in fam.symmetries] == \
        [(s.transform, s.matrix, s.offset) for s in zig.symmetries]
    assert verify(fam, box, seed=4) == []
    # an asymmetric fixed vertex removes the symmetry
    bands[0][2] = [0.8, 0.0]
    assert free_vertex_family(bands, box).symmetries == ()


def _zigzag_scene(mu=0.3, n_vertices=3):
    # equal spacing of a BL-T-B-...-BR zigzag with k vertices: k + 1 segments of horizontal
    # extent Lx / (k + 1); choose Lx so that they sit at alpha_MC: tan(alpha_MC) = Ly (k + 1) / Lx
    a = theory.alpha_mc(mu)
    return Scene.from_aspect(math.tan(a) / (n_vertices + 1), mu=mu), a


def test_reduced_nlp_is_smaller_and_agrees_with_the_full_nlp():
    """Second method: the full-space NLP. Closed form: the zigzag with equal spacing has every segment
    at alpha_MC and e = e_d(alpha_MC) (paper). The reduced NLP has n - n_free fewer variables."""
    sc, a = _zigzag_scene()
    fam = path_family(("top", "bottom", "top"), "BL", "BR")
    full = FamilySolver(fam, symmetry="off").solve(sc)
    sym = FamilySolver(fam, symmetry="auto").solve(sc)
    assert full.success and sym.success
    assert sym.symmetry == ("mirror_x",) and sym.symmetry_check == "stable"
    assert full.n_vars - sym.n_vars == fam.n_params - 1
    np.testing.assert_allclose(sym.angles, a, atol=1e-8)
    assert sym.dissipation == pytest.approx(theory.diagonal_dissipation(a, 0.3), abs=1e-10)
    assert sym.dissipation == pytest.approx(full.dissipation, abs=1e-10)
    np.testing.assert_allclose(sym.theta, [0.25, 0.5, 0.75], atol=1e-8)
    assert sym.check.realizable and sym.check.dissipation == pytest.approx(sym.dissipation, abs=1e-9)
    assert sym.to_dict()["symmetry"] == {"transforms": ["mirror_x"], "check": "stable"}


@pytest.mark.parametrize("q, r", [(3, 2), (3, 3)])
def test_reduced_lattice_finds_the_uniform_cells(q, r):
    """Closed form (paper): the uniform q x r lattice has every band at atan(q/r tan beta) and
    e = e_d(atan(q/r tan beta)); the NLP reduced to the box group's fixed points finds it."""
    mu = 0.3
    sc = Scene.from_aspect(0.8, mu=mu)
    expected = theory.diagonal_dissipation(math.atan(q / r * 0.8), mu)
    sym = FamilySolver(lattice(q, r), symmetry="require").solve(sc)
    assert sym.success and sym.symmetry == ("mirror_x", "mirror_y", "half_turn")
    assert sym.dissipation == pytest.approx(expected, abs=1e-9)
    assert sym.symmetry_check == "none"  # "require": no breaking check


def test_asymmetric_start_uses_the_full_space():
    """A start off the fixed points is solved in the full space (no symmetry claimed)."""
    sc, _ = _zigzag_scene()
    res = FamilySolver(path_family(("top", "bottom", "top"), "BL", "BR")).solve(sc, theta0=[0.2, 0.45, 0.8])
    assert res.symmetry == () and res.symmetry_check == "none"


def test_bad_symmetry_mode_is_a_clear_error():
    with pytest.raises(InputError, match="symmetry must be one of"):
        FamilySolver(x_pattern(), symmetry="yes")
    with pytest.raises(InputError, match="breaking_step"):
        FamilySolver(x_pattern(), breaking_step=0.9)


def test_a_sweep_resumes_the_neighbours_nlp_and_matches_cold_solves():
    """Second method: each scene solved cold. Warm chaining reuses the compiled NLP from the
    neighbour's solution (no projection, no start evaluation) and must give the same e."""
    fam = path_family(("top", "bottom", "top"), "BL", "BR")
    solver = FamilySolver(fam)
    prev = None
    for aspect in (0.5, 0.52, 0.55):
        sc = Scene.from_aspect(aspect, mu=0.3)
        res = solver.solve(sc, warm=prev)
        cold = FamilySolver(fam).solve(sc)
        assert res.success and cold.success
        assert res.dissipation == pytest.approx(cold.dissipation, abs=1e-10)
        assert res.check.dissipation == pytest.approx(res.dissipation, abs=1e-9)
        if prev is not None:
            assert any("resumed" in n for n in res.notes)
        prev = res


def test_breaking_check_returns_a_lower_asymmetric_optimum():
    """The check's machinery on a fixed-point set that is not optimal: the Lambda path restricted to
    t = 0.3 (a stand-in for a symmetric saddle). Independent source: a brute-force scan of the
    evaluator over t, whose minimum is at t = 1/2. The push plus the full NLP must find it and say so."""
    from sbopt.evaluate import evaluate
    from sbopt.families.symmetry import Reduction

    sc = Scene.from_aspect(0.7, mu=0.3)
    fam = path_family(("top",), "BL", "BR")
    ts = np.linspace(0.05, 0.95, 91)
    es = [evaluate(sc, fam.configuration([t], sc.box)).dissipation for t in ts]
    t_best = ts[int(np.argmin(es))]
    solver = FamilySolver(fam)
    pinned = Reduction(("mirror_x",), (), ((),), (0.3,))
    res = solver.solve_reduced(sc, [0.3], pinned)
    assert res.success and res.theta == pytest.approx([0.3])
    out = solver.breaking_check(sc, res, pinned, seed=0)
    assert out.symmetry_check == "broken" and any("symmetry broken" in n for n in out.notes)
    assert out.theta[0] == pytest.approx(t_best, abs=0.01)
    assert out.dissipation == pytest.approx(min(es), abs=1e-4) and out.dissipation < res.dissipation


def test_a_symmetric_family_with_an_asymmetric_optimum():
    """Found by scanning the generated families: the zigzag BL-T-B-TR with its mirror image, frictional
    walls (mu = 0.5, mu_w = 0.3), square box. Its symmetric layouts (mirror_x and half turn) are worse
    than an asymmetric one. Second methods: the full-space NLP from random starts (seeded) and the
    evaluator at the optimum."""
    sc = Scene.from_aspect(1.0, mu=0.5, wall_friction=0.3)
    fam = mirrored(path_family(("top", "bottom"), "BL", "TR"))
    sym = FamilySolver(fam, symmetry="require").solve(sc)
    auto = FamilySolver(fam).solve(sc, seed=0)
    full = FamilySolver(fam, symmetry="off").solve(sc, theta0=[0.25, 0.7], multistart=3, seed=1)
    assert sym.success and auto.success and full.success
    assert auto.symmetry_check == "broken" and auto.symmetry == ()
    assert auto.dissipation < sym.dissipation - 1e-3
    assert auto.dissipation == pytest.approx(full.dissipation, abs=1e-8)
    assert auto.check.realizable and auto.check.dissipation == pytest.approx(auto.dissipation, abs=1e-9)
    # the optimum is not a fixed point of the half turn (t1 = 1 - t2) nor equal to it
    assert abs(auto.theta[0] - (1.0 - auto.theta[1])) > 1e-2
