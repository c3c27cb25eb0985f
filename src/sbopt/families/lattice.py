"""q x r lattices of elementary cells with free cell widths, heights and offset.

Cell ``(i, j)`` occupies ``[X_i, X_{i+1}] x [Y_j, Y_{j+1}]``; it holds the paper's
elementary cell, the parallelogram touching its bottom at the fraction ``a`` with
sides parallel to the cell's diagonals; neighbouring cells are mirror images so
that their reflection points match. Widths and heights are free (fractions of
``Lx`` and ``Ly`` that sum to one); the uniform lattice is one point of the family.
Whether non-uniform cells are admissible is for the kinematics to say (the bands
kink at the cell boundaries unless neighbouring cells have the same shape).
"""

from __future__ import annotations

from sbopt.families.base import CORNER_MARGIN, Family
from sbopt.families.symmetry import lattice_symmetries

__all__ = ["lattice"]


def _cuts(fracs, n, L):
    xs = [0.0 * L]
    acc = 0.0
    for f in fracs:
        acc = acc + f
        xs.append(acc * L)
    xs.append(L + 0.0 * acc)
    return xs


def lattice(q: int, r: int, margin: float = CORNER_MARGIN) -> Family:
    """The q x r lattice family: parameters ``w1..w{q-1}``, ``h1..h{r-1}`` (fractions) and ``a``.

    Examples
    --------
    >>> from sbopt.scene import Box
    >>> fam = lattice(2, 1)
    >>> fam.param_names
    ('w1', 'a')
    >>> len(fam.configuration(fam.theta0, Box(2.0, 1.0)).domains)  # 2 diamonds, 2 half, 4 corners
    8
    """
    if int(q) != q or int(r) != r or q < 1 or r < 1:
        raise ValueError(f"lattice: q and r must be integers >= 1, got {q!r}, {r!r}")
    names = tuple(f"w{i + 1}" for i in range(q - 1)) + tuple(f"h{j + 1}" for j in range(r - 1)) + ("a",)
    lower = (margin,) * (q + r - 2) + (margin,)
    upper = (1.0,) * (q + r - 2) + (1.0 - margin,)
    theta0 = (1.0 / q,) * (q - 1) + (1.0 / r,) * (r - 1) + (0.5,)

    def build(th, Lx, Ly):
        X = _cuts(th[: q - 1], q, Lx)
        Y = _cuts(th[q - 1 : q + r - 2], r, Ly)
        a = th[-1]
        bands = []
        for i in range(q):
            for j in range(r):
                pts = [(a, 0.0), (1.0, 1.0 - a), (1.0 - a, 1.0), (0.0, a)]
                if i % 2:
                    pts = [(1.0 - u, v) for u, v in pts]
                if j % 2:
                    pts = [(u, 1.0 - v) for u, v in pts]
                w, h = X[i + 1] - X[i], Y[j + 1] - Y[j]
                poly = [(X[i] + u * w, Y[j] + v * h) for u, v in pts]
                bands.append(poly + [poly[0]])
        return bands

    def constraints(th):
        out = []
        if q > 1:
            out.append((1.0 - sum(th[: q - 1]), margin, 1.0))
        if r > 1:
            out.append((1.0 - sum(th[q - 1 : q + r - 2]), margin, 1.0))
        return out

    # the offset a slides every vertex along its segment: no slope depends on it
    meta = (("q", q), ("r", r), ("slope_free", (len(names) - 1,)))
    return Family(f"lattice {q}x{r}", "lattice", names, lower, upper, theta0, build, constraints, meta,
                  symmetries=lattice_symmetries(q, r))
