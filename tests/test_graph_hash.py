"""sbopt.graph_hash: the Weisfeiler-Lehman hash behind ``Configuration.canonical_key``.

Independent sources: networkx (its ``weisfeiler_lehman_graph_hash`` on the same labelled graphs, compared
live as partitions: two graphs share sbopt's hash exactly when they share networkx's; and three keys that
networkx 3.6.1 gave for the graphs of known layouts, recorded below, which pin sbopt's strings: they are
stored with the search's outcomes in the on-disk cache, so they must not change while the cache's folder
name does not), VF2 isomorphism (``networkx.is_isomorphic``) on the layouts of the search, and the
invariance of a graph hash under renumbering of the nodes.
"""

import subprocess
import sys

import networkx as nx
import numpy as np
import pytest

from derivations import vf2
from sbopt.box import GROUP, SLOPE_SIGN, WALL_MAP
from sbopt.graph_hash import weisfeiler_lehman_hash
from sbopt.scene import Box

LABELS = ("bottom", "left", "bottom,left", "", "right,top")
EDGE_LABELS = ("[-1]", "[1]", "[-1, 1]", "[1, 1]")


def _random_graph(rng, n_max=7):
    n = int(rng.integers(1, n_max + 1))
    labels = {int(u): LABELS[int(rng.integers(len(LABELS)))] for u in rng.permutation(20)[:n]}
    nodes = sorted(labels)
    edges = {}
    for _ in range(int(rng.integers(0, 2 * n + 1))):
        u, v = (int(x) for x in rng.choice(nodes, 2))  # u == v: a self-loop
        edges[(min(u, v), max(u, v))] = EDGE_LABELS[int(rng.integers(len(EDGE_LABELS)))]
    return labels, edges


def _nx_graph(labels, edges):
    g = nx.Graph()
    for u, lab in labels.items():
        g.add_node(u, label=lab)
    for (u, v), lab in edges.items():
        g.add_edge(u, v, label=lab)
    return g


def _nx_hash(labels, edges):
    return nx.weisfeiler_lehman_graph_hash(_nx_graph(labels, edges), node_attr="label", edge_attr="label",
                                           iterations=4)


def _classes(keys):
    """The partition of indices by equal key (as a set of frozensets)."""
    out = {}
    for i, k in enumerate(keys):
        out.setdefault(k, set()).add(i)
    return {frozenset(v) for v in out.values()}


def test_partition_of_random_graphs_is_networkx_s():
    """On 300 random labelled graphs (self-loops, isolated nodes, small label alphabets so that many are
    isomorphic), and each again renumbered: equal sbopt hashes exactly where networkx's hashes are equal."""
    rng = np.random.default_rng(7)
    graphs = []
    for _ in range(300):
        labels, edges = _random_graph(rng)
        graphs.append((labels, edges))
        perm = dict(zip(labels, (int(x) for x in rng.permutation(100)[:len(labels)])))
        graphs.append(({perm[u]: lab for u, lab in labels.items()},
                       {(perm[u], perm[v]): lab for (u, v), lab in edges.items()}))
    ours = [weisfeiler_lehman_hash(lab, e, iterations=4) for lab, e in graphs]
    theirs = [_nx_hash(lab, e) for lab, e in graphs]
    assert _classes(ours) == _classes(theirs)
    assert all(ours[i] == ours[i + 1] for i in range(0, len(ours), 2))  # renumbering: the same hash
    assert len(set(ours)) > 100  # the set is not trivially one class


def _layouts():
    from sbopt.search.generate import generate_families

    box = Box(1.0, 0.6)
    rng = np.random.default_rng(11)
    out = []
    for fam in generate_families(4, 3):
        for th in (np.asarray(fam.theta0, float), fam.random_theta(rng)):
            try:
                out.append(fam.configuration(th, box))
            except Exception:  # noqa: BLE001 - a random point where the family's bands do not build
                continue
    return out


