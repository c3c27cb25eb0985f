"""Calibration of the detector: angle error, bar coverage and verdicts on synthetic layouts.

Writes the calibration table of docs/detection.md (``--out``: a Markdown file,
default stdout) from fields of known band angle. Layouts: the diagonal, the X,
lattices 2x1 and 3x2, from the core model (``sbopt.evaluate`` of the family at its
start), in a box whose aspect puts the band at the chosen angle (40-70 deg):
``tan(alpha) = (q / r) Ly / Lx``, ``q = r = 1`` for the diagonal and the X. The
larger box side is 1; grid spacing ``h = 1 / n``; band smoothing ``w``; segment
``l``; noise std in units of the wall speed ``u_y = Ly / 2`` (``eps_yy = 1``), white
(per grid point) or correlated (smoothed over ``2 h``); 3 snapshots; default
pipeline (``detect`` with the default kernel, 200 bootstrap replicates... unless
``--boot``). For each cell, ``--seeds`` noise realisations (and dither seeds):

- ``mean |err|``: mean |detected - true| (deg) over all runs;
- ``cov(clear)``: fraction of the "clear" runs whose 2-sigma bar covers the truth;
- ``bad clear``: "clear" runs with |err| > 2 sigma (must be 0);
- verdicts: counts of clear / weak / none / multiple.

Usage (about 3 minutes of one core)::

    nice -n 10 python benchmarks/calibrate_detection.py --out /tmp/calibration.md
"""

import argparse
import math
import sys
import time
import warnings

import numpy as np

from sbopt.detection.detect import detect
from sbopt.detection.synthetic import domains_from_evaluation, synthetic_field
from sbopt.evaluate import evaluate
from sbopt.families import diagonal, lattice, x_pattern
from sbopt.scene import Scene

LAYOUTS = {"diagonal": (diagonal, 1, 1), "X": (x_pattern, 1, 1), "lattice 2x1": (lambda: lattice(2, 1), 2, 1),
           "lattice 3x2": (lambda: lattice(3, 2), 3, 2)}


def layout(name: str, alpha_deg: float):
    """Domains ``[(polygon, velocity)]``, the box (Lx, Ly) and the exact angle of ``name`` at ``alpha_deg``."""
    make, q, r = LAYOUTS[name]
    ratio = (r / q) * math.tan(math.radians(alpha_deg))  # Ly / Lx
    lx, ly = (1.0, ratio) if ratio <= 1 else (1.0 / ratio, 1.0)
    sc = Scene.from_aspect(ratio, mu=0.2, width=lx)
    fam = make()
    cfg = fam.configuration(fam.theta0, sc.box)
    doms = domains_from_evaluation(cfg, evaluate(sc, cfg))
    return doms, (sc.box.width, sc.box.height), math.degrees(math.atan(q / r * sc.box.height / sc.box.width))


def run_cell(name, alpha, noise, corr, n, w_cells, l_cells, seeds, boot):
    doms, (lx, ly), truth = layout(name, alpha)
    h = max(lx, ly) / n
    nx, ny = int(round(lx / h)), int(round(ly / h))
    rows = []
    for s in range(seeds):
        f = synthetic_field(doms, (lx, ly), nx, ny, width=w_cells * h, noise=noise * ly / 2, seed=1000 + s, nt=3,
                            noise_width=2 * h if corr else 0.0)
        try:
            r = detect(f, l_cells * h, n_boot=boot, seed=s, progress=False)
            rows.append((r.angle_deg - truth, r.angle_err_deg, r.quality))
        except Exception as exc:  # a failure is counted, never hidden
            rows.append((float("nan"), float("nan"), f"error: {type(exc).__name__}"))
    return truth, rows


def summarise(rows):
    err = np.array([r[0] for r in rows])
    sig = np.array([r[1] for r in rows])
    q = [r[2] for r in rows]
    clear = np.array([x == "clear" for x in q])
    cov = np.abs(err) <= 2 * sig
    counts = {k: sum(1 for x in q if x == k) for k in ("clear", "weak", "none", "multiple")}
    counts["error"] = sum(1 for x in q if x.startswith("error"))
    return {
        "mean_abs": float(np.nanmean(np.abs(err))) if np.isfinite(err).any() else float("nan"),
        "mean_sig": float(np.nanmean(sig)) if np.isfinite(sig).any() else float("nan"),
        "cov_clear": float(cov[clear].mean()) if clear.any() else float("nan"),
        "bad_clear": int((clear & ~cov).sum()),
        "n_clear": int(clear.sum()), "counts": counts, "n": len(rows),
        "mean_abs_clear": float(np.mean(np.abs(err[clear]))) if clear.any() else float("nan"),
    }


