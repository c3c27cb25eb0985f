"""Speed against error, measured in one run on one machine (issue 8).

    PYTHONPATH=src python benchmarks/run.py [--quick] [--out docs/benchmarks]

Prints a table and writes ``report.md`` and ``report.csv`` into ``--out``. Rows:

- closed forms (``sbopt.theory``): what an exact answer costs, the floor;
- the CasADi NLP per family (``FamilySolver``, compiled once, then timed) at several
  IPOPT tolerances, from a fixed off-optimum start ("cold", no compile) and warm-started
  from the optimum of a neighbouring scene (aspect ratio 1 % larger) -- the sweep use;
- the baseline a user would write: ``scipy.optimize.minimize(method="SLSQP")`` over the
  family's parameters, objective the evaluator's ``e``, finite differences, a penalty
  ``e = 1e3`` where the layout does not build, is not admissible or not realizable (on its own, with
  harder families and a profile of the warm solve: ``benchmarks/nlp_vs_slsqp.py``);
- the layout LP (``sbopt.layout.layout_search``) at several grid sizes, with and without
  member adding;
- ``sbopt rank`` for one scene as a subprocess (start-up included, ``--workers 2``) at issue 12's
  limits: 4x4 / 3 (the median of five runs, each on a fresh cache folder) and 8x8 / 6 on a fresh cache
  folder, 8x8 / 6 again on the same folder (warm),
  12x12 / 6 with its peak RSS (``--quick``: 2x2 / 1 cold and warm), through
  ``benchmarks/rank_limits.py``'s runner; the error is the best s minus the paper's s_min. The
  subprocesses read Python bytecode compiled once before them (as a user's Python keeps it); one more
  4x4 / 3 row has every process compile sbopt's sources, as this sandbox's PYTHONDONTWRITEBYTECODE=1 does;
- a catalogue (``sbopt.catalogue.sweep``) of 100 aspect ratios at 4x4 / 3 on a fresh cache folder
  (``--quick``: 10);
- the targets of issue 12 (and issue 8's on accuracy and the layout LP) against these rows.

Every error is measured against an exact answer that does not come from the code being
timed: the closed forms of the paper (``sbopt.theory``). Times are medians over several
runs (``--runs``); the machine load (``os.getloadavg``) is recorded before and after.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import os
import platform
import pstats
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
if str(SRC) not in sys.path:
    sys.path.insert(0, str(SRC))

from scipy.optimize import minimize  # noqa: E402

from sbopt import theory  # noqa: E402
from sbopt.arrangement import ConfigurationError  # noqa: E402
from sbopt.evaluate import evaluate  # noqa: E402
from sbopt.families import lattice, path_family, x_pattern  # noqa: E402
from sbopt.nlp import FamilySolver  # noqa: E402
from sbopt.scene import Scene  # noqa: E402

MU = 0.3
PENALTY = 1e3  # the SLSQP baseline's e where the evaluator has no answer

FIELDS = ["section", "case", "method", "setting", "n_vars", "n_cons", "runs", "median_s", "min_s",
          "first_call_s", "ratio_to_baseline", "angle_err", "e_err", "s_err", "iterations", "success", "note",
          "peak_rss_mb"]


def _median_time(fn, runs):
    ts, out = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts), out


def _row(**kw):
    r = {k: "" for k in FIELDS}
    r.update(kw)
    return r


# --------------------------------------------------------------------------- exact answers
def nlp_cases():
    """(name, family, scene, start, exact angles [rad] or None, exact e, exact s). Independent
    answers from the paper: a band pattern at alpha has e_d(alpha) (frictionless walls)."""
    a = theory.alpha_mc(MU)
    e_mc = theory.diagonal_dissipation(a, MU)
    cases = [
        # corner - top - corner; tan(beta) = tan(alpha_MC)/2: optimum at the midpoint, both segments alpha_MC
        ("Lambda BL-T-BR", path_family(("top",), "BL", "BR"), Scene.from_aspect(math.tan(a) / 2, mu=MU),
         [0.3], a, e_mc),
        # zigzag BL-T-B-TR; tan(beta) = tan(alpha_MC)/3: equal spacing, three segments at alpha_MC
        ("zigzag BL-T-B-TR", path_family(("top", "bottom"), "BL", "TR"), Scene.from_aspect(math.tan(a) / 3, mu=MU),
         [0.2, 0.3], a, e_mc),
        # 2x1 lattice, tan(beta) = tan(alpha_MC)/2: every band at alpha_MC (offset free)
        ("lattice 2x1", lattice(2, 1), Scene.from_aspect(math.tan(a) / 2, mu=MU), [0.5, 0.3], a, e_mc),
        # 3x2 lattice from non-uniform cells, tan(beta) = 0.9: uniform cells, angle atan(1.5 * 0.9)
        ("lattice 3x2 (non-uniform start)", lattice(3, 2), Scene.from_aspect(0.9, mu=MU), [0.2, 0.5, 0.3, 0.3],
         math.atan(1.5 * 0.9), theory.diagonal_dissipation(math.atan(1.5 * 0.9), MU)),
    ]
    # the X with frictional walls (no parameters): s = x_stress_ratio (paper, section on frictional walls)
    sx = Scene.from_aspect(1.2, mu=0.226, wall_friction=0.12)
    cases.append(("X, frictional walls (mu_w = 0.12)", x_pattern(), sx, [], math.atan(1.2),
                  theory.x_stress_ratio(1.2, 0.226) - 1.0))
    return cases


def _errors(angles, e, s, alpha, e_exact):
    ang = float(np.max(np.abs(np.asarray(angles) - alpha))) if len(angles) else float("nan")
    return ang, abs(e - e_exact), abs(s - (1.0 + e_exact))


# --------------------------------------------------------------------------- sections
def closed_forms(runs):
    rows = []
    for name, fn, exact in (
        ("e_d(alpha_MC), s_min", lambda: (theory.diagonal_dissipation(theory.alpha_mc(MU), MU),
                                          theory.stress_ratio_min(MU)), None),
        ("X curve s(beta), frictional walls", lambda: theory.x_stress_ratio(1.2, 0.226), None),
    ):
        n = 2000
        med, mn, _ = _median_time(lambda: [fn() for _ in range(n)], runs)
        rows.append(_row(section="closed form", case=name, method="sbopt.theory", setting="",
                         runs=runs, median_s=med / n, min_s=mn / n, angle_err=0.0, e_err=0.0, s_err=0.0,
                         success=True, note="the reference of every other row"))
    return rows


def slsqp(fam, scene, start, ftol):
    """The baseline: SLSQP over theta, objective the evaluator's e, finite differences."""
    box = scene.box
    nfev = [0]

    def f(th):
        nfev[0] += 1
        try:
            ev = evaluate(scene, fam.configuration(th, box))
        except ConfigurationError:
            return PENALTY
        return ev.dissipation if ev.realizable else PENALTY

    if not fam.n_params:
        e = f([])
        return {"theta": np.zeros(0), "e": e, "nfev": nfev[0], "nit": 0, "success": e < PENALTY}
    o = minimize(f, np.asarray(start, float), method="SLSQP", bounds=list(zip(fam.lower, fam.upper)),
                 options={"ftol": ftol, "maxiter": 500})
    return {"theta": o.x, "e": float(o.fun), "nfev": nfev[0], "nit": int(o.nit), "success": bool(o.success)}


