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
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from sbopt import theory
from sbopt.errors import InputError, NumericalError
from sbopt.tolerances import DEFAULT as TOLERANCES

_log = logging.getLogger("sbopt")

__all__ = ["MODELS", "REJECT_P", "Measurements", "FitResult", "read_measurements", "fit", "model_curve"]

MODELS = ("x", "incomplete-x", "constant")
_PARAMS = {"x": ("mu",), "constant": ("mu",), "incomplete-x": ("mu", "mu_w")}
_PENALTY = 1e3  # residual of a point where the trial parameters leave the model's domain


@dataclass(frozen=True, eq=False)  # holds arrays: equality is identity, hash works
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


def read_measurements(path: str | Path, errors: str | None = None) -> Measurements:
    """Read a CSV with columns ``aspect``, ``stress_ratio`` and optionally ``stress_ratio_err``.

    Lines starting with ``#`` and blank lines are skipped; the first other line is the header.
    ``errors`` names the column of measured error bars (standard deviations of the stress
    ratio); without it a column ``stress_ratio_err`` is used when present.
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
    if errors is not None and errors not in header:
        raise InputError(f"--errors {errors}: no such column in {path} (columns: {', '.join(header)})")
    err_col = errors if errors is not None else "stress_ratio_err"
    cols = {c: [] for c in ("aspect", "stress_ratio", err_col) if c in header}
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
                            np.array(cols[err_col]) if err_col in cols else None)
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


#: A model is reported as rejected when its chi^2 is this improbable (p-value below it): a significance
#: level, not a tolerance.
REJECT_P = 1e-3


@dataclass(frozen=True, eq=False)
class FitResult:
    """Fitted ``params`` ``{name: (value, stderr)}``, the residual (chi^2 or RSS) and its kind.

    With error bars the residual is ``chi^2``; ``reduced_chi2 = chi^2 / dof`` and
    ``p_value = P(chi^2_dof >= chi^2)`` say whether the model describes the data, and
    ``warnings`` says so in words when ``p_value < REJECT_P``. Without error bars there is
    no absolute goodness of fit (the scatter estimates the errors) and these are ``None``.
    ``fitted`` and ``residuals`` are the model and ``data - model`` at the measured points.
    """

    model: str
    params: dict
    residual: float
    residual_kind: str
    stderr_from: str
    n_points: int
    dof: int
    fitted: tuple = ()
    residuals: tuple = ()
    warnings: tuple = ()

    @property
    def chi2(self) -> float | None:
        return self.residual if self.residual_kind == "chi2" else None

    @property
    def reduced_chi2(self) -> float | None:
        return None if self.chi2 is None or self.dof <= 0 else self.chi2 / self.dof

    @property
    def p_value(self) -> float | None:
        if self.chi2 is None or self.dof <= 0:
            return None
        from scipy.stats import chi2

        return float(chi2.sf(self.chi2, self.dof))

    def to_dict(self) -> dict:
        return {
            "model": self.model,
            "params": {k: {"value": v, "stderr": e} for k, (v, e) in self.params.items()},
            "residual": self.residual,
            "residual_kind": self.residual_kind,
            "stderr_from": self.stderr_from,
            "n_points": self.n_points,
            "dof": self.dof,
            "chi2": self.chi2,
            "reduced_chi2": self.reduced_chi2,
            "p_value": self.p_value,
            "warnings": list(self.warnings),
        }

    def to_frame(self):
        """The fitted parameters as a pandas DataFrame (index: parameter; columns value, stderr)."""
        import pandas as pd

        return pd.DataFrame([{"param": k, "value": v, "stderr": e} for k, (v, e) in self.params.items()]).set_index("param")

    def __repr__(self) -> str:
        ps = ", ".join(f"{k}={v:.6g}±{e:.2g}" for k, (v, e) in self.params.items())
        gof = f", chi2/dof={self.reduced_chi2:.3g}" if self.reduced_chi2 is not None else f", rss={self.residual:.3g}"
        return f"FitResult({self.model}: {ps}{gof}, n={self.n_points})"


def _diagnosed(r: FitResult, data: Measurements) -> FitResult:
    """``r`` with the fitted curve, the residuals and the rejection warning."""
    from dataclasses import replace

    mu = r.params["mu"][0]
    mu_w = r.params.get("mu_w", (0.0, 0.0))[0]
    fitted = np.asarray(model_curve(r.model, data.aspect, mu, mu_w), float)
    warns = []
    p = r.p_value
    if p is not None and p < REJECT_P:
        warns.append(f"model '{r.model}' rejected by the data: chi^2 = {r.chi2:.4g} for {r.dof} degrees of freedom "
                     f"(reduced {r.reduced_chi2:.3g}, p = {p:.2g} < {REJECT_P:g}); its standard errors are not meaningful")
    for w in warns:
        _log.warning(w)
    return replace(r, fitted=tuple(float(v) for v in fitted),
                   residuals=tuple(float(v) for v in data.stress_ratio - fitted), warnings=tuple(warns))


def _fit_constant(d: Measurements) -> FitResult:
    s, e, n = d.stress_ratio, d.stress_ratio_err, d.aspect.size
    scale = float(np.max(s))  # sums of s / scale cannot overflow (s up to the largest float)
    u = s / scale
    if e is not None:
        w = (scale / e) ** 2  # weights of u; finite while e is not below 1e-154 * s
        mean_u = float(np.sum(w * u) / np.sum(w))
        se = scale / math.sqrt(float(np.sum(w)))
        residual, kind, src = float(np.sum(w * (u - mean_u) ** 2)), "chi2", "error bars"
    else:
        if n < 2:
            raise InputError("too few points: the constant model without error bars needs at least 2 (got 1)")
        mean_u = float(np.mean(u))
        se = scale * float(np.std(u, ddof=1)) / math.sqrt(n)
        rss_u = float(np.sum((u - mean_u) ** 2))
        with np.errstate(over="ignore"):
            residual = float(np.float64(rss_u) * scale * scale) if rss_u else 0.0
        kind, src = "rss", "residual variance"
    mean = mean_u * scale
    if not (math.isfinite(mean) and math.isfinite(residual) and math.isfinite(se)):
        raise NumericalError(f"constant fit: the mean stress ratio or its residual overflows (largest s = {scale:g})")
    mu = float(theory.mu_from_stress_ratio(max(mean, 1.0)))
    # mu = (s - 1) / (2 sqrt(s))  =>  dmu/ds = (s + 1) / (4 s^1.5), finite for every s >= 1
    dmu = (mean + 1.0) / (4.0 * mean * math.sqrt(mean))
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
        return _diagnosed(_fit_constant(data), data)
    names = _PARAMS[model]
    n, k = data.aspect.size, len(names)
    has_err = data.stress_ratio_err is not None
    if n < k or (not has_err and n <= k):
        need = k if has_err else k + 1
        raise InputError(f"too few points: model '{model}' needs at least {need} {'(with error bars)' if has_err else '(without error bars)'}, got {n}")
    f = _residuals(model, data)
    mu_hi = float(np.min(data.aspect)) * (1 - TOLERANCES.strict)  # the X needs tan(beta) > mu at every point
    mu0 = min(float(theory.mu_from_stress_ratio(np.min(data.stress_ratio))), 0.9 * mu_hi)
    if model == "x":
        starts, lo, hi = [[mu0]], [0.0], [mu_hi]
    else:
        starts, lo, hi = [[mu0, m] for m in (0.0, 0.3 * mu0, 0.6 * mu0)], [TOLERANCES.strict, 0.0], [3.0, 3.0]
    best = None
    starts = [np.clip(p0, lo, hi) for p0 in starts]  # e.g. all s = 1 gives mu0 = 0 below the lower bound
    for p0 in starts:
        # xtol, ftol, gtol: scipy's own stopping options
        r = least_squares(f, p0, bounds=(lo, hi), jac="3-point", x_scale="jac", xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if best is None or r.cost < best.cost:
            best = r
    r = best
    rss = float(2.0 * r.cost)
    if np.any(np.abs(r.fun) >= _PENALTY * 0.5):
        raise InputError(f"model '{model}' cannot describe the data: no parameters keep every point in its domain")
    J = r.jac
    if not (np.all(np.isfinite(J)) and np.all(np.isfinite(r.fun)) and np.all(np.isfinite(r.x))):
        raise NumericalError(f"model '{model}': the least-squares fit met a non-finite model value or slope at "
                             f"{', '.join(names)} = {', '.join(f'{v:.6g}' for v in r.x)} (aspect ratios down to "
                             f"{float(np.min(data.aspect)):.3g}); the model is not usable on these data")
    sv = np.linalg.svd(J, compute_uv=False)
    if sv[-1] <= TOLERANCES.fit_rank * sv[0]:
        raise InputError(f"model '{model}': the data do not determine {', '.join(names)} "
                         "(e.g. mu_w needs points below the joining aspect, where the incomplete X beats the X)")
    cov = np.linalg.inv(J.T @ J)
    dof = n - k
    if not has_err:
        cov = cov * rss / dof
    se = np.sqrt(np.diag(cov))
    params = {nm: (float(v), float(e)) for nm, v, e in zip(names, r.x, se)}
    r = FitResult(model, params, rss, "chi2" if has_err else "rss", "error bars" if has_err else "residual variance", n, dof)
    return _diagnosed(r, data)
