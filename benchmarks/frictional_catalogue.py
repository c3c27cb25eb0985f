"""The frictional catalogue (issue 5, item 4): the ranking along the stress-ratio curve.

Reads a catalogue made by
``sbopt catalogue models/scenes/paper-frictional.toml --aspect-range 0.3:3:16 --out out/frictional``
(or makes it with ``--make``), writes ``docs/figures/frictional-curve-with-best.png`` (the paper-like
figure: X curve, incomplete X, ranking's best) and prints the winner and margin per aspect ratio
as a Markdown table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sbopt.catalogue import read_catalogue, sweep, write_catalogue
from sbopt.plot.friction import frictional_curve_figure
from sbopt.scene import Scene

ROOT = Path(__file__).parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--catalogue", default=str(ROOT / "out" / "frictional"))
    ap.add_argument("--make", action="store_true", help="run the sweep first")
    args = ap.parse_args()
    if args.make:
        import numpy as np

        base = Scene.from_toml(ROOT / "models" / "scenes" / "paper-frictional.toml")
        write_catalogue(sweep(base, np.linspace(0.3, 3.0, 16), max_cells=3, max_reflections=2), args.catalogue)
    cat = read_catalogue(args.catalogue)
    best, rows = [], []
    for r in cat.rankings:
        if not r.classes:
            continue
        c = r.configurations[r.classes[0].members[0]]
        best.append((r.scene.box.aspect, r.classes[0].stress_ratio, c.family))
        m = r.optimum["margin"]
        rows.append(f"| {r.scene.box.aspect:.3f} | {c.label} | {r.classes[0].stress_ratio:.5f} | "
                    f"{'yes' if r.optimum['unique'] else 'no'} | {'' if m is None else f'{m:.4g}'} |")
    sc = cat.rankings[0].scene
    out = ROOT / "docs" / "figures" / "frictional-curve-with-best.png"
    frictional_curve_figure(out, sc.mu, sc.wall_friction, best=best)
    print("| tan(beta) | best | s | unique | margin (e) |\n|---|---|---|---|---|")
    print("\n".join(rows))
    print(f"\nfigure: {out}")


if __name__ == "__main__":
    main()
