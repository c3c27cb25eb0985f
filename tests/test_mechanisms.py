"""The slip-sign faces of :func:`sbopt.mechanisms.sign_patterns` against two independent sources:

- Buck's and Zaslavsky's counts of the regions of an arrangement of hyperplanes in general
  position: ``sum_{i<=d} C(n, i)`` for n affine hyperplanes in R^d, and ``2 sum_{i<d} C(n - 1, i)``
  for n central ones;
- a brute force that tests every sign vector with its own margin LP, solved from scratch
  (``mechanisms._feasible`` through the LP layer: no warm start, no shortcut from a parent's point).
"""

from __future__ import annotations

import itertools
from math import comb

import numpy as np
import pytest

from sbopt.mechanisms import _feasible, faces, sign_patterns

ZERO = 1e-12


def _affine(rng, n, d):
    """``slip = A t + b`` as ``D (v0 + Z t)``: v = (t, 1), so that the hyperplanes need not meet."""
    A, b = rng.standard_normal((n, d)), rng.standard_normal(n)
    D = np.hstack([A, b[:, None]])
    Z = np.vstack([np.eye(d), np.zeros((1, d))])
    v0 = np.zeros(d + 1)
    v0[-1] = 1.0
    return v0, Z, D


def _faces(vs, D, W):
    """The sign vector of each returned velocity field (its band slips and wall slips)."""
    out = []
    for v in vs:
        s = np.concatenate([D @ v, W @ v])
        out.append(tuple(int(x) for x in np.where(np.abs(s) <= 1e-9, 0, np.sign(s))))
    return sorted(out)


def _brute_force(v0, Z, D, W):
    """Every sign vector (+-1 per band row, +-1 or 0 per wall row) whose margin LP is feasible with a
    margin above the zero tolerance, each solved from scratch."""
    G = np.vstack([D @ Z, W @ Z])
    c = np.concatenate([D @ v0, W @ v0])
    norms = np.linalg.norm(G, axis=1)
    G, c = G / norms[:, None], c / norms
    scale = max(ZERO * 1e9, float(np.max(np.abs(c))))
    found = []
    options = [(1, -1)] * D.shape[0] + [(1, 0, -1)] * W.shape[0]
    for signs in itertools.product(*options):
        r = _feasible(G, c, list(signs), 1e3 * scale, scale)
        if r is not None and (r[1] > ZERO or not any(signs)):
            found.append(tuple(signs))
    return sorted(found)


@pytest.mark.parametrize("n, d, seed", [(4, 2, 0), (6, 2, 1), (6, 3, 2), (7, 3, 3)])
def test_affine_general_position_has_bucks_number_of_regions(n, d, seed):
    v0, Z, D = _affine(np.random.default_rng(seed), n, d)
    vs = sign_patterns(v0, Z, D, np.zeros((0, D.shape[1])), ZERO)
    assert len(vs) == sum(comb(n, i) for i in range(d + 1))  # Buck (1943)
    assert len(set(_faces(vs, D, np.zeros((0, D.shape[1]))))) == len(vs)


@pytest.mark.parametrize("n, d, seed", [(4, 2, 4), (5, 3, 5), (6, 3, 6)])
def test_central_general_position_has_zaslavskys_number_of_regions(n, d, seed):
    D = np.random.default_rng(seed).standard_normal((n, d))
    vs = sign_patterns(np.zeros(d), np.eye(d), D, np.zeros((0, d)), ZERO)
    assert len(vs) == 2 * sum(comb(n - 1, i) for i in range(d))


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_faces_with_wall_rows_match_a_brute_force_over_every_sign_vector(seed):
    rng = np.random.default_rng(seed)
    v0, Z, D = _affine(rng, 4, 2)
    W = np.hstack([rng.standard_normal((2, 2)), rng.standard_normal((2, 1))])
    vs = sign_patterns(v0, Z, D, W, ZERO)
    assert _faces(vs, D, W) == _brute_force(v0, Z, D, W)


def test_repeated_and_opposite_hyperplanes_count_once():
    rng = np.random.default_rng(10)
    v0, Z, D = _affine(rng, 4, 2)
    # the same hyperplanes again, scaled and with the opposite orientation
    D2 = np.vstack([D, 2.5 * D[:2], -0.5 * D[2:]])
    W0 = np.zeros((0, D.shape[1]))
    vs, vs2 = sign_patterns(v0, Z, D, W0, ZERO), sign_patterns(v0, Z, D2, W0, ZERO)
    assert len(vs2) == len(vs) == sum(comb(4, i) for i in range(3))
    assert _faces(vs2, D, W0) == _faces(vs, D, W0)