def test_layout_keys_agree_with_vf2():
    """On the layouts of the 4x4 / 3 families (at their starts and at a seeded random point): the
    unsymmetric keys of two layouts are equal exactly when VF2 finds an isomorphism, and
    ``Configuration.is_isomorphic`` (which returns False on different keys before any VF2 search) agrees
    with VF2 on is_isomorphic's own labels (wall initials in contact order)."""
    cfgs = _layouts()
    keys = [c.canonical_key(symmetric=False) for c in cfgs]
    by_key = {}
    for c, k in zip(cfgs, keys):
        by_key.setdefault((len(c.domains), len(c.segments)), []).append((c, k))
    n_iso = n_pairs = 0
    for group in by_key.values():  # layouts of other sizes are not isomorphic, nor are their keys equal
        for i, (a, ka) in enumerate(group):
            for b, kb in group[i + 1:]:
                n_pairs += 1
                iso = vf2(a, b, wall_sets=True)
                n_iso += iso
                assert (ka == kb) == iso, (a.to_json(), b.to_json())
                assert a.is_isomorphic(b) == vf2(a, b)
    assert n_iso > 10 and n_pairs > n_iso
    assert len(set(keys)) == len(_classes(keys))


def test_symmetric_key_is_the_least_over_the_group_of_networkx_hashes():
    """The symmetric key of a layout, recomputed with networkx's hash of the graph that the key's docstring
    describes, mapped by each element of the box's symmetry group: the same partition of the layouts."""
    cfgs = _layouts()[:60]

    def nx_key(cfg):
        keys = []
        for g_ in GROUP:
            wmap, slope = WALL_MAP[g_], SLOPE_SIGN[g_]
            labels = {d.index: ",".join(sorted(wmap.get(w, w) for w in d.walls)) for d in cfg.domains}
            lab = {}
            for s in cfg.segments:
                lab.setdefault((min(s.a, s.b), max(s.a, s.b)), []).append(s.slope_sign * slope)
            keys.append(_nx_hash(labels, {uv: str(sorted(ls)) for uv, ls in lab.items()}))
        return min(keys)

    assert _classes([c.canonical_key() for c in cfgs]) == _classes([nx_key(c) for c in cfgs])


#: Keys of known layouts in a 1 x 0.6 box, from networkx 3.6.1's ``weisfeiler_lehman_graph_hash`` of the
#: graph ``Configuration.canonical_key`` describes (node label: the sorted wall names, joined by commas;
#: edge label: the sorted slope signs between two domains; 4 iterations), computed with networkx on
#: 2026-12-25: the symmetric key (the least over the box's group) and the unsymmetric one.
NETWORKX_KEYS = {
    "x": ([[(0, 0), (1, 0.6)], [(0, 0.6), (1, 0)]],
          "0ae2ee7f89695a9996d72ee852976254", "0ae2ee7f89695a9996d72ee852976254"),
    "lambda": ([[(0.0, 0.0), (0.4, 0.6), (1.0, 0.0)]],
               "2995821fe9b5f6cddb1619eb5e20ee6c", "d71baa7d12a5dc1fdf8eeb07ef932681"),
    "zigzag": ([[(0.0, 0.0), (0.3, 0.6), (0.7, 0.0), (1.0, 0.6)]],
               "c7a9be265f8ae7bd10e07ec569f30fc8", "c7a9be265f8ae7bd10e07ec569f30fc8"),
}


@pytest.mark.parametrize("name", sorted(NETWORKX_KEYS))
def test_keys_are_the_strings_networkx_gave(name):
    from sbopt.configuration import Configuration

    bands, symmetric, plain = NETWORKX_KEYS[name]
    cfg = Configuration.from_bands(Box(1.0, 0.6), bands)
    assert cfg._canonical_key(True, None) == symmetric
    assert cfg._canonical_key(False, None) == plain


def test_bad_input():
    with pytest.raises(ValueError, match="positive"):
        weisfeiler_lehman_hash({0: "a"}, {}, iterations=0)
    with pytest.raises(ValueError, match="without a label"):
        weisfeiler_lehman_hash({0: "a"}, {(0, 1): "x"})


def test_the_search_imports_no_networkx():
    """The keys of a search need no networkx (its import is about 0.12 s of every ``sbopt rank``): a
    fresh interpreter that imports the search and ranking modules and computes a layout's keys has not
    imported it."""
    code = ("import sys; import sbopt.ranking, sbopt.search.run, sbopt.cli.app; "
            "from sbopt.families import lattice; from sbopt.scene import Box; "
            "c = lattice(2, 1).configuration(lattice(2, 1).theta0, Box(1.0, 0.6)); "
            "c.canonical_key(); c.canonical_key(symmetric=False); c.canonical_key(sliding=[True] * len(c.segments)); "
            "print('networkx' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
