"""A band layout: its domains, band segments and wall contacts, as a networkx graph.

A :class:`Configuration` is built from band polylines (:meth:`Configuration.from_bands`).
Its :class:`Topology` (which domain touches which wall, which segment separates
which domains) is the combinatorial part shared with the parametric families of the
NLP; its geometry (segment normals, tangents, lengths, contact lengths) is numeric
here and symbolic there.

Conventions: a band segment ``k`` runs from point ``p`` to point ``q`` with unit
tangent ``t = (q - p) / |q - p|`` and normal ``n = (-t_y, t_x)``; it separates the
domain ``a`` on its right (``-n`` side) from the domain ``b`` on its left, so ``n``
points from ``a`` to ``b``; the slip is ``dv = (v_b - v_a) . t``. Its angle ``alpha``
is its angle to the x axis folded into ``[0, pi/2]``.

Examples
--------
>>> from sbopt.scene import Box
>>> c = Configuration.from_bands(Box(1.0, 1.0), [[(0, 0), (1, 1)], [(0, 1), (1, 0)]])
>>> len(c.domains), len(c.segments)
(4, 4)
>>> sorted(w for d in c.domains for w in d.walls)
['bottom', 'left', 'right', 'top']
>>> c2 = Configuration.from_json(c.to_json())
>>> c2.canonical_key() == c.canonical_key()
True
"""

from __future__ import annotations

import json
import math
from collections import OrderedDict
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np
from shapely.geometry import Polygon

from sbopt.arrangement import DEFAULT_TOL, ConfigurationError, build_arrangement
from sbopt.box import GROUP, SLOPE_SIGN, WALL_MAP, WALLS
from sbopt.graph_hash import weisfeiler_lehman_hash
from sbopt.scene import Box

if TYPE_CHECKING:  # networkx is imported where a graph is built: the search's keys need none (sbopt.graph_hash)
    import networkx as nx

__all__ = [
    "ConfigurationError",
    "Contact",
    "Domain",
    "Segment",
    "Topology",
    "Configuration",
    "SCHEMA",
]

SCHEMA = "sbopt.configuration/1"

#: Canonical keys computed in this process, by the labels they are a function of (most recent last).
_KEYS: "OrderedDict[tuple, str]" = OrderedDict()
_KEYS_MAX = 16384


@dataclass(frozen=True)
class Contact:
    """A domain touching a wall along a length (contacts at a point do not count)."""

    index: int
    domain: int
    wall: str
    length: float
    edges: tuple[tuple[int, int], ...] = ()


@dataclass(frozen=True)
class Segment:
    """A band segment of the arrangement, between domains ``a`` (right) and ``b`` (left)."""

    index: int
    p: tuple[float, float]
    q: tuple[float, float]
    a: int
    b: int
    bands: tuple[int, ...]
    nodes: tuple[int, int] = (-1, -1)

    @property
    def length(self) -> float:
        return math.hypot(self.q[0] - self.p[0], self.q[1] - self.p[1])

    @property
    def tangent(self) -> tuple[float, float]:
        L = self.length
        return ((self.q[0] - self.p[0]) / L, (self.q[1] - self.p[1]) / L)

    @property
    def normal(self) -> tuple[float, float]:
        t = self.tangent
        return (-t[1], t[0])

    @property
    def alpha(self) -> float:
        """Angle to the x axis in ``[0, pi/2]`` (either sign of slope)."""
        t = self.tangent
        return math.atan2(abs(t[1]), abs(t[0]))

    @property
    def slope_sign(self) -> int:
        t = self.tangent
        return 0 if t[0] * t[1] == 0 else (1 if t[0] * t[1] > 0 else -1)


def centroid(polygon: Polygon, box) -> tuple[float, float]:
    """The centroid of ``polygon`` in ``box``, computed in box fractions ``(x / Lx, y / Ly)`` and scaled back
    (an affine map commutes with the centroid): its products of coordinates neither overflow in a box
    1e150 wide nor underflow in one 1e-150 wide.

    >>> from sbopt.scene import Box
    >>> centroid(Polygon([(0, 0), (3e150, 0), (0, 3e150)]), Box(3e150, 3e150))
    (1e+150, 1e+150)
    """
    import shapely

    scale = np.array([box.width, box.height])
    cx, cy = shapely.transform(polygon, lambda c: c / scale).centroid.coords[0]
    return float(cx * box.width), float(cy * box.height)


