"""The NLP of one family: CasADi symbols, constraints and one compiled IPOPT solver.

Decision variables ``x = [theta, v, f]``: the family parameters (only the free ones when the NLP
is reduced to the fixed points of a symmetry, ``reduction``), the domain
velocities and the unknown forces of :func:`sbopt.statics.statics_system` (band
normal forces, compressing-wall normal forces, static friction where a contact
sticks). Parameters ``p = [mu, mu_w, sigma_xx, Lx, Ly]`` (the strain rate is 1: ``e``
does not depend on it), so one solver serves a whole sweep of scenes.

Constraints: kinematics and force balance (equalities, the same builders as the
evaluator), the slip of every band and sliding wall contact of the fixed sign of
the mechanism (sticking contacts: zero slip), ``N >= 0`` (bounds), friction cones,
``sin(alpha) - mu cos(alpha) >= margin`` on sliding segments (``alpha > phi``), and
the family's own conditions (bounds keep vertices a margin away from corners), and, for a
family that keeps its topology (``Family.keep_topology``: interior vertices, junctions), every
band segment and wall contact edge ``u -> v`` of the reference advancing along its reference
tangent by at least ``Tolerances.min_length`` of the box diagonal (:func:`add_topology`).
Objective: ``e = Edot / (|eps| sigma_xx V)``. On the feasible set the energy balance
makes it equal to ``sigma_yy / sigma_xx - 1`` (wall power = dissipation), which is linear
in the forces; that form is the default (``objective="stress"``): it converges where the
bilinear ``sum mu N s dv`` stalls on degenerate, flat minima (a lattice's cell heights).
``objective="dissipation"`` uses ``Edot`` with the slip signs fixed (smooth, no ``|dv|``).
Both values are reported for every solution and must agree (a test).

The expressions are built once per family, reference and mechanism over the whole parameter vector
(:func:`full_problem`); an NLP on the fixed points of a symmetry substitutes the reduced parameters
into them, and the full NLP uses them as they are (:class:`FamilyNLP`).
"""

from __future__ import annotations

import copy
import pickle
from dataclasses import dataclass

import casadi as ca
import numpy as np

from sbopt.configuration import Configuration
from sbopt.families.base import Family
from sbopt.families.symmetry import Reduction
from sbopt.geometry import edge_advances, geometry
from sbopt.kinematics import kinematic_system, slip_system, wall_slip_system
from sbopt.scene import COMPRESSING_WALLS, Scene
from sbopt.nlp import cache
from sbopt.nlp.solver import IPOPT_OPTIONS, LBFGS, CompiledSolvers
from sbopt.statics import ForceLayout, statics_system
from sbopt.tolerances import DEFAULT

__all__ = ["Mechanism", "FamilyNLP", "FullProblem", "full_problem", "IPOPT_OPTIONS", "LBFGS", "scene_parameters",
           "independent_rows", "equality_jacobian", "rows_at", "add_topology", "reduced_parameters", "reduced_bounds"]

@dataclass(frozen=True)
class Mechanism:
    """The slip signs that fix the friction directions: bands and (frictional walls) contacts."""

    segment_signs: tuple[int, ...]
    contact_signs: tuple[int, ...]
    frictional: bool


def independent_rows(G, x, p, lbg, ubg, x_ref, p_ref, tol: float = DEFAULT.rank, jacobian=None) -> np.ndarray:
    """Indices of the constraints to keep: all inequalities and a maximal independent set of equalities.

    The kinematics and statics have more equations than unknowns, with dependencies (always:
    the volume balance of the kinematic rows and, with frictionless walls, the x force sum;
    at the reference point: whatever the layout implies). IPOPT needs independent equalities,
    so a maximal independent set at the reference is kept (QR with column pivoting of the
    equality Jacobian's transpose; a pivot below ``tol`` times ``max(1, largest)`` is dependent,
    :attr:`sbopt.tolerances.Tolerances.rank`); the dropped rows are checked at the solution.
    ``jacobian``: the symbolic Jacobian of all of ``G`` when the caller has it (its equality rows are
    then read: the same numbers as their own Jacobian).
    """
    return rows_at(equality_jacobian(G, x, p, lbg, ubg, jacobian), lbg, ubg, x_ref, p_ref, tol)


