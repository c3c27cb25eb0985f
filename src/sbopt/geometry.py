"""Geometry of a configuration as a function of its band vertices: numbers or CasADi expressions.

A parametric family keeps the combinatorial layout (the :class:`Topology` and the
provenance of every node) of a reference configuration and rebuilds the node
positions from symbolic vertices: a node is a box corner, a band vertex, or the
crossing of two input segments. Segment tangents, normals, lengths and wall
contact lengths follow, for the same kinematics and statics builders.

Examples
--------
>>> from sbopt.scene import Box
>>> from sbopt.configuration import Configuration
>>> c = Configuration.from_bands(Box(2.0, 1.0), [[(0, 0), (2, 1)], [(0, 1), (2, 0)]])
>>> g = geometry(c, c.bands, 2.0, 1.0)
>>> np.allclose(np.array(g.normals, float), c.normals)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from sbopt.configuration import Configuration
from sbopt.linear import is_symbolic

__all__ = ["Geometry", "node_positions", "geometry", "edge_advances"]


@dataclass(frozen=True, eq=False)  # holds arrays: equality is identity, hash works
class Geometry:
    """Per segment ``normals``, ``tangents``, ``lengths``; per contact ``contact_lengths``."""

    nodes: list
    normals: list
    tangents: list
    lengths: list
    contact_lengths: list


def _sqrt(x):
    if is_symbolic(x):
        import casadi as ca

        return ca.sqrt(x)
    return float(np.sqrt(x))


def _is_sx(x) -> bool:
    return is_symbolic(x) and type(x).__name__ == "SX"


_FORMS: dict = {}


def _form(formula, n: int):
    """``formula`` of ``n`` scalars as a CasADi function, made once: called on SX arguments it is inlined,
    making the nodes the written-out operations would (the same operations on the same operands, so the
    same numbers and derivatives), in one call from Python instead of one per operation (each costs about
    13 us there)."""
    key = (formula, n)
    if key not in _FORMS:
        import casadi as ca

        a = [ca.SX.sym(f"a{i}") for i in range(n)]
        _FORMS[key] = ca.Function(formula.__name__.strip("_"), a, list(formula(*a)))
    return _FORMS[key]


def _crossing(px, py, p2x, p2y, qx, qy, q2x, q2y):
    rx, ry = p2x - px, p2y - py
    sx, sy = q2x - qx, q2y - qy
    t = ((qx - px) * sy - (qy - py) * sx) / (rx * sy - ry * sx)
    return px + t * rx, py + t * ry


def _segment(ux, uy, vx, vy):
    dx, dy = vx - ux, vy - uy
    L = _sqrt(dx * dx + dy * dy)
    return dx / L, dy / L, -dy / L, dx / L, L


def _apply(formula, args) -> tuple:
    """``formula(*args)``: written out on numbers (and MX), as one call of its CasADi function
    (:func:`_form`) when an argument is an SX expression. Measured: the geometry of the 37 failing mirror pairs' 164
    NLPs at 8x8 / 6 2.1 -> 0.6 s, the rankings the same files; a test compares the numbers bit for bit.
    (The statics' friction terms so made were not the same to the last bit: one e of 26 at frictional
    6x6 / 4 moved by 1e-15 and a path at 8x8 / 6 took 327 IPOPT iterations instead of 279; they are made
    as vectors instead, :func:`sbopt.statics.statics_system`.)"""
    if any(_is_sx(x) for x in args) and not any(is_symbolic(x) and not _is_sx(x) for x in args):
        return tuple(_form(formula, len(args))(*args))
    return formula(*args)  # numbers, or MX (an SX function called on MX would make a call node instead)


def node_positions(config: Configuration, vertices: Sequence[Sequence[Any]], Lx, Ly) -> list:
    """Positions of the configuration's nodes from band ``vertices[b][v] = (x, y)``."""
    out = []
    for origin in config.node_origin:
        kind = origin[0]
        if kind == "corner":
            out.append((origin[1] * Lx, origin[2] * Ly))
        elif kind == "vertex":
            out.append(tuple(vertices[origin[1]][origin[2]]))
        else:
            (b1, v1), (b2, v2) = config.input_segments[origin[1]], config.input_segments[origin[2]]
            p, p2 = vertices[b1][v1], vertices[b1][v1 + 1]
            q, q2 = vertices[b2][v2], vertices[b2][v2 + 1]
            out.append(_apply(_crossing, (p[0], p[1], p2[0], p2[1], q[0], q[1], q2[0], q2[1])))
    return out


def geometry(config: Configuration, vertices, Lx, Ly) -> Geometry:
    """Segment and contact geometry of ``config`` with its vertices replaced by ``vertices``."""
    P = node_positions(config, vertices, Lx, Ly)
    normals, tangents, lengths = [], [], []
    for s in config.segments:
        u, v = s.nodes
        tx, ty, nx, ny, L = _apply(_segment, (P[u][0], P[u][1], P[v][0], P[v][1]))
        tangents.append((tx, ty))
        normals.append((nx, ny))
        lengths.append(L)
    clen = []
    for c in config.contacts:
        total = 0.0
        for u, v in c.edges:
            dx, dy = P[v][0] - P[u][0], P[v][1] - P[u][1]
            total = total + _sqrt(dx * dx + dy * dy)
        clen.append(total)
    return Geometry(P, normals, tangents, lengths, clen)


def edge_advances(config: Configuration, nodes) -> list:
    """``(P[v] - P[u]) . t_ref`` for every band segment and wall contact edge ``u -> v`` of ``config``.

    ``t_ref`` is the edge's unit tangent in ``config`` itself and ``nodes`` are positions (numbers
    or CasADi expressions, :func:`node_positions`); each advance is the edge's length in
    ``config`` and stays positive as long as no edge shrinks to zero or turns over.

    Examples
    --------
    >>> from sbopt.scene import Box
    >>> c = Configuration.from_bands(Box(1.0, 1.0), [[(0, 0), (1, 1)]])
    >>> [round(float(a), 6) for a in edge_advances(c, [tuple(p) for p in c.nodes])]
    [1.414214, 1.0, 1.0, 1.0, 1.0]
    """
    out = []
    ref = config.nodes
    edges = [s.nodes for s in config.segments] + [e for c in config.contacts for e in c.edges]
    for u, v in edges:
        tx, ty = ref[v][0] - ref[u][0], ref[v][1] - ref[u][1]
        L = float(np.hypot(tx, ty))
        out.append((nodes[v][0] - nodes[u][0]) * (tx / L) + (nodes[v][1] - nodes[u][1]) * (ty / L))
    return out
