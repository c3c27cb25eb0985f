"""The package's tolerances, in one frozen dataclass.

Geometric tolerances are relative to the box (multiply by :attr:`sbopt.scene.Box.size`,
the diagonal, with :meth:`Tolerances.length`); the others are relative to the scale
named beside each field. Functions take a ``tol`` (or ``tolerances``) argument whose
default comes from :data:`DEFAULT`, so a caller can pass other values explicitly.

Examples
--------
>>> from sbopt.scene import Box
>>> DEFAULT.length(Box(3.0, 4.0))   # 1e-9 of the diagonal 5
5e-09
>>> Tolerances(geometry=1e-6).geometry
1e-06
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerances", "DEFAULT"]


@dataclass(frozen=True)
class Tolerances:
    """Tolerances of the package (all dimensionless).

    Attributes
    ----------
    geometry : points closer than this times the box diagonal are one point (noding, snapping,
        a vertex on a wall).
    area : relative mismatch of the domains' total area and the box's.
    kinematics : residual of the kinematics relative to the velocity scale ``|eps| * diagonal``.
    slip : a slip below this times the largest slip is no slip (a band that does not move).
    angle_deg : angles closer than this (in degrees) are equal (uniform angle grids, mirror lines).
    strict : the margin that turns a strict inequality into a closed bound (``x > a`` as
        ``x >= a + strict * scale``), e.g. the X curve's ``tan(beta) > mu``.
    min_length : in an NLP that keeps its topology (:attr:`sbopt.families.base.Family.keep_topology`),
        every band segment and wall contact edge ``u -> v`` of the reference layout keeps
        ``(P[v] - P[u]) . t_ref >= min_length * diagonal``: no segment shrinks to zero or flips,
        so crossings stay inside the segments they lie on and the vertices on a wall keep their
        order. Small against any segment of a useful layout, large against the NLP's accuracy.
    """

    geometry: float = 1e-9
    area: float = 1e-9
    kinematics: float = 1e-9
    slip: float = 1e-9
    angle_deg: float = 1e-9
    strict: float = 1e-9
    min_length: float = 1e-4

    def length(self, box) -> float:
        """The geometric tolerance as a length in ``box`` (anything with a ``size``, the diagonal)."""
        return self.geometry * box.size


#: The tolerances used when none are passed.
DEFAULT = Tolerances()
