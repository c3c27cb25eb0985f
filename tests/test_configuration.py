"""Arrangement, graph, validation and JSON round trip of band layouts."""

import json

import networkx as nx
import pytest

from derivations import vf2
from layouts import cell, diagonal, lattice, x_pattern
from sbopt.configuration import Configuration, ConfigurationError
from sbopt.scene import Box


def test_x_splits_into_four_triangles():
    c = Configuration.from_bands(Box(2.0, 1.0), x_pattern(2.0, 1.0))
    assert len(c.domains) == 4 and len(c.segments) == 4
    # every triangle has area V / 4 (geometry of the two diagonals)
    assert all(d.area == pytest.approx(0.5) for d in c.domains)
    assert sorted(len(d.contacts) for d in c.domains) == [1, 1, 1, 1]


def test_elementary_cell_has_a_domain_without_walls():
    c = Configuration.from_bands(Box(1.0, 1.0), [cell(0, 0, 1.0, 1.0, 0.3)])
    assert len(c.domains) == 5
    free = [d for d in c.domains if not d.contacts]
    assert len(free) == 1
    # the corner triangles are right isosceles with legs a, 1 - a, a, 1 - a:
    # the parallelogram has area 1 - a^2 - (1 - a)^2 = 2 a (1 - a)
    assert free[0].area == pytest.approx(2 * 0.3 * 0.7)


@pytest.mark.parametrize("q, r", [(2, 1), (3, 2), (6, 4), (7, 5), (4, 9)])
def test_lattice_domain_count(q, r):
    # Counting (Euler): a q x r lattice of cells at offset 1/2 has one diamond per cell,
    # (q - 1)(r - 1) interior diamonds around the shared cell corners, 2(q - 1) + 2(r - 1)
    # half-diamonds on the walls and 4 corner triangles.
    Lx, Ly = 1.7, 1.1
    c = Configuration.from_bands(Box(Lx, Ly), lattice(Lx, Ly, q, r, 0.5))
    assert len(c.domains) == q * r + (q - 1) * (r - 1) + 2 * (q - 1) + 2 * (r - 1) + 4
    assert sum(d.area for d in c.domains) == pytest.approx(Lx * Ly)


def test_graph_structure():
    c = Configuration.from_bands(Box(1.0, 1.0), x_pattern(1.0, 1.0))
    g = c.graph
    assert isinstance(g, nx.MultiGraph)
    assert g.number_of_nodes() == 4 and g.number_of_edges() == 4
    for _, _, data in g.edges(data=True):
        assert data["length"] == pytest.approx(2**0.5 / 2)
        assert data["alpha"] == pytest.approx(0.7853981633974483)
    assert nx.cycle_basis(nx.Graph(g))  # the four triangles form a ring


def test_json_round_trip_and_canonical_key():
    Lx, Ly = 1.3, 0.9
    c = Configuration.from_bands(Box(Lx, Ly), lattice(Lx, Ly, 3, 2, 0.3))
    c2 = Configuration.from_json(c.to_json())
    assert c2.is_isomorphic(c)
    assert [d.area for d in c2.domains] == pytest.approx([d.area for d in c.domains])
    assert c2.canonical_key() == c.canonical_key()
    json.loads(c.to_json())


def test_mirror_images_share_the_symmetric_key():
    Lx, Ly = 1.0, 1.0
    up = Configuration.from_bands(Box(Lx, Ly), diagonal(Lx, Ly, True))
    down = Configuration.from_bands(Box(Lx, Ly), diagonal(Lx, Ly, False))
    assert up.canonical_key() == down.canonical_key()
    assert up.canonical_key(symmetric=False) != down.canonical_key(symmetric=False)
    x = Configuration.from_bands(Box(Lx, Ly), x_pattern(Lx, Ly))
    assert x.canonical_key() != up.canonical_key()


def test_cells_given_separately_or_as_straight_lines_agree():
    # a 2 x 1 lattice as two closed cells, and as the same segments drawn as two reflecting lines
    Lx, Ly = 2.0, 1.0
    a = Configuration.from_bands(Box(Lx, Ly), lattice(Lx, Ly, 2, 1, 0.5))
    lines = [[(0.5, 0.0), (1.5, 1.0), (2.0, 0.5), (1.5, 0.0), (0.5, 1.0), (0.0, 0.5), (0.5, 0.0)]]
    b = Configuration.from_bands(Box(Lx, Ly), lines)
    assert a.is_isomorphic(b) and len(a.domains) == len(b.domains)


