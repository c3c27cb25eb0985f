"""``sbopt catalogue SCENE.toml --aspect-range A:B:N --out DIR``: a sweep of rankings."""

from __future__ import annotations

import numpy as np

from sbopt.cli.rank import grid_nodes
from sbopt.cli.validate import family_limits, input_file, integer, output_dir, progress_enabled, write_figure
from sbopt.errors import InputError

__all__ = ["add_parser", "run"]


def add_parser(sub):
    c = sub.add_parser("catalogue", help="a sweep of rankings over aspect ratios (and mu, mu_w): JSON, CSV, figures")
    c.add_argument("scene", help="scene TOML (models/scenes/...)")
    c.add_argument("--aspect-range", required=True, help="A:B:N, N aspect ratios tan(beta) > 0 from A to B")
    c.add_argument("--mu-range", help="A:B:N (default: the scene's mu)")
    c.add_argument("--wall-friction-range", help="A:B:N (default: the scene's mu_w)")
    c.add_argument("--out", required=True, help="output directory (checked before the sweep starts)")
    c.add_argument("--format", dest="figure_format", choices=("png", "pdf", "svg"), default="png",
                   help="file format of the figures (default png)")
    c.add_argument("--no-figures", action="store_true", help="write only catalogue.json and summary.csv")
    c.add_argument("--max-cells", type=integer("--max-cells", low=0), default=3,
                   help="lattices q x r with q, r <= N in every ranking (default 3)")
    c.add_argument("--max-reflections", type=integer("--max-reflections", low=0), default=2,
                   help="reflecting paths with up to K reflections in every ranking (default 2)")
    c.add_argument("--space", choices=("paper", "branched"), default="paper",
                   help="the layouts searched at each point (see 'sbopt rank --space'; default paper)")
    c.add_argument("--grid", type=grid_nodes, default=None,
                   help="grid nodes per side of the layout-LP candidate (see 'sbopt rank --grid')")
    c.add_argument("--workers", type=integer("--workers", low=1), default=None,
                   help="local processes, >= 1 (default: all cores; 1: serial)")
    c.add_argument("--scheduler", default=None, help="address of a Dask distributed scheduler")
    c.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    c.add_argument("--no-cache", action="store_true",
                   help="neither read nor write the cache of compiled NLPs and family outcomes")
    c.set_defaults(func=run)
    return c


def _figures(cat, args) -> dict:
    """The catalogue's figures: best class per (mu, mu_w), the class curves, and the middle scene's optimum."""
    from sbopt.catalogue import rebuild
    from sbopt.plot import plot_class_dissipation, plot_configuration, plot_stress_ratio_curve

    files = {"stress_ratio": write_figure(plot_stress_ratio_curve(cat), args, "stress_ratio"),
             "classes": write_figure(plot_class_dissipation(cat), args, "dissipation_classes")}
    r0 = cat.rankings[len(cat.rankings) // 2]
    if r0.configurations:
        c0 = r0.configurations[0]
        files["optimum"] = write_figure(plot_configuration(rebuild(c0, r0.scene), r0.scene, title=c0.label), args,
                                        "optimum")
    return files


#: The flags of the three ranges a sweep multiplies.
RANGES = (("aspect_range", "--aspect-range"), ("mu_range", "--mu-range"), ("wall_friction_range", "--wall-friction-range"))


def _count(n: int) -> str:
    return str(n) if n < 10**9 else f"{n:.3g}"


def check_size(args) -> None:
    """Refuse (exit 2) a sweep whose peak memory (:func:`sbopt.catalogue.estimate_memory`) exceeds the limit:
    counted from the flags (scenes x families, local processes) before anything is built."""
    from sbopt.catalogue import estimate_memory, processes, range_size
    from sbopt.resources import check_memory

    n_fam = family_limits(args.max_cells, args.max_reflections)
    n = 1
    for attr, flag in RANGES:
        text = getattr(args, attr)
        n *= range_size(text, flag) if text else 1
    procs = processes(args.workers, args.scheduler, n)
    check_memory(estimate_memory(n, n_fam, args.max_cells, args.workers, args.scheduler),
                 f"catalogue of {_count(n)} scene(s) x {n_fam} families ({_count(n * n_fam)} family solves) with {procs} local "
                 "process(es)", "use fewer points in --aspect-range, --mu-range and --wall-friction-range, a lower "
                 "--max-cells, or fewer --workers")


def run(args) -> dict:
    from sbopt.catalogue import parse_range, sweep, write_catalogue
    from sbopt.scene import Scene

    base = Scene.from_toml(input_file(args.scene, "SCENE"))
    check_size(args)  # before the ranges are made: --aspect-range 1:2:1e12 is refused, not allocated
    aspects = parse_range(args.aspect_range, "--aspect-range")
    if np.any(aspects <= 0):
        raise InputError(f"--aspect-range must be > 0, got {args.aspect_range}")
    mus = parse_range(args.mu_range, "--mu-range") if args.mu_range else None
    mws = parse_range(args.wall_friction_range, "--wall-friction-range") if args.wall_friction_range else None
    out = output_dir(args.out)  # before the sweep: no work thrown away on an unwritable --out
    if getattr(args, "no_cache", False):
        from sbopt.nlp import cache

        cache.disable()
    cat = sweep(base, aspects, mus, mws, max_cells=args.max_cells, max_reflections=args.max_reflections,
                workers=args.workers, scheduler=args.scheduler, progress=progress_enabled(args),
                space=args.space, grid=args.grid)
    paths = write_catalogue(cat, out, figures=False)
    if not args.no_figures:
        paths.update(_figures(cat, args))
    best = [{"aspect": r.scene.box.aspect, "mu": r.scene.mu, "wall_friction": r.scene.wall_friction,
             "optimum": r.optimum} for r in cat.rankings]
    return {"outcome": "ok", "files": {k: str(v) for k, v in paths.items()}, "scenes": len(cat.rankings), "optima": best}
