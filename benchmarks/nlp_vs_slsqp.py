"""One family's optimum: the CasADi NLP (``FamilySolver``) against scipy SLSQP on the same family (issue 12).

    nice -n 5 python benchmarks/nlp_vs_slsqp.py [--runs 5] [--profile] [--out docs/benchmarks]

The baseline is :func:`run.slsqp` (SLSQP over theta, objective the evaluator's ``e``, finite
differences, a penalty where the evaluator has no answer), at ``ftol = 1e-10``. The NLP runs with
the package's default options (what ``sbopt rank`` uses) and the on-disk cache off
(:func:`sbopt.nlp.cache.disable`):

- *cold*: a new ``FamilySolver``, its first ``solve`` (the CasADi problem built and compiled);
- *warm*: the same solver solving again from the same start (median over ``--runs``): nothing is
  compiled, the projection, the evaluator at the start, IPOPT, the evaluator check at ``theta*``
  and, for a symmetric start, the symmetry-breaking check all run again.

Errors: every final ``e`` against the evaluator run afresh at the method's own point (the
independent check of both), and, where the paper gives one, against the closed form
(``sbopt.theory``, the cases of :func:`run.nlp_cases`). With ``--profile`` the warm solves that
miss the issue's target (>= 10x where SLSQP needs more than 3 evaluator calls; never slower than
SLSQP) are profiled (cProfile) and their time split into its parts. Writes ``nlp_vs_slsqp.md``
and ``.csv``; the load average is recorded before and after.
"""

from __future__ import annotations

import argparse
import cProfile
import csv
import math
import os
import pstats
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from run import PENALTY, ROOT, _median_time, nlp_cases, slsqp  # noqa: E402

from sbopt.evaluate import evaluate  # noqa: E402
from sbopt.families import mirrored, path_family  # noqa: E402
from sbopt.families.branched import branched_family  # noqa: E402
from sbopt.nlp import FamilySolver, cache  # noqa: E402
from sbopt.scene import Scene  # noqa: E402

FTOL = 1e-10
FIELDS = ["case", "n_params", "slsqp_s", "slsqp_calls", "slsqp_ok", "slsqp_e", "slsqp_err_eval", "slsqp_err_exact",
          "nlp_cold_s", "nlp_warm_s", "ipopt_warm_s", "nlp_resumed_s", "resumed_err_eval", "resumed_ratio", "resumed", "nlp_ok", "nlp_e", "nlp_err_eval", "nlp_err_exact",
          "ratio", "target", "met", "note"]


def harder_cases():
    """(name, family, scene, start, None, e_exact or None): no closed form; the evaluator is the check."""
    fr = Scene.from_aspect(0.7, mu=0.226, wall_friction=0.12)
    return [
        ("mirror pair: zigzag BL-T-B-TR + mirror", mirrored(path_family(("top", "bottom"), "BL", "TR")),
         Scene.from_aspect(0.5, mu=0.3), [0.25, 0.6], None, None),
        # frictional paths from the family's default start (off it these starts are not realizable)
        ("Lambda BL-T-BR, frictional walls, tan(beta) = 1.4", path_family(("top",), "BL", "BR"),
         fr.replace(aspect=1.4), None, None, None),
        ("zigzag BL-T-B-TR, frictional walls, tan(beta) = 1", path_family(("top", "bottom"), "BL", "TR"),
         fr.replace(aspect=1.0), None, None, None),
        ("branched x-half-x, frictional walls, tan(beta) = 1", branched_family("x-half-x"), fr.replace(aspect=1.0),
         None, None, None),
    ]


def _eval_e(fam, scene, theta):
    """The evaluator's e at ``theta`` (None where it has no answer)."""
    ev = evaluate(scene, fam.configuration(theta, scene.box))
    return ev.dissipation if ev.realizable else None


def _err(a, b):
    return abs(a - b) if a is not None and b is not None else float("nan")


