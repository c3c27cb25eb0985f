"""From the LP's active segments to polylines and to a configuration for the evaluator.

Examples
--------
>>> import math
>>> from sbopt.scene import Scene
>>> from sbopt.layout.search import layout_search
>>> T = math.tan(math.pi / 4 + math.atan(0.226) / 2)        # tan(beta) = tan(alpha_MC)
>>> r = layout_search(Scene.from_aspect(T, 0.226, wall_friction=0.12), nodes=(3, 3))
>>> sorted(len(p) for p in band_polylines(r))                  # the X: two corner-to-corner lines
[2, 2]
"""

from __future__ import annotations

import math
from collections import defaultdict

from sbopt.layout.search import LayoutResult
from sbopt.scene import Box
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["band_polylines", "layout_to_configuration"]


def _simplify(points: list[tuple[float, float]], closed: bool) -> list[tuple[float, float]]:
    """Drop vertices where the polyline goes straight on (collinear neighbours)."""

    def straight(p, q, r) -> bool:
        ax, ay, bx, by = q[0] - p[0], q[1] - p[1], r[0] - q[0], r[1] - q[1]
        cross = ax * by - ay * bx
        return abs(cross) <= TOLERANCES.roundoff * math.hypot(ax, ay) * math.hypot(bx, by) and ax * bx + ay * by > 0

    pts = list(points)
    changed = True
    while changed and len(pts) > 2:
        changed = False
        n = len(pts)
        rng = range(n) if closed else range(1, n - 1)
        for k in rng:
            if straight(pts[k - 1], pts[k], pts[(k + 1) % n]):
                del pts[k]
                changed = True
                break
    return pts


def band_polylines(result: LayoutResult) -> list[list[tuple[float, float]]]:
    """The active bands as polylines (closed ones repeat their first point at the end).

    At each node the incident active segments are paired greedily, straightest
    continuation first; a node of odd degree leaves one polyline ending there.
    Collinear vertices are removed, so a diagonal cut by grid nodes is one segment.
    """
    inc: dict[tuple[int, int], list[int]] = defaultdict(list)
    ends = []
    for k, b in enumerate(result.bands):
        ends.append((b.from_node, b.to_node))
        inc[b.from_node].append(k)
        inc[b.to_node].append(k)
    coord = {}
    for b in result.bands:
        coord[b.from_node], coord[b.to_node] = b.start, b.end

    def direction(k: int, node) -> tuple[float, float]:
        a, c = ends[k]
        other = c if a == node else a
        p, q = coord[node], coord[other]
        d = math.hypot(q[0] - p[0], q[1] - p[1])
        return ((q[0] - p[0]) / d, (q[1] - p[1]) / d)

    partner: dict[tuple, int] = {}  # (node, edge) -> edge it continues into
    for node, edges in inc.items():
        pairs = []
        for x in range(len(edges)):
            for y in range(x + 1, len(edges)):
                u, v = direction(edges[x], node), direction(edges[y], node)
                pairs.append((u[0] * v[0] + u[1] * v[1], edges[x], edges[y]))
        used: set[int] = set()
        for _, e1, e2 in sorted(pairs):
            if e1 not in used and e2 not in used:
                used |= {e1, e2}
                partner[(node, e1)], partner[(node, e2)] = e2, e1

    seen: set[int] = set()
    lines = []

    def walk(k: int, node) -> list:
        # start at ``node`` along edge k and follow the pairing
        pts = [coord[node]]
        while k not in seen:
            seen.add(k)
            a, c = ends[k]
            node = c if a == node else a
            pts.append(coord[node])
            nxt = partner.get((node, k))
            if nxt is None:
                break
            k = nxt
        return pts

    # open chains first (from a node where an edge has no partner), then closed loops
    for node, edges in inc.items():
        for k in edges:
            if k not in seen and (node, k) not in partner:
                lines.append(_simplify(walk(k, node), closed=False))
    for k in range(len(ends)):
        if k not in seen:
            pts = walk(k, ends[k][0])
            loop = _simplify(pts[:-1], closed=True)
            lines.append(loop + [loop[0]])
    return lines


def layout_to_configuration(result: LayoutResult, box: Box):
    """The LP mechanism as a :class:`sbopt.configuration.Configuration` (``from_bands``)."""
    from sbopt.configuration import Configuration

    return Configuration.from_bands(box, band_polylines(result))
