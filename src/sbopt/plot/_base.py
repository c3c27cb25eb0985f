"""Shared helpers of the figures: a Figure without pyplot, and saving one to a file.

Figures are :class:`matplotlib.figure.Figure` objects made without ``pyplot``: no
backend is chosen or switched, nothing is registered with pyplot's figure manager, and
Jupyter displays the returned Figure as its inline output. ``savefig`` picks the canvas
for the file's format (png, pdf, svg) by itself.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["new_axes", "save", "FORMATS"]

FORMATS = ("png", "pdf", "svg")


def new_axes(ax=None, figsize=(6.0, 4.0)):
    """``(fig, ax)``: the given axes and their figure, or a new Figure with one axes."""
    if ax is not None:
        return ax.figure, ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


def save(fig, path, dpi: int = 120) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix); returns the path."""
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    return path
