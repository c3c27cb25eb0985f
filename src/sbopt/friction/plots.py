"""The frictional-wall figure: stress ratio against the angle of the diagonal (matplotlib, Agg).

Examples
--------
>>> import tempfile, os
>>> with tempfile.TemporaryDirectory() as d:
...     path = frictional_curve_figure(os.path.join(d, "f.png"), 0.226, 0.12, n=12)
...     os.path.getsize(path) > 0
True
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

import numpy as np

from sbopt import theory
from sbopt.friction.incomplete_x import IncompleteXSolver, joining_aspect, locking_aspect

__all__ = ["frictional_curves", "frictional_curve_figure"]


def frictional_curves(mu: float, mu_w: float, aspect_range=(0.3, 3.0), n: int = 60) -> dict:
    """The X curve and the incomplete-X curve (CasADi sweep) on a grid of aspect ratios.

    Returns ``{"x": [(aspect, s)], "incomplete_x": [(aspect, s, alpha2)], "joining_aspect", "locking_aspect"}``.
    The X is taken where it is realizable (``tan(beta) > mu``), the incomplete X on
    ``(locking aspect, tan(alpha_MC))``.
    """
    lo, hi = aspect_range
    grid = np.geomspace(lo, hi, n)
    xs = [(float(t), float(theory.x_stress_ratio(t, mu))) for t in grid if t > mu * 1.02]
    t_max = math.tan(theory.alpha_mc(mu))
    t_lock = locking_aspect(mu, mu_w)
    ts = [t for t in grid if t_lock * 1.02 < t < t_max]
    inc = [(r.aspect, r.stress_ratio, r.alpha2) for r in IncompleteXSolver().sweep(ts, mu, mu_w)]
    return {"x": xs, "incomplete_x": inc, "joining_aspect": joining_aspect(mu, mu_w), "locking_aspect": t_lock}


def frictional_curve_figure(path, mu: float, mu_w: float, best: Sequence[tuple] | None = None,
                            data=None, aspect_range=(0.3, 3.0), n: int = 60, curves: dict | None = None,
                            data_label: str = "data") -> Path:
    """Write the figure ``s`` against ``beta`` (degrees) to ``path``; never shown.

    Parameters
    ----------
    path : str or Path
        Output file (format from the suffix).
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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = curves or frictional_curves(mu, mu_w, aspect_range, n)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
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
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
