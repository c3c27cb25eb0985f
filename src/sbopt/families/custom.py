"""A family from a user's layout with free vertices (the ``sbopt optimize`` input).

A vertex of a layout file is one of

* ``[x, y]``: fixed;
* ``{"wall": W, "at": c, "free": bool}``: on wall ``W`` (``"top"``, ``"bottom"``, ``"left"``,
  ``"right"``) at the coordinate ``c`` along it (x on bottom and top, y on left and right);
* ``{"at": [x, y], "free": bool}``: an interior vertex, strictly inside the box;
* ``{"on": [band, segment], "at": t, "free": bool}``: a junction on segment ``segment`` of band
  ``band`` (between its vertices ``segment`` and ``segment + 1``), at ``p + t (q - p)``,
  ``t`` in ``[0, 1]``. The band it names may have free vertices or junctions itself, as long as
  no chain of junctions returns to where it started.

``"free"`` defaults to false (the vertex stays where it is). A free wall vertex's parameter is
its fraction of the wall, a free interior vertex's are ``x / Lx`` and ``y / Ly``, a free
junction's is ``t``; each is kept ``margin`` away from its ends (corners, walls, the ends of
the segment). A junction is built from the points of its band, so in the NLP it moves with
them and stays on its segment.

Examples
--------
>>> from sbopt.scene import Box
>>> box = Box(2.0, 1.0)
>>> bands = [[[0, 0], {"at": [1.2, 0.5], "free": True}, [2, 1]],
...          [[0, 1], {"on": [0, 0], "at": 1.0}, [2, 0]]]   # the second band through the first's vertex
>>> place_vertices(bands, box)[1][1]
(1.2, 0.5)
>>> fam = free_vertex_family(bands, box)
>>> fam.param_names, fam.keep_topology
(('b0v1x', 'b0v1y'), True)
>>> fam.bands([0.5, 0.5], box)[1]
[(0.0, 1.0), (1.0, 0.5), (2.0, 0.0)]
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

from sbopt.arrangement import ConfigurationError
from sbopt.families.base import CORNER_MARGIN, Family, wall_point
from sbopt.families.symmetry import wall_vertex_symmetries
from sbopt.scene import WALLS, Box

__all__ = ["Vertex", "VERTEX_KEYS", "vertex_form", "parse_vertices", "free_vertices", "place_vertices",
           "free_vertex_family"]

#: The keys of each vertex form (``free`` is optional in all of them).
VERTEX_KEYS = {"wall": ("wall", "at", "free"), "interior": ("at", "free"), "junction": ("on", "at", "free")}


@dataclass(frozen=True)
class Vertex:
    """One parsed vertex: ``kind`` is ``"fixed"``, ``"wall"``, ``"interior"`` or ``"junction"``.

    ``value`` holds the start in the parameters' units: ``(x, y)`` in box units (fixed),
    ``(c / L,)`` (wall), ``(x / Lx, y / Ly)`` (interior), ``(t,)`` (junction); ``wall`` and
    ``on = (band, segment)`` say where it sits.
    """

    kind: str
    value: tuple[float, ...]
    free: bool = False
    wall: str | None = None
    on: tuple[int, int] | None = None


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and x == x and abs(x) != float("inf")


def _index(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def vertex_form(v: Mapping, where: str) -> str:
    """Which vertex form (``"wall"``, ``"interior"``, ``"junction"``) the keys of ``v`` make; a
    :class:`ConfigurationError` naming ``where`` for unknown keys, a missing ``at`` or a ``free``
    that is not a boolean."""
    kind = "wall" if "wall" in v else "junction" if "on" in v else "interior"
    extra = sorted(set(v) - set(VERTEX_KEYS[kind]))
    if extra:
        raise ConfigurationError(
            f"{where}: unknown key(s) {extra}; a vertex is [x, y], {{\"wall\", \"at\", \"free\"}}, "
            "{\"at\": [x, y], \"free\"} or {\"on\": [band, segment], \"at\": t, \"free\"}")
    if "at" not in v:
        raise ConfigurationError(f"{where}: missing 'at'")
    free = v.get("free", False)
    if not isinstance(free, bool):
        raise ConfigurationError(f"{where}.free must be true or false, got {free!r}")
    return kind


def _parse_vertex(v: Any, where: str, box: Box, bands) -> Vertex:
    if isinstance(v, Mapping):
        kind, at, free = vertex_form(v, where), v["at"], bool(v.get("free", False))
        if kind == "wall":
            wall = v["wall"]
            if wall not in WALLS:
                raise ConfigurationError(f"{where}: 'wall' must be one of {list(WALLS)}, got {wall!r}")
            L = box.width if wall in ("bottom", "top") else box.height
            if not _number(at) or not 0.0 <= at <= L:
                raise ConfigurationError(f"{where}.at must be a number in [0, {L:g}] along the {wall} wall, got {at!r}")
            return Vertex("wall", (float(at) / L,), free, wall=wall)
        if kind == "interior":
            ok = isinstance(at, Sequence) and len(at) == 2 and all(_number(c) for c in at)
            if not ok or not (0.0 < at[0] < box.width and 0.0 < at[1] < box.height):
                raise ConfigurationError(f"{where}.at: an interior vertex must be [x, y] strictly inside the box "
                                         f"(0, {box.width:g}) x (0, {box.height:g}), got {at!r}; a vertex on a wall "
                                         "is {\"wall\": W, \"at\": c}")
            return Vertex("interior", (float(at[0]) / box.width, float(at[1]) / box.height), free)
        on = v["on"]
        if not (isinstance(on, Sequence) and len(on) == 2 and all(_index(c) for c in on)):
            raise ConfigurationError(f"{where}.on must be [band, segment] (two integers), got {on!r}")
        hb, hs = on
        if not 0 <= hb < len(bands):
            raise ConfigurationError(f"{where}.on names band {hb}, but the layout has bands 0..{len(bands) - 1}")
        n_seg = len(bands[hb]) - 1 if isinstance(bands[hb], Sequence) else 0
        if not 0 <= hs < n_seg:
            raise ConfigurationError(f"{where}.on names segment {hs} of band {hb}, which has segments 0..{n_seg - 1}")
        if not _number(at) or not 0.0 <= at <= 1.0:
            raise ConfigurationError(f"{where}.at must be a number in [0, 1] along segment {hs} of band {hb}, got {at!r}")
        return Vertex("junction", (float(at),), free, on=(hb, hs))
    if isinstance(v, Sequence) and len(v) == 2 and all(_number(c) for c in v):
        return Vertex("fixed", (float(v[0]), float(v[1])))
    raise ConfigurationError(f"{where}: expected [x, y], {{\"wall\", \"at\", \"free\"}}, {{\"at\": [x, y], \"free\"}} "
                             f"or {{\"on\": [band, segment], \"at\": t, \"free\"}}, got {v!r}")


def _closed(band) -> bool:
    return len(band) > 2 and band[0] == band[-1]


def _order(spec: list, raw) -> list[tuple[int, int]]:
    """The vertices in an order where each junction comes after the two vertices of its segment
    (a closed band's last vertex is its first); a ConfigurationError names a vertex on a cycle."""
    def deps(b, i):
        if i == len(spec[b]) - 1 and _closed(raw[b]):
            return [(b, 0)]
        v = spec[b][i]
        return [(v.on[0], v.on[1]), (v.on[0], v.on[1] + 1)] if v.kind == "junction" else []

    state: dict = {}  # 1: on the current chain, 2: placed
    order = []
    for root in ((b, i) for b in range(len(spec)) for i in range(len(spec[b]))):
        if state.get(root) == 2:
            continue
        stack = [(root, iter(deps(*root)))]
        state[root] = 1
        while stack:  # iterative depth-first search: a long chain of junctions needs no recursion
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                state[node] = 2
                order.append(node)
            elif state.get(nxt) == 1:
                b, i = nxt
                raise ConfigurationError(f"bands[{b}][{i}]: a cyclic chain of junctions (a junction depends, through "
                                         "the segments it lies on, on itself)")
            elif state.get(nxt) is None:
                state[nxt] = 1
                stack.append((nxt, iter(deps(*nxt))))
    return order


def parse_vertices(bands: Sequence[Sequence[Any]], box: Box, what: str = "bands") -> tuple[list, list]:
    """The parsed vertices ``spec[b][i]`` (:class:`Vertex`) and an order to place them in.

    Raises :class:`ConfigurationError` naming the vertex (``bands[b][i]``): an unknown form or key,
    ``at`` outside its range, a junction naming a missing band or segment, a cyclic chain of junctions.
    """
    if not isinstance(bands, Sequence) or isinstance(bands, (str, bytes)) or not bands:
        raise ConfigurationError(f"{what} must be a non-empty list of polylines")
    for b, band in enumerate(bands):
        if not isinstance(band, Sequence) or isinstance(band, (str, bytes)) or len(band) < 2:
            raise ConfigurationError(f"{what}[{b}]: a band must be a list of at least 2 vertices")
    spec = [[_parse_vertex(v, f"{what}[{b}][{i}]", box, bands) for i, v in enumerate(band)]
            for b, band in enumerate(bands)]
    return spec, _order(spec, bands)


def free_vertices(spec: list, bands) -> list[tuple[int, int, Vertex]]:
    """``(band, index, vertex)`` of the free vertices, in band order (a closed band's last vertex,
    which is its first, is not repeated)."""
    return [(b, i, v) for b, band in enumerate(spec) for i, v in enumerate(band)
            if v.free and not (i == len(band) - 1 and _closed(bands[b]))]


def _points(spec, order, raw, value, Lx, Ly, box) -> list:
    """The band points with ``value(b, i)`` the (possibly symbolic) parameters of vertex ``(b, i)``."""
    pts: dict = {}
    for b, i in order:
        v = spec[b][i]
        if i == len(spec[b]) - 1 and _closed(raw[b]):
            pts[(b, i)] = pts[(b, 0)]
        elif v.kind == "fixed":
            pts[(b, i)] = (v.value[0] / box.width * Lx, v.value[1] / box.height * Ly)
        elif v.kind == "wall":
            pts[(b, i)] = wall_point(v.wall, value(b, i)[0], Lx, Ly)
        elif v.kind == "interior":
            fx, fy = value(b, i)
            pts[(b, i)] = (fx * Lx, fy * Ly)
        else:
            (t,) = value(b, i)
            p, q = pts[v.on], pts[(v.on[0], v.on[1] + 1)]
            pts[(b, i)] = (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]))
    return [[pts[(b, i)] for i in range(len(band))] for b, band in enumerate(spec)]


