"""The mechanism of a layout search: bands with width ~ |slip|, wall slip in red.

Examples
--------
>>> from sbopt.scene import Scene
>>> from sbopt.layout import layout_search
>>> scene = Scene.from_aspect(1.0, 0.3)
>>> fig = plot_layout(layout_search(scene, (3, 3)), scene)
>>> fig.axes[0].get_title().startswith("layout 3x3")
True
"""

from __future__ import annotations

import numpy as np

from sbopt.plot._base import new_axes
from sbopt.plot.configuration import scene_text
from sbopt.tolerances import TINY

__all__ = ["plot_layout"]


def plot_layout(result, scene, ax=None):
    """Draw a :class:`sbopt.layout.LayoutResult`; returns the Figure."""
    W, H = scene.box.width, scene.box.height
    fig, ax = new_axes(ax, (5.0, 5.0 * max(0.3, min(3.0, H / W)) + 0.5))
    ax.plot([0, W, W, 0, 0], [0, 0, H, H, 0], color="black", lw=1.5)
    nx, ny = result.nodes
    if nx * ny <= 2500:
        gx, gy = np.meshgrid(np.linspace(0, W, nx), np.linspace(0, H, ny))
        ax.plot(gx.ravel(), gy.ravel(), ".", color="0.8", ms=2)
    smax = max([abs(b.slip) for b in result.bands] + [TINY])
    for b in result.bands:
        ax.plot([b.start[0], b.end[0]], [b.start[1], b.end[1]], color="tab:blue",
                lw=0.5 + 3.0 * abs(b.slip) / smax, solid_capstyle="round")
    for w in result.wall_slips:
        ax.plot([w.start[0], w.end[0]], [w.start[1], w.end[1]], color="tab:red", lw=3, alpha=0.5)
    ax.set_aspect("equal")
    ax.set_xlim(-0.03 * W, 1.03 * W)
    ax.set_ylim(-0.03 * H, 1.03 * H)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"layout {nx}x{ny}: s = {result.stress_ratio:.6f}\n{scene_text(scene)}", fontsize=9)
    return fig
