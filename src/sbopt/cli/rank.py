"""``sbopt rank --aspect T --mu M``: every family of one scene, ranked by the dissipation.

All of the rank command lives here (its flags and its run), so that it can grow in one place.
"""

from __future__ import annotations

from sbopt.cli.validate import family_limits, integer, number, progress_enabled

__all__ = ["add_parser", "run", "scene_from_args"]


def add_parser(sub):
    r = sub.add_parser("rank", help="rank the optimal configurations of every family for one scene")
    r.add_argument("--aspect", type=number("--aspect", low=0, strict_low=True), required=True,
                   help="tan(beta) = Ly / Lx (> 0)")
    r.add_argument("--mu", type=number("--mu", low=0), required=True, help="bulk friction coefficient (>= 0)")
    r.add_argument("--wall-friction", type=number("--wall-friction", low=0), default=0.0,
                   help="wall friction mu_w (>= 0, default 0)")
    r.add_argument("--max-cells", type=integer("--max-cells", low=0), default=4,
                   help="lattices q x r with q, r <= N (default 4; the largest allowed is checked before any work)")
    r.add_argument("--max-reflections", type=integer("--max-reflections", low=0), default=3,
                   help="reflecting paths with up to K reflections, i.e. vertices on walls (default 3)")
    r.add_argument("--space", choices=("paper", "branched"), default="paper",
                   help="the layouts searched: the paper's class (default), or also the branched templates and "
                        "the layout LP's polished grid mechanism (docs/frictional-optimum.md)")
    r.add_argument("--grid", type=grid_nodes, default=None,
                   help="grid nodes per side of the layout-LP candidate, 0 or 2..41 (default 11 with --space "
                        "branched, 0 = none with --space paper; there it is a global check only)")
    r.add_argument("--top", type=integer("--top", low=1), default=None, help="print only the best N configurations")
    r.add_argument("--workers", type=integer("--workers", low=1), default=None,
                   help="processes, >= 1 (default: all cores; 1: serial)")
    r.add_argument("--retries", type=integer("--retries", low=0), default=2,
                   help="further starts for a family whose NLP fails (default 2), seeded random ones; a mirror "
                        "pair whose base pattern is solved starts at the base's optimum instead, then at its default "
                        "start, then at these but the last")
    r.add_argument("--seed", type=integer("--seed", low=0), default=0, help="seed of those starts (default 0)")
    r.add_argument("--no-cache", action="store_true",
                   help="neither read nor write the cache of compiled NLPs and family outcomes")
    r.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    r.set_defaults(func=run)
    return r


def grid_nodes(text: str) -> int:
    """``--grid``: 0 (none) or 2..41 grid nodes per side (the message is the library's, with the flag)."""
    from sbopt.search.grid import MAX_GRID

    try:
        n = int(text)
    except ValueError:
        n = None
    if n is None or not (n == 0 or 2 <= n <= MAX_GRID):
        import argparse

        raise argparse.ArgumentTypeError(f"--grid must be 0 (none) or an integer in 2..{MAX_GRID}, got {text!r}")
    return n


def scene_from_args(args):
    from sbopt.scene import Scene

    return Scene.from_aspect(args.aspect, mu=args.mu, wall_friction=args.wall_friction)


def run(args) -> dict:
    from sbopt.ranking import rank
    from sbopt.resources import check_memory
    from sbopt.search.generate import estimate_memory
    from sbopt.search.run import default_workers

    family_limits(args.max_cells, args.max_reflections)
    workers = default_workers() if args.workers is None else args.workers
    grid = (11 if args.space == "branched" else 0) if args.grid is None else args.grid
    need = estimate_memory(args.max_cells, workers)
    what = f"rank --max-cells {args.max_cells} with {workers} process(es)"
    if grid:
        from sbopt.cli.layout import estimate_memory as layout_memory

        # the grid candidate's LP runs in this process, on top of its share
        need += layout_memory((grid, grid), full=False)
        what += f" and the {grid} x {grid} grid layout"
    check_memory(need, what, "lower --max-cells, --workers or --grid")
    if args.no_cache:
        from sbopt.nlp import cache

        cache.disable()
    r = rank(scene_from_args(args), max_cells=args.max_cells, max_reflections=args.max_reflections,
             progress=progress_enabled(args), workers=args.workers, retries=args.retries, seed=args.seed,
             space=args.space, grid=args.grid)
    out = r.to_dict(top=args.top)
    if args.top is not None:  # members point only at configurations that are printed
        for c in out["classes"]:
            c["members_total"] = len(c["members"])
            c["members"] = [m for m in c["members"] if m < args.top]
    return {"outcome": "ok" if r.configurations else "not realizable", **out}
