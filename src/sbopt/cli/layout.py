"""``sbopt layout``: the global layout search (grid LP) and the drawing of its mechanism.

``add_parser(subparsers)`` registers the command; ``run(args)`` returns the JSON-ready
dictionary. Every bad input raises :class:`sbopt.errors.InputError` naming the field and
its range; a grid whose LP would not fit in memory is refused before it is built.

Examples
--------
>>> import argparse
>>> parser = argparse.ArgumentParser(prog="sbopt")
>>> _ = add_parser(parser.add_subparsers(dest="command"))
>>> args = parser.parse_args(["layout", "--aspect", "1", "--mu", "0.3", "--nodes", "2", "2"])
>>> out = args.func(args)
>>> round(out["stress_ratio"], 6), len(out["bands"]), out["lp"]["solver"]
(1.857143, 1, 'HIGHS')
"""

from __future__ import annotations

import logging
import math

from sbopt.cli.validate import add_figure_args, integer, number, write_figure
from sbopt.errors import InputError
from sbopt.resources import check_memory

__all__ = ["add_parser", "run", "estimate_memory"]

log = logging.getLogger("sbopt")


def add_parser(subparsers) -> None:
    """Register ``layout`` on an ``argparse`` subparsers object."""
    p = subparsers.add_parser(
        "layout",
        help="global layout search: least-dissipation mechanism over all bands between grid nodes (LP)",
        description="Discontinuity-layout-style LP over all bands joining nodes of an NX x NY grid.",
    )
    p.add_argument("--aspect", type=number("--aspect", low=0, strict_low=True), required=True,
                   help="tan(beta) = Ly / Lx, > 0")
    p.add_argument("--mu", type=number("--mu", low=0), required=True, help="bulk friction coefficient, >= 0")
    p.add_argument("--wall-friction", type=number("--wall-friction", low=0), default=0.0,
                   help="wall friction mu_w, >= 0 (default 0)")
    p.add_argument("--nodes", type=integer("--nodes", low=2, high=401), nargs=2, metavar=("NX", "NY"), required=True,
                   help="grid nodes per side, 2..401 (and within --max-memory)")
    p.add_argument("--max-rounds", type=integer("--max-rounds", low=1), default=50,
                   help="member-adding rounds, >= 1 (default 50)")
    p.add_argument("--full", action="store_true", help="solve over the full candidate set (no member adding)")
    p.add_argument("--solver", choices=("HIGHS", "CLARABEL"), default="HIGHS", help="LP solver (default HIGHS)")
    add_figure_args(p, "the mechanism's figure (layout.FORMAT)")
    p.set_defaults(func=run)
    return p


def _finite(name: str, value, low: float, strict: bool) -> float:
    if value is None or not isinstance(value, (int, float)) or not math.isfinite(value) or (
        value <= low if strict else value < low
    ):
        rel = ">" if strict else ">="
        raise InputError(f"{name} must be a finite number {rel} {low:g}, got {value!r}")
    return float(value)


def run(args) -> dict:
    """Run the layout search for parsed ``args`` and return the JSON dictionary."""
    from sbopt.scene import Scene

    aspect = _finite("--aspect", args.aspect, 0.0, True)
    mu = _finite("--mu", args.mu, 0.0, False)
    mu_w = _finite("--wall-friction", getattr(args, "wall_friction", 0.0), 0.0, False)
    nodes = list(args.nodes) if args.nodes is not None else []
    if len(nodes) != 2 or any(not isinstance(n, int) or n < 2 or n > 401 for n in nodes):
        raise InputError(f"--nodes must be two integers NX NY in [2, 401], got {args.nodes!r}")
    rounds = getattr(args, "max_rounds", 50)
    if not isinstance(rounds, int) or rounds < 1:
        raise InputError(f"--max-rounds must be an integer >= 1, got {rounds!r}")
    scene = Scene.from_aspect(aspect, mu, wall_friction=mu_w)
    check_memory(estimate_memory(tuple(nodes), bool(getattr(args, "full", False))),
                 f"layout --nodes {nodes[0]} {nodes[1]}", "use fewer --nodes")
    # the layout modules (cvxpy, about 2 s to import) only now: bad input and a refused size answer at once
    from sbopt.layout.lp import LayoutInfeasibleError
    from sbopt.layout.search import layout_search

    try:
        result = layout_search(scene, tuple(nodes), full=bool(getattr(args, "full", False)),
                               max_rounds=rounds, solver=getattr(args, "solver", "HIGHS"))
    except LayoutInfeasibleError as exc:  # a valid scene without a solution is a result, not an error
        log.info("layout: infeasible: %s", exc)
        return {"outcome": "infeasible", "reason": str(exc), "stress_ratio": None, "dissipation": None,
                "bands": [], "scene": scene.to_dict(), "nodes": list(nodes)}
    out = {"outcome": "ok", **result.to_dict(), "scene": scene.to_dict()}
    if getattr(args, "out", None):
        from sbopt.plot import plot_layout

        out["figures"] = [write_figure(plot_layout(result, scene), args, "layout")]
    return out


def estimate_memory(nodes: tuple[int, int], full: bool) -> float:
    """Bytes the layout search needs, from the number of candidate bands (counted, not built).

    Measured peak resident memory on 11x11 to 31x31 grids at tan(beta) = 1 (2026-12-15):
    about 160 MB of interpreter and libraries, plus about 330 bytes per candidate with
    member adding (the candidate arrays and the pricing) and 3.9 kB per candidate with
    ``--full`` (the cvxpy problem over all of them). The estimate rounds these up to
    400 bytes and 4 kB.
    """
    from sbopt.layout.grid import Grid

    n = Grid.from_box(1.0, 1.0, nodes[0], nodes[1]).n_candidates()
    return 200e6 + n * (4000.0 if full else 400.0)