def equality_jacobian(G, x, p, lbg, ubg, jacobian=None) -> ca.Function | None:
    """The function ``(x, p) -> `` the Jacobian of the equality rows of ``G`` (None: no equalities), which
    :func:`rows_at` reads; ``jacobian`` as in :func:`independent_rows`."""
    eq = np.flatnonzero(lbg == ubg)
    if not len(eq):
        return None
    # the equality rows' Jacobian alone (the inequalities' rows are never read; a quarter of the time
    # of the whole Jacobian on a 11x12 lattice's 2224 rows, the same numbers)
    Jeq = ca.jacobian(G[eq.tolist()], x) if jacobian is None else jacobian[eq.tolist(), :]
    return ca.Function("J", [x, p], [Jeq])


def rows_at(jac_eq: ca.Function | None, lbg, ubg, x_ref, p_ref, tol: float = DEFAULT.rank) -> np.ndarray:
    """The rows :func:`independent_rows` keeps at ``(x_ref, p_ref)``, from :func:`equality_jacobian`'s
    function (a problem kept in memory chooses its rows at a new point with it, :mod:`sbopt.nlp.pool`)."""
    import scipy.linalg

    eq = np.flatnonzero(lbg == ubg)
    keep_eq = eq
    if jac_eq is not None:
        J = _dense(jac_eq(x_ref, p_ref))
        if not np.all(np.isfinite(J)):
            raise RuntimeError("the constraints are not finite at the reference point (degenerate geometry)")
        _, R, piv = scipy.linalg.qr(J.T, pivoting=True, mode="economic")
        d = np.abs(np.diag(R)) if R.size else np.zeros(0)
        rank = int(np.sum(d > tol * max(1.0, d.max() if d.size else 1.0)))
        keep_eq = np.sort(eq[piv[:rank]])
    return np.sort(np.concatenate([keep_eq, np.flatnonzero(lbg != ubg)])).astype(int)


def _dense(M: ca.DM) -> np.ndarray:
    """``M`` as a dense numpy array, from its nonzeros (the same numbers as ``numpy.asarray(M)``, which
    goes entry by entry: a tenth of the time on a lattice's 500 x 500 Jacobian)."""
    out = np.zeros(M.shape)
    rows, cols = M.sparsity().get_triplet()
    out[np.asarray(rows, int), np.asarray(cols, int)] = np.asarray(M.nonzeros(), float)
    return out


def reduced_parameters(th, n: int, reduction: Reduction | None) -> list:
    """The family's ``n`` parameters as expressions of the decision symbols ``th``: ``th`` itself,
    or ``matrix @ th + offset`` on the fixed points of a symmetry (:mod:`sbopt.families.symmetry`)."""
    if reduction is None:
        return [th[i] for i in range(n)]
    T = np.asarray(reduction.matrix, float).reshape(n, reduction.n_free)
    out = []
    for i in range(n):
        expr = ca.SX(float(reduction.offset[i]))
        for j in np.flatnonzero(T[i]):
            expr = expr + float(T[i, j]) * th[int(j)]
        out.append(expr)
    return out


def reduced_bounds(family: Family, reduction: Reduction | None) -> tuple[np.ndarray, np.ndarray, list]:
    """Bounds of the decision parameters (the free ones when reduced) and ``(i, lo, hi)`` for each
    dependent parameter, whose own bounds become inequality constraints on ``theta[i]``."""
    lower, upper = np.asarray(family.lower, float), np.asarray(family.upper, float)
    if reduction is None:
        return lower, upper, []
    free = list(reduction.free)
    return lower[free], upper[free], [(i, lower[i], upper[i]) for i in reduction.dependent]