def nlp_vs_slsqp(runs, tols):
    rows = []
    for name, fam, scene, start, alpha, e_exact in nlp_cases():
        base = {}
        for tol in tols:
            # baseline first: its median is the denominator of the ratios at this tolerance
            med, mn, out = _median_time(lambda: slsqp(fam, scene, start, tol), runs)
            ok = out["success"] and out["e"] < PENALTY
            ang = e_err = s_err = float("nan")
            note = f"{out['nfev']} evaluator calls"
            if ok:
                cfg = fam.configuration(out["theta"], scene.box)
                ev = evaluate(scene, cfg)
                ang, e_err, s_err = _errors([sg.alpha for sg in cfg.segments], ev.dissipation, ev.stress_ratio,
                                            alpha, e_exact)
            else:
                note += "; failed: " + ("stayed on the penalty (start or steps not admissible)"
                                        if out["e"] >= PENALTY else "SLSQP did not converge")
            base[tol] = med
            rows.append(_row(section="family optimum", case=name, method="scipy SLSQP + evaluator (FD)",
                             setting=f"ftol={tol:g}", n_vars=fam.n_params, n_cons=0, runs=runs, median_s=med,
                             min_s=mn, ratio_to_baseline=1.0, angle_err=ang, e_err=e_err, s_err=s_err,
                             iterations=out["nit"], success=ok, note=note))
            opts = {"ipopt.tol": tol, "ipopt.constr_viol_tol": tol}
            solver = FamilySolver(fam, options=opts)
            t0 = time.perf_counter()
            first = solver.solve(scene, theta0=start if fam.n_params else None)
            first_s = time.perf_counter() - t0
            med, mn, res = _median_time(lambda: solver.solve(scene, theta0=start if fam.n_params else None), runs)
            ang, e_err, s_err = _errors(res.angles, res.dissipation, res.stress_ratio_walls, alpha, e_exact)
            ipopt = statistics.median([solver.solve(scene, theta0=start if fam.n_params else None).time_s
                                       for _ in range(runs)])
            rows.append(_row(section="family optimum", case=name, method="CasADi NLP, cold start (compiled)",
                             setting=f"ipopt.tol={tol:g}", n_vars=res.n_vars, n_cons=res.n_cons, runs=runs,
                             median_s=med, min_s=mn, first_call_s=first_s, ratio_to_baseline=med / base[tol],
                             angle_err=ang, e_err=e_err, s_err=s_err, iterations=res.iterations,
                             success=res.success,
                             note=f"IPOPT alone {ipopt * 1e3:.1f} ms (ratio {ipopt / base[tol]:.3f}); the rest is "
                                  "the projection, the evaluator at the start and the check"))
            # warm: from the optimum of a neighbouring scene (a sweep step)
            near = scene.replace(aspect=scene.box.aspect * 1.01)
            prev = solver.solve(near, theta0=start if fam.n_params else None)
            med, mn, res = _median_time(lambda: solver.solve(scene, warm=prev), runs)
            ang, e_err, s_err = _errors(res.angles, res.dissipation, res.stress_ratio_walls, alpha, e_exact)
            rows.append(_row(section="family optimum", case=name, method="CasADi NLP, warm (neighbour scene)",
                             setting=f"ipopt.tol={tol:g}", n_vars=res.n_vars, n_cons=res.n_cons, runs=runs,
                             median_s=med, min_s=mn, ratio_to_baseline=med / base[tol], angle_err=ang,
                             e_err=e_err, s_err=s_err, iterations=res.iterations, success=res.success,
                             note=f"IPOPT alone {res.time_s * 1e3:.1f} ms"))
            print(*(f"{r['method']} {r['setting']}: {r['median_s']:.4f} s, angle {r['angle_err']:.2e}"
                    for r in rows[-3:]), sep="\n  ", flush=True)
    return rows