def place_vertices(bands: Sequence[Sequence[Any]], box: Box) -> list:
    """Every vertex of a layout at its given place, as ``(x, y)`` floats (``free`` is ignored).

    A junction is placed on its segment after the segment's vertices (raises as :func:`parse_vertices`).
    """
    spec, order = parse_vertices(bands, box)
    pts = _points(spec, order, bands, lambda b, i: spec[b][i].value, box.width, box.height, box)
    return [[(float(x), float(y)) for x, y in band] for band in pts]


_LIMITS = {"wall": "of the wall from the corners", "interior": "of the box from the walls",
           "junction": "of the segment from its ends"}


def free_vertex_family(bands: Sequence[Sequence[Any]], box: Box, margin: float = CORNER_MARGIN,
                       strict: bool = False) -> Family:
    """The family whose parameters are the free vertices of ``bands``.

    Parameters are fractions in ``[margin, 1 - margin]``: ``b{b}v{i}`` (a wall vertex along its wall),
    ``b{b}v{i}x`` and ``b{b}v{i}y`` (an interior vertex), ``b{b}v{i}t`` (a junction along its segment).
    A start closer than ``margin`` to a bound is moved onto it, or refused with ``strict``
    (:class:`ConfigurationError` naming the vertex). Layouts with interior vertices or junctions
    keep the reference topology in the NLP (``keep_topology``) and declare no symmetries (the
    detection, :func:`sbopt.families.symmetry.wall_vertex_symmetries`, pairs wall vertices only).
    """
    spec, order = parse_vertices(bands, box)
    names, theta0, slots, walls = [], [], {}, []
    for b, i, v in free_vertices(spec, bands):
        if strict and not all(margin <= c <= 1.0 - margin for c in v.value):
            raise ConfigurationError(f"bands[{b}][{i}]: a free vertex must keep {margin:g} {_LIMITS[v.kind]} "
                                     f"(its start is {', '.join(f'{c:g}' for c in v.value)} in fractions); "
                                     "move it, or fix it with \"free\": false")
        suffixes = {"wall": ("",), "interior": ("x", "y"), "junction": ("t",)}[v.kind]
        slots[(b, i)] = tuple(range(len(names), len(names) + len(suffixes)))
        names += [f"b{b}v{i}{s}" for s in suffixes]
        theta0 += [min(max(c, margin), 1.0 - margin) for c in v.value]
        walls += [v.wall] * len(suffixes)

    def build(th, Lx, Ly):
        return _points(spec, order, bands,
                       lambda b, i: [th[k] for k in slots[(b, i)]] if (b, i) in slots else spec[b][i].value,
                       Lx, Ly, box)

    n = len(names)
    branched = any(v.kind in ("interior", "junction") for band in spec for v in band)
    fam = Family("custom", "custom", tuple(names), (margin,) * n, (1.0 - margin,) * n, tuple(theta0), build,
                 keep_topology=branched)
    return fam if branched else replace(fam, symmetries=wall_vertex_symmetries(fam, walls, box))
