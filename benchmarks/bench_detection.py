"""Time and memory of I_vg + C_I + bootstrap on a 512 x 512 grid with 400 snapshots (float32, chunked).

The snapshots are generated chunk by chunk (a synthetic diagonal plus fresh noise),
so the input itself is never held in memory; what is measured is the detector:
``intensity_from_arrays`` (Gaussian derivatives of ``--kernel-cells``, default 2) +
``accumulate_correlation`` (default: the dithered bilinear test) + the peak fit + the
bootstrap (200 replicates over the snapshots). Peak memory is
the resident set size (``resource.getrusage``) and the Python allocations
(``tracemalloc``) during the run. Usage::

    PYTHONPATH=src python benchmarks/bench_detection.py [--nt 400] [--n 512] [--chunk 8] [--step 1]
"""

import argparse
import json
import math
import resource
import time
import tracemalloc

import numpy as np
from shapely.geometry import Polygon

from sbopt.detection.bootstrap import bootstrap
from sbopt.detection.correlation import accumulate_correlation
from sbopt.detection.intensity import intensity_from_arrays
from sbopt.detection.peak import fit_curve
from sbopt.detection.synthetic import synthetic_field


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=512)
    ap.add_argument("--nt", type=int, default=400)
    ap.add_argument("--chunk", type=int, default=8)
    ap.add_argument("--step", type=float, default=1.0)
    ap.add_argument("--segment-cells", type=float, default=20.0)
    ap.add_argument("--mask", default="linear")
    ap.add_argument("--kernel-cells", type=float, default=2.0)
    a = ap.parse_args()
    lx, ly = 1.0, 1.0
    doms = [(Polygon([(0, 0), (lx, ly), (0, ly)]), (-0.5, -0.5)), (Polygon([(0, 0), (lx, 0), (lx, ly)]), (0.5, 0.5))]
    base = synthetic_field(doms, (lx, ly), a.n, a.n, width=4.0 / a.n)
    bvx, bvy = base.vx[0].astype(np.float32), base.vy[0].astype(np.float32)
    h = 1.0 / a.n
    rng = np.random.default_rng(0)

    def chunks():
        for s in range(0, a.nt, a.chunk):
            m = min(a.chunk, a.nt - s)
            vx = bvx + np.float32(0.01) * rng.standard_normal((m, a.n, a.n), dtype=np.float32)
            vy = bvy + np.float32(0.01) * rng.standard_normal((m, a.n, a.n), dtype=np.float32)
            yield intensity_from_arrays(vx, vy, h, h, kernel=a.kernel_cells * h)

    tracemalloc.start()
    t0 = time.perf_counter()
    curve = accumulate_correlation(chunks(), h, h, a.segment_cells * h, step_deg=a.step, mask=a.mask,
                                   progress=False)
    fit = fit_curve(curve)
    boot = bootstrap(curve, 200, seed=0)
    dt = time.perf_counter() - t0
    _, peak_py = tracemalloc.get_traced_memory()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(json.dumps({
        "grid": f"{a.n}x{a.n}", "snapshots": a.nt, "chunk": a.chunk, "angle_step_deg": a.step,
        "segment_cells": a.segment_cells, "mask": a.mask, "seconds": round(dt, 1),
        "ms_per_snapshot": round(1000 * dt / a.nt, 1), "peak_tracemalloc_MB": round(peak_py / 2**20, 1),
        "max_rss_MB": round(rss, 1), "angle_deg": round(fit.angle_deg, 3),
        "bootstrap_err_deg": round(boot.angle_err_deg, 3), "kernel_cells": a.kernel_cells,
        "input_size_if_held_float32_MB": round(2 * 4 * a.nt * a.n * a.n / 2**20, 1),
        "expected_angle_deg": round(math.degrees(math.atan2(ly, lx)), 3),
    }))


if __name__ == "__main__":
    main()