def add_topology(add, reference: Configuration, nodes, Lx, Ly) -> None:
    """Keep the reference topology: every band segment and wall contact edge advances along its
    reference direction by at least ``min_length`` of the box diagonal (:func:`sbopt.geometry.edge_advances`)."""
    min_length = DEFAULT.min_length * ca.sqrt(Lx * Lx + Ly * Ly)
    for a in edge_advances(reference, nodes):
        add(a - min_length, 0.0, ca.inf)


def scene_parameters(scene: Scene) -> np.ndarray:
    return np.array([scene.mu, scene.wall_friction, scene.sigma_xx, scene.box.width, scene.box.height])


#: Families whose name determines them (generated ones): only their problems are cached on disk.
_CACHEABLE = ("path", "lattice", "mirrored", "x", "diagonal", "branched")


def _cache_key(family, reference, mechanism, reduction, angle_margin, options, objective, x_ref, p_ref):
    """The problem's identity; the reference point is part of it, since the independent equalities are
    chosen there (the same run finds its entries again; another start or scene builds its own)."""
    if family.kind not in _CACHEABLE:
        return None
    point = tuple(float(f"{v:.12g}") for v in np.concatenate([np.ravel(x_ref), np.ravel(p_ref)]))
    red = None if reduction is None else (reduction.transforms, reduction.free, reduction.matrix, reduction.offset)
    return cache.key_of("FamilyNLP/2", family.name, family.keep_topology, family.param_names, family.lower, family.upper,
                        reference.canonical_key(symmetric=False), len(reference.segments), tuple(reference.topology.contacts),
                        tuple(reference.topology.segments), mechanism, red, angle_margin,
                        sorted((options or {}).items()), objective, point)


@dataclass(frozen=True, eq=False)  # holds CasADi expressions: compared by identity
class FullProblem:
    """One family, reference topology and mechanism over the family's whole parameter vector: the CasADi
    symbols ``theta``, ``v``, ``f``, ``p``, every constraint row ``G`` (none dropped) with its bounds, the
    objective and the quantities reported. A symmetric start's NLP on the fixed points of a symmetry and
    the full NLP of its symmetry-breaking check are both made from it (:class:`FamilyNLP`), so that the
    expressions are built once, in Python, and substituted in CasADi."""

    theta: ca.SX
    v: ca.SX
    f: ca.SX
    p: ca.SX
    G: ca.SX
    lbg: np.ndarray
    ubg: np.ndarray
    objective: ca.SX
    e: ca.SX
    sigma_yy: ca.SX
    dv: ca.SX
    w: ca.SX
    angles: ca.SX
    layout: ForceLayout


