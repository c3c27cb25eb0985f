"""``sbopt simulate`` and ``sbopt compare``: argument parsing, the JSON and the ``--summary`` table.

``sbopt.cli.dem`` registers both with ``add_parsers(subparsers)``; each ``run_*`` returns the
JSON-able dict and raises :class:`sbopt.errors.InputError` on bad input (exit 2) and
``RuntimeError`` when valid input cannot be finished (exit 1).

``sbopt simulate`` with one aspect ratio and one seed writes one run directory ``--out``;
with several (``--aspect 0.5,1,2 --seeds 0:3``) it writes ``--out/a<T>_s<S>/`` for each,
serially, on ``--workers N`` local processes, or on the Dask cluster at ``--scheduler``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from sbopt.errors import InputError

__all__ = ["add_parsers", "run_simulate", "run_compare", "summary_table", "parse_list", "parse_seeds"]


def parse_list(text: str, name: str) -> list[float]:
    """``"0.5,1,2"`` into floats."""
    try:
        vals = [float(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{name} must be a number or a comma-separated list of numbers, got {text!r}") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise InputError(f"{name} must be finite numbers, got {text!r}")
    return vals


def parse_seeds(text: str) -> list[int]:
    """``"3"``, ``"0,4,7"`` or ``"A:B"`` (A to B-1) into seeds."""
    try:
        if ":" in text:
            a, b = (int(v) for v in text.split(":"))
            seeds = list(range(a, b))
        else:
            seeds = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(f"--seed must be an integer, a list I,J,K or a range A:B, got {text!r}") from None
    if not seeds or len(seeds) > 1000:
        raise InputError(f"--seed must give 1 to 1000 seeds, got {len(seeds)} from {text!r}")
    return seeds


def add_parsers(subparsers) -> None:
    s = subparsers.add_parser("simulate", help="run a 2D biaxial DEM test in LAMMPS (extra: pip install -e '.[dem]')",
                              description="Isotropic compaction, then shear at constant strain rate under a "
                                          "servo-controlled sigma_xx; writes a run directory (docs/dem-validation.md).")
    s.add_argument("--scene", help="scene TOML: [scene] aspect (height/width) and an optional [dem] table")
    s.add_argument("--particles", type=int, help="number of discs (50..20000; default 400)")
    s.add_argument("--aspect", help="initial aspect ratio Ly/Lx (0.2..5), or a list T1,T2,... (ensemble)")
    s.add_argument("--mu-micro", type=float, help="microscopic friction of the grains (default 0.3)")
    s.add_argument("--wall-friction-micro", type=float, help="microscopic wall friction (default 0: frictionless)")
    s.add_argument("--strain", type=float, help="true axial strain of the shearing stage (0.001..0.4; default 0.15)")
    s.add_argument("--strain-rate", type=float, help="axial strain rate (default 1e-3 = the inertial number)")
    s.add_argument("--kn", type=float, help="normal stiffness (default 1000)")
    s.add_argument("--damping", type=float, help="normal damping gamma_n (default 50)")
    s.add_argument("--seed", default="0", help="seed, a list I,J,K or a range A:B (ensemble); default 0")
    s.add_argument("--out", required=True, help="run directory (new), or the parent of an ensemble's directories")
    s.add_argument("--workers", type=int, default=1, help="local processes for an ensemble (default 1)")
    s.add_argument("--scheduler", default=None, help="address of a Dask distributed scheduler (ensemble)")
    s.add_argument("--max-hours", type=float, default=24.0, help="refuse an ensemble whose estimated CPU time "
                                                                    "exceeds this (default 24)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.set_defaults(func=run_simulate)

    c = subparsers.add_parser("compare", help="compare DEM runs with the theory: s, mu, alpha_MC, band angle, rank",
                              description="Steady-state stress ratio after the peak (documented rule), mu, "
                                          "alpha_MC, the detected band angle and the theory's prediction.")
    c.add_argument("runs", nargs="*", help="run directories written by sbopt simulate")
    c.add_argument("--walls", help="a user's wall table (whitespace, header line starting with '#')")
    c.add_argument("--dump", help="a user's LAMMPS text dump (optional with --walls)")
    c.add_argument("--columns", help="strain=NAME,sxx=NAME,syy=NAME[,step=,stage=,xl=,xh=,yl=,yh=]: header "
                                      "names or 1-based indices")
    c.add_argument("--stage", type=float, default=None, help="keep the rows of this stage (needs stage=NAME)")
    c.add_argument("--aspect", type=float, default=None, help="the sample's aspect ratio if the table has no walls")
    c.add_argument("--wall-friction", type=float, default=None, help="macroscopic wall friction for the prediction "
                                                                      "(default: from the fit, else 0)")
    c.add_argument("--block-strain", type=float, default=0.005, help="block length of the steady-state rule "
                                                                      "(axial strain, default 0.005)")
    c.add_argument("--kernel", type=float, default=1.5, help="detection kernel, mean diameters (default 1.5)")
    c.add_argument("--segment", type=float, default=10.0, help="detection segment, mean diameters (default 10, "
                                                                "at most 0.4 of the smaller box side)")
    c.add_argument("--no-detection", action="store_true", help="skip the band-angle detection")
    c.add_argument("--max-cells", type=int, default=3, help="rank: lattices up to N x N (default 3)")
    c.add_argument("--max-reflections", type=int, default=2, help="rank: reflecting paths up to K (default 2)")
    c.add_argument("--summary", action="store_true", help="print a table instead of the JSON")
    c.add_argument("--figure", default=None, help="write the figure (intensity map + prediction, s against strain)")
    c.set_defaults(func=run_compare)


# -- simulate -----------------------------------------------------------------------------------------------
def _sim_params(args):
    from sbopt.dem.params import SimParams, from_scene_file

    base = from_scene_file(args.scene) if args.scene else {}
    over = {"particles": args.particles, "mu_micro": args.mu_micro, "wall_friction_micro": args.wall_friction_micro,
            "strain": args.strain, "strain_rate": args.strain_rate, "kn": args.kn, "damping": args.damping}
    base.update({k: v for k, v in over.items() if v is not None})
    aspects = parse_list(args.aspect, "--aspect") if args.aspect else [base.get("aspect", 1.0)]
    seeds = parse_seeds(args.seed)
    return [SimParams(**{**base, "aspect": a, "seed": s}) for a in aspects for s in seeds]


def _one(params, out: str, progress: bool) -> dict:
    from sbopt.dem.driver import simulate

    return {"out": out, "parameters": params.to_dict(), "run": simulate(params, out, progress=progress)}


def _one_safe(params, out: str, progress: bool) -> dict:
    """One ensemble member; a failure is returned (and reported after all members ran), not raised."""
    try:
        return _one(params, out, progress)
    except (InputError, RuntimeError) as exc:
        return {"out": out, "parameters": params.to_dict(), "error": str(exc)}


def run_simulate(args) -> dict:
    from sbopt.dem.driver import require_lammps

    if args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    plist = _sim_params(args)  # validates every run before any starts
    work = sum(p.estimated_cpu_s for p in plist)
    if not (math.isfinite(args.max_hours) and args.max_hours > 0):
        raise InputError(f"--max-hours must be a finite number > 0, got {args.max_hours}")
    if work > args.max_hours * 3600:
        raise InputError(f"the {len(plist)} run(s) need about {work / 3600:.3g} CPU hours (estimate), more than "
                         f"--max-hours {args.max_hours:g}; use fewer particles, a smaller --strain or a larger "
                         "--strain-rate, or raise --max-hours")
    require_lammps()
    progress = not args.no_progress and sys.stderr.isatty()
    if len(plist) == 1:
        return _one(plist[0], args.out, progress)
    root = Path(args.out)
    outs = [str(root / f"a{p.aspect:g}_s{p.seed}") for p in plist]
    for o in outs:
        if Path(o).exists():
            raise InputError(f"--out: {o} exists (choose a new --out for the ensemble)")
    if args.scheduler:
        from dask.distributed import Client

        with Client(args.scheduler) as client:
            futs = client.map(_one_safe, plist, outs, [False] * len(plist), pure=False)
            results = client.gather(futs)
    elif args.workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=args.workers) as ex:
            results = list(ex.map(_one_safe, plist, outs, [False] * len(plist)))
    else:
        results = [_one_safe(p, o, progress) for p, o in zip(plist, outs)]
    failed = [r for r in results if "error" in r]
    if failed:  # the complete run directories stay usable by sbopt compare
        raise RuntimeError(f"{len(failed)} of {len(results)} runs failed; first: {failed[0]['error']}")
    return {"out": str(root), "runs": results}


# -- compare --------------------------------------------------------------------------------------------------
def _load_runs(args) -> list:
    from sbopt.dem.compare import DetectionSettings, analyse_run
    from sbopt.dem.rundir import read_run_dir
    from sbopt.dem.series import parse_columns, read_walls

    if not (args.block_strain > 0 and math.isfinite(args.block_strain)):
        raise InputError(f"--block-strain must be a finite number > 0, got {args.block_strain}")
    for name in ("kernel", "segment"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0):
            raise InputError(f"--{name} must be a finite number > 0 (mean diameters), got {v}")
    if args.aspect is not None and not (math.isfinite(args.aspect) and args.aspect > 0):
        raise InputError(f"--aspect must be a finite number > 0, got {args.aspect}")
    if args.wall_friction is not None and not (math.isfinite(args.wall_friction) and args.wall_friction >= 0):
        raise InputError(f"--wall-friction must be a finite number >= 0, got {args.wall_friction}")
    det = DetectionSettings(kernel_d=args.kernel, segment_d=args.segment, enabled=not args.no_detection)
    if not args.runs and not args.walls:
        raise InputError("compare: give run directories, or --walls FILE --columns ... [--dump FILE]")
    if (args.dump or args.columns) and not args.walls:
        raise InputError("compare: --dump and --columns need --walls FILE")
    loaded = []
    for d in args.runs:
        series, dump, info = read_run_dir(d)
        loaded.append((series, dump, info))
    if args.walls:
        if not args.columns:
            raise InputError("compare: --walls needs --columns strain=NAME,sxx=NAME,syy=NAME")
        series = read_walls(args.walls, parse_columns(args.columns), stage=args.stage)
        if args.dump and not Path(args.dump).is_file():
            raise InputError(f"--dump {args.dump}: no such file")
        loaded.append((series, args.dump, {"walls": args.walls, "dump": args.dump, "aspect": args.aspect,
                                           "wall_friction_micro": None}))
    return [analyse_run(s, d, info, block_strain=args.block_strain, detection=det) for s, d, info in loaded]


def run_compare(args) -> dict:
    from sbopt.dem.compare import compare_runs, public
    from sbopt.dem.steady import SteadyStateError

    for name in ("max_cells", "max_reflections"):
        v = getattr(args, name)
        if v < (1 if name == "max_cells" else 0):
            raise InputError(f"--{name.replace('_', '-')} must be >= {1 if name == 'max_cells' else 0}, got {v}")
    try:
        entries = _load_runs(args)
    except SteadyStateError as exc:
        raise RuntimeError(str(exc)) from None
    out = compare_runs(entries, wall_friction=args.wall_friction, max_cells=args.max_cells,
                       max_reflections=args.max_reflections)
    if args.figure:
        from sbopt.plot.dem import comparison_figure

        fig = comparison_figure(entries, out)
        fig.savefig(args.figure, dpi=110)
        out["figure"] = str(args.figure)
    result = public(out)
    if args.summary:
        return {"_text": summary_table(result)}
    return result


def _fmt(ve: dict, digits: int = 3) -> str:
    if ve is None or ve.get("value") is None:
        return "-"
    e = ve.get("stderr")
    return f"{ve['value']:.{digits}f} +- {e:.{digits}f}" if e is not None else f"{ve['value']:.{digits}f}"


def summary_table(result: dict) -> str:
    """One line per run and one for the pooled values, plus the prediction."""
    lines = [f"{'run':<28} {'aspect':>7} {'s':>16} {'mu':>16} {'alpha_MC':>16} {'angle':>16} {'window (strain)':>16}"]
    for r in result["runs"]:
        name = str(r["source"].get("run_dir") or r["source"].get("walls") or "?")[-28:]
        w = r["window"]["strain"]
        asp = f"{r['aspect']:.3f}" if r.get("aspect") is not None else "-"
        lines.append(f"{name:<28} {asp:>7} {_fmt(r['stress_ratio']):>16} {_fmt(r['mu']):>16} "
                     f"{_fmt(r['alpha_mc_deg'], 1):>16} {_fmt(r['angle_deg'], 1):>16} {w[0]:>7.4f}-{w[1]:<8.4f}")
    lines.append(f"{'pooled':<28} {'':>7} {_fmt(result['stress_ratio']):>16} {_fmt(result['mu']):>16} "
                 f"{_fmt(result['alpha_mc_deg'], 1):>16} {_fmt(result['angle_deg'], 1):>16}")
    c = result["constant_stress_ratio"]
    lines.append(f"constant s across runs: chi2 = {c['chi2']:.3g} for {c['dof']} dof")
    preds = result["prediction"].get("per_aspect", [result["prediction"]])
    for p in preds:
        if "error" in p:
            lines.append(f"prediction: {p['error']}")
            continue
        sc = p["scene"]
        best = p["classes"][0]["labels"] if p["classes"] else []
        s_pred = f"{p['stress_ratio']:.4f}" if p["stress_ratio"] is not None else "none"
        lines.append(f"prediction (aspect {sc['aspect']:.3f}, mu {sc['mu']:.4f}, mu_w {sc['wall_friction']:.4f}): "
                     f"s = {s_pred}, optimal: {', '.join(best)}")
    fr = result.get("frictional")
    if fr:
        for m in ("x", "incomplete-x"):
            f = fr.get(m, {})
            if "params" in f:
                lines.append(f"fit {m}: " + ", ".join(f"{k} = {v['value']:.4f} +- {v['stderr']:.4f}"
                                                      for k, v in f["params"].items())
                             + f" ({f['residual_kind']} {f['residual']:.3g}, dof {f['dof']})")
            else:
                lines.append(f"fit {m}: {f.get('error', 'not done')}")
    return "\n".join(lines)
