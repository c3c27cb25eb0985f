"""The result of a family's optimisation: frozen, queried by name (``result.value("theta")``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from sbopt.configuration import Configuration
from sbopt.evaluate import Evaluation
from sbopt.families.symmetry import Reduction
from sbopt.nlp.problem import Mechanism

__all__ = ["OptimizationResult"]


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class OptimizationResult:
    """The optimum of one family in one scene. Query variables by name with :meth:`value`."""

    family: str
    label: str
    status: str
    success: bool
    iterations: int
    time_s: float
    theta: np.ndarray
    angles: np.ndarray
    dissipation: float
    stress_ratio: float
    stress_ratio_walls: float
    n_vars: int
    n_cons: int
    values: Mapping[str, np.ndarray] = field(repr=False)
    check: Evaluation | None = field(repr=False, default=None)
    configuration: Configuration | None = field(repr=False, default=None)
    topology_preserved: bool = True
    degenerate: bool = False
    notes: tuple[str, ...] = ()
    x: np.ndarray | None = field(repr=False, default=None)
    boundary: tuple | None = field(repr=False, default=None)
    symmetry: tuple[str, ...] = ()
    symmetry_check: str = "none"
    reduction: Reduction | None = field(repr=False, default=None)
    reference: Configuration | None = field(repr=False, default=None)
    mechanism: Mechanism | None = field(repr=False, default=None)
    #: ``(theta, e)`` of the start the NLP was made at (after the projection, when there was one); ``e`` is
    #: the evaluator's where the start is realizable, else None (a realizable start proves the family
    #: realizable at that e, whatever the NLP does from it)
    start: tuple | None = field(repr=False, default=None)

    @property
    def realized(self) -> bool:
        """Does the evaluator confirm the layout this result stands for: realizable at ``theta*``, or, when
        that layout does not rebuild because bands coincide exactly (``configuration`` None), the merged
        layout handed on in ``boundary`` (kept only when its ``e`` agrees with the NLP's)?"""
        if self.check is not None:
            return bool(self.check.realizable)
        return self.configuration is None and self.boundary is not None and bool(self.boundary[1].realizable)

    def value(self, name: str) -> np.ndarray:
        """``theta``, ``v`` (domain velocities, x/y interleaved), ``N``, ``Nc``, ``T``, ``slip``, ``angles``."""
        if name not in self.values:
            raise KeyError(f"unknown variable {name!r}; known: {sorted(self.values)}")
        return self.values[name]

    def to_dict(self) -> dict[str, Any]:
        return {
            "family": self.family,
            "label": self.label,
            "status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "time_s": self.time_s,
            "params": [float(t) for t in self.theta],
            "angles_deg": [float(np.degrees(a)) for a in self.angles],
            "dissipation": self.dissipation,
            "stress_ratio": self.stress_ratio,
            "stress_ratio_walls": self.stress_ratio_walls,
            "nlp": {"variables": self.n_vars, "constraints": self.n_cons},
            "symmetry": {"transforms": list(self.symmetry), "check": self.symmetry_check},
            "realizable": self.realized,
            "topology_preserved": self.topology_preserved,
            "degenerate": self.degenerate,
            "notes": list(self.notes),
        }