def full_problem(family: Family, reference: Configuration, mechanism: Mechanism,
                 angle_margin: float = DEFAULT.angle_margin, objective: str = "stress") -> FullProblem:
    """The constraints and objective of the module docstring over the family's whole parameter vector."""
    topo = reference.topology
    p = ca.SX.sym("p", 5)
    mu, mu_w, sxx, Lx, Ly = (p[i] for i in range(5))
    th = ca.SX.sym("theta", family.n_params)
    nv = 2 * topo.n_domains
    v = ca.SX.sym("v", nv)
    theta = reduced_parameters(th, family.n_params, None)
    geo = geometry(reference, family.build(theta, Lx, Ly), Lx, Ly)
    fr = mechanism.frictional
    stat, layout = statics_system(topo, geo.normals, geo.tangents, geo.contact_lengths,
                                  mechanism.segment_signs, mechanism.contact_signs, mu, mu_w, sxx, fr)
    f = ca.SX.sym("f", layout.size)
    g, lbg, ubg = [], [], []

    def add(expr, lo, hi):
        if type(expr) is not ca.SX:  # a number or a list; converting an SX again costs two CasADi calls
            expr = ca.SX(expr)
        if expr.shape[1] != 1:
            expr = ca.vec(expr)
        g.append(expr)
        lbg.extend([lo] * expr.shape[0])
        ubg.extend([hi] * expr.shape[0])

    add(kinematic_system(topo, geo.normals, Lx / 2, Ly / 2).residual(v), 0.0, 0.0)
    add(stat.residual(f), 0.0, 0.0)
    dv = slip_system(topo, geo.tangents).residual(v)
    signs = np.asarray(mechanism.segment_signs, int)
    slide = np.flatnonzero(signs != 0).tolist()
    tx_all = ca.vertcat(*[t[0] for t in geo.tangents]) if len(signs) else ca.SX.zeros(0, 1)
    ty_all = ca.vertcat(*[t[1] for t in geo.tangents]) if len(signs) else ca.SX.zeros(0, 1)
    if len(signs):
        # per segment, in order: s dv >= 0 and sy ty - mu sx tx >= angle_margin when it slides, dv = 0 when it
        # sticks. Each formula is made for all segments at once (one CasADi operation from Python instead of
        # one per segment, about 13 us each) with the nodes the scalar formulas give, then put in that order
        ref_t = np.asarray(reference.tangents, float).reshape(-1, 2)
        s_sl = ca.DM([float(x) for x in signs[slide]])
        sy = ca.DM([float(np.sign(ref_t[k, 1]) or 1.0) for k in slide])
        sx = ca.DM([float(np.sign(ref_t[k, 0]) or 1.0) for k in slide])
        dv_sl = dv[slide, 0]  # two indices: a column even for one segment (dv[[]] of a 1x1 is 1x0)
        rows = ca.vertcat(s_sl * dv_sl, sy * ty_all[slide, 0] - (mu * sx) * tx_all[slide, 0],
                          dv[np.flatnonzero(signs == 0).tolist(), 0])
        order, lo_rows, hi_rows = [], [], []
        n_sl, i_sl, i_st = len(slide), 0, 0
        for k, sg in enumerate(signs):
            if sg != 0:
                order += [i_sl, n_sl + i_sl]
                lo_rows += [0.0, angle_margin]
                hi_rows += [ca.inf, ca.inf]
                i_sl += 1
            else:
                order.append(2 * n_sl + i_st)
                lo_rows.append(0.0)
                hi_rows.append(0.0)
                i_st += 1
        g.append(rows[order])
        lbg.extend(lo_rows)
        ubg.extend(hi_rows)
    w = wall_slip_system(topo).residual(v)
    if fr:
        for c, s in enumerate(mechanism.contact_signs):
            add(s * w[c] if s != 0 else w[c], 0.0, ca.inf if s != 0 else 0.0)
    for jt, jn, coef, const in layout.cones:
        bound = const + (coef * f[jn] if jn >= 0 else 0.0)
        add(f[jt] - bound, -ca.inf, 0.0)
        add(-f[jt] - bound, -ca.inf, 0.0)
    for expr, lo, hi in family.constraints(theta):
        add(expr, lo, hi)
    if family.keep_topology:
        add_topology(add, reference, geo.nodes, Lx, Ly)

    edot = 0.0
    if slide:
        # mu N_k s_k dv_k, summed in the segments' order: sum1 adds ((t_0 + t_1) + t_2) + ..., as the loop over
        # the segments did
        edot = ca.sum1(((mu * f[slide, 0]) * s_sl) * dv_sl)
    if fr:
        for c, (d, wall) in enumerate(topo.contacts):
            s = mechanism.contact_signs[c]
            if s == 0:
                continue
            normal = f[layout.comp_index(c)] if wall in COMPRESSING_WALLS else sxx * geo.contact_lengths[c]
            edot = edot + mu_w * normal * s * w[c]
    e = edot / (sxx * Lx * Ly)
    comp = [layout.comp_index(c) for c in layout.comp]
    sigma_yy = (ca.sum1(ca.vertcat(*[f[i] for i in comp])) if comp else 0.0) / (2 * Lx)
    G = ca.vertcat(*g) if g else ca.SX.zeros(0, 1)
    obj = (sigma_yy / sxx - 1.0) if objective == "stress" else e
    angles = ca.atan2(ca.fabs(ty_all), ca.fabs(tx_all))
    return FullProblem(th, v, f, p, G, np.array(lbg, float), np.array(ubg, float), ca.SX(obj), ca.SX(e),
                       ca.SX(sigma_yy), ca.SX(dv), ca.SX(w), angles, layout)


