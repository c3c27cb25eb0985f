"""Convergence table of the global layout LP (frictionless walls) and a solver comparison.

Writes docs/figures/layout-convergence.{md,csv} and docs/figures/layout-solvers.md and
prints them. Frictionless walls, mu = 0.3, two aspect ratios; grids up to 41x41 with
member adding, and the full candidate set where it fits (up to 25x25). The error is
measured against the paper's s_min = (mu + sqrt(1 + mu^2))^2, which bounds every
mechanism from below (docs/layout-lp.md, section 4).

    PYTHONPATH=src python benchmarks/bench_layout.py [--quick]
"""

import argparse
import csv
import time
from pathlib import Path

from sbopt import theory
from sbopt.layout import layout_search
from sbopt.layout.grid import Grid
from sbopt.layout import lp
from sbopt.layout.lp import solve_lp
from sbopt.scene import Scene

ROOT = Path(__file__).parents[1]
MU = 0.3


def convergence(aspects, grids, full_max):
    smin = theory.stress_ratio_min(MU)
    rows = []
    for aspect in aspects:
        scene = Scene.from_aspect(aspect, MU)
        for n in grids:
            for full in (False, True):
                if full and n > full_max:
                    continue
                t0 = time.perf_counter()
                r = layout_search(scene, (n, n), full=full)
                dt = time.perf_counter() - t0
                rows.append({
                    "aspect": aspect, "grid": f"{n}x{n}", "method": "full" if full else "member adding",
                    "candidates_total": r.candidates_total, "candidates": r.candidates, "rounds": len(r.rounds),
                    "per_round": " ".join(f"{x.candidates}+{x.added}" for x in r.rounds),
                    "stress_ratio": r.stress_ratio, "bound": r.stress_ratio_bound,
                    "error": r.stress_ratio - smin, "time_s": dt, "bands": len(r.bands),
                })
                print(rows[-1], flush=True)
    return rows


def solvers(n=17, aspect=1.0):
    g = Grid.from_box(1.0, aspect, n, n)
    cand = g.candidates()
    out = []
    for name, kw in (("HiGHS dual simplex (vertex)", dict(solver="HIGHS", vertex=True, simplex=True)),
                     ("HiGHS IPM + crossover (vertex)", dict(solver="HIGHS", vertex=True)),
                     ("HiGHS IPM, no crossover", dict(solver="HIGHS", vertex=False)),
                     ("Clarabel", dict(solver="CLARABEL"))):
        saved = dict(lp.HIGHS_OPTIONS)
        if kw.pop("simplex", False):
            lp.HIGHS_OPTIONS["solver"] = "simplex"
        t0 = time.perf_counter()
        try:
            sol = solve_lp(g, cand, MU, 0.0, **kw)
        except RuntimeError as exc:  # e.g. "optimal_inaccurate": reported, not used
            out.append((name, len(cand), float("nan"), time.perf_counter() - t0, str(exc)))
            print(out[-1], flush=True)
            continue
        finally:
            lp.HIGHS_OPTIONS.clear()
            lp.HIGHS_OPTIONS.update(saved)
        dt = time.perf_counter() - t0
        nnz = int((abs(sol.slip) > 1e-7 * abs(sol.slip).max()).sum())
        out.append((name, len(cand), sol.stress_ratio, dt, nnz))
        print(out[-1], flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="grids up to 17x17 only")
    ap.add_argument("--solvers-only", action="store_true", help="only the solver comparison")
    a = ap.parse_args()
    out = ROOT / "docs" / "figures"
    if not a.solvers_only:
        convergence_report(a.quick, out)
    sv = solvers()
    smd = ["| solver | candidates | s | time [s] | active bands |", "|---|---|---|---|---|"]
    smd += [f"| {n} | {c} | {s:.10f} | {t:.2f} | {k} |" for n, c, s, t, k in sv]
    (out / "layout-solvers.md").write_text("\n".join(smd) + "\n")
    print("\n".join(smd))


def convergence_report(quick, out):
    grids = (5, 9, 17) if quick else (5, 9, 17, 25, 33, 41)
    rows = convergence((1.0, 0.5), grids, full_max=25)
    out.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0])
    with open(out / "layout-convergence.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    smin = theory.stress_ratio_min(MU)
    md = [f"Frictionless walls, mu = {MU}, s_min = {smin:.10f}. Error = s - s_min.", "",
          "| tan(beta) | grid | method | candidates (full set) | in final LP | rounds | s | certified lower bound | error | time [s] |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['aspect']} | {r['grid']} | {r['method']} | {r['candidates_total']} | {r['candidates']} | "
                  f"{r['rounds']} | {r['stress_ratio']:.10f} | {r['bound']:.10f} | {r['error']:.3e} | {r['time_s']:.2f} |")
    md += ["", "Candidates per member-adding round (in the LP + added after it):", ""]
    md += [f"- tan(beta) = {r['aspect']}, {r['grid']}: {r['per_round']}" for r in rows if r["method"] == "member adding"]
    (out / "layout-convergence.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
