"""Write tests/data/reference_lps.npz: LPs that sbopt really solves, stored as data.

The realizability LPs of every slip-sign pattern the evaluator examines for a few layouts (a
diagonal, the X with frictional walls, lattices with gcd(q, r) > 1, a reflecting path) and the
margin LPs of the slip-sign enumeration. tests/test_lp.py replays each on every backend of
sbopt.lp and compares with scipy's linprog. Run: PYTHONPATH=src python benchmarks/make_lp_store.py
"""

from pathlib import Path

import numpy as np

from sbopt import lp as lp_module
from sbopt.evaluate import evaluate
from sbopt.families import lattice, path_family, x_pattern
from sbopt.scene import Scene

SCENES = [Scene.from_aspect(0.6, mu=0.2176), Scene.from_aspect(1.2, mu=0.226, wall_friction=0.12)]
FAMILIES = [lattice(2, 2), lattice(4, 2), lattice(3, 2), x_pattern(), path_family(("top",), "BL", "BR")]


def main(out=Path(__file__).resolve().parents[1] / "tests" / "data" / "reference_lps.npz", per_kind=40):
    seen: list = []
    orig = lp_module.solve

    def spy(lp, *a, **k):
        seen.append(lp)
        return orig(lp, *a, **k)

    lp_module.solve = spy
    for mod in ("sbopt.statics", "sbopt.mechanisms"):
        __import__(mod, fromlist=["x"]).solve_lp = spy
    rng = np.random.default_rng(11)
    try:
        for sc in SCENES:
            for fam in FAMILIES:
                for th in (fam.theta0, fam.random_theta(rng)):
                    try:
                        evaluate(sc, fam.configuration(th, sc.box))
                    except Exception:
                        continue
    finally:
        lp_module.solve = orig
        for mod in ("sbopt.statics", "sbopt.mechanisms"):
            __import__(mod, fromlist=["x"]).solve_lp = orig
    picked = seen[:: max(1, len(seen) // (2 * per_kind))]
    arrays = {}
    for i, lp in enumerate(picked):
        for k, v in lp.to_npz_dict().items():
            arrays[f"{i}_{k}"] = v
    np.savez_compressed(out, n=len(picked), **arrays)
    print(f"{len(picked)} of {len(seen)} LPs -> {out}")


if __name__ == "__main__":
    main()