def test_snapping_of_arithmetic_vertices():
    # 0.1 * 3 != 0.3 in floating point; the vertices must still be identified
    Lx, Ly = 0.1 * 3, 0.7
    c = Configuration.from_bands(Box(0.3, Ly), [[(0.0, 0.0), (Lx, Ly)]])
    assert len(c.domains) == 2


@pytest.mark.parametrize(
    "bands, reason",
    [
        ([[(0, 0), (1.2, 1)]], "outside the box"),
        ([[(0, 0), (0.5, 0.5)]], "ends inside the box"),
        ([[(0, 0), (1, 0.5)]], "ends on the right wall"),
        ([[(0, 0), (0, 0), (1, 1)]], "zero length"),
        ([[(0, 0), (1, 1)], [(1, 1), (0, 0)]], "repeated"),
        ([[(0, 0), (1, 1)], [(0.25, 0.25), (0.75, 0.75)]], "overlap"),
        ([[(0, 0), (1, 0)]], "along the bottom wall"),
        ([[(0, 0)]], "at least two"),
        ([[(0, 0), (float("nan"), 1)]], "finite"),
        ([], "at least one band"),
        ([["a", "b"]], "vertices"),
    ],
)
def test_invalid_layouts(bands, reason):
    with pytest.raises(ConfigurationError, match=reason):
        Configuration.from_bands(Box(1.0, 1.0), bands)


def test_bad_json():
    with pytest.raises(ConfigurationError, match="JSON"):
        Configuration.from_json("{not json")
    with pytest.raises(ConfigurationError, match="box"):
        Configuration.from_dict({"bands": []})


def test_isomorphism_agrees_with_a_full_search():
    """``is_isomorphic`` tries the identity of domain numbers first: on moved layouts, mirror images
    (numbered differently), other topologies and layouts with swapped labels it must agree with VF2."""
    import numpy as np

    from sbopt.families import lattice as lattice_family
    from sbopt.families import mirrored, path_family
    from sbopt.families.branched import branched_family

    box = Box(1.0, 0.8)
    rng = np.random.default_rng(3)
    fams = [path_family(("top", "bottom"), "BL", "TR"), lattice_family(2, 1), branched_family("x-lens"),
            mirrored(path_family(("top",), "BL", "BR"))]
    cfgs = []
    for fam in fams:
        th = np.asarray(fam.theta0, float)
        moved = np.clip(th + 0.01 * rng.standard_normal(len(th)), fam.lower, fam.upper)
        cfgs += [fam.configuration(th, box), fam.configuration(moved, box)]
    cfgs.append(Configuration.from_bands(box, diagonal(1.0, 0.8, True)))
    cfgs.append(Configuration.from_bands(box, diagonal(1.0, 0.8, False)))  # slope signs differ: not isomorphic
    mirror = [[(1.0 - x, y) for x, y in band] for band in cfgs[0].bands]
    cfgs.append(Configuration.from_bands(box, mirror))
    pairs = [(a, b) for a in cfgs for b in cfgs]
    verdicts = [a.is_isomorphic(b) for a, b in pairs]
    assert verdicts == [vf2(a, b) for a, b in pairs]  # the definition
    assert any(verdicts) and not all(verdicts)
    assert cfgs[0]._labels() == cfgs[1]._labels()  # the fast path is taken for a moved layout ...
    assert cfgs[0]._labels() != cfgs[-1]._labels()  # ... VF2 for its mirror image


def test_canonical_keys_kept_per_process_equal_fresh_ones():
    """The per-process memo of canonical keys returns what hashing the labelled graph again gives (the
    uncached computation is the second method), for plain and skeleton keys, and a mirror image, whose
    labels differ, is hashed on its own and still shares the key."""
    from sbopt import configuration as C
    from sbopt.scene import Box

    box = Box(1.0, 0.6)
    cfg = C.Configuration.from_bands(box, [[(0.0, 0.0), (0.3, 0.6), (0.7, 0.0), (1.0, 0.6)]])
    img = C.Configuration.from_bands(box, [[(1.0, 0.0), (0.7, 0.6), (0.3, 0.0), (0.0, 0.6)]])
    sliding = [True] * len(cfg.segments)
    C._KEYS.clear()
    first = (cfg.canonical_key(), cfg.canonical_key(sliding=sliding), cfg.canonical_key(symmetric=False))
    again = (cfg.canonical_key(), cfg.canonical_key(sliding=sliding), cfg.canonical_key(symmetric=False))
    fresh = (cfg._canonical_key(True, None), cfg._canonical_key(True, sliding), cfg._canonical_key(False, None))
    assert first == again == fresh
    assert img.canonical_key() == first[0]
