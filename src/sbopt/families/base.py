"""A parametric family: a fixed combinatorial layout whose geometry is a parameter vector.

``family.build(theta, Lx, Ly)`` returns band polylines using plain arithmetic only,
so the same definition evaluates with floats (for the evaluator) and with CasADi
symbols (for the NLP). Parameters are fractions in ``[0, 1]`` (positions along a
wall, cell widths, offsets); ``constraints(theta)`` returns extra ``(expr, lo, hi)``
conditions (e.g. cell widths that must sum to less than one).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from sbopt.configuration import Configuration
from sbopt.scene import Box

__all__ = ["Family", "CORNER_MARGIN", "wall_point"]

#: Default distance (as a fraction of the wall) that a free vertex keeps from a corner: a bound of the
#: family's parameters (the NLP's domain), not a tolerance.
CORNER_MARGIN = 1e-3


def wall_point(wall: str, t, Lx, Ly):
    """The point at fraction ``t`` along ``wall`` (bottom/top: x = t Lx; left/right: y = t Ly)."""
    if wall == "bottom":
        return (t * Lx, 0.0 * Lx)
    if wall == "top":
        return (t * Lx, Ly + 0.0 * t)
    if wall == "left":
        return (0.0 * Ly, t * Ly)
    if wall == "right":
        return (Lx + 0.0 * t, t * Ly)
    raise ValueError(f"unknown wall {wall!r}")


@dataclass(frozen=True)
class Family:
    """A parametric family of layouts.

    Attributes
    ----------
    name : unique identifier, e.g. ``"lattice 3x2"`` or ``"path B-R-T-L (closed)"``.
    kind : ``"diagonal"``, ``"x"``, ``"path"``, ``"lattice"`` or ``"mirrored"``.
    param_names : names of the parameters (fractions).
    lower, upper : bounds of the parameters.
    theta0 : the family's default start (e.g. evenly spaced vertices, uniform cells).
    build : ``build(theta, Lx, Ly) -> list of polylines``, arithmetic only.
    constraints : ``constraints(theta) -> list of (expr, lo, hi)``.
    symmetries : the box transforms that map the family onto itself, as affine maps of
        ``theta`` (:class:`sbopt.families.symmetry.Symmetry`); empty when none is declared.
    retry_scale : how far the search's further starts (:meth:`retry_theta`) may move from ``theta0``
        (max norm, in fractions); None: anywhere in the bounds. Families whose topology holds only
        near their start (branched templates) set it.
    keep_topology : the NLP keeps the reference layout's topology explicitly: every band segment
        and wall contact edge keeps its direction and a minimum length
        (:attr:`sbopt.tolerances.Tolerances.min_length`). Families with interior vertices or
        junctions need it (their segments can shrink to nothing or flip, and crossings leave the
        segments they lie on); families whose vertices are on the walls keep it by construction.
    """

    name: str
    kind: str
    param_names: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    theta0: tuple[float, ...]
    build: Callable[[Sequence[Any], Any, Any], list] = field(compare=False, repr=False)
    constraints: Callable[[Sequence[Any]], list] = field(default=lambda theta: [], compare=False, repr=False)
    meta: tuple = ()
    symmetries: tuple = field(default=(), compare=False, repr=False)
    retry_scale: float | None = field(default=None, compare=False, repr=False)
    keep_topology: bool = False

    @property
    def n_params(self) -> int:
        return len(self.param_names)

    def bands(self, theta, box: Box) -> list:
        theta = np.asarray(theta, float).reshape(-1)
        return [[(float(x), float(y)) for x, y in band] for band in self.build(list(theta), box.width, box.height)]

    def configuration(self, theta, box: Box) -> Configuration:
        return Configuration.from_bands(box, self.bands(theta, box))

    def label(self, theta=None) -> str:
        if theta is None or not self.n_params:
            return self.name
        vals = ", ".join(f"{n}={float(v):.3g}" for n, v in zip(self.param_names, np.ravel(theta)))
        return f"{self.name} ({vals})"

    def retry_theta(self, rng: np.random.Generator) -> np.ndarray:
        """A further start for the search: :meth:`random_theta`, or with ``retry_scale`` a uniform
        perturbation of ``theta0`` by at most that much per parameter (clipped to the bounds)."""
        if self.retry_scale is None:
            return self.random_theta(rng)
        lo, hi = np.array(self.lower), np.array(self.upper)
        return np.clip(np.array(self.theta0) + self.retry_scale * rng.uniform(-1.0, 1.0, self.n_params), lo, hi)

    def random_theta(self, rng: np.random.Generator) -> np.ndarray:
        """A random point inside the bounds that satisfies the family constraints (rejection)."""
        lo, hi = np.array(self.lower), np.array(self.upper)
        for _ in range(1000):
            th = lo + (hi - lo) * rng.random(self.n_params)
            if all(lo_ <= float(g) <= hi_ for g, lo_, hi_ in self.constraints(list(th))):
                return th
        return np.array(self.theta0)
