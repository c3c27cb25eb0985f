"""Where does the detector break? Angle error vs band width / segment length and noise.

Layouts (expected angle from their geometry): the diagonal of a 1 x 2 box
(atan 2 = 63.435 degrees, not a grid direction) and a 3 x 2 lattice in the unit
square (atan(3/2) = 56.310 degrees, bands at alpha and 180 - alpha crossing).
Grid spacing h = 1/128, segment l = 0.1 (12.8 cells), 4 snapshots, 1 degree steps.
``noise`` is the standard deviation of the velocity noise in units of the slip of
a band; "white" is independent per grid point, "corr." is smoothed over 2 h
(like a coarse-grained particle field). Prints a markdown table. Usage::

    PYTHONPATH=src python benchmarks/breakdown.py > /tmp/table.md
"""

import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from _detection_layouts import diagonal, lattice_lines  # noqa: E402

from sbopt.detection.correlation import DetectionError  # noqa: E402
from sbopt.detection.detect import detect  # noqa: E402
from sbopt.detection.synthetic import domains_from_lines, synthetic_field  # noqa: E402

N = 128
SEG = 0.1


def layouts():
    doms, exp = diagonal(1.0, 2.0)
    yield "diagonal 1x2", doms, (1.0, 2.0), exp, math.hypot(1.0, 2.0)
    lines, exp = lattice_lines(1.0, 1.0, 3, 2)
    yield "lattice 3x2", domains_from_lines((1.0, 1.0), lines, [1.0] * len(lines)), (1.0, 1.0), exp, 1.0


def one(doms, box, exp, dv, w, noise, corr, seed=0):
    f = synthetic_field(doms, box, int(N * box[0]), int(N * box[1]), w, noise * dv, seed=seed, nt=4,
                        noise_width=2.0 / N if corr else 0.0)
    try:
        r = detect(f, SEG, chunk=1, width=False, progress=False)
    except DetectionError:
        return "no peak"
    return f"{r.angle_deg - exp:+.2f} ± {r.angle_err_deg:.2f}"


def main():
    widths = [0.0025, 0.005, 0.01, 0.02, 0.04, 0.08]
    noises = [0.0, 0.01, 0.03, 0.1, 0.3]
    for name, doms, box, exp, dv in layouts():
        print(f"\n**{name}**, expected {exp:.3f} deg: detected - expected ± angle_err_deg (degrees)\n")
        print("| w / l | w / h | " + " | ".join(f"noise {n:g} white" for n in noises[1:]) + " | noise 0 | "
              + " | ".join(f"noise {n:g} corr." for n in noises[1:]) + " |")
        print("|" + "---|" * (2 + 2 * len(noises) - 1))
        for w in widths:
            cells = [one(doms, box, exp, dv, w, n, False) for n in noises[1:]]
            cells += [one(doms, box, exp, dv, w, 0.0, False)]
            cells += [one(doms, box, exp, dv, w, n, True) for n in noises[1:]]
            print(f"| {w / SEG:.3f} | {w * N:.2f} | " + " | ".join(cells) + " |")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
