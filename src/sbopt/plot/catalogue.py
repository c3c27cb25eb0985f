"""Figures of a catalogue (a sweep of rankings): one curve per (mu, mu_w), one class curve per layout.

Examples
--------
>>> from sbopt.scene import Scene
>>> from sbopt.catalogue import sweep
>>> cat = sweep(Scene.from_aspect(1.0, mu=0.3), [0.8, 1.2], [0.2, 0.3], max_cells=1, max_reflections=0,
...             workers=1, progress=False)
>>> fig = plot_stress_ratio_curve(cat)
>>> len([l for l in fig.axes[0].get_lines() if l.get_label().startswith("s_min")])   # one per mu
2
"""

from __future__ import annotations

import numpy as np

from sbopt import theory
from sbopt.plot._base import new_axes

__all__ = ["groups", "plot_stress_ratio_curve", "plot_class_dissipation"]


def groups(cat) -> dict:
    """Rankings grouped by ``(mu, mu_w)``, each group sorted by the aspect ratio."""
    out: dict = {}
    for r in cat.rankings:
        out.setdefault((r.scene.mu, r.scene.wall_friction), []).append(r)
    return {k: sorted(v, key=lambda r: r.scene.box.aspect) for k, v in sorted(out.items())}


def plot_stress_ratio_curve(cat, ax=None):
    """Stress ratio of the best class against tan(beta), per (mu, mu_w), with the paper's curves."""
    fig, ax = new_axes(ax, (6.4, 4.4))
    markers = "osD^vP*X"
    fams: dict = {}
    for g, ((mu, mu_w), rs) in enumerate(groups(cat).items()):
        colour = f"C{g % 10}"
        pts = [(r.scene.box.aspect, r.classes[0].stress_ratio, r.configurations[r.classes[0].members[0]].family)
               for r in rs if r.classes]
        for t, s, fam in pts:
            m = fams.setdefault(fam, markers[len(fams) % len(markers)])
            ax.plot([t], [s], m, ms=5, color=colour, mfc="none")
        t_all = np.array([r.scene.box.aspect for r in rs])
        ax.axhline(theory.stress_ratio_min(mu), color=colour, ls="--", lw=0.8,
                   label=f"s_min, mu = {mu:g} (paper)")
        tt = np.linspace(t_all.min(), t_all.max(), 200)
        ok = tt > mu * (1 + 1e-6)  # drawn from just above the X's divergence at tan(beta) = mu
        if ok.any():
            ax.plot(tt[ok], theory.x_stress_ratio(tt[ok], mu), color=colour, lw=1,
                    label=f"X: s(beta), mu = {mu:g} (paper)")
        ax.plot([], [], "o", color=colour, label=f"best, mu = {mu:g}, mu_w = {mu_w:g}")
    for fam, m in fams.items():
        ax.plot([], [], m, color="0.3", mfc="none", label=f"layout: {fam}")
    ax.set_xlabel("tan(beta) = Ly / Lx")
    ax.set_ylabel("stress ratio s = sigma_yy / sigma_xx")
    ax.set_title("Best class against the aspect ratio", fontsize=10)
    ax.legend(fontsize=7)
    return fig


def plot_class_dissipation(cat, n: int = 3, ax=None):
    """e against tan(beta) of each layout (family) that is among the best ``n`` classes somewhere.

    A curve follows one layout across the aspect ratios (never a rank position), one set of
    curves per (mu, mu_w); the line style tells the groups apart.
    """
    fig, ax = new_axes(ax, (6.4, 4.4))
    styles = ["-", "--", ":", "-."]
    colours: dict = {}
    for g, ((mu, mu_w), rs) in enumerate(groups(cat).items()):
        shown = {r.configurations[m].family for r in rs for c in r.classes[:n] for m in c.members}
        for fam in sorted(shown):
            t, e = [], []
            for r in rs:
                best = [c for c in r.configurations if c.family == fam and c.realizable]
                if best:
                    t.append(r.scene.box.aspect)
                    e.append(min(c.dissipation for c in best))
            colour = colours.setdefault(fam, f"C{len(colours) % 10}")
            ax.plot(t, e, "o" + styles[g % len(styles)], ms=3, lw=0.9, color=colour,
                    label=f"{fam} (mu = {mu:g}, mu_w = {mu_w:g})")
    ax.set_xlabel("tan(beta) = Ly / Lx")
    ax.set_ylabel("e = Edot / (|eps_yy| sigma_xx V)")
    ax.set_title(f"Dissipation of the layouts in the best {n} classes", fontsize=10)
    ax.legend(fontsize=6)
    return fig
