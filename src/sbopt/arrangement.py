"""Planar arrangement of band polylines and the box: nodes, noded edges, faces.

The arrangement is built robustly (conventions, "Numerical robustness of the
geometry"): every vertex is snapped to the walls and to its neighbours within a
tolerance relative to the box size; crossings are computed once and clustered with
the same tolerance; the noded edges then share bit-identical end points, so that
``shapely.polygonize`` returns faces whose edges can be matched exactly.

Shapely is used for what it does better than hand-written code: the spatial index
(``STRtree``) that finds candidate crossings and ``polygonize`` that turns noded
linework into faces (with holes where a closed band floats in the box).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.geometry.polygon import orient

from sbopt.tolerances import DEFAULT as TOLERANCES
from sbopt.errors import InputError
from sbopt.scene import Box

__all__ = ["ConfigurationError", "Arrangement", "build_arrangement", "DEFAULT_TOL"]

#: Default snapping tolerance, relative to the box diagonal (:attr:`sbopt.tolerances.Tolerances.geometry`).
DEFAULT_TOL = TOLERANCES.geometry


class ConfigurationError(InputError):
    """An invalid band layout; the message says which band, where and why."""


@dataclass(frozen=True, eq=False)  # holds arrays: equality is identity, hash works
class Arrangement:
    """Result of :func:`build_arrangement`.

    Attributes
    ----------
    nodes : (n, 2) array of node coordinates (exact representatives).
    band_edges : list of (i, j, bands) noded band edges (node ids, set of band ids).
    wall_edges : list of (i, j, wall).
    faces : list of shapely Polygons (oriented counter-clockwise).
    band_faces : list of (left_face, right_face) for each band edge i -> j.
    wall_faces : list of the face of each wall edge.
    node_origin : for each node, where it comes from: ``("corner", fx, fy)`` (fractions
        0/1 of the box), ``("vertex", band, index)`` or ``("cross", s1, s2)`` (the crossing
        of input segments ``s1`` and ``s2``, see ``input_segments``). Parametric families use
        it to rebuild the same nodes from symbolic vertices.
    input_segments : ``(band, index)`` of each input segment (vertex index -> index + 1).
    """

    nodes: np.ndarray
    band_edges: tuple
    wall_edges: tuple
    faces: tuple
    band_faces: tuple
    wall_faces: tuple
    node_origin: tuple = ()
    input_segments: tuple = ()


class _Clusters:
    """Union-find of points within ``tol`` (grid hashing), with a preferred representative."""

    def __init__(self, tol: float):
        self.tol = tol
        self.pts: list[np.ndarray] = []
        self.xy: list[tuple[float, float]] = []  # the same points as Python floats (the distance test)
        self.rank: list[int] = []  # preference: 2 corner, 1 wall, 0 interior
        self.parent: list[int] = []
        self.grid: dict[tuple[int, int], list[int]] = {}

    def find(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]
            i = self.parent[i]
        return i

    def add(self, p: np.ndarray, pref: int) -> int:
        i = len(self.pts)
        p = np.asarray(p, float)
        self.pts.append(p)
        x, y = float(p[0]), float(p[1])
        self.xy.append((x, y))
        self.rank.append(pref)
        self.parent.append(i)
        tol, grid, xy = self.tol, self.grid, self.xy
        kx, ky = math.floor(x / tol), math.floor(y / tol)
        for cx in (kx - 1, kx, kx + 1):
            for cy in (ky - 1, ky, ky + 1):
                cell = grid.get((cx, cy))
                if cell is None:
                    continue
                for j in cell:
                    qx, qy = xy[j]
                    if abs(qx - x) <= tol and abs(qy - y) <= tol:  # max-norm distance within tol
                        self._union(i, j)
        grid.setdefault((kx, ky), []).append(i)
        return i

    def _union(self, i: int, j: int) -> None:
        ri, rj = self.find(i), self.find(j)
        if ri == rj:
            return
        if (self.rank[rj], -rj) > (self.rank[ri], -ri):
            ri, rj = rj, ri
        self.parent[rj] = ri


def _snap_to_walls(p: np.ndarray, box: Box, tol: float) -> tuple[np.ndarray, int]:
    q = p.copy()
    on = 0
    for axis, hi in ((0, box.width), (1, box.height)):
        for v in (0.0, hi):
            if abs(q[axis] - v) <= tol:
                q[axis] = v
                on += 1
    return q, min(on, 2)


def _walls_of(p: np.ndarray, box: Box) -> list[str]:
    out = []
    if p[1] == 0.0:
        out.append("bottom")
    if p[0] == box.width:
        out.append("right")
    if p[1] == box.height:
        out.append("top")
    if p[0] == 0.0:
        out.append("left")
    return out


def _point(p: np.ndarray, scale: float = 1.0) -> str:
    return f"({p[0] * scale:.12g}, {p[1] * scale:.12g})"


def _crossings(segs: np.ndarray, tol: float) -> list[tuple[int, int, np.ndarray]]:
    """Intersection points of all pairs of segments (crossings and touches).

    The arithmetic runs on the coordinates scaled by a power of two to at most 1 (exact: the same
    bits as unscaled wherever those neither overflow nor underflow), so that the products of two
    lengths stay normal floats in a box 1e150 or 1e-150 wide."""
    lines = shapely.linestrings(segs)
    tree = shapely.STRtree(lines)
    pairs = tree.query(lines, predicate="dwithin", distance=tol)
    i, j = pairs
    keep = i < j
    i, j = i[keep], j[keep]
    out = []
    unit = 2.0 ** -math.frexp(float(np.max(np.abs(segs), initial=0.0)) or 1.0)[1]
    segs, tol = segs * unit, tol * unit
    p, r = segs[i, 0], segs[i, 1] - segs[i, 0]
    q, s = segs[j, 0], segs[j, 1] - segs[j, 0]
    cross = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    lr = np.hypot(r[:, 0], r[:, 1])
    ls = np.hypot(s[:, 0], s[:, 1])
    qp = q - p
    parallel = np.abs(cross) <= TOLERANCES.roundoff * lr * ls
    # the crossing of every pair at once (elementwise: the same numbers as pair by pair); a parallel pair's
    # entries are not read
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / cross
        u = (qp[:, 0] * r[:, 1] - qp[:, 1] * r[:, 0]) / cross
        et, eu = tol / lr, tol / ls
        hit = ~parallel & (-et <= t) & (t <= 1 + et) & (-eu <= u) & (u <= 1 + eu)
    points = (p + np.clip(t, 0, 1)[:, None] * r) / unit
    for k in np.flatnonzero(parallel | hit):
        if parallel[k]:
            # parallel: collinear overlap is an error, touching end points are nodes anyway
            dist = abs(qp[k, 0] * r[k, 1] - qp[k, 1] * r[k, 0]) / lr[k]
            if dist <= tol:
                t0 = np.dot(qp[k], r[k]) / lr[k] ** 2
                t1 = np.dot(qp[k] + s[k], r[k]) / lr[k] ** 2
                lo, hi = max(min(t0, t1), 0.0), min(max(t0, t1), 1.0)
                if (hi - lo) * lr[k] > tol:
                    raise ConfigurationError(
                        f"segments {i[k]} and {j[k]} overlap along a length "
                        f"(repeated or collinear overlapping segments at {_point(p[k] + lo * r[k], 1 / unit)})"
                    )
            continue
        out.append((int(i[k]), int(j[k]), points[k]))
    return out


def build_arrangement(box: Box, bands, tol: float = DEFAULT_TOL) -> Arrangement:
    """Node the bands, validate them, and cut the box into faces.

    Parameters
    ----------
    box : Box
    bands : sequence of polylines, each a sequence of ``(x, y)`` points.
    tol : float
        Snapping tolerance relative to the box diagonal.

    Raises
    ------
    ConfigurationError
        A vertex outside the box, a band that ends inside the box or on a wall
        without reflecting, a zero-length, repeated or overlapping segment, a segment
        along a wall, or a band that separates nothing.
    """
    atol = tol * box.size
    if len(bands) == 0:
        raise ConfigurationError("bands: a layout needs at least one band")
    cl = _Clusters(atol)
    origin: list[tuple] = []  # provenance of each clustered point
    seg_vertices: list[tuple[int, int, int, int]] = []  # (cluster a, cluster b, band, vertex)
    for b, poly in enumerate(bands):
        try:
            arr = np.asarray(poly, dtype=float)
        except (TypeError, ValueError):
            raise ConfigurationError(f"band {b}: vertices must be [x, y] pairs of numbers") from None
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 2:
            raise ConfigurationError(f"band {b}: needs at least two [x, y] vertices, got {poly!r}")
        if not np.all(np.isfinite(arr)):
            raise ConfigurationError(f"band {b}: vertices must be finite numbers")
        ids = []
        for v, p in enumerate(arr):
            if p[0] < -atol or p[0] > box.width + atol or p[1] < -atol or p[1] > box.height + atol:
                raise ConfigurationError(
                    f"band {b} vertex {v} ({p[0]:g}, {p[1]:g}) lies outside the box "
                    f"[0, {box.width:g}] x [0, {box.height:g}]"
                )
            q, on = _snap_to_walls(p, box, atol)
            ids.append(cl.add(q, on))
            origin.append(("vertex", b, v))
        for v in range(len(ids) - 1):
            seg_vertices.append((ids[v], ids[v + 1], b, v))
    for fx, fy in ((0, 0), (1, 0), (1, 1), (0, 1)):
        cl.add(np.array((fx * box.width, fy * box.height)), 3)
        origin.append(("corner", fx, fy))

    def rep(i: int) -> np.ndarray:
        return cl.pts[cl.find(i)]

    segs, seg_band, seg_src = [], [], []
    seen: dict[frozenset, int] = {}
    for a, c, b, vi in seg_vertices:
        ra, rc = cl.find(a), cl.find(c)
        if ra == rc:
            raise ConfigurationError(f"band {b}: a segment has zero length at {_point(rep(a))}")
        key = frozenset((ra, rc))
        if key in seen:
            raise ConfigurationError(f"band {b}: segment {_point(rep(a))} -> {_point(rep(c))} is repeated")
        seen[key] = len(segs)
        pa, pc = rep(a), rep(c)
        common = set(_walls_of(pa, box)) & set(_walls_of(pc, box))
        if common:
            raise ConfigurationError(
                f"band {b}: segment ({pa[0]:g}, {pa[1]:g}) -> ({pc[0]:g}, {pc[1]:g}) lies along the {common.pop()} wall"
            )
        segs.append((ra, rc))
        seg_band.append(b)
        seg_src.append((b, vi))
    seg_xy = np.array([[rep(a), rep(c)] for a, c in segs])

    # crossings, clustered with the vertices
    on_seg: list[list[int]] = [[a, c] for a, c in segs]
    for i, j, p in _crossings(seg_xy, atol):
        q, on = _snap_to_walls(p, box, atol)
        k = cl.add(q, on)
        origin.append(("cross", i, j))
        on_seg[i].append(k)
        on_seg[j].append(k)

    # final node ids
    roots = sorted({cl.find(i) for i in range(len(cl.pts))})
    nid = {r: n for n, r in enumerate(roots)}
    nodes = np.array([cl.pts[r] for r in roots])
    rank_of = {"corner": 0, "vertex": 1, "cross": 2}
    best_origin: dict[int, tuple] = {}
    for i, o in enumerate(origin):
        n = nid[cl.find(i)]
        if n not in best_origin or rank_of[o[0]] < rank_of[best_origin[n][0]]:
            best_origin[n] = o

    edge_bands: dict[tuple[int, int], set[int]] = {}
    for s, members in enumerate(on_seg):
        a, c = nid[cl.find(members[0])], nid[cl.find(members[1])]
        d = nodes[c] - nodes[a]
        ids = {nid[cl.find(m)] for m in members}
        order = sorted(ids, key=lambda n: float(np.dot(nodes[n] - nodes[a], d)))
        for u, v in zip(order[:-1], order[1:]):
            key = (min(u, v), max(u, v))
            edge_bands.setdefault(key, set()).add(seg_band[s])

    # validation of band ends
    degree = np.zeros(len(nodes), int)
    for u, v in edge_bands:
        degree[u] += 1
        degree[v] += 1
    for n in np.flatnonzero(degree == 1):
        walls = _walls_of(nodes[n], box)
        where = f"({nodes[n][0]:g}, {nodes[n][1]:g})"
        if len(walls) == 2:
            continue
        if walls:
            raise ConfigurationError(f"a band ends on the {walls[0]} wall at {where} without reflecting")
        raise ConfigurationError(f"a band ends inside the box at {where}")

    # wall edges
    wall_edges = []
    for wall, axis, value, along in (
        ("bottom", 1, 0.0, 0), ("right", 0, box.width, 1), ("top", 1, box.height, 0), ("left", 0, 0.0, 1)
    ):
        on = np.flatnonzero(nodes[:, axis] == value)
        on = on[np.argsort(nodes[on, along])]
        wall_edges += [(int(u), int(v), wall) for u, v in zip(on[:-1], on[1:])]

    band_edges = tuple((u, v, frozenset(bs)) for (u, v), bs in sorted(edge_bands.items()))
    lines = [LineString([nodes[u], nodes[v]]) for u, v, _ in band_edges]
    lines += [LineString([nodes[u], nodes[v]]) for u, v, _ in wall_edges]
    faces = [orient(f, 1.0) for f in shapely.get_parts(shapely.polygonize(lines))]
    area = sum(f.area for f in faces)
    if abs(area - box.volume) > TOLERANCES.area * box.volume:
        raise ConfigurationError(f"the arrangement does not tile the box (area {area:g} of {box.volume:g})")

    lookup = {(float(x), float(y)): n for n, (x, y) in enumerate(nodes)}
    left_of: dict[tuple[int, int], int] = {}
    for fi, f in enumerate(faces):
        for ring in [f.exterior, *f.interiors]:
            cs = list(ring.coords)
            for p0, p1 in zip(cs[:-1], cs[1:]):
                left_of[(lookup[p0], lookup[p1])] = fi

    band_faces = []
    for u, v, bs in band_edges:
        lf, rf = left_of.get((u, v)), left_of.get((v, u))
        if lf is None or rf is None or lf == rf:
            raise ConfigurationError(
                f"band {min(bs)}: the segment {_point(nodes[u])} -> {_point(nodes[v])} "
                "does not separate two domains"
            )
        band_faces.append((lf, rf))
    wall_faces = []
    for u, v, _ in wall_edges:
        f = left_of.get((u, v), left_of.get((v, u)))
        wall_faces.append(f)
    return Arrangement(
        nodes=nodes,
        band_edges=band_edges,
        wall_edges=tuple(wall_edges),
        faces=tuple(faces),
        band_faces=tuple(band_faces),
        wall_faces=tuple(wall_faces),
        node_origin=tuple(best_origin[n] for n in range(len(nodes))),
        input_segments=tuple(seg_src),
    )