def test_mirror_image_of_an_arrangement_has_mirrored_faces():
    """Reflecting t -> -t maps faces to faces with the same sign vectors (invariance)."""
    rng = np.random.default_rng(11)
    v0, Z, D = _affine(rng, 6, 3)
    W0 = np.zeros((0, D.shape[1]))
    vs = sign_patterns(v0, Z, D, W0, ZERO)
    vm = sign_patterns(v0, -Z, D, W0, ZERO)
    assert _faces(vs, D, W0) == _faces(vm, D, W0)


def test_a_wall_row_on_a_band_hyperplane_with_the_opposite_orientation_is_merged():
    """A wall contact whose slip is -2 times a band's: one hyperplane, whose options are the band's (a
    band slips, so the wall's 0 is not a face). Checked by the brute force over every sign vector of
    the unmerged rows, and by the faces of the bands alone with the wall's sign the opposite of band 0's."""
    rng = np.random.default_rng(12)
    v0, Z, D = _affine(rng, 4, 2)
    W = -2.0 * D[:1]
    vs = sign_patterns(v0, Z, D, W, ZERO)
    assert _faces(vs, D, W) == _brute_force(v0, Z, D, W)
    alone = _faces(sign_patterns(v0, Z, D, np.zeros((0, D.shape[1])), ZERO), D, np.zeros((0, D.shape[1])))
    assert _faces(vs, D, W) == sorted(f + (-f[0],) for f in alone)


@pytest.mark.parametrize("seed", [7, 8, 12])
def test_each_face_has_the_same_signs_at_its_margin_point_and_its_central_point(seed):
    """:func:`faces` gives every face's signs from its margin point (:meth:`Faces.slips`) and its reported
    velocities from the central point; both are points of the one face, so the sign vectors agree, face
    by face, and they are the brute force's (every sign vector, each margin LP solved from scratch)."""
    rng = np.random.default_rng(seed)
    v0, Z, D = _affine(rng, 4, 2)
    W = -2.0 * D[:1] if seed == 12 else np.hstack([rng.standard_normal((2, 2)), rng.standard_normal((2, 1))])
    fs = faces(v0, Z, D, W, ZERO)
    at_margin = []
    for i in range(len(fs)):
        d, w = fs.slips(i)
        s = np.concatenate([d, w])
        at_margin.append(tuple(int(x) for x in np.where(np.abs(s) <= 1e-9, 0, np.sign(s))))
        assert _faces([fs.central(i)], D, W) == [at_margin[-1]]
    assert sorted(at_margin) == _brute_force(v0, Z, D, W)
    assert _faces(sign_patterns(v0, Z, D, W, ZERO), D, W) == sorted(at_margin)


def test_a_row_the_free_modes_do_not_change_takes_its_sign_at_v0():
    """A band whose slip does not depend on the free mode (its row of ``D Z`` is zero) keeps the sign of
    its slip at ``v0`` in every face, here 0 for a band that does not slip: the margin point may lie far
    from ``v0``, and only the rows that define the arrangement are read there."""
    v0 = np.array([0.0, 1.0])
    Z = np.array([[1.0], [0.0]])
    D = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 2.0]])  # slip t, slip 0, slip 2 (constant)
    fs = faces(v0, Z, D, np.zeros((0, 2)), ZERO)
    assert len(fs) == 2
    signs = sorted(tuple(int(x) for x in np.sign(fs.slips(i)[0])) for i in range(2))
    assert signs == [(-1, 0, 1), (1, 0, 1)]


@pytest.mark.parametrize("k", [1e-150, 3.1e-151, 1e150])
def test_the_faces_do_not_depend_on_the_velocity_scale(k):
    """Scaling ``v0`` and the zero slip by ``k`` (a box ``k`` times as large) scales every slip by ``k``
    and changes no face (invariance). Before the enumeration ran in a unit of its own, a box 1e-150
    wide lost faces: its hyperplane offsets, about 1e-150, were compared with absolute tolerances, and
    the X with frictional walls had 2 faces instead of 5."""
    rng = np.random.default_rng(13)
    v0, Z, D = _affine(rng, 4, 2)
    W = np.hstack([rng.standard_normal((2, 2)), rng.standard_normal((2, 1))])
    one = faces(v0, Z, D, W, ZERO)
    big = faces(k * v0, Z, D, W, k * ZERO)
    assert len(big) == len(one) == len(_brute_force(v0, Z, D, W))
    for i in range(len(one)):
        assert np.allclose(big.central(i), k * one.central(i), rtol=1e-9, atol=1e-12 * k)
        assert np.allclose(big.points[i], k * one.points[i], rtol=1e-9, atol=1e-12 * k)


