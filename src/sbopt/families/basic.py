"""The diagonal, the X and the mirror combination of a family."""

from __future__ import annotations

import zlib

import numpy as np

from sbopt.families.base import Family
from sbopt.families.symmetry import Symmetry

__all__ = ["diagonal", "x_pattern", "mirrored"]


def diagonal(rising: bool = True) -> Family:
    """One band from corner to corner (no parameters; symmetric under the half turn)."""
    if rising:
        build = lambda th, Lx, Ly: [[(0.0, 0.0), (Lx, Ly)]]  # noqa: E731
    else:
        build = lambda th, Lx, Ly: [[(0.0, Ly), (Lx, 0.0)]]  # noqa: E731
    return Family("diagonal" if rising else "diagonal (falling)", "diagonal", (), (), (), (), build,
                  meta=(("rising", rising),), symmetries=(Symmetry("half_turn", (), ()),))


def x_pattern() -> Family:
    """Both diagonals (no parameters; symmetric under the whole box group)."""
    return Family("X", "x", (), (), (), (), lambda th, Lx, Ly: [[(0.0, 0.0), (Lx, Ly)], [(0.0, Ly), (Lx, 0.0)]],
                  symmetries=tuple(Symmetry(g, (), ()) for g in ("mirror_x", "mirror_y", "half_turn")))


def coincides_with_mirror(family: Family, theta) -> bool:
    """Does a segment of the pattern at ``theta`` coincide with a segment of its mirror image?"""
    bands = family.build(list(theta), 1.0, 1.0)
    segs = set()
    for band in bands:
        for p, q in zip(band[:-1], band[1:]):
            segs.add(frozenset((tuple(np.round(p, 9)), tuple(np.round(q, 9)))))
    for band in bands:
        for p, q in zip(band[:-1], band[1:]):
            img = frozenset(((round(1.0 - float(p[0]), 9), round(float(p[1]), 9)),
                             (round(1.0 - float(q[0]), 9), round(float(q[1]), 9))))
            if img in segs:
                return True
    return False


def _distinct_start(family: Family) -> np.ndarray:
    theta0 = np.asarray(family.theta0, float)

    def candidates():  # drawn only as far as needed (the same draws, in the same order)
        yield theta0
        yield np.clip(0.8 * theta0, family.lower, family.upper)
        rng = np.random.default_rng(zlib.crc32(family.name.encode()))
        for _ in range(20):
            yield family.random_theta(rng)

    for th in candidates():
        if not coincides_with_mirror(family, th):
            return th
    return theta0  # the screen then reports that the start makes no layout


def mirrored(family: Family) -> Family:
    """A pattern together with its mirror image about ``x = Lx / 2`` (same parameters).

    It is symmetric under ``mirror_x`` at every ``theta`` and inherits the base's symmetries
    (the box group is commutative, so a base symmetry maps the mirror image too).

    When a segment of the pattern coincides with a segment of its image at the base's start
    (the Lambda path at ``t = 1/2`` is its own image), the two make no layout there; the start is
    then moved: every parameter scaled by 0.8 (which keeps the vertices' order on each wall), else
    a random point of the family drawn with a seed fixed by its name, until no segment coincides.
    The Lambda and its image get their apexes at 0.4 and 0.6:

    >>> from sbopt.families import path_family
    >>> mirrored(path_family(("top",), "BL", "BR")).theta0
    (0.4,)
    """

    def build(th, Lx, Ly):
        bands = family.build(th, Lx, Ly)
        return bands + [[(Lx - x, y) for x, y in band] for band in bands]

    n = family.n_params
    own = Symmetry("mirror_x", tuple(map(tuple, np.eye(n))), (0.0,) * n)
    theta0 = _distinct_start(family)
    return Family(
        f"{family.name} + mirror", "mirrored", family.param_names, family.lower, family.upper,
        tuple(float(t) for t in theta0), build, family.constraints, (("base", family),),
        symmetries=(own,) + tuple(family.symmetries),
    )
