"""The layout LP's mechanism as a start for the NLP: its wall vertices move off the grid.

The active bands become polylines (:func:`sbopt.layout.convert.band_polylines`); every
vertex on a wall (not a corner) becomes a free vertex of a :func:`free_vertex_family`,
interior vertices stay where the grid put them; the family's NLP then minimises the
dissipation over the free vertices.
"""

from __future__ import annotations

from sbopt.tolerances import DEFAULT as TOLERANCES
from sbopt.families.custom import free_vertex_family
from sbopt.layout.convert import band_polylines
from sbopt.layout.search import LayoutResult
from sbopt.nlp import FamilySolver, OptimizationResult
from sbopt.scene import Scene

__all__ = ["layout_family", "polish"]


def _vertex(p, box, tol):
    x, y = p
    on = {"bottom": abs(y) <= tol, "top": abs(y - box.height) <= tol,
          "left": abs(x) <= tol, "right": abs(x - box.width) <= tol}
    walls = [w for w, ok in on.items() if ok]
    if len(walls) == 1:
        w = walls[0]
        return {"wall": w, "at": x if w in ("bottom", "top") else y, "free": True}
    return [x, y]


def layout_family(result: LayoutResult, scene: Scene):
    """A family whose parameters are the LP mechanism's wall vertices (corners stay fixed)."""
    tol = TOLERANCES.length(scene.box)
    bands = [[_vertex(p, scene.box, tol) for p in poly] for poly in band_polylines(result)]
    return free_vertex_family(bands, scene.box)


def polish(result: LayoutResult, scene: Scene, **solve_kw) -> OptimizationResult:
    """Minimise the dissipation of the LP's mechanism over its wall vertices (CasADi NLP).

    Raises :class:`sbopt.configuration.ConfigurationError` when the mechanism is no valid layout
    (e.g. a polyline ending inside the box at a node where an odd number of bands meet), and
    ``RuntimeError`` when no admissible start is found.
    """
    return FamilySolver(layout_family(result, scene)).solve(scene, **solve_kw)
