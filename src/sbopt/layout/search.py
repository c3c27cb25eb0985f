"""The layout search: full candidate set or member adding, and its result.

Examples
--------
A grid of corners only holds the two diagonals; frictionless walls give the
diagonal's stress ratio ``1 + e_d(beta)``:

>>> import math
>>> from sbopt.scene import Scene
>>> from sbopt.theory import stress_ratio
>>> r = layout_search(Scene.from_aspect(1.0, mu=0.3), nodes=(2, 2))
>>> math.isclose(r.stress_ratio, stress_ratio(math.pi / 4, 0.3), rel_tol=1e-9)
True
>>> [b.angle_deg for b in r.bands]
[45.0]
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from sbopt.tolerances import DEFAULT as TOLERANCES
from sbopt.layout.grid import WALL_CODES, Grid, LayoutInputError, Segments
from sbopt.layout.lp import SOLVERS, LayoutInfeasibleError, LPSolution, price, solve_lp
from sbopt.scene import Scene

__all__ = ["Band", "WallSlip", "Round", "LayoutResult", "layout_search", "energy_stress_ratio"]


@dataclass(frozen=True)
class Band:
    """An active candidate: grid nodes, coordinates, signed slip and angle.

    ``slip`` is the jump ``v_left - v_right`` along the direction ``start -> end``
    (left and right seen looking from start to end), at the scene's strain rate.
    ``angle_deg`` is the conventions' ``alpha`` in degrees, in ``[0, 90]``.
    """

    from_node: tuple[int, int]
    to_node: tuple[int, int]
    start: tuple[float, float]
    end: tuple[float, float]
    slip: float
    angle_deg: float
    length: float


@dataclass(frozen=True)
class WallSlip:
    """Slip of the sample along a wall segment, relative to the wall, counter-clockwise positive."""

    wall: str
    start: tuple[float, float]
    end: tuple[float, float]
    slip: float


@dataclass(frozen=True)
class Round:
    """One LP of the member adding: candidates in it, its optimum, the worst dual violation
    over the full candidate set after it, and how many candidates were then added."""

    candidates: int
    stress_ratio: float
    max_violation: float
    added: int


@dataclass(frozen=True)
class LayoutResult:
    """The least-dissipation mechanism on the grid.

    ``stress_ratio_bound`` is a lower bound on the optimum over the *full* candidate
    set certified by the final duals: ``1 + e / (1 + s delta)`` with ``delta`` the
    largest relative dual violation (``docs/layout-lp.md``); it equals
    ``stress_ratio`` when no candidate is violated.
    """

    stress_ratio: float
    dissipation: float
    stress_ratio_bound: float
    bands: tuple[Band, ...]
    wall_slips: tuple[WallSlip, ...]
    rounds: tuple[Round, ...]
    candidates: int
    candidates_total: int
    nodes: tuple[int, int]
    solver: str
    time_s: float
    full: bool

    def to_dict(self) -> dict:
        """The JSON form of ``sbopt layout``."""
        return {
            "stress_ratio": self.stress_ratio,
            "dissipation": self.dissipation,
            "stress_ratio_bound": self.stress_ratio_bound,
            "bands": [
                {"from": list(b.start), "to": list(b.end), "slip": b.slip, "angle_deg": b.angle_deg,
                 "nodes": [list(b.from_node), list(b.to_node)]}
                for b in self.bands
            ],
            "wall_slips": [{"wall": w.wall, "from": list(w.start), "to": list(w.end), "slip": w.slip} for w in self.wall_slips],
            "lp": {
                "candidates": self.candidates,
                "candidates_total": self.candidates_total,
                "nodes": list(self.nodes),
                "rounds": [
                    {"candidates": r.candidates, "added": r.added,
                     "stress_ratio": r.stress_ratio if math.isfinite(r.stress_ratio) else None,
                     "max_violation": r.max_violation if math.isfinite(r.max_violation) else None}
                    for r in self.rounds
                ],
                "member_adding": not self.full,
                "solver": self.solver,
                "time_s": self.time_s,
            },
        }


def _positive_int(name: str, value, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < low:
        raise LayoutInputError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def _result(grid: Grid, scene: Scene, cand: Segments, sol: LPSolution, rounds, total, t0, full, delta, lam) -> LayoutResult:
    rate = scene.loading.strain_rate
    scale = TOLERANCES.slip * max(1.0, float(np.max(np.abs(sol.slip), initial=0.0)), float(np.max(np.abs(sol.wall_slip), initial=0.0)))
    bands = []
    for k in np.flatnonzero(np.abs(sol.slip) > scale):
        i0, j0 = grid.ij(cand.start[k])
        i1, j1 = grid.ij(cand.end[k])
        p0, p1 = grid.xy(cand.start[k]), grid.xy(cand.end[k])
        tx, ty = cand.tangent[k]
        alpha = math.degrees(math.atan2(abs(ty), abs(tx)))
        bands.append(Band((int(i0), int(j0)), (int(i1), int(j1)), (float(p0[0]), float(p0[1])),
                          (float(p1[0]), float(p1[1])), float(sol.slip[k] * rate), alpha, float(cand.length[k])))
    walls, code = grid.wall_segments()
    wslips = []
    for k in np.flatnonzero(np.abs(sol.wall_slip) > scale):
        p0, p1 = grid.xy(walls.start[k]), grid.xy(walls.end[k])
        wslips.append(WallSlip(WALL_CODES[code[k]], (float(p0[0]), float(p0[1])), (float(p1[0]), float(p1[1])),
                               float(sol.wall_slip[k] * rate)))
    s = sol.stress_ratio
    # weak duality, after scaling the duals (lam, y) by 1 / (1 + lam delta): docs/layout-lp.md
    bound = min(s, 1.0 + (lam - 1.0) / (1.0 + lam * max(delta, 0.0)))
    return LayoutResult(s, s - 1.0, bound, tuple(bands), tuple(wslips), tuple(rounds), len(cand), total,
                        (grid.nx, grid.ny), sol.solver, time.perf_counter() - t0, full)


def layout_search(
    scene: Scene,
    nodes: tuple[int, int],
    *,
    full: bool = False,
    initial_step: int = 2,
    max_rounds: int = 50,
    max_add: int | None = None,
    tol: float = TOLERANCES.pricing,
    solver: str = "HIGHS",
) -> LayoutResult:
    """Least-dissipation rigid-block mechanism with bands between the nodes of a grid.

    Parameters
    ----------
    scene : Scene
        Box, ``mu``, ``wall_friction``; ``sigma_xx`` and the strain rate only scale the result.
    nodes : (int, int)
        ``(nx, ny)``, each ``>= 2``: nodes per side, corners included.
    full : bool
        Solve over the full candidate set at once instead of member adding.
    initial_step : int
        Member adding starts with the candidates of integer step ``max(|di|, |dj|) <= initial_step``.
    max_rounds : int
        Upper limit on the LPs solved by member adding.
    max_add : int, optional
        Candidates added per round (default ``max(500, current // 2)``), most violated first.
    tol : float
        A candidate is violated if ``|dy . t| > (1 + tol) (a + lambda c)`` (default
        :attr:`sbopt.tolerances.Tolerances.pricing`).
    solver : {"HIGHS", "CLARABEL"}
        HiGHS (simplex) returns a vertex, i.e. a sparse mechanism; Clarabel (interior
        point) the centre of the optimal face.

    Returns
    -------
    LayoutResult

    Raises
    ------
    LayoutInputError
        Bad input, or (:class:`~sbopt.layout.lp.LayoutInfeasibleError`) no mechanism on
        the grid can be driven at finite stress.
    """
    if not isinstance(scene, Scene):
        raise LayoutInputError("scene must be a sbopt.scene.Scene")
    if not (isinstance(nodes, (tuple, list)) and len(nodes) == 2):
        raise LayoutInputError(f"nodes must be a pair (nx, ny) of integers >= 2, got {nodes!r}")
    grid = Grid.from_box(scene.box.width, scene.box.height, nodes[0], nodes[1])
    initial_step = _positive_int("initial_step", initial_step, 1)
    max_rounds = _positive_int("max_rounds", max_rounds, 1)
    if max_add is not None:
        max_add = _positive_int("max_add", max_add, 1)
    if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol >= 0):
        raise LayoutInputError(f"tol must be a finite number >= 0, got {tol!r}")
    if solver not in SOLVERS:
        raise LayoutInputError(f"solver must be one of {list(SOLVERS)}, got {solver!r}")
    mu, mu_w = scene.mu, scene.wall_friction
    t0 = time.perf_counter()
    allc = grid.candidates()
    total = len(allc)
    if full:
        sol = solve_lp(grid, allc, mu, mu_w, solver, vertex=True)
        delta = float(price(sol.y, sol.lam, allc, mu).max(initial=-1.0))
        rounds = [Round(total, sol.stress_ratio, delta, 0)]
        return _result(grid, scene, allc, sol, rounds, total, t0, True, delta, sol.lam)

    di = np.abs(grid.ij(allc.end)[0] - grid.ij(allc.start)[0])
    dj = np.abs(grid.ij(allc.end)[1] - grid.ij(allc.start)[1])
    step = np.maximum(di, dj)
    active = step <= initial_step
    rounds: list[Round] = []
    while True:
        cand = allc.take(np.flatnonzero(active))
        try:
            # central (non-vertex) duals: far fewer rounds on these degenerate LPs
            sol = solve_lp(grid, cand, mu, mu_w, solver, vertex=False)
        except LayoutInfeasibleError:
            if active.all():
                raise
            # the short set holds no drivable mechanism: lengthen it (a phase-1 round)
            initial_step *= 2
            newly = (step <= initial_step) & ~active
            rounds.append(Round(len(cand), math.inf, math.inf, int(newly.sum())))
            active |= newly
            continue
        viol = price(sol.y, sol.lam, allc, mu)
        delta = float(viol.max(initial=-1.0))
        out = np.flatnonzero(~active & (viol > tol))
        limit = max_add if max_add is not None else max(500, int(active.sum()) // 2)
        if out.size > limit:
            out = out[np.argsort(-viol[out], kind="stable")[:limit]]
        rounds.append(Round(len(cand), sol.stress_ratio, delta, int(out.size)))
        if out.size == 0 or len(rounds) >= max_rounds:
            break
        active[out] = True
    lam = sol.lam
    if solver == "HIGHS":  # the same set once more, to a vertex: a sparse mechanism
        sol = solve_lp(grid, cand, mu, mu_w, solver, vertex=True)
    return _result(grid, scene, cand, sol, rounds, total, t0, False, delta, lam)


def energy_stress_ratio(result: LayoutResult, scene: Scene) -> float:
    """Stress ratio recomputed from the returned slips by the energy balance alone.

    ``V |eps| (sigma_yy - sigma_xx) = sum mu sigma_n |slip| l + sum mu_w sigma_wall |slip| l``
    with ``sigma_n = sigma_xx sin^2 + sigma_yy cos^2``, solved for ``sigma_yy / sigma_xx``.
    """
    mu, mu_w = scene.mu, scene.wall_friction
    A = B = 0.0
    for b in result.bands:
        dx, dy = b.end[0] - b.start[0], b.end[1] - b.start[1]
        l2 = dx * dx + dy * dy
        A += mu * abs(b.slip) * math.sqrt(l2) * dy * dy / l2
        B += mu * abs(b.slip) * math.sqrt(l2) * dx * dx / l2
    for w in result.wall_slips:
        l = math.dist(w.start, w.end)
        if w.wall in ("left", "right"):
            A += mu_w * abs(w.slip) * l
        else:
            B += mu_w * abs(w.slip) * l
    power = scene.box.volume * scene.loading.strain_rate
    return (power + A) / (power - B)