def measure(name, fam, scene, start, e_exact, runs):
    start = list(fam.theta0) if start is None else list(start)
    th0 = start if fam.n_params else None
    slsqp(fam, scene, start, FTOL)  # imports and first-call effects out of the timing
    t_s, _, out = _median_time(lambda: slsqp(fam, scene, start, FTOL), runs)
    s_ok = out["e"] < PENALTY  # an answer (converged or not: the note says which)
    s_eval = _eval_e(fam, scene, out["theta"]) if s_ok else None
    solver = FamilySolver(fam)
    t0 = time.perf_counter()
    solver.solve(scene, theta0=th0)
    t_cold = time.perf_counter() - t0
    t_w, _, res = _median_time(lambda: solver.solve(scene, theta0=th0), runs)
    n_ok = bool(res.success and res.check is not None and res.check.realizable)
    # the sweep's path: resumed from the optimum of a neighbouring scene (aspect 1 % larger)
    prev = solver.solve(scene.replace(aspect=scene.box.aspect * 1.01), theta0=th0)
    t_r, _, res_r = _median_time(lambda: solver.solve(scene, warm=prev), runs)
    resumed = any("resumed" in n for n in res_r.notes)
    n_eval = _eval_e(fam, scene, res.theta)
    ratio = t_s / t_w
    calls = out["nfev"]
    target = ">= 10x" if calls > 3 else ">= 1x"
    met = ratio >= (10.0 if calls > 3 else 1.0)
    note = f"IPOPT {res.iterations} it; symmetry check: {res.symmetry_check}"
    if not s_ok:
        note += "; SLSQP failed (stayed on the penalty: the start or its steps not admissible)"
    elif not out["success"]:
        note += "; SLSQP did not converge (its last point)"
    if not n_ok:
        note += f"; NLP failed ({res.status})"
    return {"case": name, "n_params": fam.n_params, "slsqp_s": t_s, "slsqp_calls": calls, "slsqp_ok": s_ok,
            "slsqp_e": out["e"] if s_ok else float("nan"), "slsqp_err_eval": _err(out["e"], s_eval) if s_ok else float("nan"),
            "slsqp_err_exact": _err(out["e"], e_exact) if s_ok else float("nan"), "nlp_cold_s": t_cold,
            "nlp_warm_s": t_w, "ipopt_warm_s": res.time_s,
            "nlp_resumed_s": t_r, "resumed_err_eval": _err(res_r.dissipation, _eval_e(fam, scene, res_r.theta)),
            "resumed_ratio": t_s / t_r, "resumed": resumed, "nlp_ok": n_ok, "nlp_e": res.dissipation,
            "nlp_err_eval": _err(res.dissipation, n_eval), "nlp_err_exact": _err(res.dissipation, e_exact),
            "ratio": ratio, "target": target, "met": met, "note": note}, (solver, th0)


#: The parts of a warm solve: (label, file suffix, function). Cumulative times; they overlap where
#: one calls the other (the breaking check holds an IPOPT solve and an evaluator call).
PARTS = [
    ("IPOPT (CompiledSolvers.solve)", "sbopt/nlp/solver.py", "solve"),
    ("projection NLP", "sbopt/nlp/projection.py", "__call__"),
    ("evaluator (all calls)", "sbopt/evaluate.py", "evaluate"),
    ("  of which slip-sign LPs", "sbopt/mechanisms.py", "faces"),
    ("rebuilding configurations (Family.configuration)", "sbopt/families/base.py", "configuration"),
    ("topology check (is_isomorphic)", "sbopt/configuration.py", "is_isomorphic"),
    ("symmetry-breaking check (all of it)", "sbopt/nlp/method.py", "_breaking_check"),
    ("NLP build (FamilyNLP.__init__)", "sbopt/nlp/problem.py", "__init__"),
]


def profile(solver, scene, th0, reps=5):
    """cProfile of ``reps`` warm solves: seconds per solve of each part, the evaluator's call count."""
    pr = cProfile.Profile()
    t0 = time.perf_counter()
    pr.enable()
    for _ in range(reps):
        solver.solve(scene, theta0=th0)
    pr.disable()
    total = (time.perf_counter() - t0) / reps
    st = pstats.Stats(pr).stats
    parts, n_eval = {}, 0
    for label, fname, func in PARTS:
        hits = [(v[1], v[3]) for (f, _l, fn), v in st.items() if f.replace("\\", "/").endswith(fname) and fn == func]
        parts[label] = sum(ct for _, ct in hits) / reps
        if func == "evaluate":
            n_eval = sum(nc for nc, _ in hits) // reps
    return {"total_s": total, "parts": parts, "evaluator_calls": n_eval}


def fmt_t(v):
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else (
        f"{v * 1e3:.1f} ms" if v < 1 else f"{v:.2f} s")


def fmt_e(v):
    return "n/a" if isinstance(v, float) and math.isnan(v) else (f"{v:.1e}" if v else "0")


