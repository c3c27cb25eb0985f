"""The ``sbopt`` command line: a thin layer over the library, JSON on stdout.

Bad input (a missing file, bad JSON, a missing or invalid field, an invalid layout)
prints one line on stderr naming the problem and exits with code 2, no traceback. Valid
input that the numerics cannot finish (e.g. more slip-sign mechanisms than the cap)
prints one line ``sbopt: failed: ...`` and exits with code 1.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from sbopt.errors import InputError

__all__ = ["main", "build_parser"]


def _finite(name: str):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name} must be finite, got {text!r}")
        return v

    return parse


def _read_json(path: str) -> Any:
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such file")
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno} column {exc.colno})") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None


def cmd_theory(args) -> dict:
    from sbopt import theory

    if (args.mu is None) == (args.stress_ratio is None):
        raise InputError("theory: give exactly one of --mu or --stress-ratio")
    mu = args.mu if args.mu is not None else theory.mu_from_stress_ratio(args.stress_ratio)
    return {
        "mu": float(mu),
        "phi_deg": math.degrees(theory.phi(mu)),
        "alpha_mc_deg": math.degrees(theory.alpha_mc(mu)),
        "stress_ratio": float(theory.stress_ratio_min(mu)),
    }


def load_layout(path: str):
    """Read ``{"scene": {...}, "bands": [...]}`` into ``(Scene, bands)``."""
    from sbopt.scene import Scene

    data = _read_json(path)
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected an object with 'scene' and 'bands'")
    for key in ("scene", "bands"):
        if key not in data:
            raise InputError(f"{path}: missing field '{key}'")
    return Scene.from_dict(data["scene"]), data["bands"]


def cmd_evaluate(args) -> dict:
    from sbopt.configuration import Configuration
    from sbopt.evaluate import evaluate

    scene, bands = load_layout(args.file)
    config = Configuration.from_bands(scene.box, bands)
    ev = evaluate(scene, config)
    out = {"scene": scene.to_dict()}
    out.update(ev.to_dict(config))
    return out


def cmd_optimize(args) -> dict:
    from sbopt.families.custom import free_vertex_family
    from sbopt.nlp import FamilySolver

    scene, bands = load_layout(args.file)
    fam = free_vertex_family(bands, scene.box)
    res = FamilySolver(fam, symmetry=args.symmetry).solve(scene, multistart=args.multistart, seed=args.seed)
    out = {"scene": scene.to_dict()}
    if res.check is not None and res.configuration is not None:
        out.update(res.check.to_dict(res.configuration))
    out["bands"] = [[list(p) for p in band] for band in fam.bands(res.theta, scene.box)]
    out["solver"] = res.to_dict()
    return out


def _scene_from_args(args):
    from sbopt.scene import Scene

    return Scene.from_aspect(args.aspect, mu=args.mu, wall_friction=args.wall_friction)


def cmd_rank(args) -> dict:
    from sbopt.ranking import rank
    from sbopt.search.generate import MAX_CELLS, MAX_REFLECTIONS, check_size

    for name in ("max_cells", "max_reflections", "top", "workers", "retries"):
        v = getattr(args, name)
        low = 1 if name in ("top", "workers") else 0
        if v is not None and v < low:
            raise InputError(f"--{name.replace('_', '-')} must be >= {low}, got {v}")
    if args.max_cells > MAX_CELLS:
        raise InputError(f"--max-cells must be <= {MAX_CELLS}, got {args.max_cells}")
    if args.max_reflections > MAX_REFLECTIONS:
        raise InputError(f"--max-reflections must be <= {MAX_REFLECTIONS}, got {args.max_reflections}")
    check_size(args.max_cells, args.max_reflections)
    if args.no_cache:
        from sbopt.nlp import cache

        cache.disable()
    r = rank(_scene_from_args(args), max_cells=args.max_cells, max_reflections=args.max_reflections,
             progress=sys.stderr.isatty() and not args.no_progress, workers=args.workers, retries=args.retries,
             seed=args.seed)
    return r.to_dict(top=args.top)


def cmd_catalogue(args) -> dict:
    from sbopt.catalogue import parse_range, sweep, write_catalogue
    from sbopt.scene import Scene

    p = Path(args.scene)
    if not p.is_file():
        raise InputError(f"{args.scene}: no such file")
    base = Scene.from_toml(p)
    aspects = parse_range(args.aspect_range, "--aspect-range")
    if np.any(aspects <= 0):
        raise InputError(f"--aspect-range must be > 0, got {args.aspect_range}")
    mus = parse_range(args.mu_range, "--mu-range") if args.mu_range else None
    mws = parse_range(args.wall_friction_range, "--wall-friction-range") if args.wall_friction_range else None
    cat = sweep(base, aspects, mus, mws, max_cells=args.max_cells, max_reflections=args.max_reflections,
                workers=args.workers, scheduler=args.scheduler, progress=sys.stderr.isatty())
    paths = write_catalogue(cat, args.out)
    best = [{"aspect": r.scene.box.aspect, "mu": r.scene.mu, "wall_friction": r.scene.wall_friction,
             "optimum": r.optimum} for r in cat.rankings]
    return {"files": {k: str(v) for k, v in paths.items()}, "scenes": len(cat.rankings), "optima": best}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sbopt", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    t = sub.add_parser("theory", help="closed forms: phi, alpha_MC and the optimal stress ratio")
    t.add_argument("--mu", type=_finite("--mu"), help="effective bulk friction (>= 0)")
    t.add_argument("--stress-ratio", type=_finite("--stress-ratio"), help="measured constant stress ratio (>= 1)")
    t.set_defaults(func=cmd_theory)

    e = sub.add_parser("evaluate", help="evaluate a band layout (JSON file with 'scene' and 'bands')")
    e.add_argument("file")
    e.set_defaults(func=cmd_evaluate)

    o = sub.add_parser("optimize", help="minimise the dissipation over the free vertices of a layout (CasADi/IPOPT)")
    o.add_argument("file", help="like 'evaluate'; a vertex may be {\"wall\": ..., \"at\": c, \"free\": true}")
    o.add_argument("--multistart", type=int, default=0, help="extra random starts (default 0)")
    o.add_argument("--seed", type=int, default=0, help="seed of the random starts (and of the symmetry check)")
    o.add_argument("--symmetry", choices=["auto", "require", "off"], default="auto",
                   help="a symmetric start is solved on the fixed points of its symmetries, then checked from a "
                        "perturbed start (auto, default); without the check (require); never reduced (off)")
    o.set_defaults(func=cmd_optimize)

    r = sub.add_parser("rank", help="rank the optimal configurations of every family for one scene")
    r.add_argument("--aspect", type=_finite("--aspect"), required=True, help="tan(beta) = Ly / Lx (> 0)")
    r.add_argument("--mu", type=_finite("--mu"), required=True)
    r.add_argument("--wall-friction", type=_finite("--wall-friction"), default=0.0)
    r.add_argument("--max-cells", type=int, default=4, help="lattices q x r with q, r <= N (default 4)")
    r.add_argument("--max-reflections", type=int, default=3,
                   help="reflecting paths with up to K reflections, i.e. vertices on walls (default 3)")
    r.add_argument("--top", type=int, default=None, help="print only the best N configurations")
    r.add_argument("--workers", type=int, default=None, help="processes (default: all cores; 1: serial)")
    r.add_argument("--retries", type=int, default=2,
                   help="further seeded starts for a family whose NLP fails (default 2)")
    r.add_argument("--seed", type=int, default=0, help="seed of those starts (default 0)")
    r.add_argument("--no-cache", action="store_true", help="neither read nor write the compiled-NLP cache")
    r.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    r.set_defaults(func=cmd_rank)

    c = sub.add_parser("catalogue", help="a sweep of rankings over aspect ratios (and mu, mu_w): JSON, CSV, figures")
    c.add_argument("scene", help="scene TOML (models/scenes/...)")
    c.add_argument("--aspect-range", required=True, help="A:B:N")
    c.add_argument("--mu-range", help="A:B:N (default: the scene's mu)")
    c.add_argument("--wall-friction-range", help="A:B:N (default: the scene's mu_w)")
    c.add_argument("--out", required=True, help="output directory")
    c.add_argument("--max-cells", type=int, default=3)
    c.add_argument("--max-reflections", type=int, default=2)
    c.add_argument("--workers", type=int, default=None, help="local processes (default: all cores; 1: serial)")
    c.add_argument("--scheduler", default=None, help="address of a Dask distributed scheduler")
    c.set_defaults(func=cmd_catalogue)

    from sbopt.layout.command import add_parser as add_layout

    add_layout(sub)
    from sbopt.detection.command import add_parser as add_detect

    add_detect(sub)
    from sbopt.fitting_command import add_parser as add_fit

    add_fit(sub)
    from sbopt.dem.command import add_parsers as add_dem

    add_dem(sub)
    return p




def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()

    def fail(message: str) -> None:
        print(f"sbopt: error: {message}", file=sys.stderr)
        raise SystemExit(2)

    parser.error = fail  # one line, exit 2
    for action in parser._subparsers._group_actions:  # type: ignore[union-attr]
        for sp in action.choices.values():
            sp.error = fail
    args = parser.parse_args(argv)
    try:
        result = args.func(args)
    except InputError as exc:
        fail(str(exc))
    except (OSError, ValueError) as exc:
        fail(f"{type(exc).__name__}: {exc}")
    except RuntimeError as exc:  # valid input the numerics could not finish (e.g. the mechanism cap)
        print(f"sbopt: failed: {exc}", file=sys.stderr)
        return 1
    if isinstance(result, dict) and "_text" in result:  # a --summary table (sbopt compare)
        print(result["_text"])
        return 0
    json.dump(result, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
