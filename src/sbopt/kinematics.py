"""Kinematics of a layout: wall conditions and normal continuity across bands.

Unknowns: the velocities of the domains, ``x = (v_0x, v_0y, v_1x, ...)``.
Equations (conventions, "Kinematics"): for every wall contact the domain's velocity
component normal to the wall equals the wall's (bottom ``+u_y``, top ``-u_y``, left
``-u_x``, right ``+u_x``); for every band segment ``(v_b - v_a) . n = 0``.
The builders take the geometry as numbers or CasADi expressions (see
:mod:`sbopt.linear`), so the evaluator and the NLP share them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sbopt.box import WALL_AXIS, WALL_TANGENT_AXIS, wall_velocity as _wall_velocity
from sbopt.configuration import Topology
from sbopt.linear import LinearSystem
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = [
    "WALL_AXIS",
    "WALL_TANGENT_AXIS",
    "kinematic_system",
    "slip_system",
    "wall_slip_system",
    "KinematicSolution",
    "solve_kinematics",
]



def kinematic_system(topo: Topology, normals, u_x, u_y) -> LinearSystem:
    """Rows: one per contact, then one per segment. ``normals[k]`` is ``(n_x, n_y)`` of segment k."""
    entries, rhs = [], []
    for r, (d, wall) in enumerate(topo.contacts):
        entries.append((r, 2 * d + WALL_AXIS[wall], 1.0))
        rhs.append(_wall_velocity(wall, u_x, u_y))
    C = len(topo.contacts)
    for k, (a, b) in enumerate(topo.segments):
        nx_, ny_ = normals[k][0], normals[k][1]
        entries += [(C + k, 2 * b, nx_), (C + k, 2 * b + 1, ny_), (C + k, 2 * a, -nx_), (C + k, 2 * a + 1, -ny_)]
        rhs.append(0.0)
    return LinearSystem.from_entries(entries, rhs, (C + len(topo.segments), 2 * topo.n_domains))


def slip_system(topo: Topology, tangents) -> LinearSystem:
    """``dv_k = (v_b - v_a) . t_k`` as rows (right-hand side zero)."""
    entries = []
    for k, (a, b) in enumerate(topo.segments):
        tx, ty = tangents[k][0], tangents[k][1]
        entries += [(k, 2 * b, tx), (k, 2 * b + 1, ty), (k, 2 * a, -tx), (k, 2 * a + 1, -ty)]
    return LinearSystem.from_entries(entries, [0.0] * len(topo.segments), (len(topo.segments), 2 * topo.n_domains))


def wall_slip_system(topo: Topology) -> LinearSystem:
    """Slip of each contact relative to its wall: the domain's velocity along the wall (+x or +y)."""
    entries = [(c, 2 * d + WALL_TANGENT_AXIS[w], 1.0) for c, (d, w) in enumerate(topo.contacts)]
    return LinearSystem.from_entries(entries, [0.0] * len(topo.contacts), (len(topo.contacts), 2 * topo.n_domains))


@dataclass(frozen=True, eq=False)  # holds arrays: equality is identity, hash works
class KinematicSolution:
    """Least-squares solution of the kinematics and its null space.

    ``velocities = v0 + null @ t`` for any ``t`` (``null`` has ``dof`` orthonormal columns).
    ``residual`` is ``max |A v0 - b|`` divided by the velocity scale ``|eps| * diagonal``.
    """

    admissible: bool
    residual: float
    dof: int
    v0: np.ndarray
    null: np.ndarray


def solve_kinematics(system: LinearSystem, velocity_scale: float, tol: float = TOLERANCES.kinematics) -> KinematicSolution:
    """Solve a numeric :func:`kinematic_system` (SVD: rank, particular solution, null space)."""
    A = system.matrix()
    b = np.asarray(system.rhs, float)
    n = A.shape[1]
    if A.shape[0] == 0:
        return KinematicSolution(True, 0.0, n, np.zeros(n), np.eye(n))
    # the null space needs all of Vt, U only its first columns: the thin SVD when rows >= columns
    U, sv, Vt = np.linalg.svd(A, full_matrices=A.shape[0] < n)
    cut = max(A.shape) * np.finfo(float).eps * (sv[0] if len(sv) else 1.0) * TOLERANCES.kinematic_rank
    rank = int(np.sum(sv > cut))
    v0 = Vt[:rank].T @ ((U[:, :rank].T @ b) / sv[:rank])
    res = float(np.max(np.abs(A @ v0 - b))) / velocity_scale if len(b) else 0.0
    null = Vt[rank:].T
    return KinematicSolution(res <= tol, res, n - rank, v0, null)
