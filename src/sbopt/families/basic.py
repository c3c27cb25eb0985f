"""The diagonal, the X and the mirror combination of a family."""

from __future__ import annotations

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


def mirrored(family: Family) -> Family:
    """A pattern together with its mirror image about ``x = Lx / 2`` (same parameters).

    It is symmetric under ``mirror_x`` at every ``theta`` and inherits the base's symmetries
    (the box group is commutative, so a base symmetry maps the mirror image too).
    """

    def build(th, Lx, Ly):
        bands = family.build(th, Lx, Ly)
        return bands + [[(Lx - x, y) for x, y in band] for band in bands]

    n = family.n_params
    own = Symmetry("mirror_x", tuple(map(tuple, np.eye(n))), (0.0,) * n)
    return Family(
        f"{family.name} + mirror", "mirrored", family.param_names, family.lower, family.upper,
        family.theta0, build, family.constraints, (("base", family),), symmetries=(own,) + tuple(family.symmetries),
    )
