"""Deprecated: figures written to paths, for callers of the old API. Use :mod:`sbopt.plot`.

Each function draws with :mod:`sbopt.plot` (no backend is switched) and writes the file.
"""

from __future__ import annotations

from pathlib import Path

from sbopt.plot import plot_class_dissipation as _classes
from sbopt.plot import plot_configuration as _configuration
from sbopt.plot import plot_stress_ratio_curve as _stress
from sbopt.plot import quadrant_colour, save

__all__ = ["quadrant_colour", "plot_configuration", "plot_stress_ratio_curve", "plot_class_dissipation"]


def plot_configuration(config, scene, path, evaluation=None, title: str | None = None) -> Path:
    return save(_configuration(config, scene, evaluation=evaluation, title=title), path)


def plot_stress_ratio_curve(cat, path) -> Path:
    return save(_stress(cat), path)


def plot_class_dissipation(cat, path, n: int = 3) -> Path:
    return save(_classes(cat, n=n), path)