@dataclass(frozen=True)
class Domain:
    """A rigid domain: its polygon and its wall contacts (``{wall: length}``)."""

    index: int
    polygon: Polygon
    contacts: tuple[tuple[str, float], ...]

    @property
    def area(self) -> float:
        return float(self.polygon.area)

    @property
    def walls(self) -> tuple[str, ...]:
        return tuple(w for w, _ in self.contacts)


@dataclass(frozen=True)
class Topology:
    """The combinatorial layout: what the kinematics and statics equations need besides geometry.

    ``contacts`` is a tuple of ``(domain, wall)`` and ``segments`` of ``(a, b)``.
    """

    n_domains: int
    contacts: tuple[tuple[int, str], ...]
    segments: tuple[tuple[int, int], ...]


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class Configuration:
    """A validated band layout in a box. Build it with :meth:`from_bands`."""

    box: Box
    bands: tuple[tuple[tuple[float, float], ...], ...]
    domains: tuple[Domain, ...]
    segments: tuple[Segment, ...]
    contacts: tuple[Contact, ...]
    nodes: np.ndarray
    tol: float = DEFAULT_TOL
    node_origin: tuple = ()
    input_segments: tuple = ()

    def __repr__(self) -> str:
        from sbopt.reprs import configuration_repr

        return configuration_repr(self)

    def _repr_svg_(self) -> str:
        from sbopt.reprs import configuration_svg

        return configuration_svg(self)

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_bands(cls, box: Box, bands: Sequence[Sequence[Sequence[float]]], tol: float = DEFAULT_TOL) -> "Configuration":
        """Build the arrangement of ``bands`` (polylines of ``(x, y)``) in ``box``.

        Raises :class:`ConfigurationError` for an invalid layout (see
        :func:`sbopt.arrangement.build_arrangement`).
        """
        if not isinstance(box, Box):
            raise ConfigurationError("box must be a sbopt.scene.Box")
        if not isinstance(bands, (list, tuple)):
            raise ConfigurationError("bands must be a list of polylines [[x, y], ...]")
        arr = build_arrangement(box, bands, tol)
        nodes = arr.nodes
        contacts_by_face: dict[int, dict[str, float]] = {}
        edges_by_contact: dict[tuple[int, str], list[tuple[int, int]]] = {}
        for (u, v, wall), f in zip(arr.wall_edges, arr.wall_faces):
            length = float(np.hypot(*(nodes[v] - nodes[u])))
            d = contacts_by_face.setdefault(f, {})
            d[wall] = d.get(wall, 0.0) + length
            edges_by_contact.setdefault((f, wall), []).append((u, v))
        domains = tuple(
            Domain(i, f, tuple((w, contacts_by_face.get(i, {})[w]) for w in WALLS if w in contacts_by_face.get(i, {})))
            for i, f in enumerate(arr.faces)
        )
        segments = tuple(
            Segment(k, tuple(map(float, nodes[u])), tuple(map(float, nodes[v])), rf, lf, tuple(sorted(bs)), (u, v))
            for k, ((u, v, bs), (lf, rf)) in enumerate(zip(arr.band_edges, arr.band_faces))
        )
        contacts = []
        for d in domains:
            for w, L in d.contacts:
                contacts.append(Contact(len(contacts), d.index, w, L, tuple(edges_by_contact[(d.index, w)])))
        clean = tuple(tuple((float(x), float(y)) for x, y in band) for band in bands)
        return cls(box, clean, domains, segments, tuple(contacts), nodes, tol, arr.node_origin, arr.input_segments)

    # -- derived views ----------------------------------------------------------------
    @cached_property
    def topology(self) -> Topology:
        return Topology(
            len(self.domains),
            tuple((c.domain, c.wall) for c in self.contacts),
            tuple((s.a, s.b) for s in self.segments),
        )

    # per-segment arrays, computed once per (immutable) configuration and returned read-only: the
    # evaluator asks for them once per slip-sign mechanism, the NLP builder once per segment
    @cached_property
    def normals(self) -> np.ndarray:
        return _frozen(np.array([s.normal for s in self.segments]).reshape(-1, 2))

    @cached_property
    def tangents(self) -> np.ndarray:
        return _frozen(np.array([s.tangent for s in self.segments]).reshape(-1, 2))

    @cached_property
    def lengths(self) -> np.ndarray:
        return _frozen(np.array([s.length for s in self.segments]))

    @cached_property
    def contact_lengths(self) -> np.ndarray:
        return _frozen(np.array([c.length for c in self.contacts]))

    @cached_property
    def angles(self) -> np.ndarray:
        return _frozen(np.array([s.alpha for s in self.segments]))

    @cached_property
    def graph(self) -> nx.MultiGraph:
        """Domains as nodes (polygon, area, contacts), band segments as edges (key = segment index)."""
        import networkx as nx

        g = nx.MultiGraph(box=(self.box.width, self.box.height))
        for d in self.domains:
            g.add_node(d.index, polygon=d.polygon, area=d.area, contacts=dict(d.contacts),
                       walls="".join(w[0] for w in d.walls))
        for s in self.segments:
            g.add_edge(s.a, s.b, key=s.index, length=s.length, tangent=s.tangent, normal=s.normal,
                       alpha=s.alpha, p=s.p, q=s.q, slope=s.slope_sign)
        return g

    def canonical_key(self, symmetric: bool = True, sliding: Sequence[bool] | None = None) -> str:
        """A key equal for isomorphic layouts (Weisfeiler-Lehman hash of the labelled graph).

        Domains are labelled by the walls they touch and segments by the sign of their
        slope. With ``symmetric=True`` the key is the least over the box's symmetry
        group (the two mirror axes and the half turn), so mirror images share a key.

        ``sliding`` (one flag per segment): the key of the mechanism's *skeleton* instead. A
        segment that does not slide is no band of the mechanism: the domains it separates move as
        one block, so they are merged, and each pair of blocks is labelled by the set of slope
        signs of the sliding segments between them (a band cut into pieces by the junctions of
        non-sliding segments counts once). A branched layout whose extra segments do not slide
        then has the key of the layout it moves like (the X with lenses that do not slide: the X).
        """
        # the key is a function of these labels only (numbered as here): kept per process, so the same
        # topology met again (a family's optimum in the next scene of a sweep) is not hashed again
        memo = (bool(symmetric), None if sliding is None else tuple(bool(x) for x in sliding),
                tuple(tuple(d.walls) for d in self.domains), tuple((s.a, s.b, s.slope_sign) for s in self.segments))
        known = _KEYS.get(memo)
        if known is not None:
            _KEYS.move_to_end(memo)
            return known
        key = self._canonical_key(symmetric, sliding)
        _KEYS[memo] = key
        while len(_KEYS) > _KEYS_MAX:
            _KEYS.popitem(last=False)
        return key

    def _canonical_key(self, symmetric: bool, sliding: Sequence[bool] | None) -> str:
        parent = list(range(len(self.domains)))

        def root(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        if sliding is not None:
            for seg, moves in zip(self.segments, sliding):
                if not moves:
                    parent[root(seg.a)] = root(seg.b)
        maps = [(WALL_MAP[g], SLOPE_SIGN[g]) for g in (GROUP if symmetric else GROUP[:1])]
        keys = []
        for wmap, slope in maps:
            walls: dict[int, set] = {}
            for d in self.domains:
                walls.setdefault(root(d.index), set()).update(wmap.get(w, w) for w in d.walls)
            labels = {r: ",".join(sorted(ws)) for r, ws in walls.items()}
            # MultiGraph -> Graph with the multiset (the set, for a skeleton) of slopes as edge label
            lab: dict[tuple[int, int], list[int]] = {}
            for k, seg in enumerate(self.segments):
                if sliding is not None and not sliding[k]:
                    continue
                a, b = root(seg.a), root(seg.b)
                lab.setdefault((min(a, b), max(a, b)), []).append(seg.slope_sign * slope)
            edges = {uv: str(sorted(set(ls)) if sliding is not None else sorted(ls)) for uv, ls in lab.items()}
            keys.append(weisfeiler_lehman_hash(labels, edges, iterations=4))
        return min(keys)

    def _labels(self) -> tuple[dict, dict]:
        """Per domain index its walls, per pair of domain indices the sorted slope signs between them:
        the labelled graph that :meth:`is_isomorphic` compares."""
        edges: dict[tuple[int, int], list[int]] = {}
        for s in self.segments:
            edges.setdefault((min(s.a, s.b), max(s.a, s.b)), []).append(s.slope_sign)
        return ({d.index: "".join(w[0] for w in d.walls) for d in self.domains},
                {k: sorted(v) for k, v in edges.items()})

    def is_isomorphic(self, other: "Configuration") -> bool:
        """Same topology (domains labelled by walls, segments by slope sign), ignoring positions.

        When the domains are numbered alike (a layout rebuilt after a small move of its vertices) the
        identity is an isomorphism and is found first; layouts whose keys (:meth:`canonical_key`, unsymmetric)
        differ are not isomorphic; otherwise networkx searches for an isomorphism (VF2)."""
        if self._labels() == other._labels():
            return True
        # the unsymmetric key hashes labels equivalent to these (a domain's contacts come one per wall in WALLS
        # order, whose initials differ, so the initials are the sorted set of walls the key uses) and does not
        # depend on the numbering: different keys, no isomorphism. Equal keys can still be two layouts (a
        # hash), which VF2 then tells apart: only then is networkx imported
        if self.canonical_key(symmetric=False) != other.canonical_key(symmetric=False):
            return False
        import networkx as nx

        nm = lambda a, b: a["walls"] == b["walls"]  # noqa: E731
        em = lambda a, b: sorted(e["slope"] for e in a.values()) == sorted(e["slope"] for e in b.values())  # noqa: E731
        return nx.is_isomorphic(self.graph, other.graph, node_match=nm, edge_match=em)

    # -- JSON ---------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The documented schema ``sbopt.configuration/1``: the box and the band polylines.

        The arrangement is a deterministic function of these, so they rebuild the layout.
        The derived graph is included for readers (domains with WKT polygons and wall
        contacts, segments with their end points and domains); it is ignored on reading.
        """
        return {
            "schema": SCHEMA,
            "box": {"width": self.box.width, "height": self.box.height},
            "bands": [[list(p) for p in band] for band in self.bands],
            "tol": self.tol,
            "domains": [
                {"index": d.index, "area": d.area, "contacts": dict(d.contacts), "polygon": d.polygon.wkt}
                for d in self.domains
            ],
            "segments": [
                {"index": s.index, "p": list(s.p), "q": list(s.q), "a": s.a, "b": s.b,
                 "length": s.length, "alpha": s.alpha}
                for s in self.segments
            ],
        }

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), **kw)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Configuration":
        if not isinstance(data, Mapping) or "bands" not in data:
            raise ConfigurationError("configuration must be an object with 'box' and 'bands'")
        schema = data.get("schema", SCHEMA)
        if schema != SCHEMA:
            raise ConfigurationError(f"unknown configuration schema {schema!r}; this version reads {SCHEMA!r}")
        box = data.get("box")
        if not isinstance(box, Mapping) or "width" not in box or "height" not in box:
            raise ConfigurationError("configuration.box must be {'width': ..., 'height': ...}")
        return cls.from_bands(Box(box["width"], box["height"]), data["bands"], data.get("tol", DEFAULT_TOL))

    @classmethod
    def from_json(cls, text: str) -> "Configuration":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ConfigurationError(f"configuration is not valid JSON: {exc}") from None
        return cls.from_dict(data)
