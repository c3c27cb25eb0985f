"""Symmetries of a family: box transforms that map the family onto itself, as affine maps of ``theta``.

The box's symmetry group has three non-trivial elements: ``mirror_x`` (``x -> Lx - x``),
``mirror_y`` (``y -> Ly - y``) and ``half_turn`` (both). A :class:`Symmetry` of a family
is a transform ``g`` with an affine map ``theta' = A theta + b`` such that, for every
``theta``, the layout at ``theta'`` is the image under ``g`` of the layout at ``theta``
(the same set of band segments). Generators declare them (reflecting paths from their
wall sequence, lattices from the reversal of widths and heights); :func:`verify` checks
a declaration numerically, and the tests run it over every generated family.

A layout is symmetric under ``g`` when ``theta`` is a fixed point of the map.
:func:`reduction` parametrizes the fixed points of a group of such maps by a subset of
the parameters (the free ones); the NLP then optimizes over fewer parameters
(see :mod:`sbopt.nlp`). Whether the symmetric optimum is also optimal among asymmetric
layouts is a separate question, answered by the solver's symmetry-breaking check.

Examples
--------
>>> from sbopt.families import path_family
>>> fam = path_family(("top", "bottom", "top"), "BL", "BR")   # a corner-to-corner zigzag
>>> [s.transform for s in fam.symmetries]
['mirror_x']
>>> red = reduction(fam.symmetries, fam.n_params, fam.theta0)
>>> red.n_free, red.free   # t1 = 1 - t3 and t2 = 1/2 follow from t3
(1, (2,))
>>> [round(float(t), 6) for t in red.expand([0.7])]
[0.3, 0.5, 0.7]
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sbopt.box import CORNER_MAP as _CORNER, FLIP as _FLIP, TRANSFORMS, WALL_MAP as _WALL
from sbopt.box import transform_point as _point
from sbopt.tolerances import DEFAULT

__all__ = ["TRANSFORMS", "Symmetry", "Reduction", "transform_bands", "path_symmetries", "lattice_symmetries",
           "wall_vertex_symmetries", "verify", "group", "reduction"]


@dataclass(frozen=True)
class Symmetry:
    """``layout(matrix @ theta + offset) == transform(layout(theta))`` for every ``theta``."""

    transform: str
    matrix: tuple[tuple[float, ...], ...]
    offset: tuple[float, ...]

    def apply(self, theta) -> np.ndarray:
        theta = np.asarray(theta, float)
        if not len(self.offset):
            return theta.copy()
        return np.asarray(self.matrix, float) @ theta + np.asarray(self.offset, float)


@dataclass(frozen=True)
class Reduction:
    """The fixed points of a group of symmetries: ``theta = matrix @ theta[free] + offset``.

    ``transforms`` names the group's transforms; ``dependent`` are the parameters that
    follow from the free ones (their bounds become inequality constraints of the NLP).
    """

    transforms: tuple[str, ...]
    free: tuple[int, ...]
    matrix: tuple[tuple[float, ...], ...]
    offset: tuple[float, ...]

    @property
    def n_free(self) -> int:
        return len(self.free)

    @property
    def dependent(self) -> tuple[int, ...]:
        return tuple(i for i in range(len(self.offset)) if i not in self.free)

    def expand(self, phi) -> np.ndarray:
        """The full parameter vector (numbers only; the NLP applies ``matrix`` to its symbols)."""
        return np.asarray(self.matrix, float) @ np.asarray(phi, float) + np.asarray(self.offset, float)

    def restrict(self, theta) -> np.ndarray:
        return np.asarray(theta, float)[list(self.free)]


def transform_bands(transform: str, bands, Lx: float, Ly: float) -> list:
    """The image of band polylines under a box transform."""
    return [[_point(transform, x, y, Lx, Ly) for x, y in band] for band in bands]


def _signed_permutation(transform, n, pairs, walls) -> Symmetry:
    """``theta'[j] = theta[i]`` or ``1 - theta[i]`` (the wall's coordinate reversed) for ``(j, i)`` in pairs."""
    A, b = np.zeros((n, n)), np.zeros(n)
    for j, i in pairs:
        flip = walls[i] in _FLIP[transform]
        A[j, i] = -1.0 if flip else 1.0
        b[j] = 1.0 if flip else 0.0
    return Symmetry(transform, tuple(tuple(float(a) for a in row) for row in A), tuple(float(x) for x in b))


def path_symmetries(walls, start=None, end=None) -> tuple[Symmetry, ...]:
    """Every box transform, with every re-reading of the path, that maps a reflecting path onto its family.

    An open path ``start -> walls -> end`` is read forwards or backwards; a closed one from
    any vertex in either direction. A transform is a symmetry when the transformed walls
    (and corners) read the same in one of these ways.
    """
    walls = tuple(walls)
    k = len(walls)
    out = []
    for g in TRANSFORMS:
        gw = tuple(_WALL[g].get(w, w) for w in walls)
        if start is not None:
            gs, ge = _CORNER[g][start], _CORNER[g][end]
            if (gs, ge, gw) == (start, end, walls):
                out.append(_signed_permutation(g, k, [(i, i) for i in range(k)], walls))
            if (ge, gs, gw[::-1]) == (start, end, walls):
                out.append(_signed_permutation(g, k, [(k - 1 - i, i) for i in range(k)], walls))
            continue
        for m in range(k):
            for rev in (False, True):
                # reading j of the image: vertex sigma(j) of the original
                sigma = [((m - j) % k if rev else (j + m) % k) for j in range(k)]
                if all(gw[sigma[j]] == walls[j] for j in range(k)):
                    out.append(_signed_permutation(g, k, [(j, sigma[j]) for j in range(k)], walls))
    return _unique(out)


def _reverse_fractions(n_cells: int) -> tuple[np.ndarray, np.ndarray]:
    """The map of ``n - 1`` free fractions (the last one is ``1 - sum``) under reversal of the cells."""
    m = n_cells - 1
    A, b = np.zeros((m, m)), np.zeros(m)
    for j in range(m):
        i = n_cells - 1 - j  # new cell j is old cell n - 1 - j
        if i == m:  # the implicit last fraction
            A[j, :] = -1.0
            b[j] = 1.0
        else:
            A[j, i] = 1.0
    return A, b


def lattice_symmetries(q: int, r: int) -> tuple[Symmetry, ...]:
    """The three box transforms of a ``q x r`` lattice (widths or heights reversed; the offset
    ``a`` becomes ``1 - a`` when the number of cells reversed is odd)."""
    n = q + r - 1
    out = []
    for g in TRANSFORMS:
        A, b = np.eye(n), np.zeros(n)
        odd = False
        if g in ("mirror_x", "half_turn") and q > 1:
            A[: q - 1, : q - 1], b[: q - 1] = _reverse_fractions(q)
        if g in ("mirror_y", "half_turn") and r > 1:
            A[q - 1 : n - 1, q - 1 : n - 1], b[q - 1 : n - 1] = _reverse_fractions(r)
        if g in ("mirror_x", "half_turn"):
            odd ^= q % 2 == 1
        if g in ("mirror_y", "half_turn"):
            odd ^= r % 2 == 1
        if odd:
            A[-1, -1], b[-1] = -1.0, 1.0
        out.append(Symmetry(g, tuple(tuple(float(a) for a in row) for row in A), tuple(float(x) for x in b)))
    return tuple(out)


def wall_vertex_symmetries(family, walls, box, limit: int = 5040) -> tuple[Symmetry, ...]:
    """Detect the symmetries of a family whose parameter ``i`` is a vertex's fraction along ``walls[i]``.

    A transform sends a vertex on wall ``w`` at ``t`` to wall ``g(w)`` at ``t`` or ``1 - t``, so a
    symmetry is a signed permutation pairing the parameters of each wall with those of its image.
    Every such pairing (at most ``limit`` per transform) is tried with :func:`verify`; those that hold
    are the symmetries. Used for layouts read from a file, whose structure is not known in advance.
    """
    import itertools
    import math

    n = len(walls)
    out = []
    for g in TRANSFORMS:
        groups = {}
        for i, w in enumerate(walls):
            groups.setdefault(w, []).append(i)
        targets = {w: groups.get(_WALL[g].get(w, w), []) for w in groups}
        if any(len(targets[w]) != len(idx) for w, idx in groups.items()):
            continue
        if math.prod(math.factorial(len(idx)) for idx in groups.values()) > limit:
            continue
        choices = [[list(zip(perm, idx)) for perm in itertools.permutations(targets[w])] for w, idx in groups.items()]
        for combo in itertools.product(*choices):
            sym = _signed_permutation(g, n, [pair for part in combo for pair in part], walls)
            probe = replace(family, symmetries=(sym,))
            if not verify(probe, box, seed=0, samples=2):
                out.append(sym)
    return _unique(out)


def _unique(syms) -> tuple[Symmetry, ...]:
    seen, out = set(), []
    for s in syms:
        if (s.transform, s.matrix, s.offset) not in seen:
            seen.add((s.transform, s.matrix, s.offset))
            out.append(s)
    return tuple(out)


def _segments(bands, tol):
    out = []
    for band in bands:
        for p, q in zip(band[:-1], band[1:]):
            a = (round(float(p[0]) / tol), round(float(p[1]) / tol))
            c = (round(float(q[0]) / tol), round(float(q[1]) / tol))
            if a != c:
                out.append(tuple(sorted((a, c))))
    return sorted(set(out))


def verify(family, box, seed: int = 0, samples: int = 3, tol: float = DEFAULT.geometry) -> list[str]:
    """Check every declared symmetry at random parameters; returns the failures (empty: all hold).

    The layout at ``A theta + b`` and the transformed layout at ``theta`` must have the same
    band segments (endpoints compared on a grid of ``tol * box.size``; ``tol`` defaults to
    :attr:`sbopt.tolerances.Tolerances.geometry`).
    """
    rng = np.random.default_rng(seed)
    failures = []
    Lx, Ly = box.width, box.height
    for _ in range(samples):
        th = family.random_theta(rng)
        for s in family.symmetries:
            image = transform_bands(s.transform, family.bands(th, box), Lx, Ly)
            mapped = family.bands(s.apply(th), box)
            if _segments(image, tol * box.size) != _segments(mapped, tol * box.size):
                failures.append(f"{family.name}: {s.transform} does not map theta = {np.round(th, 6).tolist()} "
                                f"to {np.round(s.apply(th), 6).tolist()}")
    return failures


def group(symmetries, n: int, limit: int = 64) -> list[tuple[np.ndarray, np.ndarray]]:
    """The affine maps ``(A, b)`` generated by ``symmetries`` (identity included), closed under composition."""
    maps = [(np.eye(n), np.zeros(n))]
    gens = [(np.asarray(s.matrix, float).reshape(n, n), np.asarray(s.offset, float)) for s in symmetries]
    frontier = list(maps)
    while frontier:
        new = []
        for A, b in frontier:
            for G, c in gens:
                M, d = G @ A, G @ b + c
                if not any(np.allclose(M, X) and np.allclose(d, y) for X, y in maps + new):
                    new.append((M, d))
        maps += new
        frontier = new
        if len(maps) > limit:
            raise ValueError(f"the symmetry group has more than {limit} elements")
    return maps


def reduction(symmetries, n: int, theta=None, tol: float = DEFAULT.fixed_point) -> Reduction | None:
    """The fixed points of the symmetries that fix ``theta`` (all declared ones if ``theta`` is None).

    Returns None when no symmetry applies or when the fixed points are all of parameter space.
    The free parameters are chosen by QR with column pivoting (deterministic); the others are
    affine functions of them. A symmetry fixes ``theta`` when its image is within ``tol``
    (:attr:`sbopt.tolerances.Tolerances.fixed_point`) of it.
    """
    import scipy.linalg

    syms = [s for s in symmetries if theta is None or np.allclose(s.apply(theta), theta, atol=tol, rtol=0.0)]
    if not syms or n == 0:
        return None
    maps = group(syms, n)
    # the average over the group is the affine projection onto the fixed points
    P = sum(A for A, _ in maps) / len(maps)
    p = sum(b for _, b in maps) / len(maps)
    U, sv, _ = np.linalg.svd(P)
    k = int(np.sum(sv > 0.5))  # a projection's singular values on its range are >= 1
    if k == n:
        return None
    B = U[:, :k]
    _, _, piv = scipy.linalg.qr(B.T, pivoting=True)
    free = np.sort(piv[:k])
    T = B @ np.linalg.inv(B[free])
    T[np.abs(T) < DEFAULT.roundoff] = 0.0
    T[free] = np.eye(k)
    c = p - T @ p[free]
    c[np.abs(c) < DEFAULT.roundoff] = 0.0
    names = tuple(sorted({s.transform for s in syms}, key=TRANSFORMS.index))
    return Reduction(names, tuple(int(i) for i in free), tuple(tuple(float(a) for a in row) for row in T),
                     tuple(float(x) for x in c))
