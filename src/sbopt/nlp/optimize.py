"""Minimise a family's dissipation over its parameters: the driver around :class:`FamilyNLP`.

For each start ``theta0``:

1. *Projection* (a small NLP): the admissible ``theta`` nearest ``theta0``
   (kinematics only), so that a mechanism exists to read the slip signs from.
2. *Mechanism*: the evaluator at that ``theta`` gives the realizable mechanism of
   least dissipation; its slip signs fix the friction directions.
3. *NLP*: :class:`FamilyNLP` (compiled once per family, topology and mechanism,
   cached), warm-started from the evaluator's velocities and forces.
4. *Check*: the configuration is rebuilt at ``theta*``; its graph must still be the
   family's topology (networkx isomorphism), and the evaluator must agree on ``e``.
   A parameter at its bound means a vertex ran into a corner (or two cells merged):
   a degenerate boundary solution, reported with the smaller layout it became.

Examples
--------
>>> import math
>>> from sbopt.scene import Scene
>>> from sbopt.families import path_family
>>> from sbopt import theory
>>> mu = 0.3
>>> sc = Scene.from_aspect(math.tan(theory.alpha_mc(mu)) / 2, mu=mu)
>>> res = FamilySolver(path_family(("top",), "BL", "BR")).solve(sc)
>>> bool(res.success), round(float(res.value("theta")[0]), 6)
(True, 0.5)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import casadi as ca
import numpy as np

from sbopt.arrangement import ConfigurationError
from sbopt.configuration import Configuration
from sbopt.evaluate import Evaluation, evaluate, slip_signs
from sbopt.families.base import Family
from sbopt.geometry import geometry
from sbopt.kinematics import kinematic_system
from sbopt.nlp.problem import IPOPT_OPTIONS, LBFGS, FamilyNLP, Mechanism, independent_rows, scene_parameters
from sbopt.scene import COMPRESSING_WALLS, Scene

__all__ = ["OptimizationResult", "FamilySolver", "optimize"]


@dataclass(frozen=True)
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
            "realizable": bool(self.check.realizable) if self.check is not None else False,
            "topology_preserved": self.topology_preserved,
            "degenerate": self.degenerate,
            "notes": list(self.notes),
        }


class _Projection:
    """min |theta - theta0|^2 subject to the kinematics of the reference topology."""

    def __init__(self, family: Family, reference: Configuration, scene: Scene):
        topo = reference.topology
        p = ca.SX.sym("p", 5)
        t0 = ca.SX.sym("t0", family.n_params)
        th = ca.SX.sym("theta", family.n_params)
        v = ca.SX.sym("v", 2 * topo.n_domains)
        Lx, Ly = p[3], p[4]
        theta = [th[i] for i in range(family.n_params)]
        geo = geometry(reference, family.build(theta, Lx, Ly), Lx, Ly)
        g = [kinematic_system(topo, geo.normals, Lx / 2, Ly / 2).residual(v)]
        lbg = [0.0] * g[0].shape[0]
        ubg = list(lbg)
        for expr, lo, hi in family.constraints(theta):
            g.append(ca.vec(ca.SX(expr)))
            lbg.append(lo)
            ubg.append(hi)
        obj = ca.sumsqr(th - t0) + 1e-10 * ca.sumsqr(v)
        self.n = family.n_params
        self.nv = 2 * topo.n_domains
        G = ca.vertcat(*g)
        lbg, ubg = np.array(lbg, float), np.array(ubg, float)
        # reference point for the choice of independent rows: the start and its least-squares velocities
        A = kinematic_system(topo, reference.normals, scene.box.width / 2, scene.box.height / 2)
        v_ref = np.linalg.lstsq(A.matrix(), np.asarray(A.rhs, float), rcond=None)[0]
        th_ref = np.array(family.theta0 if len(family.theta0) == self.n else np.zeros(self.n))
        x_ref = np.concatenate([th_ref, v_ref])
        p_ref = np.concatenate([scene_parameters(scene), th_ref])
        keep = independent_rows(G, ca.vertcat(th, v), ca.vertcat(p, t0), lbg, ubg, x_ref, p_ref)
        prob = {"x": ca.vertcat(th, v), "p": ca.vertcat(p, t0), "f": obj, "g": G[keep.tolist()]}
        # the quasi-Newton fallback is compiled only when the exact-Hessian pass fails
        self._prob = prob
        self.solvers = [ca.nlpsol("proj", "ipopt", prob, IPOPT_OPTIONS)]
        self._g_all = ca.Function("g_all", [ca.vertcat(th, v), ca.vertcat(p, t0)], [G])
        self._lb_all, self._ub_all = lbg, ubg
        self.lbx = np.concatenate([family.lower, np.full(self.nv, -np.inf)])
        self.ubx = np.concatenate([family.upper, np.full(self.nv, np.inf)])
        self.lbg, self.ubg = lbg[keep], ubg[keep]

    def __call__(self, scene: Scene, theta0: np.ndarray) -> tuple[np.ndarray, bool]:
        x0 = np.concatenate([theta0, np.zeros(self.nv)])
        pp = np.concatenate([scene_parameters(scene), theta0])
        for k in range(2):
            if k == len(self.solvers):
                self.solvers.append(ca.nlpsol("proj_lbfgs", "ipopt", self._prob, {**IPOPT_OPTIONS, **LBFGS}))
            solver = self.solvers[k]
            sol = solver(x0=x0, p=pp, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
            x = np.asarray(sol["x"]).ravel()
            g = np.asarray(self._g_all(x, pp)).ravel()
            viol = float(np.max(np.concatenate([[0.0], self._lb_all - g, g - self._ub_all])))
            if bool(solver.stats().get("success", False)) and viol <= 1e-9 * scene.box.size:
                return x[: self.n], True
        return x[: self.n], False


def _signs(x: np.ndarray, tol: float) -> tuple[int, ...]:
    return tuple(int(s) for s in slip_signs(x, tol))


def _merge_segments(bands, tol):
    """Segments of the bands with zero-length and repeated ones removed (merged bands)."""
    out, seen = [], set()
    for band in bands:
        for p, q in zip(band[:-1], band[1:]):
            if np.hypot(q[0] - p[0], q[1] - p[1]) <= tol:
                continue
            key = frozenset((tuple(np.round(p, 9)), tuple(np.round(q, 9))))
            if key not in seen:
                seen.add(key)
                out.append([tuple(p), tuple(q)])
    return out


class FamilySolver:
    """Solves one family for any scene; compiled NLPs are cached and reused across a sweep.

    Parameters
    ----------
    family : Family
    options : extra CasADi/IPOPT options (e.g. ``{"ipopt.tol": 1e-8}``).
    angle_margin : ``sin(alpha) - mu cos(alpha)`` must stay above it on sliding segments.
    """

    def __init__(self, family: Family, options: dict | None = None, angle_margin: float = 1e-6):
        self.family = family
        self.options = options or {}
        self.angle_margin = angle_margin
        self._nlps: dict[tuple, FamilyNLP] = {}
        self._proj: dict[str, _Projection] = {}

    def _nlp(self, reference: Configuration, mech: Mechanism, x_ref, p_ref) -> FamilyNLP:
        key = (reference.canonical_key(symmetric=False), len(reference.segments), mech)
        if key not in self._nlps:
            self._nlps[key] = FamilyNLP(self.family, reference, mech, x_ref, p_ref, self.angle_margin, self.options)
        return self._nlps[key]

    def _project(self, reference: Configuration, scene: Scene, theta0: np.ndarray):
        key = reference.canonical_key(symmetric=False)
        if key not in self._proj:
            self._proj[key] = _Projection(self.family, reference, scene)
        return self._proj[key](scene, theta0)

    def solve(self, scene: Scene, theta0=None, warm: OptimizationResult | None = None,
              multistart: int = 0, seed: int | None = None) -> OptimizationResult:
        """Best result over the start ``theta0`` (or the family's default, or ``warm``) and
        ``multistart`` random starts drawn with ``seed``."""
        fam = self.family
        starts = [np.asarray(theta0 if theta0 is not None else (warm.theta if warm is not None else fam.theta0), float)]
        rng = np.random.default_rng(seed)
        starts += [fam.random_theta(rng) for _ in range(multistart)]
        best: OptimizationResult | None = None
        failures = []
        for k, th0 in enumerate(starts):
            try:
                res = self._solve_from(scene, th0, warm if k == 0 else None)
            except (ConfigurationError, RuntimeError) as exc:
                failures.append(str(exc))
                continue
            if best is None or (res.success and (not best.success or res.dissipation < best.dissipation)):
                best = res
        if best is None:
            raise RuntimeError(f"{fam.name}: no start gave an admissible layout ({'; '.join(failures[:3])})")
        return best

    def _solve_from(self, scene: Scene, th0: np.ndarray, warm: OptimizationResult | None) -> OptimizationResult:
        # A solver whose ``skip_failed_checks`` is set (the ranking's: it drops unsuccessful results
        # unread) does not run the evaluator at theta* when the NLP failed; successful results are
        # always checked.
        fam = self.family
        box = scene.box
        reference = fam.configuration(th0, box)
        notes = []
        if fam.n_params:
            th1, ok = self._project(reference, scene, th0)
            if not ok:
                raise RuntimeError(f"{fam.name}: no admissible parameters near the start")
            reference = fam.configuration(th1, box)
        else:
            th1 = np.zeros(0)
        ev = evaluate(scene, reference)
        if not ev.admissible:
            raise RuntimeError(f"{fam.name}: not kinematically admissible")
        vtol = 1e-9 * scene.loading.strain_rate * box.size
        mech = Mechanism(_signs(ev.segment_slip, vtol),
                         _signs(ev.contact_slip, vtol) if scene.walls.frictional else (0,) * len(reference.contacts),
                         scene.walls.frictional)
        from sbopt.statics import statics_system

        _, lay = statics_system(reference.topology, reference.normals, reference.tangents,
                                reference.contact_lengths, mech.segment_signs, mech.contact_signs,
                                scene.mu, scene.wall_friction, scene.sigma_xx, mech.frictional)
        n_th, n_v = fam.n_params, 2 * len(reference.domains)
        x0 = np.zeros(n_th + n_v + lay.size)
        x0[:n_th] = th1
        # the NLP works at unit strain rate: velocities scale with it
        x0[n_th : n_th + n_v] = ev.velocities.ravel() / scene.loading.strain_rate
        if ev.realizable:
            K = lay.n_segments
            x0[n_th + n_v : n_th + n_v + K] = ev.segment_force
            x0[n_th + n_v + K : n_th + n_v + K + len(lay.comp)] = [ev.contact_normal_force[c] for c in lay.comp]
            x0[n_th + n_v + K + len(lay.comp) :] = [
                ev.contact_friction[i] if kind == "contact" else 0.0 for kind, i in lay.static
            ]
        else:
            notes.append("the start is not realizable; the NLP started from zero forces")
        nlp = self._nlp(reference, mech, x0, scene_parameters(scene))
        if warm is not None and warm.x is not None and len(warm.x) == nlp.n_vars:
            x0 = warm.x
        raw = nlp.solve(scene, x0)
        x = raw["x"]
        theta = x[nlp.index["theta"]]
        values = {name: x[sl] for name, sl in nlp.index.items()}
        values["v"] = values["v"] * scene.loading.strain_rate
        values["slip"] = raw["slip"] * scene.loading.strain_rate
        values["angles"] = raw["angles"]
        lo, hi = np.array(fam.lower), np.array(fam.upper)
        at_bound = [fam.param_names[i] for i in range(fam.n_params)
                    if min(theta[i] - lo[i], hi[i] - theta[i]) <= 1e-7]
        success = raw["success"] and raw["violation"] <= 1e-8
        lean = not success and getattr(self, "skip_failed_checks", False)
        if lean:
            notes.append("the NLP failed: the evaluator was not run at theta*")
        check, cfg, preserved = None, None, False
        try:
            cfg = fam.configuration(theta, box)
            preserved = cfg.is_isomorphic(reference)
            check = None if lean else evaluate(scene, cfg)
        except ConfigurationError as exc:
            notes.append(f"the optimum does not rebuild: {exc}")
        if not preserved:
            notes.append("the optimum's layout is not the family's topology (bands merged or crossed)")
        boundary = None
        if at_bound:
            notes.append("degenerate boundary solution: " + ", ".join(at_bound) + " at its bound "
                         "(a vertex ran into a corner or a cell vanished)")
        if at_bound and not lean:
            near = 2 * max(np.max(lo), 1.0 - np.min(hi), 1e-7) if fam.n_params else 0.0
            snapped = np.where(theta <= near, 0.0, np.where(theta >= 1.0 - near, 1.0, theta))
            try:
                bcfg = Configuration.from_bands(box, _merge_segments(fam.bands(snapped, box), box.size * 1e-9))
                bev = evaluate(scene, bcfg)
                boundary = (bcfg, bev)
                notes.append(f"moved into the corners it becomes a layout of {len(bcfg.domains)} domains and "
                             f"{len(bcfg.segments)} segment(s), e = {bev.dissipation}")
            except ConfigurationError as exc:
                notes.append(f"moved into the corner it is no valid layout ({exc})")
        if check is not None and check.realizable and success:
            if abs(check.dissipation - raw["e"]) > 1e-6 * max(1.0, abs(raw["e"])):
                notes.append(f"the evaluator's e = {check.dissipation:.12g} differs from the NLP's")
        return OptimizationResult(
            family=fam.name, label=fam.label(theta), status=raw["status"], success=success,
            iterations=raw["iterations"], time_s=raw["time"], theta=theta, angles=raw["angles"],
            dissipation=raw["e"], stress_ratio=1.0 + raw["e"], stress_ratio_walls=raw["sigma_yy"] / scene.sigma_xx,
            n_vars=nlp.n_vars, n_cons=nlp.n_cons, values=values, check=check, configuration=cfg,
            topology_preserved=preserved, degenerate=bool(at_bound) or not preserved, notes=tuple(notes), x=x,
            boundary=boundary,
        )


def optimize(family: Family, scene: Scene, **kw) -> OptimizationResult:
    """One-shot :meth:`FamilySolver.solve` (compiles the NLP; use a FamilySolver for sweeps)."""
    return FamilySolver(family).solve(scene, **kw)
