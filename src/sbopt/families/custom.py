"""A family from a user's layout with free vertices (the ``sbopt optimize`` input).

A vertex is ``[x, y]`` (fixed) or ``{"wall": "top"|"bottom"|"left"|"right", "at": c, "free": true}``
with ``c`` its coordinate along the wall (x for bottom/top, y for left/right) as the
start value. A free vertex's parameter is its fraction of the wall, kept a margin
away from the corners. ``"free": false`` pins the vertex at ``c`` on that wall.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Mapping, Sequence

from sbopt.arrangement import ConfigurationError
from sbopt.families.base import CORNER_MARGIN, Family, wall_point
from sbopt.families.symmetry import wall_vertex_symmetries
from sbopt.scene import WALLS, Box

__all__ = ["free_vertex_family"]


def _parse_vertex(v: Any, b: int, i: int, box: Box):
    if isinstance(v, Mapping):
        wall = v.get("wall")
        if wall not in WALLS:
            raise ConfigurationError(f"band {b} vertex {i}: 'wall' must be one of {list(WALLS)}, got {wall!r}")
        L = box.width if wall in ("bottom", "top") else box.height
        at = v.get("at")
        if isinstance(at, bool) or not isinstance(at, (int, float)) or not (0.0 <= at <= L):
            raise ConfigurationError(f"band {b} vertex {i}: 'at' must be a number in [0, {L:g}] along the {wall} wall, got {at!r}")
        return ("wall", wall, float(at) / L, bool(v.get("free", False)))
    if isinstance(v, Sequence) and len(v) == 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v):
        return ("fixed", float(v[0]), float(v[1]))
    raise ConfigurationError(f"band {b} vertex {i}: expected [x, y] or {{'wall', 'at', 'free'}}, got {v!r}")


def free_vertex_family(bands: Sequence[Sequence[Any]], box: Box, margin: float = CORNER_MARGIN) -> Family:
    """The family whose parameters are the free vertices of ``bands`` (fractions along their walls)."""
    if not isinstance(bands, Sequence) or isinstance(bands, (str, bytes)) or not bands:
        raise ConfigurationError("bands must be a non-empty list of polylines")
    spec = [[_parse_vertex(v, b, i, box) for i, v in enumerate(band)] for b, band in enumerate(bands)]
    names, theta0, slots = [], [], {}
    for b, band in enumerate(spec):
        closed = len(band) > 2 and band[0] == band[-1]
        for i, v in enumerate(band):
            if closed and i == len(band) - 1 and (b, 0) in slots:
                slots[(b, i)] = slots[(b, 0)]  # a closed band: its last vertex is its first
                continue
            if v[0] == "wall" and v[3]:
                slots[(b, i)] = len(names)
                names.append(f"b{b}v{i}")
                theta0.append(min(max(v[2], margin), 1.0 - margin))

    def build(th, Lx, Ly):
        out = []
        for b, band in enumerate(spec):
            pts = []
            for i, v in enumerate(band):
                if v[0] == "fixed":
                    pts.append((v[1] / box.width * Lx, v[2] / box.height * Ly))
                else:
                    t = th[slots[(b, i)]] if (b, i) in slots else v[2]
                    pts.append(wall_point(v[1], t, Lx, Ly))
            out.append(pts)
        return out

    n = len(names)
    fam = Family("custom", "custom", tuple(names), (margin,) * n, (1.0 - margin,) * n, tuple(theta0), build)
    walls = [None] * n
    for (b, i), k in slots.items():
        walls[k] = spec[b][i][1]
    return replace(fam, symmetries=wall_vertex_symmetries(fam, walls, box))
