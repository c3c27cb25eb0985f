"""End-to-end detection: fields -> ``C_I`` -> fitted angle, its error, band width.

Examples
--------
>>> from sbopt.detection.synthetic import domains_from_lines, synthetic_field
>>> doms = domains_from_lines((1.0, 1.0), [((0, 0), (1, 1))], [1.0])
>>> f = synthetic_field(doms, (1.0, 1.0), 64, 64, width=0.02, seed=0)
>>> r = detect(f, segment=0.2, step_deg=2.0)
>>> abs(r.angle_deg - 45.0) < 1.0
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.detection.correlation import CorrelationCurve, DetectionError, combine, segment_correlation
from sbopt.detection.fields import VelocityField
from sbopt.detection.intensity import shear_intensity
from sbopt.detection.peak import PeakFit, fit_curve, jackknife_peak
from sbopt.detection.width import BandWidth, band_width

__all__ = ["DetectionResult", "detect"]


@dataclass(frozen=True)
class DetectionResult:
    """Detected band angle (degrees, ``[0, 90]``), its error, band width and the underlying curve.

    ``n_points`` is the number of admissible ``(grid point, snapshot)`` pairs at the
    fitted angle (folded, the grid angle nearest to it): the pairs averaged into ``C_I``.
    ``angle_err_deg`` is the larger of two estimates of the statistical error of
    the fitted centre: the fit's standard error (``fit.angle_err_deg``) and the
    leave-one-block-out jackknife error over the blocks (chunks of snapshots,
    samples) ``jackknife_err_deg`` (NaN with one block, then the fit error alone).
    The fit error ignores that neighbouring angles share pairs (their residuals
    are correlated) and the scatter between snapshots; on the LAMMPS run it is
    ten times smaller than the jackknife error. Systematic errors of the method
    are measured separately (``docs/detection.md``).
    """

    angle_deg: float
    angle_err_deg: float
    width: float
    n_points: int
    fit: PeakFit
    curve: CorrelationCurve
    band: BandWidth | None
    jackknife_err_deg: float

    def to_frame(self):
        """The result as a one-row pandas DataFrame (:func:`sbopt.frames.detection_frame`)."""
        from sbopt.frames import detection_frame

        return detection_frame(self)

    def to_json(self) -> dict:
        return {
            "angle_deg": round(self.angle_deg, 4),
            "angle_err_deg": round(self.angle_err_deg, 4),
            "width": None if not np.isfinite(self.width) else round(self.width, 6),
            "n_points": int(self.n_points),
        }


def detect(fields, segment: float, step_deg: float = 1.0, chunk: int = 8, width: bool = True,
           width_snapshots: int = 20, threshold: float = 0.5, progress: bool | None = None,
           **kw) -> DetectionResult:
    """Detect the band angle in one :class:`VelocityField` or a list of them (samples, pooled).

    ``**kw`` goes to :func:`sbopt.detection.correlation.segment_correlation`
    (``normalize``, ``mask``, ``average``).
    """
    if isinstance(fields, VelocityField):
        fields = [fields]
    fields = list(fields)
    if not fields:
        raise DetectionError("no velocity field to analyse (empty input)")
    curves = [segment_correlation(f, segment, step_deg=step_deg, chunk=chunk, progress=progress, **kw)
              for f in fields]
    curve = combine(curves)
    fit = fit_curve(curve, threshold=threshold)
    _, jk_err, _ = jackknife_peak(curve, threshold=threshold) if curve.sums.shape[0] >= 2 else (0, np.nan, 1)
    k = int(np.argmin(np.abs(curve.folded_angles_deg - fit.angle_deg)))
    n_points = int(curve.folded_counts[k])
    band = None
    w = float("nan")
    if width:
        per = max(1, width_snapshots // len(fields))
        chords = []
        for f in fields:
            sel = np.unique(np.linspace(0, f.nt - 1, min(f.nt, per)).round().astype(int))
            i_sel = shear_intensity(f.snapshots(sel))
            try:
                chords.append(band_width(i_sel, f.x, f.y, fit.angle_deg, segment,
                                         max_snapshots=per, mask=kw.get("mask", "nearest")).chords)
            except DetectionError:
                pass
        if chords:
            allc = np.concatenate(chords)
            band = BandWidth(float(np.median(allc)), allc, sum(min(f.nt, per) for f in fields))
            w = band.width
    err = fit.angle_err_deg if not np.isfinite(jk_err) else max(fit.angle_err_deg, jk_err)
    return DetectionResult(fit.angle_deg, float(err), w, n_points, fit, curve, band, float(jk_err))
