"""The layout LP: assembly (scipy.sparse), solution (cvxpy) and dual pricing.

The derivation is in ``docs/layout-lp.md``. In short, with ``sigma_xx = 1`` and
``|eps_yy| = 1`` (the stress ratio is independent of both), the Charnes-Cooper
form of ``min s = (V + A) / (V - B)`` over compatible slips is::

    min   V tau + a . (p + m) + aw . (wp + wm)
    s.t.  V tau - c . (p + m) - cw . (wp + wm) = 1          (dual: -lambda)
          G (p - m) + Gw w + b tau = 0                       (dual: y, 2 per node)
          tau, p, m, wp, wm >= 0

where ``a = mu l sin^2``, ``c = mu l cos^2`` (``sigma_n = sigma_xx sin^2 + sigma_yy cos^2``),
``aw``/``cw`` are ``mu_w l`` on confining/compressing wall segments, ``G`` is the
node-compatibility matrix (``+t`` at a segment's start node, ``-t`` at its end),
and ``b`` holds the jumps between the two walls' velocities at the corners. With
frictionless walls the wall slips ``w`` are free variables.

A candidate ``i`` is dual feasible when ``|(y_start - y_end) . t_i| <= a_i + lambda c_i``.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from sbopt.box import corner_jump
from sbopt.layout.grid import Grid, LayoutInputError, Segments
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["SOLVERS", "LayoutInfeasibleError", "LPSolution", "node_matrix", "corner_jumps", "solve_lp", "price"]

SOLVERS = ("HIGHS", "CLARABEL")

#: HiGHS interior point: about 8x faster than its dual simplex on these highly
#: degenerate LPs (25x25 grid, 8600 candidates: 0.9 s vs 7 s). With crossover it
#: returns a basic (vertex) solution, i.e. a sparse mechanism; without, central duals,
#: which make member adding converge in far fewer rounds (docs/layout-lp.md).
HIGHS_OPTIONS = {"solver": "ipm"}


class LayoutInfeasibleError(LayoutInputError):
    """No compatible mechanism in the candidate set can be driven at finite stress."""


@dataclass(frozen=True)
class LPSolution:
    """Solution of one LP: stress ratio, slips at unit strain rate, duals, solver data."""

    stress_ratio: float
    slip: np.ndarray  # candidate slips (unit |eps_yy|)
    wall_slip: np.ndarray  # wall-segment slips (unit |eps_yy|)
    lam: float  # dual of the normalisation row (equals the stress ratio)
    y: np.ndarray  # node duals, shape (n_nodes, 2)
    solver: str
    time_s: float


def node_matrix(grid: Grid, seg: Segments) -> sp.csc_matrix:
    """``2 n_nodes x len(seg)`` compatibility matrix: ``+t`` at the start node, ``-t`` at the end node."""
    n = len(seg)
    cols = np.arange(n)
    rows = np.concatenate([2 * seg.start, 2 * seg.start + 1, 2 * seg.end, 2 * seg.end + 1])
    vals = np.concatenate([seg.tangent[:, 0], seg.tangent[:, 1], -seg.tangent[:, 0], -seg.tangent[:, 1]])
    return sp.csc_matrix((vals, (rows, np.tile(cols, 4))), shape=(2 * grid.n_nodes, n))


def corner_jumps(grid: Grid) -> np.ndarray:
    """Right-hand side ``b`` (per unit strain rate): the wall-to-wall jump at each corner.

    At a corner the exterior is shared by two wall bodies; the jump ``v_left - v_right``
    across the ray leaving the corner outward is, counter-clockwise from bottom-left,
    ``(ux, uy)``, ``(ux, -uy)``, ``(-ux, -uy)``, ``(-ux, uy)`` with ``ux = Lx/2``, ``uy = Ly/2``.
    """
    ux, uy = grid.width / 2.0, grid.height / 2.0
    b = np.zeros(2 * grid.n_nodes)
    for k, corner in zip(grid.corners(), ("BL", "BR", "TR", "TL")):
        b[2 * k : 2 * k + 2] += corner_jump(corner, ux, uy)
    return b


@contextlib.contextmanager
def _quiet_stdout():
    """Keep solver banners written at the C level off stdout (the CLI prints JSON there)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), fd)
        try:
            yield
        finally:
            os.dup2(saved, fd)
            os.close(saved)


