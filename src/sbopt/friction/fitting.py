"""Fit the friction coefficients to measured ``(aspect, stress_ratio)`` points.

Models
------
``x``            the X curve ``s = 1 + mu (t^2 + 1) / (t - mu)`` (:func:`sbopt.theory.x_stress_ratio`): ``mu``.
``constant``     frictionless walls, a constant ``s``: ``mu = tan(asin((s - 1)/(s + 1)))`` of the (weighted) mean.
``incomplete-x`` the frictional curve: the incomplete X below ``tan(alpha_MC)`` (it is the X above its
                 joining aspect), the X above (:mod:`sbopt.friction.incomplete_x`): ``mu`` and ``mu_w``.

Weighted least squares (``scipy.optimize.least_squares``) with residuals ``(s - model) / err``
when error bars are given, else ``s - model``. Standard errors from the Jacobian,
``cov = (J^T J)^-1``, taken as absolute with error bars and scaled by the residual variance
``RSS / (n - p)`` without (``stderr_from`` says which).

Examples
--------
>>> import numpy as np
>>> t = np.array([0.6, 0.9, 1.3, 2.0, 3.0])
>>> data = Measurements(t, theory.x_stress_ratio(t, 0.226), None)
>>> r = fit(data, "x")
>>> round(r.params["mu"][0], 8), r.stderr_from
(0.226, 'residual variance')
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from sbopt import theory
from sbopt.errors import InputError

__all__ = ["MODELS", "Measurements", "FitResult", "read_measurements", "fit", "model_curve"]

MODELS = ("x", "incomplete-x", "constant")
_PARAMS = {"x": ("mu",), "constant": ("mu",), "incomplete-x": ("mu", "mu_w")}
_PENALTY = 1e3  # residual of a point where the trial parameters leave the model's domain


@dataclass(frozen=True)
class Measurements:
    """Measured points: ``aspect = tan(beta) > 0``, ``stress_ratio >= 1``, optional ``stress_ratio_err > 0``."""

    aspect: np.ndarray
    stress_ratio: np.ndarray
    stress_ratio_err: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.aspect, dtype=float).ravel()
        s = np.asarray(self.stress_ratio, dtype=float).ravel()
        if t.shape != s.shape or t.size == 0:
            raise InputError("aspect and stress_ratio must be non-empty and of the same length")
        for name, v in (("aspect", t), ("stress_ratio", s)):
            if not np.all(np.isfinite(v)):
                raise InputError(f"{name} must be finite numbers (no NaN/inf), row {int(np.argmin(np.isfinite(v))) + 1}")
        if np.any(t <= 0):
            raise InputError(f"aspect must be > 0, got {t[t <= 0][0]!r} in row {int(np.argmax(t <= 0)) + 1}")
        if np.any(s < 1):
            raise InputError(f"stress_ratio must be >= 1, got {s[s < 1][0]!r} in row {int(np.argmax(s < 1)) + 1}")
        e = None
        if self.stress_ratio_err is not None:
            e = np.asarray(self.stress_ratio_err, dtype=float).ravel()
            if e.shape != s.shape or not np.all(np.isfinite(e)) or np.any(e <= 0):
                raise InputError("stress_ratio_err must be finite numbers > 0, one per row")
        object.__setattr__(self, "aspect", t)
        object.__setattr__(self, "stress_ratio", s)
        object.__setattr__(self, "stress_ratio_err", e)


def read_measurements(path: str | Path) -> Measurements:
    """Read a CSV with columns ``aspect``, ``stress_ratio`` and optionally ``stress_ratio_err``.

    Lines starting with ``#`` and blank lines are skipped; the first other line is the header.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such file")
    try:
        lines = [ln for ln in p.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    rows = list(csv.DictReader(lines))
    header = [h.strip() for h in (csv.DictReader(lines).fieldnames or [])]
    for col in ("aspect", "stress_ratio"):
        if col not in header:
            raise InputError(f"{path}: missing column '{col}' (columns: aspect, stress_ratio[, stress_ratio_err])")
    cols = {c: [] for c in ("aspect", "stress_ratio", "stress_ratio_err") if c in header}
    for i, row in enumerate(rows, start=1):
        row = {(k or "").strip(): v for k, v in row.items()}
        for c in cols:
            text = (row.get(c) or "").strip()
            try:
                v = float(text)
            except ValueError:
                raise InputError(f"{path}: column '{c}', data row {i}: not a number: {text!r}") from None
            if not math.isfinite(v):
                raise InputError(f"{path}: column '{c}', data row {i}: must be finite, got {text!r}")
            cols[c].append(v)
    try:
        return Measurements(np.array(cols["aspect"]), np.array(cols["stress_ratio"]),
                            np.array(cols["stress_ratio_err"]) if "stress_ratio_err" in cols else None)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def model_curve(model: str, aspect, mu: float, mu_w: float = 0.0):
    """The model's stress ratio at ``aspect`` (array). Raises InputError outside its domain."""
    t = np.asarray(aspect, dtype=float)
    if model == "x":
        return theory.x_stress_ratio(t, mu)
    if model == "constant":
        return np.full_like(t, theory.stress_ratio_min(mu), dtype=float)
    if model == "incomplete-x":
        from sbopt.friction.incomplete_x import incomplete_x_stress_ratio

        t_mc = math.tan(theory.alpha_mc(mu))
        out = np.empty_like(t, dtype=float)
        low = t < t_mc
        if np.any(low):
            out[low] = incomplete_x_stress_ratio(t[low], mu, mu_w)
        if np.any(~low):
            out[~low] = theory.x_stress_ratio(t[~low], mu)
        return out
    raise InputError(f"model must be one of {', '.join(MODELS)}, got {model!r}")


@dataclass(frozen=True)
class FitResult:
    """Fitted ``params`` ``{name: (value, stderr)}``, the residual (chi^2 or RSS) and its kind."""

    model: str
    params: dict
    residual: float
    residual_kind: str
    stderr_from: str
    n_points: int
    dof: int

    def to_dict(self) -> dict:
        return {
            "model": self.model,
            "params": {k: {"value": v, "stderr": e} for k, (v, e) in self.params.items()},
            "residual": self.residual,
            "residual_kind": self.residual_kind,
            "stderr_from": self.stderr_from,
            "n_points": self.n_points,
            "dof": self.dof,
        }


def _fit_constant(d: Measurements) -> FitResult:
    s, e, n = d.stress_ratio, d.stress_ratio_err, d.aspect.size
    if e is not None:
        w = 1.0 / e**2
        mean, se = float(np.sum(w * s) / np.sum(w)), float(1.0 / math.sqrt(np.sum(w)))
        residual, kind, src = float(np.sum(w * (s - mean) ** 2)), "chi2", "error bars"
    else:
        if n < 2:
            raise InputError("too few points: the constant model without error bars needs at least 2 (got 1)")
        mean = float(np.mean(s))
        se = float(np.std(s, ddof=1) / math.sqrt(n))
        residual, kind, src = float(np.sum((s - mean) ** 2)), "rss", "residual variance"
    mu = float(theory.mu_from_stress_ratio(mean))
    x = (mean - 1.0) / (mean + 1.0)
    dmu = (1.0 - x * x) ** -1.5 * 2.0 / (mean + 1.0) ** 2  # d tan(asin x)/dx * dx/ds
    return FitResult("constant", {"mu": (mu, dmu * se), "stress_ratio": (mean, se)}, residual, kind, src, n, n - 1)


def _residuals(model: str, d: Measurements):
    w = 1.0 if d.stress_ratio_err is None else 1.0 / d.stress_ratio_err

    def f(p):
        mu, mu_w = p[0], (p[1] if len(p) > 1 else 0.0)
        try:
            m = model_curve(model, d.aspect, mu, mu_w)
        except InputError:
            return np.full(d.aspect.size, _PENALTY)
        return (d.stress_ratio - m) * w

    return f


def fit(data: Measurements, model: str) -> FitResult:
    """Fit ``model`` (``"x"``, ``"incomplete-x"``, ``"constant"``) to ``data``; see the module doc."""
    if model not in MODELS:
        raise InputError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    if model == "constant":
        return _fit_constant(data)
    names = _PARAMS[model]
    n, k = data.aspect.size, len(names)
    has_err = data.stress_ratio_err is not None
    if n < k or (not has_err and n <= k):
        need = k if has_err else k + 1
        raise InputError(f"too few points: model '{model}' needs at least {need} {'(with error bars)' if has_err else '(without error bars)'}, got {n}")
    f = _residuals(model, data)
    mu_hi = float(np.min(data.aspect)) * (1 - 1e-9)  # the X needs tan(beta) > mu at every point
    mu0 = min(float(theory.mu_from_stress_ratio(np.min(data.stress_ratio))), 0.9 * mu_hi)
    if model == "x":
        starts, lo, hi = [[mu0]], [0.0], [mu_hi]
    else:
        starts, lo, hi = [[mu0, m] for m in (0.0, 0.3 * mu0, 0.6 * mu0)], [1e-9, 0.0], [3.0, 3.0]
    best = None
    for p0 in starts:
        r = least_squares(f, p0, bounds=(lo, hi), jac="3-point", x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or r.cost < best.cost:
            best = r
    r = best
    rss = float(2.0 * r.cost)
    if np.any(np.abs(r.fun) >= _PENALTY * 0.5):
        raise InputError(f"model '{model}' cannot describe the data: no parameters keep every point in its domain")
    J = r.jac
    sv = np.linalg.svd(J, compute_uv=False)
    if sv[-1] <= 1e-10 * sv[0]:
        raise InputError(f"model '{model}': the data do not determine {', '.join(names)} "
                         "(e.g. mu_w needs points below the joining aspect, where the incomplete X beats the X)")
    cov = np.linalg.inv(J.T @ J)
    dof = n - k
    if not has_err:
        cov = cov * rss / dof
    se = np.sqrt(np.diag(cov))
    params = {nm: (float(v), float(e)) for nm, v, e in zip(names, r.x, se)}
    return FitResult(model, params, rss, "chi2" if has_err else "rss", "error bars" if has_err else "residual variance", n, dof)
