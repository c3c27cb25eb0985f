"""How stable a ranking is under round-off-sized changes of the scene: the optimum, its class, and which
families the search decides.

For each reference scene of issue 12 (frictionless walls at tan(alpha_MC) / tan(beta) = 2, 3/2 and
sqrt(2), the issue's 0.6; frictional walls, mu = 0.226 and mu_w = 0.12, at tan(beta) = 1.0, 1.25 and 1.6)
the 4x4 / 3 ranking is run at the aspect ratio a and at a (1 + k delta), k = -2, -1, 1, 2, for delta =
1e-12 and 1e-9 (in one process, its compiled solvers forgotten before every ranking, as a new process
would start; the outcome cache off). Reported beside each scene: the optimum's e and the largest change
of it, which should be of the order of |de*/da| a k delta (its "error" is that change against the
slope measured by the central difference at the largest delta); whether the optimum class keeps its
members; the number of classes; every family whose verdict (solved or not) differs from the one at a;
and every family whose e along k = -2..2 jumps (a second difference of three consecutive values beyond
the ranking's rtol, where a smooth change gives round-off): IPOPT reached another local optimum of that
family's NLP at one of the points. A family that is decided at a but
not at a neighbour is one that the solver finds or loses by round-off (it is reported as
``solver_failed`` with its reasons where it is lost, never dropped silently); a family at another local
optimum can leave or join a degenerate optimum class. Each family's e is the best of the starts the
search tried, a local optimum of its NLP, not a proved minimum over the family.

Run: PYTHONPATH=src python benchmarks/rank_stability.py [--quick] [--out docs/benchmarks]
Writes rank_stability.md and rank_stability.csv (about 4 minutes on 2 cores; --quick: two scenes,
delta = 1e-12 only).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
os.environ["SBOPT_NO_RESULT_CACHE"] = "1"  # every ranking solved, none read back

from sbopt import theory  # noqa: E402
from sbopt.ranking import rank  # noqa: E402
from sbopt.scene import Scene  # noqa: E402
from sbopt.search.run import clear_solvers  # noqa: E402

MU, MU_F, MU_W = 0.2176, 0.226, 0.12
T_MC = math.tan(float(theory.alpha_mc(MU)))
SCENES = [  # (label, tan(beta), mu, mu_w)
    ("tan(alpha_MC)/tan(beta) = 2", T_MC / 2, MU, 0.0),
    ("tan(alpha_MC)/tan(beta) = 3/2", T_MC / 1.5, MU, 0.0),
    ("tan(alpha_MC)/tan(beta) = sqrt(2)", T_MC / math.sqrt(2), MU, 0.0),
    ("tan(beta) = 0.6", 0.6, MU, 0.0),
    ("frictional walls, tan(beta) = 1.0", 1.0, MU_F, MU_W),
    ("frictional walls, tan(beta) = 1.25", 1.25, MU_F, MU_W),
    ("frictional walls, tan(beta) = 1.6", 1.6, MU_F, MU_W),
]
STEPS = (-2, -1, 1, 2)


def one(aspect: float, mu: float, mu_w: float, workers: int) -> dict:
    clear_solvers()
    t0 = time.perf_counter()
    r = rank(Scene.from_aspect(aspect, mu, wall_friction=mu_w), progress=False, workers=workers)
    d = r.to_dict()
    verdict = {c["family"]: "solved" for c in d["configurations"]}
    e = {c["family"]: float(c["dissipation"]) for c in d["configurations"]}
    for c in d["configurations"]:
        for a in c.get("aliases", ()):
            verdict[a] = "solved"
            e[a] = float(c["dissipation"])
    for f in d["failures"]:
        verdict[f["family"]] = "solver_failed"
    best = r.classes[0]
    members = frozenset(r.configurations[i].family for i in best.members)
    return {"e": float(best.dissipation), "members": members, "classes": len(r.classes), "verdict": verdict,
            "family_e": e, "rtol": float(d["limits"]["rtol"]), "time": time.perf_counter() - t0}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=None, help="folder for rank_stability.md/.csv (default: print only)")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    scenes = SCENES[3:5] if args.quick else SCENES
    deltas = (1e-12,) if args.quick else (1e-12, 1e-9)
    rows, t_all = [], time.perf_counter()
    for label, a, mu, mu_w in scenes:
        base = one(a, mu, mu_w, args.workers)
        for delta in deltas:
            runs = {k: one(a * (1 + k * delta), mu, mu_w, args.workers) for k in STEPS}
            slope = (runs[2]["e"] - runs[-2]["e"]) / (4 * delta * a)  # de*/da by the central difference
            de = max(abs(runs[k]["e"] - base["e"]) for k in STEPS)
            err = max(abs(runs[k]["e"] - base["e"] - slope * k * delta * a) for k in STEPS)
            flips = sorted({n for k in STEPS for n in set(base["verdict"]) | set(runs[k]["verdict"])
                            if runs[k]["verdict"].get(n) != base["verdict"].get(n)})
            # a family's e along k = -2..2 is linear in k up to round-off (its own slope, which can be large: a
            # lattice near phi has e ~ 128 and de/da ~ -2e4); a second difference of three consecutive values
            # beyond the ranking's rtol is a jump: another local optimum of the family's NLP
            seq = [runs[-2], runs[-1], base, runs[1], runs[2]]
            moved = sorted({n for n in base["family_e"] for i in range(3)
                            if all(n in x["family_e"] for x in seq[i:i + 3])
                            and abs(seq[i]["family_e"][n] - 2 * seq[i + 1]["family_e"][n] + seq[i + 2]["family_e"][n])
                            > base["rtol"] * abs(base["family_e"][n])})
            rows.append({
                "scene": label, "tan(beta)": f"{a:.12g}", "delta": f"{delta:g}", "e*": f"{base['e']:.12g}",
                "max abs de*": f"{de:.2e}", "de*/da": f"{slope:.4g}", "error vs slope": f"{err:.2e}",
                "optimum class kept": "yes" if all(runs[k]["members"] == base["members"] for k in STEPS) else "no",
                "classes": " / ".join(str(x["classes"]) for x in (runs[-2], runs[-1], base, runs[1], runs[2])),
                "families flipping": "; ".join(flips) or "none",
                "families at another local optimum": "; ".join(moved) or "none",
                "time per ranking": f"{sum(r['time'] for r in runs.values()) / len(runs):.1f} s",
            })
            print(rows[-1], flush=True)
    total = time.perf_counter() - t_all
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "rank_stability.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        cols = list(rows[0])
        lines = ["# Rankings under round-off-sized changes of the scene", "",
                 f"Generated by `python benchmarks/rank_stability.py` in one run ({time.strftime('%Y-%m-%d %H:%M')} "
                 f"UTC, {total:.0f} s, {args.workers} worker processes). 4x4 lattices / 3 reflections; each scene at "
                 "a (1 + k delta), k = -2, -1, 0, 1, 2 (the classes column lists them in that order). See the "
                 "module docstring for what each column means.", "",
                 "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        lines += ["| " + " | ".join(r[c] for c in cols) + " |" for r in rows]
        (out / "rank_stability.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