class FamilyNLP:
    """One family, one reference topology, one mechanism: the NLP and its solver.

    Attributes ``n_vars`` and ``n_cons`` give the size (``dropped``: dependent equalities
    left out); ``index`` maps variable names (``theta``, ``v``, ``N``, ``Nc``, ``T``) to
    slices of ``x``. ``x_ref``, ``p_ref``: a reference point (an admissible mechanism)
    where the independent equalities are chosen. ``full``: the :class:`FullProblem` of this family,
    reference and mechanism, or a function that gives it (called only when the problem is not read
    from the cache); None builds it.
    """

    def __init__(self, family: Family, reference: Configuration, mechanism: Mechanism,
                 x_ref: np.ndarray, p_ref: np.ndarray, angle_margin: float = DEFAULT.angle_margin, options: dict | None = None,
                 objective: str = "stress", reduction: Reduction | None = None, full=None):
        self.family, self.reference, self.mechanism = family, reference, mechanism
        self.reduction = reduction
        self.x_ref, self.p_ref = np.array(x_ref, float), np.array(p_ref, float)
        # no key (nor the serialised problem) when the cache is off: neither would be read
        key = (_cache_key(family, reference, mechanism, reduction, angle_margin, options, objective, x_ref, p_ref)
               if cache.enabled() else None)
        data = cache.load(key) if key is not None else None
        if data is not None and self._load(data, options):
            self.cached = True
            return
        self.cached = False
        self._build(family, reference, mechanism, x_ref, p_ref, angle_margin, options, objective, reduction, full)
        if key is not None:
            cache.store(key, self._dump())

    def _build(self, family, reference, mechanism, x_ref, p_ref, angle_margin, options, objective, reduction, full):
        fp = full() if callable(full) else full
        if fp is None:
            fp = full_problem(family, reference, mechanism, angle_margin, objective)
        layout, p, v, f = fp.layout, fp.p, fp.v, fp.f
        self.layout = layout
        nv = int(v.shape[0])
        th_lower, th_upper, dependent = reduced_bounds(family, reduction)
        exprs = [fp.G, fp.objective, fp.e, fp.sigma_yy, fp.dv, fp.w, fp.angles]
        lbg, ubg = fp.lbg, fp.ubg
        if reduction is None:
            th = fp.theta
        else:
            # the fixed points of the symmetry: the full problem with theta = matrix @ th + offset
            th = ca.SX.sym("theta", reduction.n_free)
            theta = reduced_parameters(th, family.n_params, reduction)
            exprs = ca.substitute(exprs, [fp.theta], [ca.vertcat(*theta)])
            if dependent:  # a dependent parameter's own bounds become rows
                exprs[0] = ca.vertcat(exprs[0], *[theta[i] for i, _, _ in dependent])
                lbg = np.concatenate([lbg, [lo for _, lo, _ in dependent]])
                ubg = np.concatenate([ubg, [hi for _, _, hi in dependent]])
        G, obj, e, sigma_yy, dv, w, angles = exprs
        n_th = int(th.shape[0])

        x = ca.vertcat(th, v, f)
        self._g_all = ca.Function("g_all", [x, p], [G])
        self._lbg_all, self._ubg_all = lbg, ubg
        # the Jacobian of every row, made once: the rank test reads its equality rows and IPOPT's
        # constraint Jacobian is its kept rows (CasADi would otherwise differentiate the kept rows again
        # when the first solver is made: 90 % of making a quasi-Newton solver; the same numbers)
        J = ca.jacobian(G, x)
        # the rank test's function is kept: a problem kept in memory chooses its rows at another point with it
        # (sbopt.nlp.pool), and is reused there only where they are these rows
        self._jac_eq = equality_jacobian(G, x, p, lbg, ubg, jacobian=J)
        keep = rows_at(self._jac_eq, lbg, ubg, x_ref, p_ref)
        self.keep = keep
        self.dropped = int(len(lbg) - len(keep))
        if len(keep):
            G, J = G[keep.tolist()], J[keep.tolist(), :]
        else:
            G, J = ca.SX.zeros(0, 1), ca.SX.zeros(0, x.shape[0])
        jac_g = ca.Function("nlp_jac_g", [x, p], [G, J], ["x", "p"], ["g", "jac_g_x"])
        lbg, ubg = lbg[keep], ubg[keep]
        self.n_vars, self.n_cons = int(x.shape[0]), int(G.shape[0])
        K, Cc = layout.n_segments, len(layout.comp)
        n0 = n_th + nv
        self.index = {
            "theta": slice(0, n_th),
            "v": slice(n_th, n0),
            "N": slice(n0, n0 + K),
            "Nc": slice(n0 + K, n0 + K + Cc),
            "T": slice(n0 + K + Cc, n0 + layout.size),
        }
        self.lbg, self.ubg = lbg, ubg
        lbx = np.full(self.n_vars, -np.inf)
        ubx = np.full(self.n_vars, np.inf)
        lbx[self.index["theta"]] = th_lower
        ubx[self.index["theta"]] = th_upper
        lbx[n0 : n0 + K + Cc] = 0.0
        self.lbx, self.ubx = lbx, ubx
        self._fg = ca.Function("fg", [x, p], [obj, G])
        self._solvers_from(self._fg, options, {"jac_g": jac_g})
        self._aux = ca.Function("aux", [x, p], [e, sigma_yy, dv, w, angles])

    _ARRAYS = ("lbg", "ubg", "lbx", "ubx", "_lbg_all", "_ubg_all")

    def _dump(self) -> bytes:
        """The compiled problem as plain data (:mod:`sbopt.nlp.cache`)."""
        lay = self.layout
        return pickle.dumps({
            "fg": self._fg.serialize(), "g_all": self._g_all.serialize(), "aux": self._aux.serialize(),
            "arrays": {k: np.asarray(getattr(self, k)) for k in self._ARRAYS},
            "index": {k: (v.start, v.stop) for k, v in self.index.items()},
            "sizes": (self.n_vars, self.n_cons, self.dropped),
            "layout": (lay.n_segments, lay.comp, lay.static),
        })

    def _load(self, data: bytes, options) -> bool:
        try:
            d = pickle.loads(data)
            fg = ca.Function.deserialize(d["fg"])
            self._g_all = ca.Function.deserialize(d["g_all"])
            self._aux = ca.Function.deserialize(d["aux"])
            for k in self._ARRAYS:
                setattr(self, k, np.asarray(d["arrays"][k], float))
            self.index = {k: slice(a, b) for k, (a, b) in d["index"].items()}
            self.n_vars, self.n_cons, self.dropped = d["sizes"]
            n_seg, comp, static = d["layout"]
        except Exception:  # noqa: BLE001 - a damaged or foreign entry: build instead
            return False
        # the force layout without its symbolic cone coefficients (the NLP holds them)
        self.layout = ForceLayout(n_seg, tuple(comp), tuple(static), ())
        self._jac_eq, self.keep = None, None  # the rows it was made with are not known: never reused elsewhere
        self._fg = fg
        self._solvers_from(fg, options)
        return True

    def _solvers_from(self, fg, options, derivatives: dict | None = None) -> None:
        """IPOPT's problem from the function ``fg(x, p) = (f, g)``, called on fresh symbols: a problem built
        here and one loaded from the cache are then the same expression graph (the same answers, to
        the last bit). ``derivatives``: IPOPT's derivative functions made already (a built problem's
        constraint Jacobian; for a loaded one CasADi makes it, with the same numbers)."""
        x, p = ca.SX.sym("x", self.n_vars), ca.SX.sym("p", 5)
        f, g = fg(x, p)
        self.solvers = CompiledSolvers({"x": x, "p": p, "f": f, "g": g}, self.family.kind, options, derivatives)

    def rows_chosen_at(self, x_ref, p_ref) -> np.ndarray | None:
        """The rows this problem's rank test keeps at ``(x_ref, p_ref)`` (what a problem made there keeps), or
        None for a problem read from the disk cache (its rank test is not kept)."""
        if self._jac_eq is None or self.keep is None:
            return None
        return rows_at(self._jac_eq, self._lbg_all, self._ubg_all, x_ref, p_ref)

    def moved_to(self, reference: Configuration, x_ref, p_ref) -> "FamilyNLP":
        """This problem as if made at ``reference`` and ``(x_ref, p_ref)`` (a shallow copy: the compiled
        functions and solvers are shared). Only :mod:`sbopt.nlp.pool` calls it, where the rows chosen there are
        this problem's rows."""
        out = copy.copy(self)
        out.reference = reference
        out.x_ref, out.p_ref = np.array(x_ref, float), np.array(p_ref, float)
        return out

    def built_at(self, x_ref, p_ref) -> bool:
        """Were the independent equalities chosen at this reference point?"""
        return (self.x_ref.shape == np.shape(x_ref) and np.array_equal(self.x_ref, x_ref)
                and np.array_equal(self.p_ref, p_ref))

    def theta_of(self, x: np.ndarray) -> np.ndarray:
        """The family's full parameter vector at the NLP point ``x`` (expanded from the free
        parameters when the NLP is reduced to a symmetry)."""
        th = np.asarray(x, float)[self.index["theta"]]
        return th if self.reduction is None else self.reduction.expand(th)

    def solve(self, scene: Scene, x0: np.ndarray, rounds: int = 3, polish: bool = True,
              max_iter: int | None = None, max_resto_iter: int | None = None, exact_first: bool = False) -> dict:
        """Solve from ``x0`` with the compiled solvers (:meth:`CompiledSolvers.solve`, whose ``exact_first``
        starts with the exact Hessian) and report the
        point, ``e``, ``sigma_yy``, slips, angles, IPOPT's status and the largest violation of any
        constraint, the dropped dependent equalities included; ``stats``: the solver's statistics
        (:meth:`CompiledSolvers.solve`), which :meth:`polish` needs."""
        p = scene_parameters(scene)
        x, stats = self.solvers.solve(x0, p, self.lbx, self.ubx, self.lbg, self.ubg, rounds, polish, max_iter,
                                      max_resto_iter, exact_first)
        return self._report(p, x, stats)

    def polish(self, scene: Scene, raw: dict) -> dict:
        """A result of ``solve(..., polish=False)`` polished (:meth:`CompiledSolvers.polish`): what
        ``solve`` with the polish gives from the same start."""
        p = scene_parameters(scene)
        x, stats = self.solvers.polish(raw["x"], p, self.lbx, self.ubx, self.lbg, self.ubg, raw["stats"])
        return self._report(p, x, stats)

    def _report(self, p, x: np.ndarray, stats: dict) -> dict:
        e, syy, dv, w, ang = (np.asarray(a).ravel() for a in self._aux(x, p))
        gval = np.asarray(self._g_all(x, p)).ravel()
        viol = float(np.max(np.concatenate([[0.0], self._lbg_all - gval, gval - self._ubg_all])))
        return {
            "x": x, "e": float(e[0]), "sigma_yy": float(syy[0]), "slip": dv, "wall_slip": w, "angles": ang,
            "status": stats.get("return_status", "unknown"), "success": bool(stats.get("success", False)),
            "iterations": int(stats.get("iter_count", -1)), "time": float(stats.get("t_wall_total", np.nan)),
            "violation": viol, "rounds": stats["rounds"], "stats": stats,
        }
