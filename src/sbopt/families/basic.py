"""The diagonal, the X and the mirror combination of a family."""

from __future__ import annotations

from sbopt.families.base import Family

__all__ = ["diagonal", "x_pattern", "mirrored"]


def diagonal(rising: bool = True) -> Family:
    """One band from corner to corner (no parameters)."""
    if rising:
        build = lambda th, Lx, Ly: [[(0.0, 0.0), (Lx, Ly)]]  # noqa: E731
    else:
        build = lambda th, Lx, Ly: [[(0.0, Ly), (Lx, 0.0)]]  # noqa: E731
    return Family("diagonal" if rising else "diagonal (falling)", "diagonal", (), (), (), (), build,
                  meta=(("rising", rising),))


def x_pattern() -> Family:
    """Both diagonals (no parameters)."""
    return Family("X", "x", (), (), (), (), lambda th, Lx, Ly: [[(0.0, 0.0), (Lx, Ly)], [(0.0, Ly), (Lx, 0.0)]])


def mirrored(family: Family) -> Family:
    """A pattern together with its mirror image about ``x = Lx / 2`` (same parameters)."""

    def build(th, Lx, Ly):
        bands = family.build(th, Lx, Ly)
        return bands + [[(Lx - x, y) for x, y in band] for band in bands]

    return Family(
        f"{family.name} + mirror", "mirrored", family.param_names, family.lower, family.upper,
        family.theta0, build, family.constraints, (("base", family),),
    )
