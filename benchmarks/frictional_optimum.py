"""Write docs/figures/frictional-optimum.{csv,png} and print the table of docs/frictional-optimum.md.

For the paper's frictional scene (mu = 0.226, mu_w = 0.12) at 16 aspect ratios from 0.3 to 3, the
ranking's best configuration in the paper's space and in the branched space (same limits: lattices
q, r <= 3, paths up to 2 reflections; the branched space adds the templates and the polished
11 x 11 grid layout), next to the X and incomplete-X curves. For each best, the evaluator at its
bands gives the largest wall slip (the paper: the X is the only configuration without wall slip).

    PYTHONPATH=src nice python benchmarks/frictional_optimum.py
"""

import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.plot.friction import frictional_curves, plot_frictional_curve
from sbopt.ranking import rank
from sbopt.scene import Scene

ROOT = Path(__file__).parents[1]
MU, MU_W = 0.226, 0.12
LIMITS = {"max_cells": 3, "max_reflections": 2}


def wall_slip(scene: Scene, bands) -> float:
    """The largest |slip| of a wall contact of the layout (the evaluator)."""
    ev = evaluate(scene, Configuration.from_bands(scene.box, bands))
    slips = [] if ev.contact_slip is None else np.abs(ev.contact_slip)
    return float(np.max(slips)) if len(slips) else 0.0