def layout_rows(grids, full_max, runs):
    from sbopt.layout import layout_search

    rows = []
    a = theory.alpha_mc(MU)
    smin = theory.stress_ratio_min(MU)
    for aspect, label in ((math.tan(a), "tan(beta) = tan(alpha_MC): s_min exact on every grid"),
                          (1.0, "tan(beta) = 1: error = grid discretisation (s_min is a lower bound)")):
        scene = Scene.from_aspect(aspect, mu=MU)
        for n in grids:
            for full in (False, True):
                if full and n > full_max:
                    continue
                reps = runs if n <= 17 else 1
                med, mn, r = _median_time(lambda: layout_search(scene, (n, n), full=full), reps)
                angs = [math.radians(b.angle_deg) for b in r.bands]
                ang = float(max(abs(x - a) for x in angs)) if angs and aspect != 1.0 else float("nan")
                rows.append(_row(section="layout LP", case=f"{n}x{n} grid, {label}",
                                 method="layout LP, " + ("full set" if full else "member adding"),
                                 setting="HiGHS IPM, tol 1e-6", n_vars=1 + 2 * r.candidates + 2 * (4 * n - 4),
                                 n_cons=1 + 2 * n * n, runs=reps, median_s=med, min_s=mn, angle_err=ang,
                                 e_err=abs(r.dissipation - (smin - 1)), s_err=abs(r.stress_ratio - smin),
                                 iterations=len(r.rounds), success=True,
                                 note=f"{r.candidates} of {r.candidates_total} candidates in the final LP, "
                                      f"{len(r.bands)} active bands"))
                print(f"layout {n}x{n} {'full' if full else 'adding'} t={aspect:.3f}: {med:.2f} s, "
                      f"s - s_min = {r.stress_ratio - smin:.2e}", flush=True)
    return rows


