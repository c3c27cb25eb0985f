"""A fit of the friction coefficients: data with error bars, the fitted curve, the residuals.

Examples
--------
>>> import numpy as np
>>> from sbopt import theory
>>> from sbopt.friction.fitting import Measurements, fit
>>> t = np.array([0.6, 0.9, 1.3, 2.0, 3.0])
>>> d = Measurements(t, theory.x_stress_ratio(t, 0.226) + 0.01 * np.array([1, -1, 1, -1, 1]), 0.01 + 0 * t)
>>> fig = plot_fit(d, fit(d, "x"))
>>> [a.get_ylabel() for a in fig.axes]
['stress ratio s', 'residual / error']
"""

from __future__ import annotations

import logging

import numpy as np

from sbopt.errors import InputError
from sbopt.tolerances import DEFAULT as TOLERANCES

log = logging.getLogger("sbopt")

__all__ = ["plot_fit"]


def plot_fit(data, result, ax=None):
    """Data and fit on ``ax`` and the residuals on an axes beneath it; returns the Figure."""
    from sbopt.friction.fitting import model_curve

    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(6.0, 5.0), layout="constrained")
        ax, res = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    else:
        fig, res = ax.figure, ax.inset_axes([0.0, -0.42, 1.0, 0.32])
    err = data.stress_ratio_err
    ax.errorbar(data.aspect, data.stress_ratio, yerr=err, fmt="o", ms=3, color="0.2", label="data")
    mu = result.params["mu"][0]
    mu_w = result.params.get("mu_w", (0.0, 0.0))[0]
    tt = np.linspace(float(np.min(data.aspect)), float(np.max(data.aspect)), 300)
    if result.model == "x":
        tt = tt[tt > mu * (1 + TOLERANCES.strict)]
    try:
        curve = model_curve(result.model, tt, mu, mu_w)
        ax.plot(tt, curve, "C3-", label=f"{result.model}: " + ", ".join(f"{k} = {v:.4g}" for k, (v, _) in result.params.items()
                                                                      if k != "stress_ratio"))
    except InputError as exc:  # the model is not defined over the whole range: no curve, and say so
        log.info("plot_fit: no curve drawn: %s", exc)
    ax.set_ylabel("stress ratio s")
    gof = (f"chi^2/dof = {result.reduced_chi2:.3g} (p = {result.p_value:.2g})" if result.reduced_chi2 is not None
           else f"RSS = {result.residual:.3g}")
    ax.set_title(f"fit of the {result.model} model: {gof}", fontsize=9)
    ax.legend(fontsize=8)
    ax.tick_params(labelbottom=False)
    scale = err if err is not None else 1.0
    res.axhline(0.0, color="0.5", lw=0.8)
    res.plot(data.aspect, np.asarray(result.residuals) / scale, "o", ms=3, color="C0")
    res.set_xlabel("tan(beta) = Ly / Lx")
    res.set_ylabel("residual / error" if err is not None else "residual")
    res.set_xlim(ax.get_xlim())
    return fig