def figure(rows, curves):
    """Left: the best s of each space on the X and incomplete-X curves; right: the branched space's gain."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11.5, 4.4))
    left, right = fig.subplots(1, 2)
    best = [(r["aspect"], r["paper_s"], "paper space") for r in rows]
    best += [(r["aspect"], r["branched_s"], "branched space") for r in rows]
    plot_frictional_curve(MU, MU_W, best=best, curves=curves, ax=left)
    left.set_title("best s in each space, the X and the incomplete X", fontsize=10)
    beta = [r["beta_deg"] for r in rows]
    right.plot(beta, [r["branched_s"] - r["paper_s"] for r in rows], "o-", color="C4", ms=4,
               label="branched best - paper best")
    right.axhline(0.0, color="0.5", lw=0.8)
    right.set_xlabel("angle of the diagonal beta (degrees)")
    right.set_ylabel("difference of the best s")
    right.set_title("what the branched space gains", fontsize=10)
    right.legend(fontsize=8)
    fig.tight_layout()
    return fig


def main(n: int = 16) -> None:
    rows = []
    for t in np.linspace(0.3, 3.0, n):
        sc = Scene.from_aspect(float(t), MU, wall_friction=MU_W)
        row = {"aspect": float(t), "beta_deg": math.degrees(math.atan(t))}
        for space in ("paper", "branched"):
            t0 = time.perf_counter()
            r = rank(sc, progress=False, workers=2, space=space, **LIMITS)
            best = r.configurations[0]
            row[f"{space}_best"] = best.family
            row[f"{space}_s"] = best.stress_ratio
            row[f"{space}_unique"] = bool(r.optimum["unique"])
            row[f"{space}_margin"] = r.optimum["margin"]
            row[f"{space}_wall_slip"] = wall_slip(sc, best.bands)
            row[f"{space}_time_s"] = time.perf_counter() - t0
            if space == "branched":
                g = r.optimum.get("global_check", {})
                row["grid_s"] = g.get("grid_stress_ratio")
                row["grid_below_best_family"] = g.get("below_best")
        rows.append(row)
        print(f"{t:.3f} paper {row['paper_best']} {row['paper_s']:.6f} | branched {row['branched_best']} "
              f"{row['branched_s']:.6f} ({row['paper_time_s']:.0f} s + {row['branched_time_s']:.0f} s)",
              file=sys.stderr, flush=True)
    curves = frictional_curves(MU, MU_W, (0.3, 3.0), 60)
    out = ROOT / "docs" / "figures"
    with open(out / "frictional-optimum.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    figure(rows, curves).savefig(out / "frictional-optimum.png", dpi=120)
    print("| tan(beta) | paper: best | s | unique | wall slip | branched: best | s | unique | wall slip | 11x11 grid s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        g = "-" if r["grid_s"] is None else f"{r['grid_s']:.5f}"
        print(f"| {r['aspect']:.3f} | {r['paper_best']} | {r['paper_s']:.5f} | {'yes' if r['paper_unique'] else 'no'} | "
              f"{r['paper_wall_slip']:.2g} | {r['branched_best']} | {r['branched_s']:.5f} | "
              f"{'yes' if r['branched_unique'] else 'no'} | {r['branched_wall_slip']:.2g} | {g} |")
    total = sum(r["paper_time_s"] + r["branched_time_s"] for r in rows)
    print(f"\n{len(rows)} aspect ratios, {total:.0f} s in all")


def crossing(competitor, lo: float, hi: float, steps: int = 8) -> float:
    """The aspect ratio in [lo, hi] where ``competitor(scene)`` (its best s) meets the X (closed form),
    by bisection on the sign of s_competitor - s_X - 1e-7 (the X wins where it is positive)."""
    from sbopt import theory

    def gap(t):
        return competitor(Scene.from_aspect(t, MU, wall_friction=MU_W)) - float(theory.x_stress_ratio(t, MU)) - 1e-7

    g_lo = gap(lo)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if (gap(mid) > 0) == (g_lo > 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def family_best(fam):
    from sbopt.nlp import FamilySolver

    solver = FamilySolver(fam)

    def best(scene):
        res = solver.solve(scene)
        return res.check.stress_ratio if res.success and res.check is not None and res.check.realizable else np.inf
    return best


def grid_best(nodes: int = 11):
    from sbopt.search.grid import grid_outcome

    def best(scene):
        oc, _ = grid_outcome(scene, nodes)
        return oc.result.stress_ratio if oc.verdict == "solved" else np.inf
    return best


def gaps(out_path) -> None:
    """The numbers of docs/frictional-optimum.md's "where the X is unique" beyond the table: x-half-x's
    best of four starts against the X near the lower end, the grid layout against the X near the upper
    end, and the idle lenses' slip at 1.25. Written to ``out_path``."""
    from sbopt import theory
    from sbopt.evaluate import evaluate
    from sbopt.families.branched import branched_family
    from sbopt.nlp import FamilySolver

    fam = branched_family("x-half-x")
    solver = FamilySolver(fam)
    lines = ["# x-half-x (best of 4 starts: theta0 and 3 retry_theta draws, seeds 1-3) minus the X's closed form"]
    for t in (1.02, 1.10, 1.15, 1.20, 1.22, 1.25, 1.27):
        sc = Scene.from_aspect(t, MU, wall_friction=MU_W)
        best, idle = np.inf, None
        for seed in range(4):
            th = fam.retry_theta(np.random.default_rng(seed)) if seed else None
            try:
                r = solver.solve(sc, theta0=th)
            except RuntimeError:
                continue
            if r.success and r.check is not None and r.check.realizable and r.check.stress_ratio < best:
                best = r.check.stress_ratio
                ev = evaluate(sc, fam.configuration(r.theta, sc.box))
                slip = np.abs(ev.segment_slip)
                idle = float(slip.min() / slip.max())
        lines.append(f"tan(beta) = {t:.2f}: s - s_X = {best - float(theory.x_stress_ratio(t, MU)):.3e}; "
                     f"smallest/largest segment slip = {idle:.2e}")
    lines.append("# the polished 11 x 11 grid layout minus the X's closed form")
    g = grid_best(11)
    for t in (1.92, 2.00, 2.05, 2.10):
        sc = Scene.from_aspect(t, MU, wall_friction=MU_W)
        lines.append(f"tan(beta) = {t:.2f}: s - s_X = {g(sc) - float(theory.x_stress_ratio(t, MU)):.3e}")
    Path(out_path).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    if "--gaps" in sys.argv:
        gaps(ROOT / "docs" / "figures" / "frictional-optimum-gaps.txt")
    elif "--figure-only" in sys.argv:  # redraw from the CSV of the last run
        with open(ROOT / "docs" / "figures" / "frictional-optimum.csv") as fh:
            rows = [{k: (float(v) if v and (k.endswith("_s") or k in ("aspect", "beta_deg")) else v) for k, v in r.items()}
                    for r in csv.DictReader(fh)]
        figure(rows, frictional_curves(MU, MU_W, (0.3, 3.0), 60)).savefig(
            ROOT / "docs" / "figures" / "frictional-optimum.png", dpi=120)
    else:
        main()
