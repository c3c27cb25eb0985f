"""Parametric families of band layouts and their generators."""

from sbopt.families.base import CORNER_MARGIN, Family
from sbopt.families.basic import diagonal, mirrored, x_pattern
from sbopt.families.lattice import lattice
from sbopt.families.paths import path_family, reflecting_paths

__all__ = ["CORNER_MARGIN", "Family", "diagonal", "lattice", "mirrored", "path_family", "reflecting_paths", "x_pattern"]
