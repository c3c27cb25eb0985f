"""Write docs/figures/frictional-curve.png and docs/figures/frictional-curve.csv.

The X curve (closed form, equal to the generic machinery: tests/test_friction_incomplete_x.py)
and the incomplete-X curve (CasADi sweep, warm-started) for the paper's frictional scene
(models/scenes/paper-frictional.toml: mu = 0.226, mu_w = 0.12), with the synthetic data of
models/data/synthetic-frictional.csv. The ranking's best can be added through `best=`.

    PYTHONPATH=src python benchmarks/frictional_curve.py
"""

import csv
import math
from pathlib import Path

from sbopt.friction.fitting import read_measurements
from sbopt.plot.friction import frictional_curve_figure, frictional_curves
from sbopt.scene import Scene

ROOT = Path(__file__).parents[1]


def main() -> None:
    scene = Scene.from_toml(ROOT / "models" / "scenes" / "paper-frictional.toml")
    mu, mu_w = scene.mu, scene.wall_friction
    curves = frictional_curves(mu, mu_w, (0.2, 3.0), 80)
    data = read_measurements(ROOT / "models" / "data" / "synthetic-frictional.csv")
    png = frictional_curve_figure(ROOT / "docs" / "figures" / "frictional-curve.png", mu, mu_w, data=data, curves=curves,
                                  data_label="synthetic data (mu=0.226, mu_w=0.12, noise)")
    inc = {round(t, 12): (s, a) for t, s, a in curves["incomplete_x"]}
    with open(ROOT / "docs" / "figures" / "frictional-curve.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["aspect", "beta_deg", "s_x", "s_incomplete_x", "alpha2_deg"])
        for t, s in curves["x"]:
            si, a = inc.get(round(t, 12), ("", None))
            w.writerow([f"{t:.6f}", f"{math.degrees(math.atan(t)):.4f}", f"{s:.8f}",
                        si if si == "" else f"{si:.8f}", "" if a is None else f"{math.degrees(a):.4f}"])
    print(png, "joining aspect", curves["joining_aspect"], "locking aspect", curves["locking_aspect"])


if __name__ == "__main__":
    main()
