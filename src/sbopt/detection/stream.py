r"""Detection from particle frames streamed one at a time (bounded memory), and from ensembles of runs.

:func:`detect_frames` coarse-grains each frame on its own grid (its box: ``box``,
``boxes[t]``, or the frame's disc extent), computes that frame's ``C_I`` sums and
drops the grid: memory is one frame plus its grid, plus at most ``WIDTH_FIELDS``
grids kept (evenly thinned as the stream goes) for the band width, plus the sums of
at most ``MAX_SNAPSHOT_BLOCKS`` snapshot blocks (beyond that, consecutive frames are
paired into one block, which then is one unit of the bootstrap: a block of
consecutive, correlated frames). The memory of
the coarse graining is estimated before each frame and refused (``InputError``
naming ``--kernel``/``--spacing``) if it cannot fit.

:func:`detect_runs` does the same for several runs (files): ``C_I`` pooled over all
frames of all runs, the bootstrap resampling the runs first (the error over the
samples), and each run's own angle in ``sample_angles_deg``.

Examples
--------
>>> from sbopt.detection.synthetic import domains_from_lines, sample_particles, synthetic_field
>>> doms = domains_from_lines((2.0, 1.0), [((0, 0), (2, 1))], [1.0])
>>> f = synthetic_field(doms, (2.0, 1.0), 120, 60, width=0.03, seed=0, nt=2)
>>> parts = sample_particles(f, 8000, seed=1)
>>> r = detect_frames(parts.frames, segment=0.25, kernel=0.03, box=parts.box, n_boot=50)
>>> abs(r.angle_deg - 26.565) < 1.5
True
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Iterable

import numpy as np

from sbopt.detection.budget import check_bytes
from sbopt.detection.correlation import CorrelationCurve, DetectionError, combine
from sbopt.detection.detect import DetectionResult, field_curve, finish
from sbopt.detection.fields import VelocityField
from sbopt.detection.particles import ParticleError, ParticleFrame, coarse_grain_frame, grid_for_box, _check_box
from sbopt.detection.smoothing import KernelChoice

__all__ = ["frame_field", "detect_frames", "detect_runs", "merge_blocks", "cg_bytes", "WIDTH_FIELDS",
           "MAX_SNAPSHOT_BLOCKS"]

#: Coarse-grained grids kept for the band width.
WIDTH_FIELDS = 8
#: Snapshot blocks kept per run; beyond, consecutive frames are paired into one block.
MAX_SNAPSHOT_BLOCKS = 256


def cg_bytes(n_particles: int, nx: int, ny: int) -> float:
    """Estimated peak bytes of :func:`coarse_grain_frame`: the two kernel matrices and their products."""
    return 8.0 * (3 * n_particles * (nx + ny) + 8 * nx * ny)


def _kernel_of(frame: ParticleFrame, kernel) -> float:
    if kernel is None:
        if frame.radius is None:
            raise ParticleError("--kernel is required for particle data without radii")
        return float(2.0 * np.mean(frame.radius))
    try:
        k = float(kernel)
    except (TypeError, ValueError):
        raise ParticleError(f"--kernel must be a number, got {kernel!r}") from None
    if not (math.isfinite(k) and k > 0):
        raise ParticleError(f"--kernel must be a finite length > 0 for particle data, got {kernel!r}")
    return k


def frame_field(frame: ParticleFrame, kernel: float, spacing: float | None = None, box=None) -> VelocityField:
    """One frame coarse-grained (Gaussian ``kernel``) on the grid of ``box`` (default: its disc extent)."""
    if spacing is not None and not (math.isfinite(spacing) and spacing > 0):
        raise ParticleError(f"--spacing must be a finite length > 0, got {spacing!r}")
    b = _check_box(box) if box is not None else frame.extent()
    h = kernel / 2 if spacing is None else spacing
    nx_est, ny_est = (b[1] - b[0]) / h, (b[3] - b[2]) / h
    check_bytes(cg_bytes(frame.n, nx_est, ny_est), "--kernel/--spacing",
                f"the grid would be {nx_est:.0f} x {ny_est:.0f} points for {frame.n} particles; use a larger spacing")
    x, y = grid_for_box(b, h)
    _, vx, vy = coarse_grain_frame(frame, kernel, x, y)
    return VelocityField(x, y, vx, vy)


def merge_blocks(curves) -> CorrelationCurve:
    """Several curves of one sample summed into one snapshot block per spatial tile label."""
    c = combine(curves)
    tiles, inv = np.unique(c.block_tile, return_inverse=True)
    inv = inv.ravel()
    out = [np.zeros((tiles.size, c.angles_deg.size)) for _ in range(3)]
    for acc, a in zip(out, (c.sums, c.counts, c.starts)):
        np.add.at(acc, inv, a)
    return CorrelationCurve(c.angles_deg, *out, c.segment, c.average, None, np.zeros(tiles.size, int), tiles)


def _run_curve(frames: Iterable[ParticleFrame], segment, kernel, spacing, box, boxes, kw, keep):
    """Pooled curve of a run; at most ``MAX_SNAPSHOT_BLOCKS`` snapshot blocks of consecutive frames."""
    kc, group, groups, per_group, n = None, [], [], 1, 0
    for t, fr in enumerate(frames):
        if kc is None:
            kc = KernelChoice(_kernel_of(fr, kernel), "coarse graining", float("nan"), float("nan"))
        b = boxes[t] if boxes is not None else box
        f = frame_field(fr, kc.kernel, spacing, b)
        group.append(field_curve(f, segment, kc, **kw))
        n += 1
        if len(group) == per_group:
            groups.append(merge_blocks(group) if per_group > 1 else group[0])
            group = []
        if len(groups) > MAX_SNAPSHOT_BLOCKS:  # pair consecutive blocks: memory stays bounded
            groups = [merge_blocks(groups[i : i + 2]) for i in range(0, len(groups), 2)]
            per_group *= 2
        keep.append(f)
        if len(keep) > 2 * WIDTH_FIELDS:
            del keep[1::2]  # thin evenly: memory stays bounded
    if group:
        groups.append(merge_blocks(group))
    if not groups:
        raise ParticleError("no frame to analyse (empty input)")
    return combine(groups), kc, n


def detect_frames(frames: Iterable[ParticleFrame], segment: float, kernel: float | None = None,
                  spacing: float | None = None, box=None, boxes=None, threshold: float = 0.5,
                  n_boot: int = 200, seed=0, width: bool = True, **kw) -> DetectionResult:
    """Detect the band angle from particle frames, streamed (module docstring).

    Parameters
    ----------
    frames : iterable of ParticleFrame
        E.g. :func:`sbopt.detection.dumps.iter_lammps_frames` (one frame in memory at a time).
    segment : float
        Segment length (units of the data).
    kernel : float, optional
        Gaussian coarse-graining std; default: the first frame's mean diameter.
    spacing : float, optional
        Grid spacing, default ``kernel / 2``.
    box, boxes : (x0, x1, y0, y1) for all frames, or one per frame (e.g. the wall
        positions); default each frame's disc extent.
    **kw
        ``step_deg``, ``chunk``, ``tiles``, ``mask``, ``progress``... of :func:`sbopt.detection.detect.detect`.
    """
    keep = []
    curve, kc, n = _run_curve(frames, segment, kernel, spacing, box, boxes, {"seed": seed, **kw}, keep)
    res = finish(curve, segment, kc, keep[:: max(1, len(keep) // WIDTH_FIELDS)] if width else (), threshold,
                 n_boot, seed, kw.get("mask", "linear"), spacing=(keep[0].dx, keep[0].dy))
    return replace(res, info={"frames": n, "snapshot_blocks": curve.n_snapshots})


def detect_runs(runs: Iterable[Iterable[ParticleFrame]], segment: float, kernel: float | None = None,
                spacing: float | None = None, box=None, threshold: float = 0.5, n_boot: int = 200, seed=0,
                width: bool = True, **kw) -> DetectionResult:
    """An ensemble of runs (e.g. one per file): ``C_I`` pooled, error over the samples (module docstring)."""
    keep, per_run, kc, n = [], [], kernel, 0
    for frames in runs:
        c, kc_run, n_run = _run_curve(frames, segment, kc.kernel if isinstance(kc, KernelChoice) else kc, spacing,
                                      box, None, {"seed": seed, **kw}, keep)
        kc, n = kc_run, n + n_run
        per_run.append(c)
    if not per_run:
        raise DetectionError("no run to analyse (empty input)")
    curve = combine(per_run, samples=True)
    res = finish(curve, segment, kc, keep[:: max(1, len(keep) // WIDTH_FIELDS)] if width else (), threshold,
                 n_boot, seed, kw.get("mask", "linear"), spacing=(keep[0].dx, keep[0].dy))
    return replace(res, info={"frames": n, "snapshot_blocks": curve.n_snapshots})
