"""Frictional walls: the X curve, the incomplete X of flat samples, and their figure.

See ``docs/incomplete-x.md`` for the derivation of the incomplete X.
"""

from sbopt.friction.incomplete_x import (
    IncompleteXResult,
    IncompleteXSolver,
    incomplete_x_stress_ratio,
    joining_aspect,
    locking_aspect,
    model_at,
)
from sbopt.friction.x_curve import x_curve, x_curve_minimum

__all__ = [
    "IncompleteXResult",
    "IncompleteXSolver",
    "incomplete_x_stress_ratio",
    "joining_aspect",
    "locking_aspect",
    "model_at",
    "x_curve",
    "x_curve_minimum",
]