#: The rows of issue 12 (``benchmarks/rank_limits.py`` measures the same and more): (cells, reflections,
#: cache). "cold" runs on a fresh cache folder; "warm" repeats the row before it on the same folder.
#: A fourth entry False: the sources compiled anew by every process, as this sandbox's PYTHONDONTWRITEBYTECODE=1
#: has it (``rank_limits._python_env``; the other rows read bytecode compiled once before them, as a user's do).
#: A fifth: the runs of the row, each cold one on a fresh folder (the median and the least are reported; back-to-back
#: runs of one command vary by 20 to 30 % on the 2-core machine, and the 4x4 / 3 target lies within that).
RANK_LIMITS = [(4, 3, "cold", True, 5), (4, 3, "cold", False), (8, 6, "cold"), (8, 6, "warm"), (12, 6, "cold")]
QUICK_RANK_LIMITS = [(2, 1, "cold"), (2, 1, "warm")]


def rank_rows(limits, profile_small: bool, timeout: float):
    """``sbopt rank`` as a subprocess (start-up included) on the issue's limits, through
    ``rank_limits.run_rank``: wall time, peak RSS, the outcome counts, and the best s against the paper's
    s_min (frictionless walls: every layout has s >= s_min, the "error" of the row)."""
    import tempfile

    import rank_limits as rl

    rows, cache = [], None
    for cells, refl, kind, *more in limits:
        bytecode = more[0] if more else True
        n_runs = more[1] if len(more) > 1 else 1
        walls, outcomes, failed = [], set(), None
        for _ in range(n_runs):
            if kind == "cold":
                cache = tempfile.mkdtemp(prefix="sbopt-bench-")
            r = rl.run_rank(cells, refl, cache, 2, timeout, bytecode=bytecode)
            walls.append(r["wall_s"])
            outcomes.add(tuple(sorted((k, v) for k, v in r.items() if k.startswith("n_"))))
            failed = failed or r.get("note")  # the first failing run's note, whichever run it was
        case = (f"tan(beta) = {rl.ASPECT}, mu = {rl.MU}, lattices <= {cells}x{cells}, paths <= {refl} reflections"
                + (f" ({r['families']} families)" if "families" in r else ""))
        ok = failed is None and len(outcomes) == 1
        note = failed or ""
        if ok:
            counts = {k[2:]: v for k, v in r.items() if k.startswith("n_")}
            note = (f"best: {r['best']}; outcomes {counts}; peak RSS {r['peak_rss_mb']:.0f} MB; "
                    "error: best s - s_min (paper), >= 0"
                    + (f"; runs {', '.join(f'{w:.2f}' for w in walls)} s, the same outcomes" if n_runs > 1 else ""))
        elif failed is None:
            note = f"the outcomes differ between the runs: {sorted(outcomes)}"
        method = f"sbopt rank --workers 2 (subprocess), {kind} cache" + (
            "" if bytecode else ", sources compiled by every process (PYTHONDONTWRITEBYTECODE=1)")
        median = float(np.median(walls))
        rows.append(_row(section="rank", case=case, method=method,
                         runs=n_runs, median_s=median, min_s=min(walls), s_err=r.get("gap_to_s_min", ""),
                         success=ok, note=note, peak_rss_mb=r.get("peak_rss_mb", float("nan"))))
        print(f"rank {cells}/{refl} {kind}{'' if bytecode else ' (no bytecode)'}: {median:.1f} s"
              + (f" (median of {n_runs}, least {min(walls):.1f} s)" if n_runs > 1 else ""), flush=True)
    profile = profile_rank(4, 3) if profile_small else None
    return rows, profile


def profile_rank(cells, refl):
    """Where the time of one rank goes (cProfile, in this process, fresh solver cache)."""
    import cProfile

    from sbopt import ranking

    from sbopt.search import run as search_run

    import tempfile

    search_run.clear_solvers()
    os.environ["SBOPT_CACHE_DIR"] = tempfile.mkdtemp(prefix="sbopt-bench-")  # cold: nothing compiled
    scene = Scene.from_aspect(0.6, mu=0.2176)
    pr = cProfile.Profile()
    t0 = time.perf_counter()
    pr.enable()
    ranking.rank(scene, max_cells=cells, max_reflections=refl, progress=False)
    pr.disable()
    total = time.perf_counter() - t0
    st = pstats.Stats(pr, stream=io.StringIO())
    return {"limits": (cells, refl), "total_s": total, **breakdown(st)}


