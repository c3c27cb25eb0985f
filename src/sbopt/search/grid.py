"""The layout LP's grid mechanism as a ranking candidate, and the global check it gives.

The families a ranking searches only find what they contain. The layout LP
(:func:`sbopt.layout.search.layout_search`) answers independently: among all mechanisms whose
bands join nodes of an ``n x n`` grid, the one needing the least ``sigma_yy``. Its mechanism is
converted to band polylines (:func:`sbopt.layout.convert.band_polylines`), checked by the
evaluator, then polished by the NLP with its vertices free (:func:`sbopt.layout.polish.layout_family`).
The better of the grid layout and the polished one (both verified by the evaluator) enters the
ranking as the family ``layout-lp NxN``.

Three numbers are reported (:func:`global_check`): the LP's optimum (a bound over the grid's
mechanisms, computed with the LP's own slip directions), the evaluator's stress ratio of the grid
layout, and the polished one. ``below_best`` says whether the candidate beats the best family of
the space; then the families' optimum is not global and the ranking's note says so.

Examples
--------
>>> from sbopt.scene import Scene
>>> oc, fam = grid_outcome(Scene.from_aspect(1.0, 0.226, wall_friction=0.12), 3)   # a 3 x 3 grid: the X
>>> oc.verdict, oc.family, len(oc.result.configuration.domains)
('solved', 'layout-lp 3x3', 4)
"""

from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from sbopt.arrangement import ConfigurationError
from sbopt.errors import InputError
from sbopt.evaluate import evaluate
from sbopt.nlp import FamilySolver, OptimizationResult
from sbopt.scene import Scene
from sbopt.search.run import Outcome
from sbopt.search.screen import topology_verdict

__all__ = ["DEFAULT_GRID", "MAX_GRID", "grid_outcome", "global_check", "check_grid"]

log = logging.getLogger("sbopt")

#: The grid of the branched space's candidate: 11 x 11 nodes. Measured (mu = 0.226, mu_w = 0.12):
#: at tan(beta) = 0.5 its mechanism is realizable at s = 1.8342 (the 17 x 17 one at 1.8414; the 13 x 13
#: one has more than 4096 slip-sign mechanisms for the evaluator), at 0.7 at 1.6955 (13 x 13).
DEFAULT_GRID = 11
#: The largest grid a ranking accepts for its candidate (the LP has about n^4 / 3 candidate bands).
MAX_GRID = 41


def check_grid(nodes) -> int:
    """``nodes`` (0: no grid candidate) if it is an integer in [0, MAX_GRID] other than 1, else InputError."""
    if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)) or not (nodes == 0 or 2 <= nodes <= MAX_GRID):
        raise InputError(f"grid must be 0 (none) or an integer in 2..{MAX_GRID}, got {nodes!r}")
    return int(nodes)


def _evaluated(fam, theta, cfg, ev, t0, note) -> OptimizationResult:
    """The grid layout itself as a result (the evaluator's numbers at the grid's vertices)."""
    return OptimizationResult(
        family=fam.name, label=fam.name, status="evaluated grid layout", success=True, iterations=0,
        time_s=time.perf_counter() - t0, theta=np.asarray(theta, float), angles=np.asarray(cfg.angles),
        dissipation=float(ev.dissipation), stress_ratio=1.0 + float(ev.dissipation),
        stress_ratio_walls=float(ev.stress_ratio), n_vars=0, n_cons=0, values={"theta": np.asarray(theta, float)},
        check=ev, configuration=cfg, notes=(note,))