def write(rows, profiles, meta, out: Path):
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "nlp_vs_slsqp.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    md = ["# One family's optimum: NLP against SLSQP", "",
          f"Generated by `python benchmarks/nlp_vs_slsqp.py --runs {meta['runs']}"
          f"{' --profile' if profiles else ''}` ({meta['started']} UTC, {meta['wall_s']:.0f} s). "
          f"Machine: {meta['machine']}. Load average (1, 5, 15 min) before: {meta['load_before']}, after: "
          f"{meta['load_after']} (2 cores shared with other developers: timings can be off by tens of percent).", "",
          f"SLSQP: `run.slsqp` (objective the evaluator's e, finite differences, ftol = {FTOL:g}). NLP: "
          "`FamilySolver` with the default options (ipopt.tol = 1e-12), on-disk cache off. Cold: first solve of a new "
          "solver, compile included. Warm: the same solver again from the same start (median of the runs). "
          "`err eval`: |e - e_evaluator| with the evaluator run afresh at the method's own optimum; `err exact`: "
          "against the paper's closed form where there is one. Ratio: SLSQP time / NLP warm time. Resumed: the sweep's "
          "path, `solve(scene, warm=previous)` from the optimum of a neighbouring scene (aspect 1 % larger): the "
          "neighbour's NLP from its solution, without projection or start evaluation (IPOPT and the check only). Target (issue 12): "
          ">= 10x where SLSQP needs more than 3 evaluator calls, never slower than SLSQP.", "",
          "| case | params | SLSQP | calls | SLSQP e | err eval | err exact | NLP cold | NLP warm | IPOPT of the returned solve | "
          "NLP e | err eval | err exact | ratio | target | met | resumed | err eval | ratio | note |", "|" + "---|" * 20]
    for r in rows:
        md.append("| " + " | ".join([
            r["case"], str(r["n_params"]), fmt_t(r["slsqp_s"]), str(r["slsqp_calls"]),
            f"{r['slsqp_e']:.10g}" if r["slsqp_ok"] else "failed", fmt_e(r["slsqp_err_eval"]),
            fmt_e(r["slsqp_err_exact"]), fmt_t(r["nlp_cold_s"]), fmt_t(r["nlp_warm_s"]), fmt_t(r["ipopt_warm_s"]),
            f"{r['nlp_e']:.10g}" + ("" if r["nlp_ok"] else " (failed)"), fmt_e(r["nlp_err_eval"]),
            fmt_e(r["nlp_err_exact"]), f"{r['ratio']:.2f}", r["target"], "yes" if r["met"] else "**no**",
            fmt_t(r["nlp_resumed_s"]) + ("" if r["resumed"] else " (not resumed)"), fmt_e(r["resumed_err_eval"]),
            f"{r['resumed_ratio']:.2f}", r["note"]]) + " |")
    md.append("")
    if profiles:
        md += ["## Where the warm time goes", "",
               "cProfile of 5 warm solves of each case that misses its target, seconds per solve (with the profiler's "
               "overhead). Cumulative times: they overlap (the symmetry-breaking check holds an IPOPT solve and an "
               "evaluator call; the evaluator and the topology check rebuild nothing themselves).", "",
               "| case | warm (profiled) | evaluator calls | " + " | ".join(p[0].strip() for p in PARTS) + " |",
               "|" + "---|" * (3 + len(PARTS))]
        for name, p in profiles.items():
            md.append(f"| {name} | {fmt_t(p['total_s'])} | {p['evaluator_calls']} | " + " | ".join(
                f"{fmt_t(v)} ({100 * v / p['total_s']:.0f} %)" for v in p["parts"].values()) + " |")
        md.append("")
    md += meta.get("notes", [])
    (out / "nlp_vs_slsqp.md").write_text("\n".join(md) + "\n")
    return out / "nlp_vs_slsqp.md"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="repetitions per timing (median)")
    ap.add_argument("--profile", action="store_true", help="profile the warm solves that miss the target")
    ap.add_argument("--only", default=None, help="only the cases whose name contains this text")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks"))
    a = ap.parse_args(argv)
    import platform

    import casadi
    import numpy as np
    import scipy

    cache.disable()
    started = time.strftime("%Y-%m-%d %H:%M", time.gmtime())
    load_before = tuple(round(x, 2) for x in os.getloadavg())
    t_all = time.perf_counter()
    rows, profiles = [], {}
    for name, fam, scene, start, _alpha, e_exact in nlp_cases() + harder_cases():
        if a.only and a.only not in name:
            continue
        row, (solver, th0) = measure(name, fam, scene, start, e_exact, a.runs)
        rows.append(row)
        print(f"{name}: SLSQP {row['slsqp_s'] * 1e3:.1f} ms ({row['slsqp_calls']} calls), NLP warm "
              f"{row['nlp_warm_s'] * 1e3:.1f} ms, cold {row['nlp_cold_s'] * 1e3:.0f} ms, ratio {row['ratio']:.2f}",
              file=sys.stderr, flush=True)
        if a.profile and not row["met"]:
            profiles[name] = profile(solver, scene, th0)
    machine = (f"{platform.machine()}, {os.cpu_count()} logical cores, Python {platform.python_version()}, "
               f"numpy {np.__version__}, scipy {scipy.__version__}, casadi {casadi.__version__}")
    meta = {"runs": a.runs, "started": started, "machine": machine, "load_before": load_before,
            "load_after": tuple(round(x, 2) for x in os.getloadavg()), "wall_s": time.perf_counter() - t_all,
            "notes": NOTES}
    print(write(rows, profiles, meta, Path(a.out)).read_text())