def breakdown(st: pstats.Stats) -> dict:
    """Cumulative seconds of the parts of a rank (they overlap where noted)."""
    want = {
        "NLP passes (FamilyNLP.solve: IPOPT)": ("sbopt/nlp/problem.py", "solve"),
        "projection NLP": ("sbopt/nlp/method.py", "_project"),
        "evaluator (all calls)": ("sbopt/evaluate.py", "evaluate"),
        "  of which statics LPs (HiGHS)": ("sbopt/statics.py", "realize"),
        "  of which least-norm forces (Clarabel QP)": ("sbopt/statics.py", "least_norm_forces"),
        "  of which slip-sign faces (margin LPs, HiGHS)": ("sbopt/mechanisms.py", "faces"),
        "NLP build + compile (FamilyNLP.__init__)": ("sbopt/nlp/problem.py", "__init__"),
        "flat-parameter checks": ("sbopt/ranking.py", "flat_parameters"),
    }
    out = {}
    for label, (fname, func) in want.items():
        tot = 0.0
        for (f, _line, fn), (_cc, _nc, _tt, ct, _callers) in st.stats.items():
            if f.replace("\\", "/").endswith(fname) and fn == func:
                tot += ct
        out[label] = tot
    order = list(out.items())
    return {"parts": dict(order)}


def sweep_rows(n_aspects):
    """The catalogue of issue 12: ``n_aspects`` scenes at 4x4 / 3 (``rank_limits.catalogue_row``, two
    processes, a fresh cache folder); error: the largest gap of a scene's best s to s_min."""
    import tempfile

    import rank_limits as rl

    c = rl.catalogue_row(n_aspects, tempfile.mkdtemp(prefix="sbopt-bench-"))
    print(f"catalogue {n_aspects}: {c['wall_s']:.1f} s", flush=True)
    return [_row(section="catalogue", case=f"{n_aspects} aspect ratios 0.3..3, mu = {rl.MU}, lattices <= 4x4, "
                                           "paths <= 3 reflections",
                 method="sbopt.catalogue.sweep (2 worker processes), cold cache", setting="", runs=1,
                 median_s=c["wall_s"], min_s=c["wall_s"], s_err=c["max_gap_to_s_min"],
                 success=c["ranked"] == n_aspects,
                 note=f"{c['ranked']} of {n_aspects} scenes with an optimum; error: the largest best s - s_min "
                      "(paper) over the scenes")]


# --------------------------------------------------------------------------- report
def fmt(v, kind="g"):
    if v == "" or v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "n/a"
        if kind == "t":
            return f"{v * 1e3:.2f} ms" if v < 1 else f"{v:.2f} s"
        return f"{v:.2e}" if v != 0 else "0"
    return str(v)


def write(rows, meta, profile, targets, out: Path):
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "report.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    md = ["# Speed against error", "",
          f"Generated by `python benchmarks/run.py{' --quick' if meta['quick'] else ''}` in one run "
          f"({meta['started']} UTC, {meta['wall_s']:.0f} s). Machine: {meta['machine']}. "
          f"Load average (1, 5, 15 min) before: {meta['load_before']}, after: {meta['load_after']} "
          "(the 2 cores were shared with other work; see the note on noise below).", "",
          "Errors are against exact answers from the paper's closed forms (`sbopt.theory`): angle in rad "
          "(max over the band segments), `e` and `s` absolute. Times are medians over the runs; the NLP's "
          "first call (compile + solve) is listed separately. Ratios are to the SLSQP baseline at the same "
          "tolerance, measured in the same run.", ""]
    md += ["## Targets", "", "| target | measured | met? |", "|---|---|---|"]
    md += [f"| {t} | {m} | {'yes' if ok else '**no**'} |" for t, m, ok in targets]
    md += [""]
    for section in ("closed form", "family optimum", "layout LP", "rank", "catalogue"):
        sel = [r for r in rows if r["section"] == section]
        if not sel:
            continue
        md += [f"## {section}", "",
               "| case | method | setting | vars | cons | runs | median | first call | ratio | angle err | e err | "
               "s err | iter | ok | note |", "|" + "---|" * 15]
        for r in sel:
            md.append("| " + " | ".join([r["case"], r["method"], r["setting"], fmt(r["n_vars"]), fmt(r["n_cons"]),
                                         fmt(r["runs"]), fmt(r["median_s"], "t"), fmt(r["first_call_s"], "t"),
                                         (f"{r['ratio_to_baseline']:.3f}" if r["ratio_to_baseline"] != "" else ""),
                                         fmt(r["angle_err"]), fmt(r["e_err"]), fmt(r["s_err"]),
                                         fmt(r["iterations"]), fmt(r["success"]), r["note"]]) + " |")
        md.append("")
    if profile:
        md += ["## Where the time of `sbopt rank` goes", "",
               f"cProfile of one `rank` (lattices <= {profile['limits'][0]}x{profile['limits'][0]}, paths <= "
               f"{profile['limits'][1]} reflections, same scene, fresh solver cache, in this process): "
               f"{profile['total_s']:.1f} s in total (with the profiler's overhead). Cumulative times; "
               "the indented lines are parts of the line above.", "",
               "| part | s | share |", "|---|---|---|"]
        md += [f"| {k} | {v:.2f} | {100 * v / profile['total_s']:.0f} % |" for k, v in profile["parts"].items()]
        md.append("")
    md += meta.get("notes", [])
    (out / "report.md").write_text("\n".join(md) + "\n")
    return out / "report.md"