def costs(seg: Segments, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """``(a, c)``: dissipation per unit |slip| multiplying ``sigma_xx`` and ``sigma_yy``."""
    return mu * seg.length * seg.sin2, mu * seg.length * seg.cos2


def wall_costs(walls: Segments, code: np.ndarray, mu_w: float) -> tuple[np.ndarray, np.ndarray]:
    confining = (code == 1) | (code == 3)
    return mu_w * walls.length * confining, mu_w * walls.length * ~confining


def solve_lp(
    grid: Grid, cand: Segments, mu: float, mu_w: float, solver: str = "HIGHS", vertex: bool = True
) -> LPSolution:
    """Solve the layout LP over the candidates ``cand`` plus all wall segments.

    ``vertex``: with HiGHS, run the crossover to a basic solution (else the interior
    point's central primal and dual solution). Clarabel always gives the central one.

    Raises :class:`LayoutInfeasibleError` if no mechanism of the set has ``V - B > 0``.
    """
    if solver not in SOLVERS:
        raise LayoutInputError(f"solver must be one of {list(SOLVERS)}, got {solver!r}")
    walls, code = grid.wall_segments()
    n, nw = len(cand), len(walls)
    vol = grid.width * grid.height
    a, c = costs(cand, mu)
    G = node_matrix(grid, cand)
    Gw = node_matrix(grid, walls)
    b = corner_jumps(grid)
    frictional = mu_w > 0
    cols_obj = [np.array([vol]), a, a]
    cols_norm = [np.array([vol]), -c, -c]
    cols_node = [sp.csc_matrix(b[:, None]), G, -G]
    if frictional:
        aw, cw = wall_costs(walls, code, mu_w)
        cols_obj += [aw, aw]
        cols_norm += [-cw, -cw]
        cols_node += [Gw, -Gw]
    x = cp.Variable(1 + 2 * n + (2 * nw if frictional else 0), nonneg=True)
    A_node = sp.hstack(cols_node, format="csc")
    norm = cp.Constant(np.concatenate(cols_norm)) @ x == 1.0
    if frictional:
        nodes = A_node @ x == np.zeros(2 * grid.n_nodes)
    else:
        w = cp.Variable(nw)
        nodes = A_node @ x + Gw @ w == np.zeros(2 * grid.n_nodes)
    prob = cp.Problem(cp.Minimize(np.concatenate(cols_obj) @ x), [norm, nodes])
    t0 = time.perf_counter()
    with _quiet_stdout():
        try:
            if solver == "HIGHS":
                opts = dict(HIGHS_OPTIONS, run_crossover="on" if vertex else "off")
                prob.solve(solver="HIGHS", output_flag=False, highs_options=opts)
            else:
                prob.solve(solver="CLARABEL")
        except cp.error.SolverError as exc:  # pragma: no cover - solver failure, not input
            raise RuntimeError(f"layout LP: solver {solver} failed: {exc}") from exc
    elapsed = time.perf_counter() - t0
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise LayoutInfeasibleError(
            f"no compatible mechanism on the {grid.nx}x{grid.ny} node grid can be driven at finite stress "
            f"(every one has V|eps| - B <= 0); refine nodes (>= 2) or check mu = {mu} against the aspect ratio"
        )
    if prob.status != cp.OPTIMAL:
        raise RuntimeError(f"layout LP: solver {solver} ended with status {prob.status}")
    xv = np.asarray(x.value, dtype=float)
    tau = xv[0]
    slip = (xv[1 : 1 + n] - xv[1 + n : 1 + 2 * n]) / tau
    if frictional:
        wall_slip = (xv[1 + 2 * n : 1 + 2 * n + nw] - xv[1 + 2 * n + nw :]) / tau
    else:
        wall_slip = np.asarray(w.value, dtype=float) / tau
    lam = -float(norm.dual_value)
    y = np.asarray(nodes.dual_value, dtype=float).reshape(-1, 2)
    return LPSolution(float(prob.value), slip, wall_slip, lam, y, solver, elapsed)


def price(y: np.ndarray, lam: float, cand: Segments, mu: float) -> np.ndarray:
    """Relative dual violation ``|(y_start - y_end) . t| / (a + lam c) - 1`` of each candidate.

    Positive values are violated dual constraints: adding such a candidate can lower
    the optimum. A floor on the capacity keeps ``mu = 0`` well defined.
    """
    a, c = costs(cand, mu)
    cap = np.maximum(a + lam * c, TOLERANCES.roundoff * cand.length)
    g = np.einsum("ij,ij->i", y[cand.start] - y[cand.end], cand.tangent)
    return np.abs(g) / cap - 1.0
