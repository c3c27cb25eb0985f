"""The comparison figure: the measured intensity map with the predicted optimal pattern, and s(strain).

Built on a :class:`matplotlib.figure.Figure` directly: no pyplot, the user's backend is never touched.
"""

from __future__ import annotations

import numpy as np

__all__ = ["comparison_figure"]


def _predicted_bands(best, box):
    """Band polylines of the predicted optimum, scaled from the unit-width scene to ``box``."""
    from sbopt.families.spec import family_from_spec
    from sbopt.scene import Box

    x0, x1, y0, y1 = box
    lx, ly = x1 - x0, y1 - y0
    # the ranking's own bands (its scene has unit width), or its family rebuilt
    bands = best.bands or family_from_spec(best.spec).bands(best.params, Box(1.0, ly / lx))
    return [np.array([[x0 + p[0] * lx, y0 + p[1] * lx] for p in band]) for band in bands]


def comparison_figure(entries: list[dict], result: dict, ax=None):
    """Left: mean shear intensity of the last steady-state frame of the first run with a detection, the
    predicted optimal pattern over it; right: ``s`` against strain for every run, the window, the theory's ``s``."""
    from matplotlib.figure import Figure

    from sbopt.detection.intensity import shear_intensity

    if ax is None:
        fig = Figure(figsize=(11, 4.5))
        ax_map, ax_s = fig.subplots(1, 2)
    else:
        ax_map, ax_s = ax
        fig = ax_map.figure
    with_map = [e for e in entries if e.get("detection", {}).get("_fields")]
    best = (result.get("_best") or [None])[0]
    if with_map:
        f = with_map[0]["detection"]["_fields"][-1]
        i_map = shear_intensity(f).mean(axis=0)
        x0, x1, y0, y1 = f.extent
        im = ax_map.imshow(i_map, origin="lower", extent=(x0, x1, y0, y1), cmap="magma", aspect="equal")
        fig.colorbar(im, ax=ax_map, label=r"$I=|\nabla v|^2$")
        if best is not None:
            for k, b in enumerate(_predicted_bands(best, (x0, x1, y0, y1))):
                ax_map.plot(b[:, 0], b[:, 1], "-", color="cyan", lw=1.5, label=best.label if k == 0 else None)
            ax_map.legend(loc="upper right", fontsize=7)
        ax_map.set_title("measured intensity (last steady frame), predicted optimum", fontsize=9)
    else:
        ax_map.text(0.5, 0.5, "no dump frame analysed", ha="center", va="center", transform=ax_map.transAxes)
    for e in entries:
        ser, st = e["_series"], e["_steady"]
        ax_s.plot(ser.strain, ser.ratio, lw=0.5, alpha=0.6)
        ax_s.axvspan(st.strain_from, st.strain_to, color="0.85", zorder=0)
        ax_s.hlines(st.value, st.strain_from, st.strain_to, colors="k", lw=1.5)
    preds = result["prediction"].get("per_aspect", [result["prediction"]])
    for p in preds:
        if p.get("stress_ratio") is not None:
            ax_s.axhline(p["stress_ratio"], color="tab:red", ls="--", lw=1,
                         label=f"theory s = {p['stress_ratio']:.3f} (aspect {p['scene']['aspect']:.2f})")
    ax_s.set_xlabel(r"axial strain $|\varepsilon_{yy}|$")
    ax_s.set_ylabel(r"$s=\sigma_{yy}/\sigma_{xx}$")
    ax_s.set_title("stress ratio; grey: steady-state window, black: its mean", fontsize=9)
    ax_s.legend(fontsize=7)
    fig.tight_layout()
    return fig
