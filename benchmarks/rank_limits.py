"""`sbopt rank` at the limits researchers use: time, memory and the accounting of every family.

Each row runs `sbopt rank` as a subprocess (process start-up included) three times on one cache
folder: "cold" (a fresh folder: everything built and solved, and stored), "warm NLPs" (the
compiled NLPs read back, the family outcomes not: `SBOPT_NO_RESULT_CACHE=1`, every family solved
again), and "warm" (the default: the family outcomes read back too, as a user's second run of the
same ranking). Each records the wall time, the CPU time, the peak RSS of the largest process of that
run, the outcome counts and the optimum: its stress ratio s and the gap to the paper's
s_min = (mu + sqrt(1 + mu^2))^2, the lower bound of every layout with frictionless walls (the
"error" beside the time). A 100-point catalogue at 4x4 / 3 is timed through the Python API (two
processes), cold and warm.

Run: PYTHONPATH=src python benchmarks/rank_limits.py [--quick] [--out docs/benchmarks]
Writes rank_limits.md and rank_limits.csv.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from sbopt import theory  # noqa: E402

ASPECT, MU = 0.6, 0.2176


#: Runs its arguments and reports, on its last stderr line, the peak RSS of that run's processes (the
#: largest of them: the rank process and its workers), which the benchmark's own children's maximum
#: would mix up with earlier rows.
_WRAP = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]); "
         "sys.stderr.write('\\nRSS %d\\n' % resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); "
         "sys.exit(r.returncode)")


#: The subprocesses' compiled bytecode: a folder of this benchmark's own (``PYTHONPYCACHEPREFIX``), filled by
#: one small ranking before the first timed one. A user's Python keeps the bytecode of the modules it imports
#: (pip compiles an installed package's, and an editable install's is written at its first import), so a
#: user's second process does not compile sbopt's sources again; this sandbox sets PYTHONDONTWRITEBYTECODE=1,
#: under which every process would (about 0.1 to 0.25 s of a start-up, measured). ``bytecode=False`` in
#: :func:`run_rank` measures that way too, for comparison.
_PYCACHE: list[str] = []


def _python_env(env: dict, bytecode: bool) -> dict:
    env = dict(env)
    if not bytecode:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        env.pop("PYTHONPYCACHEPREFIX", None)
        return env
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    if not _PYCACHE:
        _PYCACHE.append(tempfile.mkdtemp(prefix="sbopt-bench-pyc-"))
        warm = dict(env, PYTHONPYCACHEPREFIX=_PYCACHE[0])
        subprocess.run([sys.executable, "-m", "sbopt.cli", "rank", "--aspect", str(ASPECT), "--mu", str(MU),
                        "--max-cells", "2", "--max-reflections", "1", "--workers", "2", "--no-cache",
                        "--no-progress"], capture_output=True, env=warm, check=True)
    env["PYTHONPYCACHEPREFIX"] = _PYCACHE[0]
    return env


def run_rank(cells: int, refl: int, cache_dir: str, workers: int, timeout: float, results: bool = True,
             bytecode: bool = True) -> dict:
    cmd = [sys.executable, "-c", _WRAP, sys.executable, "-m", "sbopt.cli", "rank", "--aspect", str(ASPECT),
           "--mu", str(MU), "--max-cells", str(cells), "--max-reflections", str(refl), "--workers", str(workers),
           "--no-progress"]
    env = _python_env(dict(os.environ, SBOPT_CACHE_DIR=cache_dir, PYTHONPATH=str(ROOT / "src")), bytecode)
    env.pop("SBOPT_NO_RESULT_CACHE", None)
    if not results:
        env["SBOPT_NO_RESULT_CACHE"] = "1"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"wall_s": float("nan"), "note": f"not finished in {timeout:.0f} s"}
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    rss = [ln for ln in out.stderr.splitlines() if ln.startswith("RSS ")]
    row = {"wall_s": wall, "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
           "peak_rss_mb": int(rss[-1].split()[1]) / 1024.0 if rss else float("nan")}
    if out.returncode != 0:
        row["note"] = f"exit {out.returncode}: {out.stderr.strip()[:200]}"
        return row
    d = json.loads(out.stdout)
    s_min = float(theory.stress_ratio_min(MU))
    best = d["classes"][0]["stress_ratio"] if d["classes"] else float("nan")
    row.update(families=d["limits"]["families"], **{f"n_{k}": v for k, v in d["outcomes"].items()},
               s_best=best, gap_to_s_min=best - s_min, best=", ".join(d["optimum"]["labels"][:3]))
    return row


def catalogue_row(n: int, cache_dir: str) -> dict:
    """The sweep through the API in this process, on the cache folder ``cache_dir``."""
    os.environ["SBOPT_CACHE_DIR"] = cache_dir
    os.environ.pop("SBOPT_NO_RESULT_CACHE", None)
    from sbopt.catalogue import sweep
    from sbopt.scene import Scene
    from sbopt.search import run

    run.clear_solvers()  # as a new process: nothing compiled in memory
    t0 = time.perf_counter()
    cat = sweep(Scene.from_aspect(1.0, mu=MU), list(np.linspace(0.3, 3.0, n)), max_cells=4, max_reflections=3,
                workers=2, progress=False)
    wall = time.perf_counter() - t0
    gaps = [r.classes[0].stress_ratio - float(theory.stress_ratio_min(MU)) for r in cat.rankings if r.classes]
    return {"wall_s": wall, "scenes": n, "ranked": len(gaps), "max_gap_to_s_min": max(gaps),
            "min_gap_to_s_min": min(gaps)}


def write(rows: list, cat: list | None, out: Path, workers: int, note: str = "") -> None:
    out.mkdir(parents=True, exist_ok=True)
    keys = sorted({k for r in rows for k in r})
    with open(out / "rank_limits.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    load = os.getloadavg()[0]
    md = ["# `sbopt rank` at real limits", "",
          f"tan(beta) = {ASPECT}, mu = {MU}, frictionless walls, `--workers {workers}`, this machine "
          f"({os.cpu_count()} cores, load average {load:.1f} at the end). Written by "
          "`benchmarks/rank_limits.py`; process start-up included; peak RSS is that of the largest process.", "",
          "| run | cache | wall s | CPU s | peak RSS MB | families | optimal | alias | not admissible | "
          "not realizable | solver failed | best s | s - s_min |", "|" + "---|" * 13]
    for r in rows:
        md.append(f"| {r['case']} | {r['cache']} | {r.get('wall_s', float('nan')):.1f} | {r.get('cpu_s', float('nan')):.1f} | "
                  f"{r.get('peak_rss_mb', float('nan')):.0f} | {r.get('families', '')} | {r.get('n_optimal', '')} | "
                  f"{r.get('n_alias', '')} | {r.get('n_not_admissible', '')} | {r.get('n_not_realizable', '')} | "
                  f"{r.get('n_solver_failed', '')} | {r.get('s_best', float('nan')):.6f} | "
                  f"{r.get('gap_to_s_min', float('nan')):.2e} |" + (f" {r['note']}" if "note" in r else ""))
    for c in cat or []:
        md += ["", f"Catalogue ({c['cache']} cache): {c['scenes']} scenes at 4x4 / 3 (tan(beta) 0.3-3, two "
                   f"processes): {c['wall_s']:.1f} s; gap of the best s to s_min between {c['min_gap_to_s_min']:.2e} "
                   f"and {c['max_gap_to_s_min']:.2e}."]
    md.append("")
    if note:
        md += ["", note, ""]
    (out / "rank_limits.md").write_text("\n".join(md))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2x2/1 and 4x4/3 only, a 10-point catalogue")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks"))
    ap.add_argument("--timeout", type=float, default=1800.0)
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    limits = [(2, 1), (4, 3)] if a.quick else [(4, 3), (8, 6), (12, 6)]
    rows = []
    for cells, refl in limits:
        with tempfile.TemporaryDirectory(prefix="sbopt-bench-cache-") as cache_dir:
            for state, results in (("cold", True), ("warm NLPs", False), ("warm", True)):
                r = run_rank(cells, refl, cache_dir, a.workers, a.timeout, results)
                r.update(case=f"rank {cells}x{cells} / {refl}", cache=state)
                rows.append(r)
                print(json.dumps(r), flush=True)
    cat = []
    with tempfile.TemporaryDirectory(prefix="sbopt-bench-cache-") as cache_dir:
        for state in ("cold", "warm"):
            cat.append(dict(catalogue_row(10 if a.quick else 100, cache_dir), cache=state))
            print(json.dumps(cat[-1]), flush=True)
    write(rows, cat, Path(a.out), a.workers)
    print(f"wrote {Path(a.out) / 'rank_limits.md'}")


if __name__ == "__main__":
    main()
