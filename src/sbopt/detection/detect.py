"""End-to-end detection: fields -> ``C_I`` -> fitted angle, bootstrap error, verdict, band width.

Examples
--------
>>> from sbopt.detection.synthetic import domains_from_lines, synthetic_field
>>> doms = domains_from_lines((2.0, 1.0), [((0, 0), (2, 1))], [1.0])
>>> f = synthetic_field(doms, (2.0, 1.0), 128, 64, width=0.02, seed=0)
>>> r = detect(f, segment=0.25, step_deg=2.0, n_boot=50)
>>> abs(r.angle_deg - 26.565) < 1.0, r.quality
(True, 'clear')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field as dc_field

import numpy as np

from sbopt.detection.bootstrap import bootstrap
from sbopt.detection.correlation import (
    CorrelationCurve,
    DetectionError,
    check_segment,
    combine,
    edge_margin,
    segment_correlation,
    tile_grid,
)
from sbopt.detection.fields import VelocityField
from sbopt.detection.intensity import shear_intensity
from sbopt.detection.peak import PeakFit, fit_curve, fit_peak, jackknife_peak
from sbopt.detection.quality import Verdict, judge
from sbopt.detection.smoothing import KernelChoice, check_kernel, default_kernel
from sbopt.detection.width import BandWidth, band_width
from sbopt.tolerances import TINY

__all__ = ["DetectionResult", "detect", "detect_samples", "field_curve", "finish", "SYSTEMATIC_DEG"]

#: Systematic floor added in quadrature to the bootstrap error (degrees): the method's
#: resolution error measured on noise-free fields (calibration table, docs/detection.md).
SYSTEMATIC_DEG = 0.3


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class DetectionResult:
    """Detected band angle (degrees, ``[0, 90]``), its error, verdict, band width and the curve.

    ``angle_err_deg`` = ``sqrt(bootstrap_err_deg^2 + SYSTEMATIC_DEG^2)``: the standard
    deviation of the angle over a hierarchical block bootstrap (samples, snapshots,
    spatial tiles; :mod:`sbopt.detection.bootstrap`) and the method's systematic floor.
    ``quality`` is ``"clear" | "weak" | "none" | "multiple"`` (:mod:`sbopt.detection.quality`).
    ``n_points`` is the number of admissible ``(grid point, snapshot)`` pairs at the
    fitted angle (folded). ``sample_angles_deg`` holds the angle fitted to each
    sample's own curve (NaN where it has no peak). ``kernel`` is the smoothing used.
    """

    angle_deg: float
    angle_err_deg: float
    width: float
    n_points: int
    fit: PeakFit
    curve: CorrelationCurve
    band: BandWidth | None
    jackknife_err_deg: float
    bootstrap_err_deg: float = float("nan")
    verdict: Verdict | None = None
    kernel: KernelChoice | None = None
    spacing: tuple = (float("nan"), float("nan"))
    sample_angles_deg: tuple = ()
    info: dict = dc_field(default_factory=dict)

    @property
    def quality(self) -> str:
        return self.verdict.quality if self.verdict is not None else "none"

    def to_frame(self):
        """The result as a one-row pandas DataFrame (:func:`sbopt.frames.detection_frame`)."""
        from sbopt.frames import detection_frame

        return detection_frame(self)

    def to_json(self) -> dict:
        """The command's JSON: angle, error, verdict, and the parameters used (kernel, segment, spacing, frames)."""
        def r(v, nd=4):
            return None if v is None or not np.isfinite(v) else round(float(v), nd)

        v = self.verdict
        out = {
            "angle_deg": r(self.angle_deg),
            "angle_err_deg": r(self.angle_err_deg),
            "quality": self.quality,
            "quality_reason": v.reason if v else "",
            "prominence_z": r(v.z, 2) if v else None,
            "runner_up_deg": r(v.runner_up_deg, 2) if v and v.runner_up_deg is not None else None,
            "width": r(self.width, 6),
            "n_points": int(self.n_points),
            "segment": r(self.curve.segment, 6),
            "kernel": r(self.kernel.kernel, 6) if self.kernel else None,
            "kernel_source": self.kernel.source if self.kernel else None,
            "noise_estimate": r(self.kernel.noise, 6) if self.kernel else None,
            "spacing": [r(self.spacing[0], 6), r(self.spacing[1], 6)],
            "frames": self.curve.n_snapshots,
            "samples": self.curve.n_samples,
            "tiles": self.curve.n_tiles,
            "bootstrap_err_deg": r(self.bootstrap_err_deg),
            "systematic_err_deg": SYSTEMATIC_DEG,
        }
        if self.curve.n_samples > 1:
            out["sample_angles_deg"] = [r(a, 3) for a in self.sample_angles_deg]
        # the folded C_I(alpha) itself, so that ``sbopt plot RESULT.json`` can draw a saved detection
        out["correlation"] = {"angles_deg": [r(a, 3) for a in self.curve.folded_angles_deg],
                              "values": [r(c, 8) for c in self.curve.folded_values]}
        out.update(self.info)
        return out


