"""The projection NLP: the kinematically admissible parameters nearest a start."""

from __future__ import annotations

import pickle

import casadi as ca
import numpy as np

from sbopt.configuration import Configuration
from sbopt.families.base import Family
from sbopt.families.symmetry import Reduction
from sbopt.geometry import geometry
from sbopt.kinematics import kinematic_system
from sbopt.nlp import cache
from sbopt.nlp.problem import (_CACHEABLE, IPOPT_OPTIONS, LBFGS, add_topology, independent_rows, reduced_bounds,
                               reduced_parameters, scene_parameters)
from sbopt.scene import Scene
from sbopt.tolerances import DEFAULT, Tolerances

__all__ = ["Projection", "PROJECTION_OPTIONS"]

#: The projection (a least-distance problem) converges in tens of iterations when an admissible
#: layout is near; the 1000-iteration runs measured at 4x4 lattices / 3 reflections all ended in
#: failure, so each of its two passes stops at 300.
PROJECTION_OPTIONS = {**IPOPT_OPTIONS, "ipopt.max_iter": 300}

#: Not a tolerance: the weight of ``|v|^2`` in the objective, which makes the velocities (free in a
#: least-distance problem on ``theta``) unique without moving ``theta`` measurably.
VELOCITY_WEIGHT = 1e-10


def _cache_key(family, reference, reduction, scene):
    """The independent rows are chosen at the family's start in this box: both are in the key."""
    if family.kind not in _CACHEABLE:
        return None
    red = None if reduction is None else (reduction.transforms, reduction.free, reduction.matrix, reduction.offset)
    return cache.key_of("Projection/2", family.name, family.keep_topology, family.param_names, family.lower, family.upper, family.theta0,
                        reference.canonical_key(symmetric=False), tuple(reference.topology.contacts),
                        tuple(reference.topology.segments), red, sorted(PROJECTION_OPTIONS.items()),
                        tuple(float(f"{v:.12g}") for v in scene_parameters(scene)))


