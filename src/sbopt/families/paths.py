"""Reflecting paths: piecewise straight bands whose vertices lie on walls.

A path is closed (its vertices visit a cyclic sequence of walls) or runs from a box
corner to another through a sequence of walls. Each vertex's position along its
wall is a free parameter (a fraction in ``(0, 1)``): the reflections need not be
mirror-like, the NLP chooses the angles. :func:`reflecting_paths` enumerates the
wall sequences up to a number of reflections, up to the symmetries of the box (the
two mirror axes and the half turn) and, for closed paths, rotation and reversal.
The diagonal (no reflection) and the elementary cell (closed, bottom-right-top-left)
are the smallest members.
"""

from __future__ import annotations

import itertools
from typing import Iterator

from sbopt.box import CORNER_MAP, CORNER_UNIT as _CORNER_XY, CORNERS, GROUP, WALL_MAP, WALL_SHORT as _SHORT
from sbopt.families.base import CORNER_MARGIN, Family, wall_point
from sbopt.families.symmetry import path_symmetries

__all__ = ["path_family", "reflecting_paths", "CORNERS"]

_WALL_MAPS = [WALL_MAP[g] for g in GROUP]
_CORNER_MAPS = [CORNER_MAP[g] for g in GROUP]


def _positions(walls, closed=True):
    """Default start. Open paths: the i-th of k vertices at (i + 1) / (k + 1) along its wall (a
    zigzag with equal steps). Closed paths: the visits to one wall spread evenly along it."""
    if not closed:
        return tuple((i + 1) / (len(walls) + 1) for i in range(len(walls)))
    count = {w: walls.count(w) for w in set(walls)}
    seen = {w: 0 for w in count}
    out = []
    for w in walls:
        seen[w] += 1
        out.append(seen[w] / (count[w] + 1))
    return tuple(out)


def path_family(walls, start: str | None = None, end: str | None = None, margin: float = CORNER_MARGIN) -> Family:
    """A reflecting path: closed over ``walls`` (``start = end = None``) or corner to corner.

    Examples
    --------
    >>> fam = path_family(("bottom", "right", "top", "left"))
    >>> fam.name
    'path B-R-T-L (closed)'
    >>> path_family(("top",), "BL", "BR").name
    'path BL-T-BR'
    """
    walls = tuple(walls)
    closed = start is None
    if closed != (end is None):
        raise ValueError("a path is closed (no corners) or has both a start and an end corner")
    if closed and len(walls) < 3:
        raise ValueError("a closed path needs at least three vertices")
    seq = walls + (walls[:1] if closed else ())
    if any(a == b for a, b in zip(seq[:-1], seq[1:])):
        raise ValueError(f"consecutive vertices on the same wall: {walls}")
    if not closed:
        if walls and (walls[0] in CORNERS[start] or walls[-1] in CORNERS[end]):
            raise ValueError("a path may not leave its corner along a wall")
        if start == end and len(walls) < 2:
            raise ValueError("a path that returns to its corner needs at least two reflections")
        if not walls and set(CORNERS[start]) & set(CORNERS[end]):
            raise ValueError("a straight corner-to-corner band must join opposite corners")
    names = tuple(f"t{i + 1}" for i in range(len(walls)))

    def build(th, Lx, Ly):
        pts = [wall_point(w, t, Lx, Ly) for w, t in zip(walls, th)]
        if closed:
            return [pts + [pts[0]]]
        (fx0, fy0), (fx1, fy1) = _CORNER_XY[start], _CORNER_XY[end]
        return [[(fx0 * Lx, fy0 * Ly)] + pts + [(fx1 * Lx, fy1 * Ly)]]

    code = "-".join(_SHORT[w] for w in walls)
    name = f"path {code} (closed)" if closed else f"path {start}{'-' + code if code else ''}-{end}"
    n = len(walls)
    return Family(name, "path", names, (margin,) * n, (1.0 - margin,) * n, _positions(walls, closed), build,
                  meta=(("walls", walls), ("start", start), ("end", end)),
                  symmetries=path_symmetries(walls, start, end))


def _canonical(walls, start, end):
    forms = []
    for wm, cm in zip(_WALL_MAPS, _CORNER_MAPS):
        w = tuple(wm.get(x, x) for x in walls)
        if start is None:
            for k in range(len(w)):
                rot = w[k:] + w[:k]
                forms += [(rot, None, None), (tuple(reversed(rot)), None, None)]
        else:
            s, e = cm.get(start, start), cm.get(end, end)
            forms += [(w, s, e), (tuple(reversed(w)), e, s)]
    return min(forms, key=lambda f: (f[0], f[1] or "", f[2] or ""))


def reflecting_paths(max_reflections: int, closed: bool = True, open_: bool = True) -> Iterator[Family]:
    """All reflecting-path families with up to ``max_reflections`` vertices on walls, deduplicated."""
    if int(max_reflections) != max_reflections or max_reflections < 0:
        raise ValueError(f"max_reflections must be an integer >= 0, got {max_reflections!r}")
    walls4 = ("bottom", "right", "top", "left")
    seen = set()
    for k in range(0, max_reflections + 1):
        if open_:
            for start, end in itertools.product(CORNERS, CORNERS):
                for ws in itertools.product(walls4, repeat=k):
                    try:
                        fam = path_family(ws, start, end)
                    except ValueError:
                        continue
                    key = _canonical(ws, start, end)
                    if key not in seen:
                        seen.add(key)
                        yield fam
        if closed and k >= 3:
            for ws in itertools.product(walls4, repeat=k):
                try:
                    fam = path_family(ws)
                except ValueError:
                    continue
                key = _canonical(ws, None, None)
                if key not in seen:
                    seen.add(key)
                    yield fam