def _kernel_for(fields, kernel, segment) -> KernelChoice:
    f0 = fields[0]
    x0, x1, y0, y1 = f0.extent
    check_segment(segment, f0.dx, f0.dy, x1 - x0, y1 - y0)
    if isinstance(kernel, KernelChoice):
        return kernel
    if kernel is None:
        return default_kernel(fields[0], segment)
    w = check_kernel(kernel, fields[0], segment)
    return KernelChoice(w, "user", float("nan"), float("nan"))


def _sample_angles(curve: CorrelationCurve, threshold: float) -> tuple:
    if curve.n_samples < 2:
        return ()
    den = curve.starts if curve.average == "all" else curve.counts
    out = []
    for s in np.unique(curve.block_sample):
        sel = curve.block_sample == s
        d = curve._fold(den[sel].sum(0))
        with np.errstate(invalid="ignore", divide="ignore"):
            vals = np.where(d > 0, curve._fold(curve.sums[sel].sum(0)) / np.maximum(d, TINY), np.nan)
        try:
            out.append(fit_peak(curve.folded_angles_deg, vals, threshold=threshold).angle_deg)
        except DetectionError:
            out.append(float("nan"))
    return tuple(out)


def _width(fields, angle, segment, kernel, per_field, mask):
    chords = []
    for f in fields:
        sel = np.unique(np.linspace(0, f.nt - 1, min(f.nt, per_field)).round().astype(int))
        my, mx = edge_margin(kernel, f.dx, f.dy)
        i_sel = shear_intensity(f.snapshots(sel), kernel)[..., my : f.ny - my, mx : f.nx - mx]
        try:
            chords.append(band_width(i_sel, f.x[mx : f.nx - mx], f.y[my : f.ny - my], angle, segment,
                                     max_snapshots=per_field, mask=mask).chords)
        except DetectionError:
            pass
    if not chords:
        return None
    allc = np.concatenate(chords)
    return BandWidth(float(np.median(allc)), allc, sum(min(f.nt, per_field) for f in fields))


def field_curve(f: VelocityField, segment: float, kc: KernelChoice, step_deg: float = 1.0, chunk: int = 8,
                progress=None, tiles=None, seed=0, **kw) -> CorrelationCurve:
    """``C_I`` of one field with the grid smoothing of ``kc`` and the default spatial tiles."""
    x0, x1, y0, y1 = f.extent
    tl = tile_grid(x1 - x0, y1 - y0, segment) if tiles is None else tiles
    return segment_correlation(f, segment, step_deg=step_deg, chunk=chunk, progress=progress,
                               kernel=_grid_kernel(kc), tiles=tl, seed=seed, **kw)


def _grid_kernel(kc: KernelChoice) -> float:
    return 0.0 if kc.source == "coarse graining" else kc.kernel


