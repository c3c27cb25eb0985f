"""Branched families: layouts whose bands split and merge at interior junctions.

The paper's class of layouts has bands "without splitting or merging" and vertices on the
walls only. With frictional walls, layouts outside it win on flat boxes: the paper's
figure of complex shear-band structures shows an X in the middle with a half X on each
confining wall, and the layout LP (``sbopt layout``) finds structures whose corners emit
two bands and whose X arms branch. This module makes such structures parametric families.

A :class:`Template` is a graph: its nodes are box corners, points on a wall (one
parameter, the fraction along the wall) or free interior points (two parameters, the
fractions ``x / Lx`` and ``y / Ly``); its edges are straight band segments. The family's
layout is one two-point band per edge, so a node where three or more edges meet is a
junction. Bands may also cross between nodes (the arrangement finds the crossing).

Symmetries are derived, not declared: a box transform is a symmetry when it maps the
template's default positions onto themselves node for node (kinds and walls included) and
its edge set onto itself; the affine map of the parameters follows from the nodes'
pairing (:func:`template_symmetries`; the tests check each with
:func:`sbopt.families.symmetry.verify`). The NLP keeps the template's topology
(``keep_topology``: no segment shrinks to zero or flips; see :mod:`sbopt.nlp.problem`).

Examples
--------
>>> fam = branched_family("x-half-x")
>>> fam.kind, fam.n_params
('branched', 14)
>>> sorted(s.transform for s in fam.symmetries)
['half_turn', 'mirror_x', 'mirror_y']
>>> from sbopt.scene import Box
>>> len(fam.configuration(fam.theta0, Box(1.0, 0.7)).domains)
10
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.box import CORNER_MAP, CORNER_UNIT, FLIP, TRANSFORMS, WALL_MAP, transform_point
from sbopt.families.base import CORNER_MARGIN, Family, wall_point
from sbopt.families.symmetry import Symmetry
from sbopt.tolerances import DEFAULT

__all__ = ["Node", "Template", "TEMPLATES", "template_family", "template_symmetries", "branched_family",
           "branched_families"]


@dataclass(frozen=True)
class Node:
    """A template node: ``kind`` ``"corner"`` (``where`` a corner name), ``"wall"`` (``where`` a wall,
    ``at`` the default fraction along it) or ``"free"`` (``at`` the default ``(x / Lx, y / Ly)``)."""

    name: str
    kind: str
    where: str | None = None
    at: float | tuple[float, float] | None = None

    def unit(self) -> tuple[float, float]:
        """The default position in units of the box."""
        if self.kind == "corner":
            return tuple(float(c) for c in CORNER_UNIT[self.where])
        if self.kind == "wall":
            return tuple(float(c) for c in wall_point(self.where, float(self.at), 1.0, 1.0))
        return (float(self.at[0]), float(self.at[1]))


@dataclass(frozen=True)
class Template:
    """A branched structure: ``nodes``, ``edges`` (pairs of node names) and what it is."""

    name: str
    nodes: tuple[Node, ...]
    edges: tuple[tuple[str, str], ...]
    description: str = ""

    def __repr__(self) -> str:
        return f"Template({self.name!r}: {len(self.nodes)} nodes, {len(self.edges)} edges)"


def _corners():
    return tuple(Node(c, "corner", c) for c in ("BL", "BR", "TR", "TL"))


def _mirror_x(nodes, edges):
    """Nodes and edges completed by their mirror images about x = Lx / 2 (names primed)."""
    def image(n: Node) -> Node:
        if n.kind == "corner":
            return Node(CORNER_MAP["mirror_x"][n.name], "corner", CORNER_MAP["mirror_x"][n.where])
        if n.kind == "wall":
            w = WALL_MAP["mirror_x"].get(n.where, n.where)
            return Node(n.name + "'", "wall", w, 1.0 - n.at if n.where in FLIP["mirror_x"] else n.at)
        return Node(n.name + "'", "free", None, (1.0 - n.at[0], n.at[1]))

    names = {n.name: image(n).name for n in nodes}
    names.update({c: CORNER_MAP["mirror_x"][c] for c in CORNER_MAP["mirror_x"]})
    names["O"] = "O"  # the centre is its own image
    extra = tuple(image(n) for n in nodes if n.kind != "corner")
    return nodes + extra, edges + tuple((names[a], names[b]) for a, b in edges)


def _template(name, description, nodes, edges) -> Template:
    """A template from its left half (mirrored about x = Lx / 2); ``O`` is the centre if present."""
    own = tuple(n for n in nodes if n.name != "O")
    centre = tuple(n for n in nodes if n.name == "O")
    all_nodes, all_edges = _mirror_x(_corners() + own, tuple(edges))
    return Template(name, all_nodes + centre, tuple(dict.fromkeys(all_edges)), description)


_C = Node("O", "free", None, (0.5, 0.5))

#: The branched structures, each from the layout LP's mechanisms or the paper's figure of complex
#: shear-band structures (frictional walls). Default positions are fractions of the box.
TEMPLATES = {
    t.name: t for t in (
        _template(
            "x-half-x",
            "a middle X whose arms bend, with a half X on each confining wall joined to the bends (the LP's "
            "mechanism at tan(beta) = 0.7, mu = 0.226, mu_w = 0.12 on a 17 x 17 grid: 10 domains, no wall slip)",
            (Node("A", "free", None, (0.3125, 0.5)), Node("B", "free", None, (0.375, 0.6875)),
             Node("C", "free", None, (0.375, 0.3125)), _C),
            (("TL", "A"), ("A", "BL"), ("A", "B"), ("A", "C"), ("TL", "B"), ("BL", "C"), ("B", "O"), ("C", "O"))),
        _template(
            "x-lens",
            "the X with a half X (a lens from corner to corner) on each confining wall, the paper's "
            "figure of complex structures completed by the X's arms",
            (Node("A", "free", None, (0.25, 0.5)), _C),
            (("TL", "A"), ("A", "BL"), ("TL", "O"), ("BL", "O"))),
        _template(
            "x-wall-lens",
            "a lens on each confining wall whose two ends reflect into the bent arms of the X",
            (Node("P", "wall", "left", 0.25), Node("Q", "wall", "left", 0.75), Node("A", "free", None, (0.2, 0.5)),
             Node("D", "free", None, (0.3, 0.3)), Node("U", "free", None, (0.3, 0.7)), _C),
            (("P", "A"), ("A", "Q"), ("P", "D"), ("Q", "U"), ("BL", "D"), ("D", "O"), ("TL", "U"), ("U", "O"))),
        _template(
            "x-branched-arms",
            "an X whose arms branch, the branches meeting on the confining wall",
            (Node("W", "wall", "left", 0.5), Node("B", "free", None, (0.3, 0.7)), Node("C", "free", None, (0.3, 0.3)), _C),
            (("TL", "B"), ("B", "O"), ("B", "W"), ("BL", "C"), ("C", "O"), ("C", "W"))),
        _template(
            "double-half-x",
            "two nested half X on each confining wall, their bands reflected at the compressing walls "
            "and merged into a small middle X (the LP's mechanism at tan(beta) = 0.5 on a 17 x 17 grid: 20 domains)",
            (Node("E", "free", None, (0.25, 0.5)), Node("F", "free", None, (0.1875, 0.5)),
             Node("G", "free", None, (0.375, 0.125)), Node("H", "free", None, (0.375, 0.875)),
             Node("Bw", "wall", "bottom", 0.3125), Node("Tw", "wall", "top", 0.3125), _C),
            (("TL", "E"), ("E", "G"), ("TL", "F"), ("F", "Bw"), ("Bw", "G"), ("G", "O"),
             ("BL", "E"), ("E", "H"), ("BL", "F"), ("F", "Tw"), ("Tw", "H"), ("H", "O"))),
    )
}


#: The search's further starts move every node by at most this fraction of the box from its default:
#: a random point of the whole box would give another topology (nodes crossing each other).
RETRY_SCALE = 0.05


def _parameters(template: Template):
    """``(names, slots)``: parameter names and, per node, its parameter indices."""
    names, slots = [], {}
    for n in template.nodes:
        if n.kind == "wall":
            slots[n.name] = (len(names),)
            names.append(f"{n.name}.t")
        elif n.kind == "free":
            slots[n.name] = (len(names), len(names) + 1)
            names += [f"{n.name}.x", f"{n.name}.y"]
        else:
            slots[n.name] = ()
    return names, slots


def template_symmetries(template: Template, tol: float = DEFAULT.geometry) -> tuple[Symmetry, ...]:
    """The box transforms mapping the template onto itself, as affine maps of its parameters (default
    positions compared within ``tol``, in units of the box)."""
    names, slots = _parameters(template)
    n = len(names)
    nodes = {nd.name: nd for nd in template.nodes}
    edges = {frozenset(e) for e in template.edges}
    out = []
    for g in TRANSFORMS:
        image = {}
        for nd in template.nodes:
            x, y = transform_point(g, *nd.unit(), 1.0, 1.0)
            match = [m for m in template.nodes if m.kind == nd.kind and abs(m.unit()[0] - x) <= tol
                     and abs(m.unit()[1] - y) <= tol
                     and (nd.kind != "wall" or m.where == WALL_MAP[g].get(nd.where, nd.where))]
            if len(match) != 1:
                break
            image[nd.name] = match[0].name
        else:
            if {frozenset((image[a], image[b])) for a, b in template.edges} != edges:
                continue
            A, b = np.zeros((n, n)), np.zeros(n)
            for src, dst in image.items():
                nd = nodes[src]
                flips = ([nd.where in FLIP[g]] if nd.kind == "wall"
                         else [g in ("mirror_x", "half_turn"), g in ("mirror_y", "half_turn")])
                for i, j, flip in zip(slots[src], slots[dst], flips):
                    A[j, i] = -1.0 if flip else 1.0
                    b[j] = 1.0 if flip else 0.0
            out.append(Symmetry(g, tuple(tuple(float(a) for a in row) for row in A), tuple(float(c) for c in b)))
    return tuple(out)


def template_family(template: Template, margin: float = CORNER_MARGIN) -> Family:
    """The parametric family of a template: one parameter per wall node, two per free node."""
    names, slots = _parameters(template)
    nodes = template.nodes
    theta0 = []
    for nd in nodes:
        if nd.kind == "wall":
            theta0.append(float(nd.at))
        elif nd.kind == "free":
            theta0 += [float(nd.at[0]), float(nd.at[1])]
    index = {nd.name: nd for nd in nodes}
    edges = template.edges

    def build(th, Lx, Ly):
        pos = {}
        for nd in nodes:
            s = slots[nd.name]
            if nd.kind == "corner":
                cx, cy = CORNER_UNIT[nd.where]
                pos[nd.name] = (cx * Lx, cy * Ly)
            elif nd.kind == "wall":
                pos[nd.name] = wall_point(nd.where, th[s[0]], Lx, Ly)
            else:
                pos[nd.name] = (th[s[0]] * Lx, th[s[1]] * Ly)
        return [[pos[a], pos[b]] for a, b in edges]

    k = len(names)
    assert all(a in index and b in index for a, b in edges), "an edge names a missing node"
    fam = Family(f"branched {template.name}", "branched", tuple(names), (margin,) * k, (1.0 - margin,) * k,
                 tuple(theta0), build, meta=(("template", template.name),),
                 symmetries=template_symmetries(template), retry_scale=RETRY_SCALE, keep_topology=True)
    return fam


def branched_family(name: str) -> Family:
    """The family of the template ``name`` (a key of :data:`TEMPLATES`)."""
    if name not in TEMPLATES:
        raise KeyError(f"unknown branched template {name!r}; known: {sorted(TEMPLATES)}")
    return template_family(TEMPLATES[name])


def branched_families() -> list[Family]:
    """Every branched template's family, in the order of :data:`TEMPLATES`."""
    return [template_family(t) for t in TEMPLATES.values()]
