"""Global layout search: the least-dissipation mechanism over all bands between grid nodes.

A discontinuity-layout-optimisation style linear program (Smith and Gilbert, 2007)
solved with cvxpy; the derivation is in ``docs/layout-lp.md``.
"""

from sbopt.layout.grid import Grid, LayoutInputError
from sbopt.layout.lp import LayoutInfeasibleError
from sbopt.layout.search import Band, LayoutResult, Round, WallSlip, energy_stress_ratio, layout_search

__all__ = [
    "Band",
    "Grid",
    "LayoutInfeasibleError",
    "LayoutInputError",
    "LayoutResult",
    "Round",
    "WallSlip",
    "energy_stress_ratio",
    "layout_search",
]