class Projection:
    """min |theta - theta0|^2 subject to the kinematics of the reference topology."""

    def __init__(self, family: Family, reference: Configuration, scene: Scene, reduction: Reduction | None = None):
        self.reduction = reduction
        self.n = family.n_params if reduction is None else reduction.n_free
        key = _cache_key(family, reference, reduction, scene)
        data = cache.load(key) if key is not None else None
        if data is not None and self._load(data):
            return
        self._build(family, reference, scene, reduction)
        if key is not None:
            cache.store(key, pickle.dumps({"prob": self._fg.serialize(), "g_all": self._g_all.serialize(),
                                           "arrays": {k: getattr(self, k) for k in self._ARRAYS}, "nv": self.nv}))

    _ARRAYS = ("lbx", "ubx", "lbg", "ubg", "_lb_all", "_ub_all")

    def _load(self, data: bytes) -> bool:
        try:
            d = pickle.loads(data)
            fg = ca.Function.deserialize(d["prob"])
            self._g_all = ca.Function.deserialize(d["g_all"])
            for k in self._ARRAYS:
                setattr(self, k, np.asarray(d["arrays"][k], float))
            self.nv = int(d["nv"])
        except Exception:  # noqa: BLE001 - a damaged or foreign entry: build instead
            return False
        self._fg = fg
        self._solvers_from(fg)
        return True

    def _solvers_from(self, fg) -> None:
        """As :meth:`sbopt.nlp.problem.FamilyNLP._solvers_from`: built and loaded problems are one graph."""
        x, p = ca.SX.sym("x", self.n + self.nv), ca.SX.sym("p", 5 + self.n)
        f, g = fg(x, p)
        self._prob = {"x": x, "p": p, "f": f, "g": g}
        self.solvers = [ca.nlpsol("proj", "ipopt", self._prob, PROJECTION_OPTIONS)]

    def _build(self, family, reference, scene, reduction):
        topo = reference.topology
        p = ca.SX.sym("p", 5)
        t0 = ca.SX.sym("t0", self.n)
        th = ca.SX.sym("theta", self.n)
        v = ca.SX.sym("v", 2 * topo.n_domains)
        Lx, Ly = p[3], p[4]
        theta = reduced_parameters(th, family.n_params, reduction)
        geo = geometry(reference, family.build(theta, Lx, Ly), Lx, Ly)
        g = [kinematic_system(topo, geo.normals, Lx / 2, Ly / 2).residual(v)]
        lbg = [0.0] * g[0].shape[0]
        ubg = list(lbg)

        def add(expr, lo, hi):
            expr = ca.vec(ca.SX(expr))
            g.append(expr)
            lbg.extend([lo] * expr.shape[0])
            ubg.extend([hi] * expr.shape[0])

        for expr, lo, hi in family.constraints(theta):
            add(expr, lo, hi)
        if family.keep_topology:
            add_topology(add, reference, geo.nodes, Lx, Ly)
        th_lower, th_upper, dependent = reduced_bounds(family, reduction)
        for i, lo, hi in dependent:
            add(theta[i], lo, hi)
        obj = ca.sumsqr(th - t0) + VELOCITY_WEIGHT * ca.sumsqr(v)
        self.nv = 2 * topo.n_domains
        G = ca.vertcat(*g)
        lbg, ubg = np.array(lbg, float), np.array(ubg, float)
        # reference point for the choice of independent rows: the start and its least-squares velocities
        A = kinematic_system(topo, reference.normals, scene.box.width / 2, scene.box.height / 2)
        v_ref = np.linalg.lstsq(A.matrix(), np.asarray(A.rhs, float), rcond=None)[0]
        th_ref = np.array(family.theta0 if len(family.theta0) == family.n_params else np.zeros(family.n_params))
        th_ref = th_ref if reduction is None else reduction.restrict(th_ref)
        x_ref = np.concatenate([th_ref, v_ref])
        p_ref = np.concatenate([scene_parameters(scene), th_ref])
        keep = independent_rows(G, ca.vertcat(th, v), ca.vertcat(p, t0), lbg, ubg, x_ref, p_ref)
        self._fg = ca.Function("proj_fg", [ca.vertcat(th, v), ca.vertcat(p, t0)], [obj, G[keep.tolist()]])
        # the quasi-Newton fallback is compiled only when the exact-Hessian pass fails
        self._solvers_from(self._fg)
        self._g_all = ca.Function("g_all", [ca.vertcat(th, v), ca.vertcat(p, t0)], [G])
        self._lb_all, self._ub_all = lbg, ubg
        self.lbx = np.concatenate([th_lower, np.full(self.nv, -np.inf)])
        self.ubx = np.concatenate([th_upper, np.full(self.nv, np.inf)])
        self.lbg, self.ubg = lbg[keep], ubg[keep]

    def __call__(self, scene: Scene, theta0: np.ndarray, tol: Tolerances = DEFAULT) -> tuple[np.ndarray, bool]:
        """The admissible parameters nearest ``theta0`` (full vectors in and out) and whether found (IPOPT
        succeeded and the kinematic residual is within ``tol.kinematics`` of the velocity scale, the box
        diagonal at the NLP's unit strain rate)."""
        red = self.reduction
        theta0 = np.asarray(theta0, float) if red is None else red.restrict(theta0)
        x0 = np.concatenate([theta0, np.zeros(self.nv)])
        pp = np.concatenate([scene_parameters(scene), theta0])
        for k in range(2):
            if k == len(self.solvers):
                self.solvers.append(ca.nlpsol("proj_lbfgs", "ipopt", self._prob, {**PROJECTION_OPTIONS, **LBFGS}))
            solver = self.solvers[k]
            sol = solver(x0=x0, p=pp, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
            x = np.asarray(sol["x"]).ravel()
            g = np.asarray(self._g_all(x, pp)).ravel()
            viol = float(np.max(np.concatenate([[0.0], self._lb_all - g, g - self._ub_all])))
            theta = x[: self.n] if red is None else red.expand(x[: self.n])
            if bool(solver.stats().get("success", False)) and viol <= tol.kinematics * scene.box.size:
                return theta, True
        return theta, False