def grid_outcome(scene: Scene, nodes: int):
    """``(outcome, family)`` of the grid candidate ``layout-lp NxN`` (module docstring; family None when
    the LP has no mechanism). The outcome's ``reason`` holds the LP's stress ratio and the grid
    layout's, as ``"lp=...; grid=..."``, when solved."""
    from sbopt.layout.polish import layout_family
    from sbopt.layout.search import layout_search

    nodes = check_grid(nodes)
    name = f"layout-lp {nodes}x{nodes}"
    t0 = time.perf_counter()
    lp = layout_search(scene, nodes=(nodes, nodes))
    if lp.stress_ratio is None or not lp.bands:
        return Outcome(name, "not_realizable", f"the layout LP on the {nodes} x {nodes} grid has no mechanism",
                       time_s=time.perf_counter() - t0), None
    try:
        fam = layout_family(lp, scene)
        fam = replace(fam, name=name, kind="layout-lp", meta=(("grid", nodes),))
        cfg = fam.configuration(fam.theta0, scene.box)
        ev = evaluate(scene, cfg)
    except (ConfigurationError, RuntimeError) as exc:
        # the LP solved; its mechanism could not be made a layout the evaluator checks (or the evaluator
        # could not decide it): the check is undecided, and says why
        return Outcome(name, "solver_failed", f"lp={lp.stress_ratio:.12g}; the {nodes} x {nodes} grid mechanism was "
                       f"not converted into a checkable layout ({exc})", "conversion or evaluation failed", 1,
                       time.perf_counter() - t0), None
    why = topology_verdict(fam)
    if why or not ev.realizable:
        return Outcome(name, "not_realizable", f"lp={lp.stress_ratio:.12g}; " + (
            why or "the evaluator finds the grid mechanism not realizable"), time_s=time.perf_counter() - t0), fam
    info = f"lp={lp.stress_ratio:.12g}; grid={ev.stress_ratio:.12g}"
    best = _evaluated(fam, fam.theta0, cfg, ev, t0, f"the LP's mechanism on the {nodes} x {nodes} grid, unpolished")
    try:
        # the solver's own budget (3 passes of up to 1000 iterations), not the search's (2 of 400): one
        # candidate of hundreds of free vertices, which the search's budget left short of convergence
        # at tan(beta) = 0.7 on an 11 x 11 grid (measured: 452 iterations, not converged, 13.9 s; with
        # this budget 751 iterations, converged to x-half-x's optimum, 5.0 s)
        res = FamilySolver(fam).solve(scene)
        chk = res.check
        if (chk is not None and chk.realizable and res.configuration is not None
                and chk.dissipation < best.dissipation):
            # the evaluator's numbers at the polished vertices: verified whether or not IPOPT met its own
            # tolerance (it often ends at an acceptable level on these many-vertex layouts), and whether or
            # not two vertices met so that the arrangement is another topology (measured at tan(beta) =
            # 2.28: which of the two happens flips with a 2e-16 change of the aspect ratio, at the same e
            # to 1e-8). The candidate is the layout the evaluator checked, not the NLP's model of it.
            new = res.configuration
            merged = "" if res.topology_preserved else (
                f"; two or more of its vertices met, so its arrangement is not the grid layout's "
                f"({len(new.domains)} domains and {len(new.segments)} segments, against {len(cfg.domains)} "
                f"and {len(cfg.segments)})")
            best = _evaluated(fam, res.theta, res.configuration, chk, t0,
                              f"the LP's mechanism on the {nodes} x {nodes} grid, polished by the NLP "
                              f"(IPOPT: {res.status}); the evaluator's values at the polished vertices" + merged)
            best = replace(best, status=f"polished grid layout (IPOPT: {res.status})", iterations=res.iterations,
                           n_vars=res.n_vars, n_cons=res.n_cons)
        else:
            log.info("%s: the polish did not improve the grid layout (%s)", name, res.status)
    except (RuntimeError, ConfigurationError) as exc:
        log.info("%s: the polish failed (%s); the grid layout stands", name, exc)
    return Outcome(name, "solved", info, best.status, 1, time.perf_counter() - t0, result=best), fam


def global_check(outcome: Outcome, best_stress_ratio: float | None, rtol: float, atol: float) -> dict:
    """``{"grid", "verdict", "lp_stress_ratio", "grid_stress_ratio", "polished_stress_ratio", "below_best"}``
    of the grid candidate's outcome against the best family's stress ratio (None: no family was
    realizable).

    ``lp_stress_ratio`` is the LP's optimum over the grid's mechanisms, computed with the LP's own
    relaxed force balance: a number to compare grids with, neither attainable nor a bound on the
    realizable layouts (at tan(beta) = 0.5 it is 1.780 where the best realizable layout has 1.832).
    ``grid_stress_ratio`` is the evaluator's at the converted grid layout, ``polished_stress_ratio`` the
    evaluator's after the polish (None when the polish did not improve it). ``below_best`` is None
    (undecided) when the grid layout could not be checked; then ``reason`` says why."""
    nodes = outcome.family.split()[-1]
    out = {"grid": nodes, "verdict": outcome.verdict, "lp_stress_ratio": None, "grid_stress_ratio": None,
           "polished_stress_ratio": None, "below_best": None}
    parts = [p for p in outcome.reason.split("; ")]
    if parts and parts[0].startswith("lp="):
        out["lp_stress_ratio"] = float(parts[0][3:])
    if outcome.verdict != "solved":
        out["reason"] = "; ".join(p for p in parts if not p.startswith("lp=")) or outcome.reason
        if outcome.verdict == "not_realizable":
            out["below_best"] = False  # decided: the grid layout is no realizable competitor
        return out
    out["grid_stress_ratio"] = float(dict(p.split("=") for p in parts if "=" in p)["grid"])
    s = float(outcome.result.stress_ratio)
    out["polished_stress_ratio"] = s if outcome.result.status.startswith("polished grid layout") else None
    if best_stress_ratio is None:
        out["below_best"] = True
    else:
        out["below_best"] = bool(best_stress_ratio - s > atol + rtol * abs(best_stress_ratio))
    return out
