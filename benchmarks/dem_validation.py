"""The numbers of docs/dem-validation.md: `sbopt compare` over the validation ensembles.

The ensembles are made first (one process, ``nice -n 10``; cost in docs/dem-validation.md)::

    sbopt simulate --particles 600 --aspect 0.5,1,2 --seed 0:3 --strain 0.15 --out VAL/frictionless
    sbopt simulate --particles 600 --aspect 0.6,0.9,1.2,1.6,2.2 --seed 0:2 --wall-friction-micro 0.3 \\
        --strain 0.15 --out VAL/frictional

then::

    PYTHONPATH=src python benchmarks/dem_validation.py VAL [--max-cells 4 --max-reflections 3]

prints the tables (markdown) and writes ``docs/figures/dem_frictionless.png`` and
``docs/figures/dem_frictional.png`` (the `sbopt compare --figure` of each ensemble).
"""

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

from sbopt import theory

ROOT = Path(__file__).resolve().parents[1]


def compare(dirs, figure, max_cells, max_reflections):
    cmd = [sys.executable, "-m", "sbopt.cli", "compare", *map(str, dirs), "--figure", str(figure),
           "--max-cells", str(max_cells), "--max-reflections", str(max_reflections)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"compare failed: {r.stderr.strip()}")
    return json.loads(r.stdout)


def cost(dirs):
    cpu = [json.loads((d / "run.json").read_text())["cpu_time_s"] for d in dirs]
    wall = [json.loads((d / "run.json").read_text())["wall_time_s"] for d in dirs]
    return sum(cpu), sum(wall)


def per_run_table(res):
    lines = ["| run | aspect (window mean) | s | window (strain) | alpha_MC(s) (deg) | detected angle (deg) | "
             "detected - alpha_MC (deg) |", "|---|---|---|---|---|---|---|"]
    for r in res["runs"]:
        name = Path(r["source"]["run_dir"]).name
        s, a, g = r["stress_ratio"], r["alpha_mc_deg"], r["angle_deg"]
        w = r["window"]["strain"]
        diff = "-" if g["value"] is None else f"{g['value'] - a['value']:+.1f} +- {math.hypot(g['stderr'], a['stderr']):.1f}"
        gtxt = "-" if g["value"] is None else f"{g['value']:.1f} +- {g['stderr']:.1f}"
        lines.append(f"| {name} | {r['aspect']:.3f} | {s['value']:.3f} +- {s['stderr']:.3f} | {w[0]:.3f}-{w[1]:.3f} | "
                     f"{a['value']:.1f} +- {a['stderr']:.1f} | {gtxt} | {diff} |")
    return lines


def by_aspect(res):
    groups = {}
    for r in res["runs"]:
        groups.setdefault(r["source"]["aspect_initial"], []).append(r)
    lines = ["| initial aspect | runs | mean window aspect | mean s | spread of s (std/sqrt n) | mean angle (deg) | "
             "alpha_MC(mean s) (deg) |", "|---|---|---|---|---|---|---|"]
    for t in sorted(groups):
        g = groups[t]
        s = np.array([r["stress_ratio"]["value"] for r in g])
        ang = np.array([r["angle_deg"]["value"] for r in g if r["angle_deg"]["value"] is not None])
        se = s.std(ddof=1) / math.sqrt(s.size) if s.size > 1 else float("nan")
        a_mc = math.degrees(theory.alpha_mc(theory.mu_from_stress_ratio(s.mean())))
        lines.append(f"| {t:g} | {len(g)} | {np.mean([r['aspect'] for r in g]):.3f} | {s.mean():.3f} | {se:.3f} | "
                     f"{ang.mean():.1f} | {a_mc:.1f} |")
    return lines


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("val", type=Path)
    ap.add_argument("--max-cells", type=int, default=4)
    ap.add_argument("--max-reflections", type=int, default=3)
    a = ap.parse_args()
    figs = ROOT / "docs" / "figures"
    out = []
    for name in ("frictionless", "frictional"):
        dirs = sorted(p for p in (a.val / name).iterdir() if (p / "run.json").is_file())
        if not dirs:
            continue
        res = compare(dirs, figs / f"dem_{name}.png", a.max_cells, a.max_reflections)
        (a.val / f"compare_{name}.json").write_text(json.dumps(res, indent=1))
        cpu, wall = cost(dirs)
        out += [f"## {name}", "", f"{len(dirs)} runs, simulation CPU {cpu:.0f} s (wall {wall:.0f} s)", ""]
        out += per_run_table(res) + [""] + by_aspect(res) + [""]
        c = res["constant_stress_ratio"]
        out.append(f"pooled s = {res['stress_ratio']['value']:.4f} +- {res['stress_ratio']['stderr']:.4f}, "
                   f"chi2 = {c['chi2']:.1f} for {c['dof']} dof; pooled angle = {res['angle_deg']['value']:.2f} +- "
                   f"{res['angle_deg']['stderr']:.2f}; alpha_MC(pooled s) = {res['alpha_mc_deg']['value']:.2f} +- "
                   f"{res['alpha_mc_deg']['stderr']:.2f}")
        preds = res["prediction"].get("per_aspect", [res["prediction"]])
        out += ["", "| aspect | mu | mu_w | predicted s | optimal |", "|---|---|---|---|---|"]
        for p in preds:
            lab = ", ".join(p["classes"][0]["labels"]) if p.get("classes") else "-"
            sp = f"{p['stress_ratio']:.4f}" if p.get("stress_ratio") is not None else "-"
            out.append(f"| {p['scene']['aspect']:.3f} | {p['scene']['mu']:.4f} | {p['scene']['wall_friction']:.4f} | "
                       f"{sp} | {lab} |")
        fr = res.get("frictional")
        if fr:
            out += ["", "| aspect | s (mean over realisations) | error | realisations | X(mu_fit) | incomplete X |",
                    "|---|---|---|---|---|---|"]
            xs = fr.get("x", {}).get("curve_at_points") or [None] * len(fr["points"])
            ix = fr.get("incomplete-x", {}).get("curve_at_points") or [None] * len(fr["points"])
            for p, xv, iv in zip(fr["points"], xs, ix):
                f = (lambda v: "-" if v is None else f"{v:.3f}")
                out.append(f"| {p['aspect']:.3f} | {p['stress_ratio']:.3f} | {p['stderr']:.3f} | {p['realisations']} | "
                           f"{f(xv)} | {f(iv)} |")
            for m in ("x", "incomplete-x"):
                f = fr.get(m, {})
                if "params" in f:
                    out.append(f"- fit {m}: " + ", ".join(f"{k} = {v['value']:.4f} +- {v['stderr']:.4f}"
                                                          for k, v in f["params"].items())
                               + f"; chi2 = {f['residual']:.1f} for {f['dof']} dof")
                else:
                    out.append(f"- fit {m}: {f.get('error')}")
        out.append("")
    print("\n".join(out))


if __name__ == "__main__":
    main()
