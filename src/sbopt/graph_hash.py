"""The Weisfeiler-Lehman hash of a small labelled graph, without building a networkx graph.

:meth:`sbopt.configuration.Configuration.canonical_key` hashes the labelled graph of a layout's domains
(nodes, labelled by the walls they touch) and band segments (edges, labelled by their slope signs) with the
Weisfeiler-Lehman algorithm (Shervashidze et al., "Weisfeiler-Lehman graph kernels", JMLR 12, 2011) as
:func:`networkx.weisfeiler_lehman_graph_hash` states it for an undirected graph with node and edge labels
(networkx 3.6): each round relabels every node by the hash of its label followed by the sorted
concatenation of ``edge label + neighbour label`` over its neighbours; the graph's hash is the hash of the
sorted label counts of every round. Node labels are hashed with BLAKE2b of ``digest_size`` bytes.

Why not networkx's function itself: the key is computed on the search's hot path, in processes that need
nothing else of networkx (``import networkx`` is about 0.12 s of a 2-3 s ``sbopt rank``), and the keys are
stored with the search's outcomes in the on-disk cache (:mod:`sbopt.nlp.cache`), whose folder is keyed by
sbopt's and CasADi's versions, not networkx's: networkx changed its hashes in 3.5 (graphs without labels,
directed graphs), and keys from two algorithms compared with each other would split one layout into two. The
algorithm here is part of sbopt's version. The tests compare it with networkx's function (the same
partitions of random labelled graphs, and the strings networkx 3.6.1 gave for known layouts; equal keys
exactly for isomorphic layouts) and check its invariance under relabelling. networkx is still imported where
a layout's graph is built, and by :meth:`~sbopt.configuration.Configuration.is_isomorphic` when two layouts
numbered differently have equal keys (VF2 then decides); a search of the paper's families met neither.

Examples
--------
>>> a = weisfeiler_lehman_hash({0: "b", 1: "t"}, {(0, 1): "[1]"})
>>> b = weisfeiler_lehman_hash({5: "t", 3: "b"}, {(5, 3): "[1]"})
>>> a == b, len(a)
(True, 32)
"""

from __future__ import annotations

from collections import Counter
from hashlib import blake2b
from typing import Mapping

__all__ = ["weisfeiler_lehman_hash"]


def _digest(text: str, digest_size: int) -> str:
    return blake2b(text.encode("ascii"), digest_size=digest_size).hexdigest()


def weisfeiler_lehman_hash(labels: Mapping, edges: Mapping, iterations: int = 3, digest_size: int = 16) -> str:
    """The Weisfeiler-Lehman hash of an undirected simple graph (module docstring).

    Parameters
    ----------
    labels : mapping
        Node -> label (any object; its ``str`` is hashed). Every node of ``edges`` must be here.
    edges : mapping
        ``(u, v)`` -> edge label, one entry per edge in either orientation (``(u, u)``: a self-loop,
        which makes ``u`` its own neighbour once, as in a networkx ``Graph``).
    iterations : int
        Relabelling rounds (positive).
    digest_size : int
        Bytes of each BLAKE2b digest; the hash has ``2 * digest_size`` hexadecimal digits.

    Returns
    -------
    str
        Equal for isomorphic labelled graphs; different graphs can share a hash (rarely).

    Examples
    --------
    >>> weisfeiler_lehman_hash({0: "a", 1: "a", 2: "b"}, {(0, 1): "x", (1, 2): "y"}) == \\
    ...     weisfeiler_lehman_hash({0: "b", 1: "a", 2: "a"}, {(2, 1): "x", (1, 0): "y"})
    True
    """
    if iterations <= 0:
        raise ValueError("the Weisfeiler-Lehman hash needs a positive number of iterations")
    nbrs: dict = {u: {} for u in labels}
    for (u, v), lab in edges.items():
        if u not in nbrs or v not in nbrs:
            raise ValueError(f"edge {(u, v)} has a node without a label")
        nbrs[u][v] = str(lab)
        nbrs[v][u] = str(lab)
    node = {u: str(lab) for u, lab in labels.items()}
    counts: list = []
    for _ in range(iterations):
        node = {u: _digest(node[u] + "".join(sorted(e + node[v] for v, e in nbrs[u].items())), digest_size)
                for u in nbrs}
        counts.extend(sorted(Counter(node.values()).items(), key=lambda kv: kv[0]))
    return _digest(str(tuple(counts)), digest_size)
