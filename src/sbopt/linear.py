"""Sparse linear systems whose coefficients are numbers or CasADi expressions.

The kinematics and statics are assembled once, as triplets ``(row, col, value)``
plus a right-hand side; the values are floats when the geometry is numeric and
CasADi expressions when it depends on the family parameters ``theta`` or on scene
parameters. The same :class:`LinearSystem` then gives a numpy matrix for the
evaluator and a CasADi residual ``A(theta) x - b(theta)`` for the NLP.

Examples
--------
>>> s = LinearSystem.from_entries([(0, 0, 2.0), (0, 1, 1.0), (1, 1, 3.0)], [1.0, 3.0], (2, 2))
>>> s.matrix().tolist()
[[2.0, 1.0], [0.0, 3.0]]
>>> s.residual(np.array([0.0, 1.0])).tolist()
[0.0, 0.0]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

__all__ = ["LinearSystem", "is_symbolic", "stack"]


def is_symbolic(x: Any) -> bool:
    """True for CasADi SX/MX expressions (numbers and numpy arrays are numeric)."""
    return _casadi_type(type(x))


def _casadi_type(t: type) -> bool:
    return t.__module__.startswith("casadi")


def stack(values: Sequence[Any]):
    """A column of values: a float array if all are numeric, else a CasADi column."""
    values = list(values)
    if any(_casadi_type(t) for t in {type(v) for v in values}):  # one test per type, not per value
        import casadi as ca

        return ca.vertcat(*values) if len(values) else ca.DM.zeros(0, 1)
    out = np.array(values, dtype=float)
    if out.size != len(values):
        raise TypeError("stack: every value must be one number")
    return out.reshape(len(values))


@dataclass(frozen=True, eq=False)  # holds arrays: equality is identity, hash works
class LinearSystem:
    """``A x = rhs`` with ``A`` given as triplets; ``vals`` and ``rhs`` numeric or symbolic."""

    rows: np.ndarray
    cols: np.ndarray
    vals: Any
    rhs: Any
    shape: tuple[int, int]

    @classmethod
    def from_entries(cls, entries, rhs, shape) -> "LinearSystem":
        entries = list(entries)
        rows, cols, vals = (list(c) for c in zip(*entries)) if entries else ([], [], [])
        return cls(np.array(rows, dtype=int), np.array(cols, dtype=int), stack(vals), stack(list(rhs)), tuple(shape))

    @property
    def symbolic(self) -> bool:
        return is_symbolic(self.vals) or is_symbolic(self.rhs)

    def matrix(self) -> np.ndarray:
        """Dense numpy matrix (numeric systems only; duplicate entries add up)."""
        if self.symbolic:
            raise TypeError("matrix() needs numeric coefficients; use residual() for CasADi")
        A = np.zeros(self.shape)
        np.add.at(A, (self.rows, self.cols), self.vals)
        return A

    def residual(self, x):
        """``A x - rhs`` for a numpy vector or a CasADi column ``x``."""
        if self.symbolic or is_symbolic(x):
            import casadi as ca

            nnz = len(self.rows)
            S = ca.DM(ca.Sparsity.triplet(self.shape[0], nnz, self.rows.tolist(), list(range(nnz))), 1.0)
            prod = self.vals * x[self.cols.tolist()] if nnz else ca.DM.zeros(0, 1)
            return ca.mtimes(S, prod) - self.rhs
        out = np.zeros(self.shape[0])
        np.add.at(out, self.rows, np.asarray(self.vals) * np.asarray(x)[self.cols])
        return out - np.asarray(self.rhs)