def fmt_row(label, truth, s):
    c = s["counts"]
    cov = "-" if not np.isfinite(s["cov_clear"]) else f"{100 * s['cov_clear']:.0f} %"
    mac = "-" if not np.isfinite(s["mean_abs_clear"]) else f"{s['mean_abs_clear']:.2f}"
    verdicts = f"{c['clear']}/{c['weak']}/{c['none']}/{c['multiple']}" + (f" ({c['error']} errors)" if c["error"] else "")
    return (f"| {label} | {truth:.2f} | {s['mean_abs']:.2f} | {s['mean_sig']:.2f} | {mac} | {cov} | "
            f"{s['bad_clear']} | {verdicts} |")


HEAD = ("| case | true angle (deg) | mean abs. error (deg) | mean sigma (deg) | mean abs. error, clear | "
        "2-sigma coverage, clear | clear outside 2 sigma | clear/weak/none/multiple |\n|---|---|---|---|---|---|---|---|")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--boot", type=int, default=100)
    ap.add_argument("--n", type=int, default=128, help="grid points along the longer side (default 128)")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    warnings.simplefilter("error")  # nothing but results: a warning is a bug
    t0 = time.process_time()
    out = []
    total = {"rows": []}

    def cell(label, **kw):
        truth, rows = run_cell(**kw, seeds=a.seeds, boot=a.boot)
        total["rows"] += rows
        s = summarise(rows)
        out.append(fmt_row(label, truth, s))
        print(out[-1], file=sys.stderr)

    d = {"n": a.n, "w_cells": 1.5, "l_cells": 12.0, "corr": False}
    out += ["### Layouts, angles and white noise", "",
            f"Grid {a.n} points along the longer side, band smoothing w = 1.5 h, segment l = 12 h, 3 snapshots, "
            f"{a.seeds} seeds per cell. Noise: std in units of the wall speed.", "", HEAD]
    for name in LAYOUTS:
        for alpha in (40.0, 55.0, 70.0):
            for noise in (0.0, 0.05, 0.2):
                cell(f"{name}, {alpha:g} deg, white {100 * noise:g} %", name=name, alpha=alpha, noise=noise, **d)
    out += ["", "### Correlated noise (smoothed over 2 h)", "", HEAD]
    for name in ("diagonal", "lattice 3x2"):
        for noise in (0.05, 0.1, 0.2):
            cell(f"{name}, 55 deg, correlated {100 * noise:g} %", name=name, alpha=55.0, noise=noise,
                 **{**d, "corr": True})
    out += ["", "### Band width against the segment (lattice 3x2, 55 deg, white 5 %)", "", HEAD]
    for w in (0.8, 1.5, 3.0, 5.0):
        cell(f"w = {w:g} h = {w / 12:.2f} l", name="lattice 3x2", alpha=55.0, noise=0.05, **{**d, "w_cells": w})
    out += ["", "### Grid resolution (lattice 3x2, 55 deg, white 5 %, w and l fixed in box units)", "", HEAD]
    for n in (64, 128, 256):
        cell(f"{n} points (w = {1.5 * n / a.n:g} h, l = {12 * n / a.n:g} h)", name="lattice 3x2", alpha=55.0,
             noise=0.05, n=n, w_cells=1.5 * n / a.n, l_cells=12.0 * n / a.n, corr=False)
    out += ["", "### Beyond the range: where the verdict must stop saying clear (lattice 3x2, 55 deg)", "", HEAD]
    for noise in (0.5, 1.0, 2.0):
        cell(f"white {100 * noise:g} %", name="lattice 3x2", alpha=55.0, noise=noise, **d)
    for w in (8.0, 12.0):
        cell(f"white 5 %, w = {w:g} h = {w / 12:.2f} l", name="lattice 3x2", alpha=55.0, noise=0.05,
             **{**d, "w_cells": w})
    out += ["", "### The issue's case (3x2 lattice, 1 x 0.8 box, 200 x 160, w = 3 h, l = 12 h, white 5 %)", "", HEAD]
    cell("issue 14, 3x2 noisy", name="lattice 3x2", alpha=math.degrees(math.atan(1.2)), noise=0.05, n=200,
         w_cells=3.0, l_cells=12.0, corr=False)
    s = summarise(total["rows"])
    cpu = time.process_time() - t0
    out += ["", f"All {s['n']} runs: {s['n_clear']} clear, 2-sigma coverage of the clear runs "
            f"{100 * s['cov_clear']:.1f} %, clear runs outside their 2-sigma bar: {s['bad_clear']}; "
            f"verdicts clear/weak/none/multiple {s['counts']['clear']}/{s['counts']['weak']}/"
            f"{s['counts']['none']}/{s['counts']['multiple']}, errors {s['counts']['error']}. CPU {cpu:.0f} s."]
    text = "\n".join(out) + "\n"
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