def finish(curve: CorrelationCurve, segment: float, kc: KernelChoice, width_fields=(), threshold: float = 0.5,
           n_boot: int = 200, seed=0, mask: str = "linear", width_snapshots: int = 20,
           spacing=(float("nan"), float("nan"))) -> DetectionResult:
    """Fit, bootstrap, verdict and band width of a pooled curve (the last step of every detection)."""
    fit = fit_curve(curve, threshold=threshold)
    boot = bootstrap(curve, n_boot=n_boot, seed=seed, threshold=threshold)
    n_units = curve.n_samples if curve.n_samples > 1 else curve.n_snapshots
    jk_err = jackknife_peak(curve, threshold=threshold)[1] if n_units <= 64 else float("nan")
    k = int(np.argmin(np.abs(curve.folded_angles_deg - fit.angle_deg)))
    band = None
    width_fields = list(width_fields)
    if width_fields:
        band = _width(width_fields, fit.angle_deg, segment, _grid_kernel(kc),
                      max(1, width_snapshots // len(width_fields)), mask)
    w = band.width if band is not None else float("nan")
    b_err = boot.angle_err_deg
    err = math.hypot(b_err, SYSTEMATIC_DEG) if np.isfinite(b_err) else float("nan")
    v = curve.folded_values
    with np.errstate(invalid="ignore", divide="ignore"):
        shape = v / np.nanmean(v)
    verdict = judge(curve.folded_angles_deg, shape, boot.shape_err, fit.angle_deg, err,
                    fit.fit_ok, curve.step_deg, mask=mask, width_ratio=w / segment, peak_sigma_deg=fit.sigma_deg)
    return DetectionResult(fit.angle_deg, float(err), w, int(curve.folded_counts[k]), fit, curve, band,
                           float(jk_err), float(b_err), verdict, kc, tuple(spacing), _sample_angles(curve, threshold))


def _width_pick(fields: list, cap: int = 8) -> list:
    if len(fields) <= cap:
        return fields
    return [fields[i] for i in np.unique(np.linspace(0, len(fields) - 1, cap).round().astype(int))]


def detect(fields, segment: float, step_deg: float = 1.0, chunk: int = 8, width: bool = True,
           width_snapshots: int = 20, threshold: float = 0.5, progress: bool | None = None,
           kernel=None, n_boot: int = 200, seed=0, tiles=None, samples: bool = False,
           **kw) -> DetectionResult:
    """Detect the band angle in one :class:`VelocityField` or a list of them (pooled ``C_I``).

    Parameters
    ----------
    fields : VelocityField or list of them
        Snapshots of one sample (``samples=False``: e.g. the frames of a run, each on
        its own grid) or one field per sample (``samples=True``: an ensemble).
    segment : float
        Segment length ``l`` (units of the grid).
    kernel : float, KernelChoice or None
        Gaussian smoothing of the fields before differentiation (std, units of the
        grid; 0: none). None: chosen from the noise level (:func:`default_kernel`).
        Coarse-grained particle data pass ``KernelChoice(W, "coarse graining", ...)``:
        the grid is then not smoothed again.
    n_boot, seed : bootstrap replicates and their seed (also seeds the sub-cell dither).
    tiles : (ty, tx) or None
        Spatial blocks of the bootstrap; default :func:`tile_grid` (tiles >= 2 l).
    **kw
        ``normalize``, ``mask``, ``average``, ``dither`` of :func:`segment_correlation`.
    """
    if isinstance(fields, VelocityField):
        fields = [fields]
    fields = list(fields)
    if not fields:
        raise DetectionError("no velocity field to analyse (empty input)")
    kc = _kernel_for(fields, kernel, segment)
    curves = [field_curve(f, segment, kc, step_deg, chunk, progress, tiles, seed, **kw) for f in fields]
    curve = combine(curves, samples=samples)
    return finish(curve, segment, kc, _width_pick(fields) if width else (), threshold, n_boot, seed,
                  kw.get("mask", "linear"), width_snapshots, (fields[0].dx, fields[0].dy))


def detect_samples(samples, segment: float, width: bool = True, threshold: float = 0.5, n_boot: int = 200,
                   seed=0, kernel=None, width_snapshots: int = 20, **kw) -> DetectionResult:
    """An ensemble: ``samples`` is a list of runs, each a :class:`VelocityField` or a list of them.

    ``C_I`` is pooled over all snapshots of all samples (as the paper averages over
    samples and time steps); the bootstrap resamples the samples first, so the error
    is the error over the samples. The result's ``sample_angles_deg`` are per sample.
    ``**kw`` as for :func:`detect` (``step_deg``, ``chunk``, ``tiles``, ``mask``...).
    """
    runs = [[s] if isinstance(s, VelocityField) else list(s) for s in samples]
    if not runs or not all(runs):
        raise DetectionError("detect_samples needs at least one sample with at least one field")
    kc = _kernel_for(runs[0], kernel, segment)
    step_deg, chunk, progress, tiles = (kw.pop(k, d) for k, d in
                                        (("step_deg", 1.0), ("chunk", 8), ("progress", None), ("tiles", None)))
    per_run = [combine([field_curve(f, segment, kc, step_deg, chunk, progress, tiles, seed, **kw) for f in run])
               for run in runs]
    curve = combine(per_run, samples=True)
    fields = [f for run in runs for f in run]
    return finish(curve, segment, kc, _width_pick(fields) if width else (), threshold, n_boot, seed,
                  kw.get("mask", "linear"), width_snapshots, (fields[0].dx, fields[0].dy))
