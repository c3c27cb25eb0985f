"""The frictional-wall figure: stress ratio against the angle of the diagonal.

Examples
--------
>>> fig = plot_frictional_curve(0.226, 0.12, n=12)
>>> fig.axes[0].get_xlabel()
'angle of the diagonal beta (degrees)'
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from sbopt import theory
from sbopt.friction.curves import frictional_curves
from sbopt.plot._base import new_axes, save

__all__ = ["plot_frictional_curve", "frictional_curve_figure", "frictional_curves"]


def plot_frictional_curve(mu: float, mu_w: float, best: Sequence[tuple] | None = None,
                          data=None, aspect_range=(0.3, 3.0), n: int = 60, curves: dict | None = None,
                          data_label: str = "data", ax=None):
    """The figure ``s`` against ``beta`` (degrees); returns the Figure.

    Parameters
    ----------
    mu, mu_w : float
        Bulk and wall friction.
    best : list of (aspect, s, label), optional
        The ranking's best pattern per aspect ratio (drawn as points, labelled by pattern).
    data : Measurements, optional
        Measured points (with error bars if present).
    curves : dict, optional
        Precomputed :func:`frictional_curves` output.
    data_label : str
        Legend label of ``data`` (say "synthetic" when it is).
    """
    c = curves or frictional_curves(mu, mu_w, aspect_range, n)
    fig, ax = new_axes(ax, (6.4, 4.4))
    deg = lambda t: np.degrees(np.arctan(np.asarray(t, float)))  # noqa: E731
    xt, xsr = zip(*c["x"])
    ax.plot(deg(xt), xsr, "k-", label=f"X (mu = {mu:g})")
    if c["incomplete_x"]:
        it, isr, _ = zip(*c["incomplete_x"])
        ax.plot(deg(it), isr, "C3--", lw=2, label=f"incomplete X (mu_w = {mu_w:g})")
    if c["joining_aspect"]:
        ax.axvline(deg(c["joining_aspect"]), color="0.6", lw=0.8, ls=":", label="incomplete X joins the X")
    ax.axvline(math.degrees(theory.alpha_mc(mu)), color="C0", lw=0.8, ls=":", label="alpha_MC")
    if best:
        labels = sorted({b[2] for b in best})
        for k, lab in enumerate(labels):
            pts = [(b[0], b[1]) for b in best if b[2] == lab]
            ax.plot(deg([p[0] for p in pts]), [p[1] for p in pts], "o", ms=4, color=f"C{(k + 4) % 10}", label=f"best: {lab}")
    if data is not None:
        err = data.stress_ratio_err
        ax.errorbar(deg(data.aspect), data.stress_ratio, yerr=err, fmt="s", ms=3, color="0.3", label=data_label)
    ax.set_xlabel("angle of the diagonal beta (degrees)")
    ax.set_ylabel("stress ratio s = sigma_yy / sigma_xx")
    top = min(max(xsr), 3.0 * theory.stress_ratio_min(mu))
    ax.set_ylim(1.0, top)
    ax.legend(fontsize=8)
    ax.set_title("Frictional walls: stress ratio of the X and the incomplete X", fontsize=10)
    return fig


def frictional_curve_figure(path, mu: float, mu_w: float, **kw) -> Path:
    """:func:`plot_frictional_curve` written to ``path`` (format from the suffix)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    return save(plot_frictional_curve(mu, mu_w, **kw), out)