NOTES = [
    "## Notes", "",
    "- **A bound on the ratio.** A warm solve from a start runs the evaluator at the start (it chooses the "
    "mechanism, i.e. the slip signs that fix the friction directions) and again at `theta*` (the check that "
    "guards the optimum), unless `theta*` is the start itself (no free parameters: the start's evaluation is the "
    "check). SLSQP costs its evaluator calls and nothing else. With IPOPT for free, the ratio is therefore at most "
    "n / 2 for a baseline of n calls: 10x needs SLSQP to take 20 calls or more, plus 10 calls per evaluator-time "
    "of IPOPT. On the small families IPOPT is 1 to 3 evaluator-times (5 to 25 ms, 0.5 to 0.9 ms per iteration "
    "of IPOPT's own work: the function evaluations are about 2 % of it), so the target holds only where SLSQP "
    "needs on the order of 50 calls or more (the frictional zigzag: 130). A family without parameters (the X) "
    "costs one evaluator call plus IPOPT, always more than SLSQP's single call.",
    "- **Never slower than SLSQP** fails where SLSQP takes 1 to 5 calls: the X, the lattices (SLSQP's finite "
    "differences step off the admissible set, see the penalty and stop: it returns the start, or fails from a "
    "non-uniform start, whereas the NLP solves them), and short paths.",
    "- **Done here without changing any result** (checked: theta, e, status, notes and the check's e are "
    "identical to the previous code on every case of this table and a symmetric 2x2 lattice): the check at "
    "`theta*` reuses the start's evaluation when `theta*` is the start; the symmetry-breaking check rebuilds and "
    "evaluates its candidate only when the candidate's e is lower (only then can it replace the symmetric "
    "optimum); the topology check tries the identity of domain numbers before networkx's VF2 search.",
    "- **Not done (they would change results or weaken a guard):** skipping the NLP for families without "
    "parameters (the evaluator's e would replace the NLP's), other IPOPT passes or options (the L-BFGS pass "
    "is there for the degenerate problems), dropping the check at `theta*` or the symmetry-breaking check "
    "(which, on symmetric families, is up to half of the warm time: a second IPOPT solve). Memoising evaluations "
    "or configurations per start would make this 'warm' row fast without helping a ranking or a sweep (they never "
    "solve the same scene from the same start twice), so it is not done either.",
    "- **The resumed row of x-half-x** (the sweep's path) is slower than its warm row: the symmetry-breaking "
    "check's full NLP, from the resumed optimum pushed off the fixed points, runs into IPOPT's iteration cap in "
    "its L-BFGS pass (measured: 1074 iterations, 0.71 s of 0.8 s) and then converges with the exact Hessian to a "
    "higher e; from the family's start the same check takes about 30 iterations. A matter of IPOPT's path from "
    "that push, not of repeated work.",
    "- **The evaluator's own cost** on frictional layouts is mostly the slip-sign LPs (`sbopt.mechanisms`): "
    "per LP about a third is HiGHS, the rest the Python around it (a `highspy.Highs` object per LP, the "
    "violation checks). Making it cheaper speeds up both methods alike, so it leaves the ratio where it is or "
    "lowers it.",
]

if __name__ == "__main__":
    main()
