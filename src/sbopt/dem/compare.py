"""Compare DEM runs with the theory: steady-state s, mu, alpha_MC, detected angle, rank's prediction.

One run (:func:`analyse_run`) gives the steady-state stress ratio ``s`` with its error
(:mod:`sbopt.dem.steady`), ``mu = tan(asin((s - 1)/(s + 1)))`` and ``alpha_MC = 45 + phi/2``
with errors propagated to first order, the band angle detected (public detection API)
over the dump frames inside the steady-state window, and the mean aspect ratio of the
box over the window (the theory's ``tan(beta)``).

Several runs (:func:`compare_runs`) are pooled: ``s`` is the inverse-variance weighted
mean (the "constant" model of :mod:`sbopt.fitting`, with its chi^2: is ``s`` constant
across the runs?), ``angle_deg`` the weighted mean of the runs' angles. Runs with
frictional walls also get the measured ``s(tan beta)`` points (mean over the
realisations of one aspect ratio) and the X and incomplete-X fits of
:func:`sbopt.fitting.fit`.

The prediction (:func:`predict`) is :func:`sbopt.ranking.rank` on the scene of the
measured aspect ratio (one per initial aspect ratio of an ensemble, at the mean window
aspect of its runs), with ``mu`` from the incomplete-X fit when there is one, else
from the measured ``s`` (exact for frictionless walls only: said in ``assumptions``),
and the macroscopic wall friction from the fit, else the one given (default 0).

Examples
--------
>>> (mu, se_mu), (alpha, se_alpha) = mu_alpha(3.0, 0.0)   # sin(phi) = 1/2
>>> round(mu ** 2, 12), round(alpha, 9)
(0.333333333333, 60.0)
>>> weighted_mean([1.0, 3.0], [1.0, 1.0])[:2]   # equal weights: the plain mean, error 1 / sqrt(2)
(2.0, 0.7071067811865475)
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sbopt import theory
from sbopt.dem.series import WallSeries
from sbopt.dem.steady import SteadyState, steady_state
from sbopt.errors import InputError

__all__ = ["public", "DetectionSettings", "analyse_run", "compare_runs", "predict", "mu_alpha", "weighted_mean"]


@dataclass(frozen=True)
class DetectionSettings:
    """Detection settings in mean diameters: kernel std, segment length (capped at ``max_segment_box``
    of the smaller box side), angle step in degrees; ``enabled=False`` skips detection."""

    kernel_d: float = 1.5
    segment_d: float = 10.0
    max_segment_box: float = 0.4
    step_deg: float = 1.0
    enabled: bool = True


def public(obj):
    """A copy of ``obj`` without the private ``_``-keys (arrays and objects kept for the figure);
    a non-finite float becomes ``None`` (JSON null: "not determined"), never a NaN in the output."""
    if isinstance(obj, dict):
        return {k: public(v) for k, v in obj.items() if not (isinstance(k, str) and k.startswith("_"))}
    if isinstance(obj, (list, tuple)):
        return [public(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _ve(value, stderr) -> dict:
    f = (lambda v: None if v is None or not math.isfinite(v) else float(v))
    return {"value": f(value), "stderr": f(stderr)}


def mu_alpha(s: float, se: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """``((mu, se_mu), (alpha_MC_deg, se_alpha_deg))`` from ``s >= 1`` and its standard error (first order)."""
    if not s >= 1.0:
        raise InputError(f"stress ratio must be >= 1 for mu = tan(asin((s-1)/(s+1))), got {s:g}")
    mu = float(theory.mu_from_stress_ratio(s))
    x = (s - 1.0) / (s + 1.0)
    dx = 2.0 / (s + 1.0) ** 2
    dmu = (1.0 - x * x) ** -1.5 * dx
    dphi = dx / math.sqrt(1.0 - x * x)
    return (mu, dmu * se), (math.degrees(theory.alpha_mc(mu)), math.degrees(0.5 * dphi * se))


def weighted_mean(values, errors) -> tuple[float, float, float, int]:
    """Inverse-variance mean, its standard error, chi^2 about it and the degrees of freedom."""
    v, e = np.asarray(values, float), np.asarray(errors, float)
    ok = np.isfinite(v) & np.isfinite(e) & (e > 0)
    v, e = v[ok], e[ok]
    if v.size == 0:
        return math.nan, math.nan, math.nan, 0
    w = 1.0 / e**2
    m = float(np.sum(w * v) / np.sum(w))
    return m, float(1.0 / math.sqrt(np.sum(w))), float(np.sum(w * (v - m) ** 2)), int(v.size - 1)


def _frames_in_window(particles, series: WallSeries, st: SteadyState):
    """Indices of the dump frames inside the window and their boxes (wall positions at that step)."""
    if series.step is None:
        return list(range(particles.nt)), None, "no step column: every dump frame is used"
    lo, hi = int(series.step[st.start]), int(series.step[st.stop - 1])
    keep, boxes = [], []
    for k, f in enumerate(particles.frames):
        if lo <= f.timestep <= hi:
            keep.append(k)
            if series.box is not None:
                j = int(np.argmin(np.abs(series.step - f.timestep)))
                boxes.append(tuple(float(b) for b in series.box[j]))
    return keep, (boxes if series.box is not None else None), None


def detect_angle(dump: str | Path, series: WallSeries, st: SteadyState, settings: DetectionSettings) -> dict:
    """The band angle over the steady-state frames of ``dump``; a failure is reported, not raised."""
    from sbopt.detection.detect import detect
    from sbopt.detection.particles import coarse_grain_each, read_lammps_dump

    size = Path(dump).stat().st_size if Path(dump).is_file() else 0
    avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else None
    if avail and 4 * size > avail:  # the text reader holds the lines and the arrays: about 4x the file
        raise InputError(f"{dump}: {size / 2**30:.2f} GiB; reading it needs about {4 * size / 2**30:.1f} GiB, "
                         f"{avail / 2**30:.1f} GiB free: pass a dump of the steady-state frames only")
    parts = read_lammps_dump(dump)
    keep, boxes, note = _frames_in_window(parts, series, st)
    out = {"frames": len(keep), "frames_in_dump": parts.nt, "kernel_d": settings.kernel_d, "note": note}
    if not keep:
        out.update(_ve(None, None), error="no dump frame inside the steady-state window")
        return out
    sel = parts.select(keep)
    d = sel.mean_diameter
    side = min(min(b[1] - b[0], b[3] - b[2]) for b in boxes) if boxes else None
    seg = settings.segment_d * d if side is None else min(settings.segment_d * d, settings.max_segment_box * side)
    out["segment_d"] = seg / d
    try:
        fields = coarse_grain_each(sel, settings.kernel_d * d, boxes=boxes)
        res = detect(fields, seg, step_deg=settings.step_deg, chunk=1, progress=False)
    except (InputError, ValueError, RuntimeError) as exc:  # detection failure on valid data: reported
        out.update(_ve(None, None), error=f"detection failed: {exc}")
        return out
    out.update(_ve(res.angle_deg, res.angle_err_deg), n_points=res.n_points,
               width_d=(res.width / d if math.isfinite(res.width) else None))
    out["_fields"], out["_result"] = fields, res
    return out


def analyse_run(series: WallSeries, dump: str | Path | None = None, info: dict | None = None,
                block_strain: float = 0.005, detection: DetectionSettings | None = None) -> dict:
    """Everything measured on one run (see the module docstring); ``info`` is copied into the entry."""
    st = steady_state(series.strain, series.sxx, series.syy, block_strain=block_strain)
    (mu, se_mu), (a, se_a) = mu_alpha(st.value, st.stderr)
    entry = {"source": dict(info or {}), "stress_ratio": _ve(st.value, st.stderr), "mu": _ve(mu, se_mu),
             "alpha_mc_deg": _ve(a, se_a), "window": st.to_dict(),
             "aspect": series.aspect(st.start, st.stop)}
    if entry["aspect"] is None and info and info.get("aspect") is not None:
        entry["aspect"] = float(info["aspect"])
        entry["aspect_from"] = "initial aspect (no wall positions in the table)"
    settings = detection or DetectionSettings()
    if dump is not None and settings.enabled:
        entry["detection"] = detect_angle(dump, series, st, settings)
        entry["angle_deg"] = {k: entry["detection"][k] for k in ("value", "stderr")}
    else:
        entry["angle_deg"] = _ve(None, None)
    entry["_series"], entry["_steady"] = series, st
    return entry


def predict(aspect: float | None, mu: float, mu_w: float, max_cells: int = 2, max_reflections: int = 1,
            assumptions: list[str] | None = None) -> dict:
    """``rank`` on the scene ``(aspect, mu, mu_w)``: the optimal classes and their ``s``."""
    from sbopt.ranking import rank
    from sbopt.scene import Scene

    if aspect is None:
        return {"error": "no aspect ratio known (give xl,xh,yl,yh columns or --aspect)"}
    r = rank(Scene.from_aspect(aspect, mu=mu, wall_friction=mu_w), max_cells=max_cells,
             max_reflections=max_reflections, progress=False)
    classes = []
    for c in r.classes[:3]:
        classes.append({"stress_ratio": c.stress_ratio, "dissipation": c.dissipation,
                        "labels": [r.configurations[i].label for i in c.members],
                        "angles_deg": [sorted({round(a, 6) for a in r.configurations[i].angles_deg})
                                       for i in c.members]})
    best = r.configurations[r.classes[0].members[0]] if r.classes else None
    return {"scene": {"aspect": aspect, "mu": mu, "wall_friction": mu_w},
            "stress_ratio": classes[0]["stress_ratio"] if classes else None,
            "alpha_mc_deg": math.degrees(theory.alpha_mc(mu)), "classes": classes,
            "optimum": r.optimum, "limits": r.limits, "outcomes": r.outcome_counts(), "assumptions": assumptions or [],
            "_best": best}


def _frictional_points(entries: list[dict]) -> list[dict]:
    by: dict[float, list[dict]] = {}
    for e in entries:
        t0 = e["source"].get("aspect_initial")
        t0 = e["aspect"] if t0 is None else t0
        if t0 is None:
            continue  # no aspect ratio known: the run cannot be placed on s(tan beta)
        by.setdefault(round(float(t0), 6), []).append(e)
    pts = []
    for key in sorted(by):
        grp = by[key]
        s = np.array([g["stress_ratio"]["value"] for g in grp])
        se = np.array([g["stress_ratio"]["stderr"] for g in grp])
        t = float(np.mean([g["aspect"] for g in grp]))
        if s.size >= 2:  # realisations: the spread between them is the honest error of the mean
            err = max(float(np.std(s, ddof=1) / math.sqrt(s.size)), float(np.sqrt(np.sum(se**2)) / s.size))
        else:
            err = float(se[0])
        pts.append({"aspect": t, "stress_ratio": float(np.mean(s)), "stderr": err, "realisations": int(s.size)})
    return pts


def frictional_fits(entries: list[dict]) -> dict:
    """The measured ``s(tan beta)`` points and the X / incomplete-X fits (when there are enough points)."""
    from sbopt.fitting import Measurements, fit, model_curve

    pts = _frictional_points(entries)
    out: dict = {"points": pts, "aspect_is": "mean box aspect over each run's steady-state window"}
    data = Measurements(np.array([p["aspect"] for p in pts]), np.array([p["stress_ratio"] for p in pts]),
                        np.array([p["stderr"] for p in pts]))
    for model in ("x", "incomplete-x"):
        try:
            r = fit(data, model)
        except InputError as exc:
            out[model] = {"error": str(exc)}
            continue
        d = r.to_dict()
        mu = r.params["mu"][0]
        mw = r.params.get("mu_w", (0.0, 0.0))[0]
        try:
            d["curve_at_points"] = [float(v) for v in model_curve(model, data.aspect, mu, mw)]
        except InputError as exc:
            d["curve_at_points"] = None
            d["curve_error"] = str(exc)
        out[model] = d
    return out


def compare_runs(entries: list[dict], wall_friction: float | None = None, max_cells: int = 2,
                 max_reflections: int = 1) -> dict:
    """Pool analysed runs (see the module docstring) into the ``sbopt compare`` JSON."""
    s, se_s, chi2, dof = weighted_mean([e["stress_ratio"]["value"] for e in entries],
                                       [e["stress_ratio"]["stderr"] for e in entries])
    (mu, se_mu), (a, se_a) = mu_alpha(s, se_s)
    ang = weighted_mean([e["angle_deg"]["value"] if e["angle_deg"]["value"] is not None else math.nan
                         for e in entries],
                        [e["angle_deg"]["stderr"] if e["angle_deg"]["stderr"] is not None else math.nan
                         for e in entries])
    out = {"runs": [public(e) for e in entries],
           "stress_ratio": _ve(s, se_s), "mu": _ve(mu, se_mu), "alpha_mc_deg": _ve(a, se_a),
           "angle_deg": _ve(ang[0], ang[1]),
           "constant_stress_ratio": {"chi2": chi2, "dof": dof,
                                     "note": "chi2 of the runs' s about their weighted mean: about dof if s is "
                                             "constant across the runs within their errors"},
           "window": {"rule": entries[0]["window"]["rule"],
                      "per_run": [e["window"]["strain"] for e in entries]}}
    mw_micro = [float(e["source"].get("wall_friction_micro", 0.0) or 0.0) for e in entries]
    if any(m > 0 for m in mw_micro) and any(m == 0 for m in mw_micro):
        raise InputError("compare: frictionless and frictional runs mixed; compare them separately "
                         f"(wall_friction_micro of the runs: {sorted(set(mw_micro))})")
    frictional = any(m > 0 for m in mw_micro) or (wall_friction or 0.0) > 0
    mu_p, mw_p, notes = mu, float(wall_friction or 0.0), []
    if frictional:
        out["frictional"] = frictional_fits(entries)
        ix = out["frictional"].get("incomplete-x", {})
        if "params" in ix:
            mu_p, mw_p = ix["params"]["mu"]["value"], ix["params"]["mu_w"]["value"]
            notes.append("mu and mu_w from the incomplete-X fit over the runs")
        else:
            notes.append("frictional walls without an incomplete-X fit: mu from the pooled s (Mohr-Coulomb, "
                         "exact only for frictionless walls), mu_w = " + (f"{mw_p:g} (given)" if wall_friction
                                                                           else "0 (not given)"))
    else:
        notes.append("frictionless walls: mu from the pooled s, mu_w = 0")
    groups: dict[float, list[float]] = {}  # one prediction per initial aspect: at the mean window aspect
    for e in entries:
        if e.get("aspect") is not None:
            t0 = e["source"].get("aspect_initial")
            groups.setdefault(round(float(e["aspect"] if t0 is None else t0), 6), []).append(e["aspect"])
    aspects = [float(np.mean(groups[k])) for k in sorted(groups)]
    preds = [predict(t, mu_p, mw_p, max_cells, max_reflections, notes) for t in aspects] or [
        predict(None, mu_p, mw_p)]
    out["_best"] = [p.pop("_best", None) for p in preds]
    out["prediction"] = preds[0] if len(preds) == 1 else {"per_aspect": preds, "assumptions": notes}
    return out
