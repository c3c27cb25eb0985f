"""The figures of a band detection: the shear intensity map and the correlation C_I(alpha).

The intensity map is the mean of ``|grad v|^2`` over the very snapshots the angle pools
(every field, every selected snapshot, when they share one grid; otherwise the first
field, and the title says so).
"""

from __future__ import annotations

import numpy as np

from sbopt.plot._base import new_axes

__all__ = ["plot_intensity", "plot_correlation", "plot_saved_correlation"]


def plot_intensity(fields, ax=None, max_snapshots: int = 200, kernel: float = 0.0):
    """Mean shear intensity of ``fields`` (a VelocityField or a list); returns the Figure.

    ``kernel`` smooths each field before differentiation (as the detection did, see
    :func:`sbopt.detection.intensity.shear_intensity`).
    """
    from sbopt.detection.intensity import shear_intensity

    fields = [fields] if not isinstance(fields, (list, tuple)) else list(fields)
    f0 = fields[0]
    same = all(f.nx == f0.nx and f.ny == f0.ny and f.extent == f0.extent for f in fields)
    use = fields if same else fields[:1]
    total, count = np.zeros((f0.ny, f0.nx)), 0
    for f in use:
        k = min(f.nt, max(1, max_snapshots // len(use)))
        sel = np.unique(np.linspace(0, f.nt - 1, k).round().astype(int))
        total += shear_intensity(f.snapshots(sel), kernel).sum(axis=0)
        count += sel.size
    fig, ax = new_axes(ax, (5.5, 5.0 * f0.ny / f0.nx + 1.0))
    x0, x1, y0, y1 = f0.extent
    im = ax.imshow(total / max(count, 1), origin="lower", extent=(x0, x1, y0, y1), cmap="magma", aspect="equal")
    fig.colorbar(im, ax=ax, label=r"$I_{vg}=|\nabla v|^2$", shrink=0.8)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    what = f"mean of {count} snapshot(s)" + ("" if same else f" of field 1 of {len(fields)}")
    ax.set_title(f"local shear intensity ({what})", fontsize=9)
    return fig


def plot_correlation(result, ax=None):
    """``C_I(alpha)`` folded into [0, 90] degrees with its Gaussian fit; returns the Figure."""
    fig, ax = new_axes(ax, (5.5, 4.0))
    c = result.curve
    ax.plot(c.folded_angles_deg, c.folded_values, "+", label=f"$C_I$, l = {c.segment:g}")
    f = result.fit
    if f.fit_ok:
        a = np.linspace(0, 90, 361)
        quality = getattr(result, "quality", None)
        ax.plot(a, f.model(a), "-", label=f"fit: {f.angle_deg:.2f} $\\pm$ {result.angle_err_deg:.2f}$^\\circ$"
                + (f" ({quality})" if quality else ""))
    ax.set_xlabel(r"$\alpha$ (degrees, $\alpha$ and $180^\circ-\alpha$ folded)")
    ax.set_ylabel(r"$C_I(\alpha, l)$")
    ax.set_xlim(0, 90)
    ax.legend(fontsize=8)
    return fig


def plot_saved_correlation(d: dict, ax=None):
    """``C_I(alpha)`` from a saved ``sbopt detect`` JSON (its ``correlation``), with the detected angle, its
    2-sigma band and the verdict; returns the Figure."""
    fig, ax = new_axes(ax, (5.5, 4.0))
    c = d["correlation"]
    ang = np.array([np.nan if a is None else a for a in c["angles_deg"]], float)
    val = np.array([np.nan if v is None else v for v in c["values"]], float)
    ax.plot(ang, val, "+", label=f"$C_I$, l = {d.get('segment')}")
    a, e = d.get("angle_deg"), d.get("angle_err_deg")
    if a is not None:
        ax.axvline(a, color="C1", label=f"{a:.2f} $\\pm$ {e:.2f}$^\\circ$ ({d.get('quality')})")
        if e is not None:
            ax.axvspan(a - 2 * e, a + 2 * e, color="C1", alpha=0.15)
    ax.set_xlabel(r"$\alpha$ (degrees, $\alpha$ and $180^\circ-\alpha$ folded)")
    ax.set_ylabel(r"$C_I(\alpha, l)$")
    ax.set_xlim(0, 90)
    ax.legend(fontsize=8)
    return fig