def _calls(note: str) -> int:
    """The SLSQP row's evaluator calls, from its note ("7 evaluator calls")."""
    return int(note.split(" evaluator calls")[0].split()[-1])


def targets_of(rows, quick):
    """Issue 12's targets (and issue 8's on accuracy and the layout LP) against this run's rows."""
    t = []
    fam = [r for r in rows if r["section"] == "family optimum"]
    def key(r):  # a row's case and tolerance ("ftol=1e-06" and "ipopt.tol=1e-06" give "1e-06")
        return r["case"], r["setting"].split("=")[1]

    base = {key(r): r for r in fam if r["method"].startswith("scipy SLSQP")}
    for lbl in ("cold", "warm"):
        sel = [r for r in fam if r["method"].startswith(f"CasADi NLP, {lbl}")]
        # where SLSQP fails (stays on the penalty, or does not converge) it is no baseline to be faster than
        fair = [r for r in sel if base[key(r)]["success"]]
        hard = [r for r in fair if _calls(base[key(r)]["note"]) > 3]
        sp_hard = [1 / r["ratio_to_baseline"] for r in hard]
        sp_all = [1 / r["ratio_to_baseline"] for r in fair]
        t.append((f"NLP ({lbl}) >= 10x faster than SLSQP where SLSQP needs > 3 evaluator calls",
                  f"{min(sp_hard, default=float('nan')):.1f}x to {max(sp_hard, default=float('nan')):.1f}x over "
                  f"{len(hard)} rows", bool(hard) and min(sp_hard) >= 10))
        t.append((f"NLP ({lbl}) never slower than SLSQP (where SLSQP succeeds)",
                  f"slowest {min(sp_all, default=float('nan')):.2f}x over {len(fair)} rows",
                  bool(fair) and min(sp_all) >= 1))
    tight = [r for r in fam if r["method"].startswith("CasADi") and (r["setting"].endswith("1e-12")
                                                                    or r["setting"].endswith("1e-10"))]
    worst = max(r["angle_err"] for r in tight if not math.isnan(r["angle_err"]))
    t.append(("NLP angle errors < 1e-8 rad (ipopt.tol <= 1e-10)", f"max {worst:.1e} rad", worst < 1e-8))
    goals = {("4x4", "cold"): 2.0, ("8x8", "cold"): 10.0, ("8x8", "warm"): 3.0, ("12x12", "cold"): 30.0}
    for r in (r for r in rows if r["section"] == "rank"):
        size = r["case"].split("lattices <= ")[1].split(",")[0]
        kind = r["method"].split(", ")[-1].split()[0]
        goal = goals.get((size, kind))
        if goal is None:
            continue
        refl = r["case"].split("paths <= ")[1].split()[0]
        got = f"{r['median_s']:.1f} s" if r["success"] else r["note"]
        t.append((f"`sbopt rank` {size} / {refl}, {kind} cache <= {goal:g} s", got,
                  bool(r["success"]) and r["median_s"] <= goal))
        if size == "12x12":
            t.append(("`sbopt rank` 12x12 / 6 peak RSS <= 1 GB", f"{r['peak_rss_mb']:.0f} MB",
                      r["peak_rss_mb"] <= 1024))
    for r in (r for r in rows if r["section"] == "catalogue"):
        t.append((f"catalogue ({r['case'].split(',')[0]}, 4x4 / 3) <= 60 s, cold cache", f"{r['median_s']:.1f} s",
                  r["median_s"] <= 60 and r["case"].startswith("100 ")))
    lay = [r for r in rows if r["section"] == "layout LP" and r["case"].startswith("41x41")
           and "member" in r["method"]]
    if lay:
        worst = max(r["median_s"] for r in lay)
        t.append(("layout LP 41x41 with member adding < 60 s", f"{worst:.1f} s (slowest of {len(lay)} aspect ratios)",
                  worst < 60))
    return t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small grids, small rank limits, 10-point sweep (~1 min)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks"))
    ap.add_argument("--runs", type=int, default=None, help="repetitions per timing (default 5, quick 3)")
    ap.add_argument("--rank-timeout", type=float, default=900.0,
                    help="seconds after which one `sbopt rank` subprocess is killed and reported as not finished")
    a = ap.parse_args(argv)
    runs = a.runs or (3 if a.quick else 5)
    started = time.strftime("%Y-%m-%d %H:%M", time.gmtime())
    load_before = tuple(round(x, 2) for x in os.getloadavg())
    t_all = time.perf_counter()
    import casadi
    import scipy

    machine = (f"{platform.machine()} ({_cpu_model()}), {os.cpu_count()} logical cores, "
               f"{platform.python_implementation()} {platform.python_version()}, numpy {np.__version__}, "
               f"scipy {scipy.__version__}, casadi {casadi.__version__}; BLAS on one thread in every row "
               "(sbopt.resources.single_threaded_blas, as in the search)")
    from sbopt.resources import single_threaded_blas

    with single_threaded_blas():  # the NLP and SLSQP rows as the search and the command line run them
        return _measure(a, runs, started, load_before, t_all, machine)


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _measure(a, runs, started, load_before, t_all, machine) -> None:
    rows = closed_forms(runs)
    rows += nlp_vs_slsqp(runs, (1e-6, 1e-8, 1e-10) if a.quick else (1e-6, 1e-8, 1e-10, 1e-12))
    rows += layout_rows((9, 17) if a.quick else (9, 17, 25, 41), full_max=17 if a.quick else 25, runs=runs)
    rk, profile = rank_rows(QUICK_RANK_LIMITS if a.quick else RANK_LIMITS, profile_small=not a.quick,
                            timeout=a.rank_timeout)
    rows += rk
    rows += sweep_rows(10 if a.quick else 100)
    meta = {"quick": a.quick, "started": started, "machine": machine, "load_before": load_before,
            "load_after": tuple(round(x, 2) for x in os.getloadavg()), "wall_s": time.perf_counter() - t_all}
    meta["notes"] = NOTES
    targets = targets_of(rows, a.quick)
    path = write(rows, meta, profile, targets, Path(a.out))
    print(path.read_text())


