"""Figures, written to files (matplotlib, Agg backend; never a blocking window).

Domains are coloured by the quadrant their velocity points to, as in the paper's
snapshots: red north, yellow east, green south, black west.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sbopt import theory  # noqa: E402

__all__ = ["quadrant_colour", "plot_configuration", "plot_stress_ratio_curve", "plot_class_dissipation"]

_QUADRANT = {"north": "#d62728", "east": "#f2c80f", "south": "#2ca02c", "west": "#222222"}


def _save(fig, path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def quadrant_colour(v) -> str:
    """Colour of a velocity by the quadrant it points to (paper: red-north, yellow-east, ...)."""
    vx, vy = float(v[0]), float(v[1])
    if abs(vy) >= abs(vx):
        return _QUADRANT["north" if vy > 0 else "south"]
    return _QUADRANT["east" if vx > 0 else "west"]


def plot_configuration(config, scene, path, evaluation=None, title: str | None = None) -> Path:
    """Box, bands, domains coloured by velocity direction, velocity arrows."""
    from sbopt.evaluate import evaluate

    ev = evaluation if evaluation is not None else evaluate(scene, config)
    fig, ax = plt.subplots(figsize=(5, 5 * min(max(scene.box.aspect, 0.3), 3)))
    for d in config.domains:
        xs, ys = d.polygon.exterior.xy
        colour = "#cccccc" if ev.velocities is None else quadrant_colour(ev.velocities[d.index])
        ax.fill(xs, ys, color=colour, alpha=0.45, lw=0)
    for s in config.segments:
        ax.plot([s.p[0], s.q[0]], [s.p[1], s.q[1]], color="k", lw=1.6)
    if ev.velocities is not None:
        c = np.array([d.polygon.representative_point().coords[0] for d in config.domains])
        ax.quiver(c[:, 0], c[:, 1], ev.velocities[:, 0], ev.velocities[:, 1], angles="xy", color="#1f3b73")
    ax.plot([0, scene.box.width, scene.box.width, 0, 0], [0, 0, scene.box.height, scene.box.height, 0], "k-", lw=2)
    ax.set_aspect("equal")
    ax.set_xlim(-0.02 * scene.box.width, 1.02 * scene.box.width)
    ax.set_ylim(-0.02 * scene.box.height, 1.02 * scene.box.height)
    s = "" if ev.stress_ratio is None else f"  s = {ev.stress_ratio:.4f}"
    ax.set_title((title or "") + s, fontsize=9)
    return _save(fig, path)


def _best(cat):
    pts = []
    for r in cat.rankings:
        if r.classes:
            c = r.classes[0]
            pts.append((r.scene.box.aspect, c.stress_ratio, r.configurations[c.members[0]].family, r.scene))
    return pts


def plot_stress_ratio_curve(cat, path) -> Path:
    """Stress ratio of the best class against tan(beta), with the paper's curves for reference."""
    pts = _best(cat)
    fig, ax = plt.subplots(figsize=(6, 4))
    if pts:
        t = np.array([p[0] for p in pts])
        s = np.array([p[1] for p in pts])
        fams = [p[2] for p in pts]
        sc = pts[0][3]
        for fam in dict.fromkeys(fams):
            m = np.array([f == fam for f in fams])
            ax.plot(t[m], s[m], "o", ms=4, label=f"best: {fam}")
        tt = np.linspace(t.min(), t.max(), 200)
        ax.axhline(theory.stress_ratio_min(sc.mu), color="grey", ls="--", label="s_min(mu) (paper)")
        ok = np.arctan(tt) > np.arctan(sc.mu) + 1e-6
        if ok.any():
            ax.plot(tt[ok], theory.x_stress_ratio(tt[ok], sc.mu), color="C3", lw=1, label="X: s(beta) (paper)")
    ax.set_xlabel("tan(beta) = Ly / Lx")
    ax.set_ylabel("stress ratio s")
    ax.legend(fontsize=7)
    return _save(fig, path)


def plot_class_dissipation(cat, path, n: int = 3) -> Path:
    """Normalised dissipation e of the best ``n`` classes against tan(beta)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for k in range(n):
        t = [r.scene.box.aspect for r in cat.rankings if len(r.classes) > k]
        e = [r.classes[k].dissipation for r in cat.rankings if len(r.classes) > k]
        ax.plot(t, e, "o-", ms=3, lw=0.8, label=f"class {k}")
    ax.set_xlabel("tan(beta)")
    ax.set_ylabel("e = Edot / (|eps| sigma_xx V)")
    ax.legend(fontsize=7)
    return _save(fig, path)
