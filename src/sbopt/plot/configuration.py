"""A layout drawn as in the paper's snapshots: domains coloured by their velocity's direction.

Domains are coloured by the quadrant their velocity points to (red north, yellow east,
green south, black west); a resting domain (speed below ``1e-9`` of the velocity scale
``|eps| * diagonal``, :attr:`sbopt.tolerances.Tolerances.kinematics`) is drawn white
with a hatch, not coloured by the sign of its round-off. Arrows show the velocities; the
title names the layout, the scene and the stress ratio.

Examples
--------
>>> from sbopt.scene import Scene
>>> from sbopt.configuration import Configuration
>>> scene = Scene.from_aspect(1.0, mu=0.3)
>>> fig = plot_configuration(Configuration.from_bands(scene.box, [[(0, 0), (1, 1)]]), scene)
>>> type(fig).__name__, fig.axes[0].get_xlabel()
('Figure', 'x')
"""

from __future__ import annotations

import numpy as np

from sbopt.plot._base import new_axes
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["quadrant_colour", "plot_configuration", "RESTING", "scene_text"]

_QUADRANT = {"north": "#d62728", "east": "#f2c80f", "south": "#2ca02c", "west": "#222222"}
#: Colour of a resting domain.
RESTING = "#ffffff"


def quadrant_colour(v, scale: float = 1.0) -> str:
    """Colour of a velocity by the quadrant it points to; :data:`RESTING` below ``1e-9 * scale``."""
    vx, vy = float(v[0]), float(v[1])
    if np.hypot(vx, vy) <= TOLERANCES.kinematics * scale:
        return RESTING
    if abs(vy) >= abs(vx):
        return _QUADRANT["north" if vy > 0 else "south"]
    return _QUADRANT["east" if vx > 0 else "west"]


def scene_text(scene) -> str:
    """``tan(beta) = 0.6, mu = 0.22, mu_w = 0`` for a title."""
    return f"tan(beta) = {scene.box.aspect:.4g}, mu = {scene.mu:.4g}, mu_w = {scene.wall_friction:.4g}"


def plot_configuration(config, scene, evaluation=None, title: str | None = None, ax=None):
    """Box, bands, domains coloured by velocity direction, velocity arrows; returns the Figure."""
    from sbopt.evaluate import evaluate

    ev = evaluation if evaluation is not None else evaluate(scene, config)
    W, H = scene.box.width, scene.box.height
    fig, ax = new_axes(ax, (5.0, 5.0 * min(max(scene.box.aspect, 0.3), 3.0) + 0.6))
    vscale = scene.loading.strain_rate * scene.box.size
    for d in config.domains:
        xs, ys = d.polygon.exterior.xy
        if ev.velocities is None:
            ax.fill(xs, ys, color="#cccccc", alpha=0.45, lw=0)
            continue
        colour = quadrant_colour(ev.velocities[d.index], vscale)
        ax.fill(xs, ys, facecolor=colour, alpha=0.45 if colour != RESTING else 1.0, lw=0,
                hatch="//" if colour == RESTING else None, edgecolor="0.7")
    for s in config.segments:
        ax.plot([s.p[0], s.q[0]], [s.p[1], s.q[1]], color="k", lw=1.6)
    if ev.velocities is not None:
        c = np.array([d.polygon.representative_point().coords[0] for d in config.domains])
        v = np.where(np.hypot(*ev.velocities.T)[:, None] > TOLERANCES.kinematics * vscale, ev.velocities, 0.0)
        ax.quiver(c[:, 0], c[:, 1], v[:, 0], v[:, 1], angles="xy", color="#1f3b73")
    ax.plot([0, W, W, 0, 0], [0, 0, H, H, 0], "k-", lw=2)
    ax.set_aspect("equal")
    ax.set_xlim(-0.02 * W, 1.02 * W)
    ax.set_ylim(-0.02 * H, 1.02 * H)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    s = "not realizable" if ev.stress_ratio is None else f"s = {ev.stress_ratio:.4f}"
    head = f"{title}\n" if title else ""
    ax.set_title(f"{head}{scene_text(scene)}: {s}", fontsize=9)
    return fig
