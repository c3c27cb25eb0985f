"""Write models/data/synthetic-frictional.csv: SYNTHETIC stress-ratio data for `sbopt fit`.

The frictional curve (incomplete X below tan(alpha_MC), the X above) of the paper's
mu = 0.226, mu_w = 0.12 from the CasADi solver, plus Gaussian noise (sd 0.02, seed 2024).
Not measured data: it exists to exercise and test the fit.

    PYTHONPATH=src python benchmarks/make_fit_data.py
"""

import math
from pathlib import Path

import numpy as np

from sbopt.friction import IncompleteXSolver

MU, MU_W, SD, SEED = 0.226, 0.12, 0.02, 2024


def main() -> None:
    rng = np.random.default_rng(SEED)
    t = np.round(np.linspace(0.22, 3.0, 24), 4)
    t_mc = math.tan(math.pi / 4 + math.atan(MU) / 2)
    solver = IncompleteXSolver()
    s = np.array([solver.solve(x, MU, MU_W).stress_ratio if x < t_mc else 1 + MU * (x * x + 1) / (x - MU) for x in t])
    s_noisy = s + rng.normal(0.0, SD, t.size)
    out = Path(__file__).parents[1] / "models" / "data" / "synthetic-frictional.csv"
    with open(out, "w") as fh:
        fh.write(f"# SYNTHETIC data (benchmarks/make_fit_data.py): frictional curve, mu={MU}, mu_w={MU_W},\n")
        fh.write(f"# Gaussian noise sd={SD}, seed={SEED}. Not a measurement.\n")
        fh.write("aspect,stress_ratio,stress_ratio_err\n")
        for x, y in zip(t, s_noisy):
            fh.write(f"{x:.4f},{y:.6f},{SD}\n")
    print(out)


if __name__ == "__main__":
    main()
