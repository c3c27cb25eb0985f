"""Layouts built by hand for the tests, from the paper's descriptions (not from sbopt code).

Vertices come from arithmetic (cell widths Lx / q and so on), not from exact
literals, as the conventions ask, so the arrangement's snapping is exercised.
"""

from __future__ import annotations


def diagonal(Lx, Ly, rising=True):
    return [[(0.0, 0.0), (Lx, Ly)]] if rising else [[(0.0, Ly), (Lx, 0.0)]]


def x_pattern(Lx, Ly):
    return [[(0.0, 0.0), (Lx, Ly)], [(0.0, Ly), (Lx, 0.0)]]


def cell(x0, y0, w, h, a, mirror_x=False, mirror_y=False):
    """The elementary cell of the paper in the rectangle [x0, x0+w] x [y0, y0+h]: the parallelogram
    with sides parallel to the cell's diagonals touching its bottom at the fraction ``a``."""
    pts = [(a, 0.0), (1.0, 1.0 - a), (1.0 - a, 1.0), (0.0, a)]
    if mirror_x:
        pts = [(1.0 - u, v) for u, v in pts]
    if mirror_y:
        pts = [(u, 1.0 - v) for u, v in pts]
    poly = [(x0 + u * w, y0 + v * h) for u, v in pts]
    return poly + [poly[0]]


def lattice(Lx, Ly, q, r, a=0.5):
    """q x r elementary cells, neighbours mirrored so that the reflection points match."""
    w, h = Lx / q, Ly / r
    return [cell(i * w, j * h, w, h, a, mirror_x=bool(i % 2), mirror_y=bool(j % 2)) for i in range(q) for j in range(r)]
