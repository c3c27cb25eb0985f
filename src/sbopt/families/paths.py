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

from typing import Iterator

import numpy as np

from sbopt.box import ARRIVE as _ARRIVE
from sbopt.box import CORNER_LEAVE as _START
from sbopt.box import CORNER_MAP, CORNER_UNIT as _CORNER_XY, CORNERS, GROUP, WALL_MAP, WALL_SHORT as _SHORT
from sbopt.box import LEAVE as _LEAVE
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




def _reflect(d, wall):
    return (d[0], -d[1]) if wall in ("top", "bottom") else (-d[0], d[1])


def _fits(d, rule):
    return all(r == 0 or r == c for c, r in zip(d, rule))


def reflection_directions(walls, start=None, end=None):
    """The sign ``(sx, sy)`` of every segment's direction when each vertex *reflects* the band: the
    direction's component normal to the wall reverses and the one along the wall keeps its sign (the
    band goes on along the wall the way it came, at any angle). None when the wall sequence cannot
    be traversed so: it folds back at some vertex.

    >>> reflection_directions(("top",), "BL", "BR")   # the Lambda: up-right, then down-right
    ((1, 1), (1, -1))
    >>> reflection_directions(("right", "left"), "BL", "BR") is None   # would fold back at a wall
    True
    """
    walls = tuple(walls)
    closed = start is None
    firsts = [_START[start]] if not closed else [d for d in ((1, 1), (1, -1), (-1, 1), (-1, -1))
                                                 if _fits(d, _LEAVE[walls[0]])]
    inner = walls[1:] if closed else walls
    for d0 in firsts:
        dirs = [d0]
        for w in inner:
            if not _fits(dirs[-1], _ARRIVE[w]):
                break
            dirs.append(_reflect(dirs[-1], w))
        else:
            last = dirs[-1]
            if closed:
                if _fits(last, _ARRIVE[walls[0]]) and _reflect(last, walls[0]) == d0:
                    return tuple(dirs)
            else:
                cx, cy = _CORNER_XY[end]
                if last == (1 if cx else -1, 1 if cy else -1):
                    return tuple(dirs)
    return None


