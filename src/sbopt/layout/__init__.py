"""Global layout search: the least-dissipation mechanism over all bands between grid nodes.

A discontinuity-layout-optimisation style linear program (Smith and Gilbert, 2007)
solved with cvxpy; the derivation is in ``docs/layout-lp.md``.

The names below are loaded on first use (PEP 562): ``sbopt.layout.grid`` (the grid and its
candidate count, which the command's memory estimate needs) imports without cvxpy, whose import
takes about 2 s; ``sbopt.layout.lp`` and ``sbopt.layout.search`` bring it in.
"""

import importlib

_HOME = {
    "Grid": "grid",
    "LayoutInputError": "grid",
    "LayoutInfeasibleError": "lp",
    "Band": "search",
    "LayoutResult": "search",
    "Round": "search",
    "WallSlip": "search",
    "energy_stress_ratio": "search",
    "layout_search": "search",
}

__all__ = sorted(_HOME)


def __getattr__(name):
    if name in _HOME:
        return getattr(importlib.import_module(f"sbopt.layout.{_HOME[name]}"), name)
    raise AttributeError(f"module 'sbopt.layout' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