NOTES = [
    "## Notes", "",
    "- **Noise.** The 2 cores were shared (see the load average); single timings of the long rows "
    "(the rank at the issue's limits, the 41x41 LP, the sweep) can be off by tens of percent. The "
    "ratios in the family table are measured back to back and are more stable.",
    "- **What the NLP time holds.** A cold `FamilySolver.solve` runs the evaluator at the start (it chooses "
    "the mechanism; a projection NLP first when the start is not admissible, as the off-optimum starts of "
    "these rows are not), IPOPT (a quasi-Newton pass and a Newton polish) and the evaluator again at the "
    "optimum (the check). A warm solve (a sweep step) resumes the neighbour's compiled NLP from its solution: "
    "IPOPT and the check only. The note of each NLP row gives IPOPT alone; the evaluator's check is what "
    "remains, and on the frictional X (no parameters) it is the whole of SLSQP's one call.",
    "- **Symmetry.** The cold starts of these rows are not symmetric and the warm solves keep the "
    "neighbour's full-space NLP, so the NLPs run in the full parameter space; `sbopt rank` "
    "starts symmetric families on their fixed points and runs the symmetry-breaking check (`docs/nlp.md`).",
    "- **The baseline on lattices.** Off the uniform cells a lattice is not kinematically admissible, so "
    "SLSQP's finite differences step off the admissible set and see the penalty: from a non-uniform start "
    "it cannot move, from a uniform start the angle is already fixed by the box and it returns the start. "
    "The NLP handles this with the projection and the kinematics as constraints.",
]


if __name__ == "__main__":
    main()