def path_family(walls, start: str | None = None, end: str | None = None, margin: float = CORNER_MARGIN,
                folded: bool = False) -> Family:
    """A reflecting path: closed over ``walls`` (``start = end = None``) or corner to corner.

    Every vertex reflects the band (:func:`reflection_directions`): along the wall the band goes on
    the way it came. Where that depends on the parameters (a segment between two opposite walls),
    it is a linear constraint of the family, so the NLP stays in the class. A wall sequence that
    folds back raises ``ValueError``, unless ``folded=True`` (a family outside the paper's class of
    reflected bands, without those constraints; for tests and explicit studies).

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
    dirs = reflection_directions(walls, start, end)
    if dirs is None and not folded:
        raise ValueError(f"the band folds back at a wall (no vertex sequence {walls} reflects it)")
    sign_rows = _sign_rows(walls, closed, dirs) if dirs is not None else []

    def constraints(th):
        return [(s_ * (th[j] - th[i]), 0.0, float("inf")) for i, j, s_ in sign_rows]

    def build(th, Lx, Ly):
        pts = [wall_point(w, t, Lx, Ly) for w, t in zip(walls, th)]
        if closed:
            return [pts + [pts[0]]]
        (fx0, fy0), (fx1, fy1) = _CORNER_XY[start], _CORNER_XY[end]
        return [[(fx0 * Lx, fy0 * Ly)] + pts + [(fx1 * Lx, fy1 * Ly)]]

    code = "-".join(_SHORT[w] for w in walls)
    name = f"path {code} (closed)" if closed else f"path {start}{'-' + code if code else ''}-{end}"
    name += " (folded)" if folded and dirs is None else ""
    n = len(walls)
    theta0 = _positions(walls, closed)
    if any(s_ * (theta0[j] - theta0[i]) < 0 for i, j, s_ in sign_rows):
        theta0 = _inside(sign_rows, n, margin)
    meta = (("walls", walls), ("start", start), ("end", end), ("directions", dirs))
    if folded:
        meta += (("folded", True),)
    return Family(name, "path", names, (margin,) * n, (1.0 - margin,) * n, theta0, build, constraints,
                  meta=meta, symmetries=path_symmetries(walls, start, end))


def _sign_rows(walls, closed, dirs):
    """``(i, j, s)``: ``s (t_j - t_i) >= 0`` for each segment from vertex ``i`` to ``j`` between two
    opposite walls, whose direction component along them (``s``) the walls do not fix."""
    n = len(walls)
    rows = []
    for k in range(n if closed else n - 1):
        i, j = (k, (k + 1) % n)
        a, b = walls[i], walls[j]
        d = dirs[k + (0 if closed else 1)]
        if {a, b} == {"top", "bottom"}:
            rows.append((i, j, d[0]))
        elif {a, b} == {"left", "right"}:
            rows.append((i, j, d[1]))
    return rows


def _inside(rows, n, margin):
    """A start inside the sign constraints: the point of the bounds that satisfies them with the
    largest margin (an LP), rounded to 1e-9."""
    from sbopt.lp import LP, solve

    A = np.zeros((len(rows), n + 1))
    for k, (i, j, s_) in enumerate(rows):
        A[k, j] += s_
        A[k, i] -= s_
        A[k, n] = -1.0
    c = np.zeros(n + 1)
    c[n] = -1.0
    res = solve(LP(c, A, np.zeros(len(rows)), np.full(len(rows), np.inf), np.append(np.full(n, margin), 0.0),
                   np.append(np.full(n, 1.0 - margin), 1.0)))
    if res.status != "optimal" or res.x[n] <= 0:
        raise ValueError("no vertex positions reflect the band at every vertex")
    return tuple(float(round(t, 9)) for t in res.x[:n])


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


def _ahead(d):
    """The walls a band with direction signs ``d`` can reach next, and the corner straight ahead."""
    walls = ("right" if d[0] > 0 else "left", "top" if d[1] > 0 else "bottom")
    corner = ("T" if d[1] > 0 else "B") + ("R" if d[0] > 0 else "L")
    return walls, corner


def _sequences(max_reflections: int):
    """Wall sequences that reflect the band at every vertex (open: with their corners), walked
    direction by direction, so that sequences that fold back are never formed."""
    def walk(d, ws, k_max):
        yield ws, d
        if len(ws) < k_max:
            for w in _ahead(d)[0]:
                if not ws or w != ws[-1]:
                    yield from walk(_reflect(d, w), ws + (w,), k_max)

    for start, d0 in _START.items():
        for ws, d in walk(d0, (), max_reflections):
            yield ws, start, _ahead(d)[1]
    for w0 in ("bottom", "right", "top", "left"):
        for d0 in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            if not _fits(d0, _LEAVE[w0]):
                continue
            for ws, d in walk(d0, (w0,), max_reflections):
                if len(ws) >= 3 and ws[-1] != w0 and w0 in _ahead(d)[0] and _reflect(d, w0) == d0:
                    yield ws, None, None


def reflecting_paths(max_reflections: int, closed: bool = True, open_: bool = True) -> Iterator[Family]:
    """All reflecting-path families with up to ``max_reflections`` vertices on walls, deduplicated
    under the box's symmetries (and, closed, rotation and reversal), shortest first.

    Only sequences along which every vertex reflects the band are formed (:func:`path_family`);
    a sequence whose sign constraints leave no vertex positions is left out too.
    """
    if int(max_reflections) != max_reflections or max_reflections < 0:
        raise ValueError(f"max_reflections must be an integer >= 0, got {max_reflections!r}")
    found = {}
    for ws, start, end in _sequences(int(max_reflections)):
        if (start is None and not closed) or (start is not None and not open_):
            continue
        key = _canonical(ws, start, end)
        if key in found:
            continue
        try:
            found[key] = path_family(ws, start, end)
        except ValueError:
            found[key] = None
    fams = [f for f in found.values() if f is not None]
    fams.sort(key=lambda f: (f.n_params, dict(f.meta)["start"] is None))
    yield from fams
