"""Per-family cost of the branched templates against the reflecting-path families, with the error.

For the frictional scene (mu = 0.226, mu_w = 0.12) at tan(beta) = 0.5, 0.7 and 1.0, every branched
template and every reflecting path (with its mirror pair) up to 3 reflections is solved by its own
FamilySolver (the compile included, the NLP cache off). The error is |e_NLP - e_evaluator| at the
NLP's optimum (the evaluator is the independent check). A second table gives each family's time in
the search itself (``solve_families`` over the branched space at 4x4 / 3, one process, outcome and NLP
caches off: the screens, the starts, the retries and the failures included). Writes
docs/benchmarks/branched_speed.{md,csv}.

    PYTHONPATH=src nice python benchmarks/branched_speed.py
"""

import csv
import statistics
import sys
import time
from pathlib import Path

from sbopt.evaluate import evaluate
from sbopt.families import mirrored, reflecting_paths, x_pattern
from sbopt.families.branched import branched_families
from sbopt.nlp import FamilySolver, cache
from sbopt.scene import Scene
from sbopt.search.generate import generate_families
from sbopt.search.run import solve_families

ROOT = Path(__file__).parents[1]
ASPECTS = (0.5, 0.7, 1.0)


def run(fam, scene) -> dict:
    t0 = time.perf_counter()
    try:
        res = FamilySolver(fam).solve(scene)
    except RuntimeError as exc:
        return {"time_s": time.perf_counter() - t0, "status": f"no start ({str(exc)[:40]})", "ok": False}
    dt = time.perf_counter() - t0
    ok = bool(res.success and res.realized)
    err = None
    if ok:  # against the evaluator at the layout the result stands for (merged bands: the merged layout)
        ev = (evaluate(scene, fam.configuration(res.theta, scene.box)) if res.configuration is not None
              else res.boundary[1])
        err = abs(res.dissipation - ev.dissipation)
    return {"time_s": dt, "status": res.status, "ok": ok, "s": res.stress_ratio if ok else None, "error": err,
            "n_params": fam.n_params}


def main() -> None:
    cache.disable()
    paths = list(reflecting_paths(3))
    paths += [mirrored(p) for p in paths if dict(p.meta).get("start") is not None and p.n_params]
    # one untimed solve first, so that no row pays the process's imports (scipy.linalg alone is 0.6 s)
    FamilySolver(x_pattern()).solve(Scene.from_aspect(ASPECTS[0], 0.226, wall_friction=0.12))
    rows = []
    for t in ASPECTS:
        sc = Scene.from_aspect(t, 0.226, wall_friction=0.12)
        for kind, fams in (("branched", branched_families()), ("path", paths)):
            for fam in fams:
                r = run(fam, sc)
                rows.append({"aspect": t, "kind": kind, "family": fam.name, **r})
                print(t, fam.name, f"{r['time_s']:.2f}", r["status"], r.get("error"), file=sys.stderr, flush=True)
    out = ROOT / "docs" / "benchmarks"
    keys = ["aspect", "kind", "family", "n_params", "time_s", "status", "ok", "s", "error"]
    with open(out / "branched_speed.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    lines = ["| tan(beta) | kind | families | solved | median time (s) | median time of the solved (s) | max time (s) "
             "| max error abs(e_NLP - e_eval) |",
             "|---|---|---|---|---|---|---|---|"]
    for t in ASPECTS:
        for kind in ("branched", "path"):
            sel = [r for r in rows if r["aspect"] == t and r["kind"] == kind]
            ok = [r for r in sel if r["ok"]]
            errs = [r["error"] for r in ok if r["error"] is not None]
            lines.append(f"| {t:g} | {kind} | {len(sel)} | {len(ok)} | {statistics.median(r['time_s'] for r in sel):.2f} | "
                         f"{statistics.median(r['time_s'] for r in ok):.2f} | "
                         f"{max(r['time_s'] for r in sel):.2f} | {max(errs):.1e} |" if errs else
                         f"| {t:g} | {kind} | {len(sel)} | 0 | - | - | - | - |")
    lines.append("")
    lines.append("| tan(beta) | template | parameters | time (s) | status | s | error |")
    lines.append("|---|---|---|---|---|---|---|")
    for r in rows:
        if r["kind"] == "branched":
            s = "-" if r.get("s") is None else f"{r['s']:.6f}"
            e = "-" if r.get("error") is None else f"{r['error']:.1e}"
            lines.append(f"| {r['aspect']:g} | {r['family']} | {r.get('n_params', '-')} | {r['time_s']:.2f} | "
                         f"{r['status']} | {s} | {e} |")
    lines += ["", "In the search (`solve_families`, branched space, 4x4 / 3, one process, caches off; every outcome "
              "of the kind, failures included; the path families are the reflecting paths and their mirror pairs):",
              "", "| tan(beta) | kind | families | mean time (s) | median time (s) "
              "| ratio of the means to the paths' |", "|---|---|---|---|---|---|"]
    fams = generate_families(4, 3, space="branched")
    for t in ASPECTS:
        sc = Scene.from_aspect(t, 0.226, wall_friction=0.12)
        outs = solve_families(sc, fams, workers=1, progress=False)
        kinds = {"branched": [], "path": []}
        for fam, oc in zip(fams, outs):
            kind = "branched" if fam.kind == "branched" else ("path" if fam.kind in ("path", "mirrored") else None)
            if kind:
                kinds[kind].append(oc.time_s)
        base = statistics.mean(kinds["path"])
        for kind, ts in kinds.items():
            lines.append(f"| {t:g} | {kind} | {len(ts)} | {statistics.mean(ts):.3f} | {statistics.median(ts):.3f} | "
                         f"{statistics.mean(ts) / base:.1f}x |")
    load = Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"
    (out / "branched_speed.md").write_text(
        "# Branched templates against reflecting paths: time per family and error\n\n"
        "Made by `benchmarks/branched_speed.py` (one FamilySolver per family, compile included, NLP cache off, "
        f"mu = 0.226, mu_w = 0.12; the 2-core machine, shared: load average {load} at the end). The error is "
        "|e_NLP - e_evaluator| at the NLP's optimum. A failed path family (no admissible start, or not "
        "realizable) usually ends fast, so the median over all families flatters the paths; the median over "
        "the solved ones compares like with like.\n\n" + "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
