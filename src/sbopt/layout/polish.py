"""The layout LP's mechanism as a start for the NLP: every vertex moves off the grid.

The active bands become polylines (:func:`sbopt.layout.convert.band_polylines`) and every
vertex that is not a corner becomes free (:func:`layout_vertices`): a vertex on a wall a free
wall vertex, a vertex inside the box a free interior vertex, a vertex lying inside another
band's segment (a band ending on another one, a T-junction, or a kink touching it) a free
junction on that segment. A point shared by several polylines is free once: its later
occurrences are fixed junctions at the end of a segment of its first one, so they move with it.
The family's NLP (which then keeps the LP layout's topology) minimises the dissipation.
"""

from __future__ import annotations

import math

from sbopt.tolerances import DEFAULT as TOLERANCES
from sbopt.families.custom import free_vertex_family
from sbopt.layout.convert import band_polylines
from sbopt.layout.search import LayoutResult
from sbopt.nlp import FamilySolver, OptimizationResult
from sbopt.scene import Box, Scene

__all__ = ["layout_vertices", "layout_family", "polish"]


def _on_segment(p, a, b, tol) -> float | None:
    """The fraction ``t`` of ``p`` along ``a -> b`` when ``p`` lies strictly inside the segment, else None."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    L = math.hypot(dx, dy)
    if L <= tol:
        return None
    t = ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)
    off = abs((p[0] - a[0]) * dy - (p[1] - a[1]) * dx) / L
    return t if off <= tol and tol < t * L < L - tol else None


def _walls(p, box: Box, tol) -> list[str]:
    x, y = p
    on = {"bottom": abs(y) <= tol, "top": abs(y - box.height) <= tol,
          "left": abs(x) <= tol, "right": abs(x - box.width) <= tol}
    return [w for w, ok in on.items() if ok]


def layout_vertices(polylines, box: Box, tol: float | None = None) -> list:
    """Polylines of points as a layout in which every vertex but the corners is free.

    Examples
    --------
    >>> box = Box(1.0, 1.0)
    >>> lay = layout_vertices([[(0, 0), (0.5, 0.5), (1, 0)], [(0.25, 0.25), (0, 1)]], box)
    >>> lay[0][1], lay[1][0]
    ({'at': [0.5, 0.5], 'free': True}, {'on': [0, 0], 'at': 0.5, 'free': True})
    """
    tol = TOLERANCES.length(box) if tol is None else tol
    owner: dict = {}  # a point (rounded to tol) -> (band, index) of its first occurrence
    out = []
    for b, poly in enumerate(polylines):
        row = []
        closed = len(poly) > 2 and math.dist(poly[0], poly[-1]) <= tol
        for i, p in enumerate(poly):
            if closed and i == len(poly) - 1:
                row.append(row[0])  # a closed band ends where it starts
                continue
            key = (round(p[0] / tol), round(p[1] / tol))
            walls = _walls(p, box, tol)
            if len(walls) == 2:
                row.append([float(p[0]), float(p[1])])
            elif key in owner:
                ob, oi = owner[key]
                s, t = (oi, 0.0) if oi < len(polylines[ob]) - 1 else (oi - 1, 1.0)
                row.append({"on": [ob, s], "at": t, "free": False})
            else:
                owner[key] = (b, i)
                host = next(((hb, hs, t) for hb, hp in enumerate(polylines) for hs in range(len(hp) - 1)
                             if not (hb == b and hs in (i - 1, i))
                             and (t := _on_segment(p, hp[hs], hp[hs + 1], tol)) is not None), None)
                if host is not None:
                    row.append({"on": [host[0], host[1]], "at": float(host[2]), "free": True})
                elif walls:
                    w = walls[0]
                    row.append({"wall": w, "at": float(p[0] if w in ("bottom", "top") else p[1]), "free": True})
                else:
                    row.append({"at": [float(p[0]), float(p[1])], "free": True})
        out.append(row)
    return out


def layout_family(result: LayoutResult, scene: Scene):
    """A family whose parameters are the LP mechanism's vertices (corners stay fixed): wall vertices,
    interior vertices and junctions (:func:`layout_vertices`)."""
    return free_vertex_family(layout_vertices(band_polylines(result), scene.box), scene.box)


def polish(result: LayoutResult, scene: Scene, **solve_kw) -> OptimizationResult:
    """Minimise the dissipation of the LP's mechanism over all its vertices (CasADi NLP).

    Raises :class:`sbopt.configuration.ConfigurationError` when the mechanism is no valid layout
    (e.g. a polyline ending inside the box at a node where an odd number of bands meet), and
    ``RuntimeError`` when no admissible start is found.
    """
    return FamilySolver(layout_family(result, scene)).solve(scene, **solve_kw)