def test_the_reported_point_of_a_thin_face_keeps_the_face_s_signs():
    """One free mode ``t``, slips ``t`` and ``t - 3e-3``, zero slip 1e-3 (a derivation): the face
    ``0 < t < 3e-3`` has the largest margin 1.5e-3, so the point that keeps half of it has slips of
    0.75e-3, below the zero slip, and would read as a band that does not slip. The point reported must
    have the face's signs: the margin LP's point then stands in for it."""
    v0, Z = np.array([0.0, 1.0]), np.array([[1.0], [0.0]])
    D = np.array([[1.0, 0.0], [1.0, -3e-3]])
    zero = 1e-3
    fs = faces(v0, Z, D, np.zeros((0, 2)), zero)
    signs = []
    for i in range(len(fs)):
        face = tuple(int(x) for x in np.where(np.abs(fs.slips(i)[0]) <= zero, 0, np.sign(fs.slips(i)[0])))
        at = D @ fs.central(i)
        assert tuple(int(x) for x in np.where(np.abs(at) <= zero, 0, np.sign(at))) == face
        signs.append(face)
    assert sorted(signs) == [(-1, -1), (1, -1), (1, 1)]


@pytest.mark.parametrize("n, d, seed", [(8, 3, 11), (10, 3, 12)])
def test_the_proof_of_too_many_faces_never_claims_more_than_there_are(n, d, seed, monkeypatch):
    """INDEPENDENT SOURCE: Buck's number of regions of n affine hyperplanes in general position in R^d.
    With the cap below it the enumeration ends in its "more than" error, proved by points or not; the
    proof alone (sampled points) never claims the cap when the cap is above Buck's number; and with the
    proof switched off the error is the same."""
    from sbopt import mechanisms

    v0, Z, D = _affine(np.random.default_rng(seed), n, d)
    W = np.zeros((0, D.shape[1]))
    regions = sum(comb(n, i) for i in range(d + 1))
    assert len(sign_patterns(v0, Z, D, W, ZERO, max_patterns=regions + 1)) == regions
    G, c = D @ Z, D @ v0
    scale = float(np.max(np.abs(c)))
    allowed = [(1, -1)] * n
    assert not mechanisms._surely_more_faces(G, c, allowed, 1e3 * scale, scale, regions + 1)
    assert mechanisms._surely_more_faces(G, c, allowed, 1e3 * scale, scale, regions // 2)
    with pytest.raises(RuntimeError, match="more than"):
        faces(v0, Z, D, W, ZERO, max_patterns=regions // 2)
    monkeypatch.setattr(mechanisms, "_surely_more_faces", lambda *a: False)
    with pytest.raises(RuntimeError, match="more than"):
        faces(v0, Z, D, W, ZERO, max_patterns=regions // 2)


def test_the_proof_is_not_tried_where_the_normals_span_few_dimensions(monkeypatch):
    """16 hyperplanes in R^7 whose normals span a plane: at most Buck's sum_{i <= 2} C(16, i) = 137 faces
    (INDEPENDENT SOURCE: Buck's bound in the normals' span), so no proof of 4096 is tried, and the
    enumeration finds at most that many."""
    from sbopt import mechanisms

    rng = np.random.default_rng(5)
    basis = rng.standard_normal((2, 7))
    G = rng.standard_normal((16, 2)) @ basis
    c = rng.standard_normal(16)
    called = []
    real = np.random.default_rng

    def spy(*a, **k):
        called.append(a)
        return real(*a, **k)

    allowed = [(1, -1)] * 16
    with monkeypatch.context() as m:
        m.setattr(np.random, "default_rng", spy)
        assert not mechanisms._surely_more_faces(G, c, allowed, 1e3, 1.0, 4096)
    assert called == []  # the gate closed before any point was drawn
    v0, Z = np.append(np.zeros(7), 1.0), np.vstack([np.eye(7), np.zeros((1, 7))])
    D = np.hstack([G, c[:, None]])
    assert len(sign_patterns(v0, Z, D, np.zeros((0, 8)), ZERO)) <= sum(comb(16, i) for i in range(3))
