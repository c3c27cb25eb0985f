"""Minimise a family's dissipation over its parameters: the driver around :class:`FamilyNLP`.

For each start ``theta0``:

1. *Projection* (a small NLP, only when ``theta0`` is not kinematically admissible): the
   admissible ``theta`` nearest ``theta0``, so that a mechanism exists to read the slip signs from.
2. *Mechanism*: the evaluator at that ``theta`` gives the realizable mechanism of
   least dissipation; its slip signs fix the friction directions.
3. *NLP*: :class:`FamilyNLP` (compiled once per family, topology and mechanism,
   cached), warm-started from the evaluator's velocities and forces.
4. *Check*: the configuration is rebuilt at ``theta*``; its graph must still be the
   family's topology (``Configuration.is_isomorphic``: the canonical keys, then VF2), and the evaluator
   must agree on ``e``.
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

from dataclasses import replace

import numpy as np

from sbopt.arrangement import ConfigurationError
from sbopt.configuration import Configuration
from sbopt.errors import InputError
from sbopt.evaluate import Evaluation, evaluate
from sbopt.families.base import Family
from sbopt.families.symmetry import Reduction
from sbopt.families.symmetry import reduction as symmetry_reduction
from sbopt.nlp import pool
from sbopt.nlp.problem import FamilyNLP, FullProblem, Mechanism, full_problem, scene_parameters
from sbopt.nlp.projection import Projection
from sbopt.nlp.result import OptimizationResult
from sbopt.scene import Scene
from sbopt.tolerances import DEFAULT, TINY, Tolerances

__all__ = ["FamilySolver", "optimize", "SYMMETRY_MODES", "START_FACES", "UNREALIZABLE_START_ITER", "EXACT_CHECK_VARS",
           "UNREALIZABLE_START_RESTO", "REROW_AT_END"]

SYMMETRY_MODES = ("auto", "require", "off")

#: A start that no force layout realizes fixes the slip signs of one face of its slip-sign arrangement:
#: the face of least statics violation (the mechanism closest to realizable; one LP per face) when the
#: start has at most START_FACES faces, else the first face enumerated. Measured at tan(beta) = 0.6,
#: mu = 0.2176, 8x8 / 6 against the first face always: 5 more families decided (mirror pairs, whose
#: starts mostly have 3 faces), none lost, every other e the same to the last bit; at 4x4 / 3 and
#: tan(beta) = 0.5, 0.9, 1.2, 2: 2 to 3 more each, none lost (docs/ranking.md, "Session 13").
START_FACES = 64

#: IPOPT iterations (one pass) for a start whose mechanism is not realizable (see ``_solve_from``).
UNREALIZABLE_START_ITER = 200

#: Successive iterations of IPOPT's restoration phase (``max_resto_iter``) allowed in that pass: a
#: start that is not realizable is where IPOPT restores feasibility for long stretches, at several times
#: the cost of an ordinary iteration (``docs/nlp.md``, "Effort caps").
UNREALIZABLE_START_RESTO = 60

#: An NLP made at its start whose solution violates a row dropped there as dependent is solved again from
#: the start with the rows chosen at the point it reached (also after ``again`` made it anew at the start).
#: Most such starts are not realizable (zero forces, frictional walls: 44 of 45 firings in a review's seven
#: rankings and a frictional catalogue); the one that motivated it is a degenerate start: at
#: tan(alpha_MC) / tan(beta) = 3/2 exactly, `path BL-T-R-B-TL + mirror` starts at its base's optimum,
#: realizable at e_MC, and was reported at another local optimum (e = 0.55973) instead of joining the
#: optimum class, as it does 1e-12 away. Measured against the code before (session 18, 4x4 / 3 at seven
#: frictionless and five frictional scenes, 8x8 / 6 at 0.6, frictional 6x6 / 4 at 0.7): every optimum the
#: same; 24 families decided that failed (23 with frictional walls), none lost; three at a lower local
#: optimum, one at a higher one (`path BL-R-T-B-T-BL + mirror` at 6x6 / 4: 1.0207 -> 1.0651); the
#: serial catalogues: frictionless (20 points) the same, frictional (8 points) every optimum the same, 26
#: gained, none lost; docs/ranking.md, "How stable a ranking is under round-off".
REROW_AT_END = True

#: The symmetry-breaking check's first pass takes the exact Hessian on NLPs of at least this many
#: variables (velocities and forces included), quasi-Newton below. Its start is a push of 0.02 off a
#: KKT point, where Newton steps converge in a few tens of iterations; L-BFGS took 130 to 240 there on
#: the big lattices at 8 to 17 ms each. Measured on the 76 coprime lattices of 12x12 / 6 (tan(beta) =
#: 0.6, mu = 0.2176): the checks 28.9 -> 20.2 s CPU, every verdict and e the same. Below 600 the gain
#: is uneven: from 500 up the checks took 19.4 s, but the 7x8 lattice's (502 variables, in every 8x8
#: ranking) 0.17 -> 0.89 s (docs/nlp.md, "The symmetry-breaking check's first pass").
EXACT_CHECK_VARS = 600


def _merge_segments(bands, tol):
    """Segments of the bands with zero-length ones and repeated ones (both ends within ``tol`` of a
    kept segment's ends) removed: the bands merged."""
    out: list = []
    starts, ends = np.zeros((0, 2)), np.zeros((0, 2))  # the kept segments' ends, for one test against all
    for band in bands:
        for p, q in zip(band[:-1], band[1:]):
            p, q = np.asarray(p, float), np.asarray(q, float)
            if np.hypot(*(q - p)) <= tol:
                continue
            same = np.maximum(np.hypot(*(p - starts).T), np.hypot(*(q - ends).T)) <= tol
            flipped = np.maximum(np.hypot(*(p - ends).T), np.hypot(*(q - starts).T)) <= tol
            if np.any(same | flipped):
                continue
            out.append((p, q))
            starts, ends = np.vstack([starts, p]), np.vstack([ends, q])
    return [[tuple(p), tuple(q)] for p, q in out]


class FamilySolver:
    """Solves one family for any scene; compiled NLPs are cached and reused across a sweep.

    Parameters
    ----------
    family : Family
    options : extra CasADi/IPOPT options (e.g. ``{"ipopt.tol": 1e-8}``).
    angle_margin : ``sin(alpha) - mu cos(alpha)`` must stay above it on sliding segments (None:
        ``tolerances.angle_margin``).
    symmetry : how the family's symmetries (:mod:`sbopt.families.symmetry`) are used.
        ``"auto"`` (default): when a start is symmetric under some of them, the NLP runs on
        their fixed points (only the free parameters are variables), then a *symmetry-breaking
        check* solves the full NLP from the optimum pushed off the fixed points in a random
        direction (``seed``); if that finds a lower ``e``, the asymmetric optimum is returned and
        the note says so. ``"require"``: the symmetric optimum, without the check. ``"off"``:
        the full parameter space always.
    breaking_step : how far (in wall fractions, max norm) the check pushes the parameters.
    check_failed : run the evaluator at ``theta*`` also when the NLP failed (default). The ranking,
        which drops failed results unread, turns it off; successful results are always checked.
    rounds : IPOPT passes (quasi-Newton, exact Hessian, ...; the symmetry-breaking check of a big NLP starts
        with the exact Hessian, ``EXACT_CHECK_VARS``) before a solve gives up (default 3).
    tolerances : :class:`sbopt.tolerances.Tolerances`: ``nlp_violation`` (a feasible solution),
        ``at_bound``, ``merge`` and ``geometry`` (degenerate solutions), ``agreement`` and ``resume``
        (the evaluator's ``e`` against the NLP's), ``e_atol``/``e_rtol`` (a lower ``e`` in the
        symmetry-breaking check); the evaluator's checks use the same object.
    """

    def __init__(self, family: Family, options: dict | None = None, angle_margin: float | None = None,
                 symmetry: str = "auto", breaking_step: float = 0.02, check_failed: bool = True, rounds: int = 3,
                 tolerances: Tolerances = DEFAULT):
        self.family = family
        self.rounds = int(rounds)
        self.options = options or {}
        self.tol = tolerances
        self.angle_margin = tolerances.angle_margin if angle_margin is None else angle_margin
        self.symmetry = _mode(symmetry)
        if not (isinstance(breaking_step, (int, float)) and 0.0 < breaking_step < 0.5):
            raise InputError(f"breaking_step must be a number in (0, 0.5), got {breaking_step!r}")
        self.breaking_step = float(breaking_step)
        self.check_failed = bool(check_failed)
        self._nlps: dict[tuple, FamilyNLP] = {}
        self._proj: dict[tuple, Projection] = {}
        self._full: tuple | None = None  # (topology and mechanism, pool key, FullProblem) during a solve

    def _nlp(self, reference: Configuration, mech: Mechanism, x_ref, p_ref, red: Reduction | None,
             fresh: bool = False) -> FamilyNLP:
        shape = (reference.canonical_key(symmetric=False), len(reference.segments), mech)
        key = shape + (red,)
        if fresh or key not in self._nlps:
            # a problem kept from another scene or start is reused where its rows are the ones chosen here, i.e.
            # where it is the problem made here (sbopt.nlp.pool); otherwise one is made
            pk = pool.key_of(self.family, reference, mech, red, self.angle_margin, self.options, "stress")
            nlp = pool.find(pk, reference, x_ref, p_ref)
            if nlp is None:
                nlp = FamilyNLP(self.family, reference, mech, x_ref, p_ref, self.angle_margin, self.options,
                                reduction=red, full=lambda: self._full_problem(shape, reference, mech, pk))
                if pk is not None and self._full is not None and self._full[1] == pk.full:
                    # kept only when made from this layout's own expressions (the solve's kept ones are chosen by
                    # ``shape``, which another layout of the same topology shares)
                    pool.keep(pk, nlp)
            self._nlps[key] = nlp
        return self._nlps[key]

    def _full_problem(self, shape: tuple, reference: Configuration, mech: Mechanism, key=None) -> FullProblem:
        """The expressions of the NLPs of one topology and mechanism (:class:`sbopt.nlp.problem.FullProblem`),
        kept for the next NLP of the same ones within a :meth:`solve`: the symmetry-breaking check's full
        NLP follows the reduced one it checks, and is then made from the same expressions. Otherwise those
        kept from another scene (``key``: :func:`sbopt.nlp.pool.key_of`), the same expressions."""
        if self._full is None or self._full[0] != shape:
            made = pool.full_problem(key, lambda: full_problem(self.family, reference, mech, self.angle_margin))
            self._full = (shape, None if key is None else key.full, made)
        return self._full[2]

    def _project(self, reference: Configuration, scene: Scene, theta0: np.ndarray, red: Reduction | None):
        key = (reference.canonical_key(symmetric=False), red)
        if key not in self._proj:
            self._proj[key] = Projection(self.family, reference, scene, red)
        return self._proj[key](scene, theta0, self.tol)

    def solve_reduced(self, scene: Scene, theta0, reduction: Reduction | None) -> OptimizationResult:
        """One solve from ``theta0`` on the parameters that ``reduction`` leaves free (None: all), without
        the symmetry-breaking check; :meth:`solve` is this plus the check and the multistart."""
        try:
            return self._solve_from(scene, np.asarray(theta0, float), None, reduction)
        finally:
            self._full = None  # as in solve: the expressions serve one call

    def breaking_check(self, scene: Scene, result: OptimizationResult, reduction: Reduction,
                       seed: int = 0) -> OptimizationResult:
        """The symmetry-breaking check of a result on the fixed points of ``reduction`` (class docstring):
        the full NLP from the result pushed off those points in a direction drawn with ``seed``."""
        try:
            return self._breaking_check(scene, result, reduction, np.random.default_rng(seed))
        finally:
            self._full = None

    @property
    def n_compiled(self) -> int:
        """How many NLPs (topology, mechanism, reduction) this solver has compiled or loaded."""
        return len(self._nlps)

    def reduction_at(self, theta) -> Reduction | None:
        """The fixed points of the family's symmetries that ``theta`` has (None: no symmetry applies)."""
        fam = self.family
        if not fam.n_params or not fam.symmetries:
            return None
        return symmetry_reduction(fam.symmetries, fam.n_params, np.asarray(theta, float))

    def solve(self, scene: Scene, theta0=None, warm: OptimizationResult | None = None,
              multistart: int = 0, seed: int | None = None, symmetry: str | None = None) -> OptimizationResult:
        """Best result over the start ``theta0`` (or the family's default, or ``warm``) and
        ``multistart`` random starts drawn with ``seed`` (None: 0; the symmetry-breaking check draws its
        direction from the same generator); ``symmetry`` overrides the solver's mode."""
        fam = self.family
        mode = self.symmetry if symmetry is None else _mode(symmetry)
        starts = [np.asarray(theta0 if theta0 is not None else (warm.theta if warm is not None else fam.theta0), float)]
        rng = np.random.default_rng(0 if seed is None else seed)  # reproducible: the same draws on every run
        starts += [fam.random_theta(rng) for _ in range(multistart)]
        failures: list[str] = []
        try:
            best = self._best_of(scene, starts, warm, theta0, mode, rng, failures)
        finally:
            self._full = None  # the expressions serve one solve: only the compiled NLPs are kept
        if best is None:
            raise RuntimeError(f"{fam.name}: no start gave an admissible layout ({'; '.join(failures[:3])})")
        return best

    def _best_of(self, scene, starts, warm, theta0, mode, rng, failures) -> OptimizationResult | None:
        """The best result over ``starts`` (:meth:`solve`); each start's failure is appended to ``failures``."""
        best: OptimizationResult | None = None
        for k, th0 in enumerate(starts):
            resuming = k == 0 and theta0 is None and warm is not None and warm.x is not None
            if mode == "off":
                red = None
            else:  # a sweep keeps the neighbour's choice (full space or its fixed points)
                red = warm.reduction if resuming else self.reduction_at(th0)
            try:
                res = self._resume(scene, warm, red) if resuming else None
                if res is None:
                    res = self._solve_from(scene, th0, warm if k == 0 else None, red)
                if red is not None and not res.success and mode == "auto":
                    res = self._solve_from(scene, th0, None, None)  # the symmetric NLP failed: full space
                elif red is not None and mode == "auto":
                    res = self._breaking_check(scene, res, red, np.random.default_rng(rng.integers(2**32)))
            except (ConfigurationError, RuntimeError) as exc:
                failures.append(str(exc))
                continue
            if best is None or (res.success and (not best.success or res.dissipation < best.dissipation)):
                best = res
        return best

    def _resume(self, scene: Scene, warm: OptimizationResult | None, red: Reduction | None):
        """A sweep's next scene: the neighbour's compiled NLP (same topology and mechanism) from its
        solution, without projection or start evaluation (cvxpy's ``Parameter`` reuse). None when
        there is nothing to resume or the resumed solve does not succeed with the same topology."""
        if warm is None or warm.x is None or warm.reference is None or warm.mechanism is None:
            return None
        if warm.reduction != red or warm.family != self.family.name:
            return None
        nlp = self._nlp(warm.reference, warm.mechanism, warm.x, scene_parameters(scene), red)
        if len(warm.x) != nlp.n_vars:
            return None
        res = self._finish(scene, nlp, nlp.solve(scene, warm.x, rounds=self.rounds), warm.reference, warm.mechanism,
                           ["resumed from the neighbouring scene's solution (same topology and mechanism)"], red)
        # the evaluator chooses the least-dissipating mechanism at theta*: agreeing with it means the
        # neighbour's mechanism is still the right one here
        ok = (res.success and res.topology_preserved and res.check is not None and res.check.realizable
              and abs(res.check.dissipation - res.dissipation) <= self.tol.resume * max(1.0, abs(res.dissipation)))
        return res if ok else None

    def _breaking_check(self, scene: Scene, res: OptimizationResult, red: Reduction,
                        rng: np.random.Generator) -> OptimizationResult:
        """Solve the full NLP from the symmetric optimum pushed off the fixed points; keep the lower ``e``.

        A symmetric stationary point is stationary in the full space too (symmetric criticality),
        so IPOPT started exactly on it would not move; the push tests whether it is a minimum
        or a saddle among asymmetric layouts.
        """
        fam = self.family
        T = np.asarray(red.matrix, float).reshape(fam.n_params, red.n_free)
        r = rng.standard_normal(fam.n_params)
        d = r - T @ np.linalg.lstsq(T, r, rcond=None)[0] if red.n_free else r
        theta_p = np.clip(res.theta + self.breaking_step * d / max(np.max(np.abs(d)), TINY),
                          np.array(fam.lower), np.array(fam.upper))
        reference, mech = res.reference, res.mechanism
        n_sym = red.n_free
        x0 = np.concatenate([theta_p, res.x[n_sym:]])
        # the independent equalities are chosen at a feasible point (the symmetric optimum): chosen at
        # the pushed, infeasible start they can include rows that are dependent on the feasible set,
        # and IPOPT then stops at spurious points (measured: the Lambda path stuck at the push)
        x_ref = np.concatenate([res.theta, res.x[n_sym:]])
        tol = self.tol.e_atol + self.tol.e_rtol * abs(res.dissipation)
        try:
            nlp = self._nlp(reference, mech, x_ref, scene_parameters(scene), None)
            # the check compares e only, so its passes are not polished (the exact-Hessian polish, and
            # compiling it, cost about a tenth of a symmetric lattice's solve); a lower e is polished
            # afterwards, the point a polished solve from the same start gives (its passes not run again)
            raw = nlp.solve(scene, x0, rounds=self.rounds, polish=False, exact_first=nlp.n_vars >= EXACT_CHECK_VARS)
            lower = raw["e"] < res.dissipation - tol
            if lower:
                raw = nlp.polish(scene, raw)
            # only a lower e can replace the symmetric optimum: a candidate that is not lower keeps
            # ``res`` whatever the evaluator says of it, so it is neither rebuilt nor evaluated
            lower = lower and raw["e"] < res.dissipation - tol
            cand = self._finish(scene, nlp, raw, reference, mech, [], None) if lower else None
        except (ConfigurationError, RuntimeError) as exc:
            return replace(res, notes=res.notes + (f"symmetry-breaking check not possible ({exc})",),
                           symmetry_check="failed")
        usable = cand is not None and cand.success and cand.realized
        if usable and cand.dissipation < res.dissipation - tol:
            return replace(cand, symmetry_check="broken", notes=cand.notes + (
                f"symmetry broken: the optimum on the fixed points of {', '.join(red.transforms)} has "
                f"e = {res.dissipation:.12g}; from a perturbed start the full NLP found e = {cand.dissipation:.12g}",))
        if cand is None and raw["success"] and raw["violation"] <= self.tol.nlp_violation:
            what = f"e = {raw['e']:.12g}"
        else:
            what = f"no better realizable point ({raw['status']})"
        return replace(res, symmetry_check="stable", notes=res.notes + (
            f"symmetric under {', '.join(red.transforms)} ({red.n_free} of {fam.n_params} parameters free); "
            f"the full NLP from a perturbed start gave {what}, not lower",))

    def _solve_from(self, scene: Scene, th0: np.ndarray, warm: OptimizationResult | None,
                    red: Reduction | None = None, hand_on: bool = True) -> OptimizationResult:
        fam = self.family
        box = scene.box
        th1 = np.asarray(th0, float) if red is None or not fam.n_params else red.expand(red.restrict(th0))
        reference = fam.configuration(th1, box)
        # the start needs a mechanism: the face closest to realizable when it has few faces (START_FACES)
        ev = evaluate(scene, reference, self.tol, least_violation=START_FACES)
        if not ev.admissible and fam.n_params and (red is None or red.n_free):
            # project onto the admissible parameters only when the start is not admissible: an
            # admissible start is its own projection, and moving it by the solver's 1e-10 splits
            # coinciding slip hyperplanes of uniform lattices into thousands of thin faces
            th1, ok = self._project(reference, scene, th1, red)
            if not ok:
                raise RuntimeError(f"{fam.name}: no admissible parameters near the start")
            reference = fam.configuration(th1, box)
            ev = evaluate(scene, reference, self.tol, least_violation=START_FACES)
        if not ev.admissible:
            raise RuntimeError(f"{fam.name}: not kinematically admissible")
        mech, x0, notes = self._start(scene, reference, ev, th1, red)
        x_start, p_ref = x0, scene_parameters(scene)
        nlp = self._nlp(reference, mech, x0, p_ref, red)
        if warm is not None and warm.x is not None and len(warm.x) == nlp.n_vars and warm.reduction == red:
            x0 = warm.x
        # a start that is not realizable (zero forces) rarely converges: measured at 4x4 lattices / 3
        # reflections, 42 of the 62 failures (most at 3 x 1000 iterations) and 4 of the 27 successes
        # (all within 68 iterations). Such a start gets one pass of at most UNREALIZABLE_START_ITER,
        # with at most UNREALIZABLE_START_RESTO successive restoration iterations.

        def run(nlp):
            if ev.realizable:
                return nlp.solve(scene, x0, rounds=self.rounds)
            return nlp.solve(scene, x0, rounds=1, max_iter=UNREALIZABLE_START_ITER,
                             max_resto_iter=UNREALIZABLE_START_RESTO)

        def again(first: dict, why: str, at=None) -> dict:
            # a problem reused from another start or scene keeps the independent equalities chosen there:
            # solved again from this start with them chosen at this start (what a fresh solver does), or
            # ``at`` another point, both solves' work reported
            nonlocal nlp
            nlp = self._nlp(reference, mech, x_start if at is None else at, p_ref, red, fresh=True)
            where = "this start" if at is None else "the point it reached"
            notes.append(f"{why}; solved again with the rows chosen at {where} (the work of both solves is "
                         "reported)")
            second = run(nlp)
            # the pass's own iterations are what its caps count (the note below)
            return dict(second, iterations=first["iterations"] + second["iterations"],
                        time=first["time"] + second["time"], pass_iterations=second["iterations"])

        raw = run(nlp)
        if raw["success"] and raw["violation"] > self.tol.nlp_violation and not nlp.built_at(x_start, p_ref):
            # a row dropped as dependent where the problem was made is violated here
            raw = again(raw, "the reused NLP violated a dropped dependent row")
        rerowed = False
        if REROW_AT_END and raw["success"] and raw["violation"] > self.tol.nlp_violation:
            # made at this start (or made again here by ``again``), and the point IPOPT reached violates a row
            # dropped there as dependent: a degenerate start (bands meeting: a mirror pair at its base's
            # optimum), or, most often, a start that is not realizable, whose zero forces make rows
            # dependent that are not elsewhere. Solved again from the start with the rows chosen at that
            # point (REROW_AT_END)
            rerowed = True
            raw = again(raw, f"the NLP violated a row dropped as dependent at its start (by {raw['violation']:.3g})",
                        at=raw["x"])
        if not ev.realizable and raw["status"] == "Maximum_Iterations_Exceeded":
            if raw.get("pass_iterations", raw["iterations"]) >= UNREALIZABLE_START_ITER:
                notes.append(f"the start is not realizable and the NLP did not converge in "
                             f"{UNREALIZABLE_START_ITER} iterations (the cap for such starts)")
            else:  # fewer iterations than the cap: the restoration phase's cap ended the pass
                notes.append(f"the start is not realizable and the NLP stopped after {UNREALIZABLE_START_RESTO} "
                             f"successive restoration iterations, at iteration "
                             f"{raw.get('pass_iterations', raw['iterations'])} (the cap for such starts)")
        res = self._finish(scene, nlp, raw, reference, mech, notes, red, start=(th1, ev))
        if res.success and not res.realized and not rerowed and not nlp.built_at(x_start, p_ref):
            # an optimum the evaluator does not confirm (measured: double-half-x at tan(beta) = 1 after 0.5
            # and 0.7 in a sweep; a fresh solver reaches the X)
            raw = again(raw, f"the reused NLP's optimum (e = {res.dissipation:.12g}) was not confirmed by the "
                             "evaluator")
            res = self._finish(scene, nlp, raw, reference, mech, notes, red, start=(th1, ev))
        if (hand_on and not ev.realizable and not res.success and res.check is not None and res.check.realizable
                and res.topology_preserved):
            # the capped pass ended where the evaluator finds the layout realizable (it is checked there
            # when ``check_failed``): that point is a realizable start, solved again once with the full
            # passes. Without it the cap decides whether a start converges, and where IPOPT's path is
            # near the cap that changes with the machine's round-off (measured: lattice 3 x 2 from
            # [0.2, 0.5, 0.3, 0.3] at tan(beta) = 0.9)
            ended = f"the capped pass ended at a realizable layout (e = {res.check.dissipation:.12g})"
            try:
                again = self._solve_from(scene, res.theta, None, red, hand_on=False)
            except (ConfigurationError, RuntimeError) as exc:
                return replace(res, notes=res.notes + (f"{ended}; solving again from there failed ({exc})",))
            if again.success:  # the work of both solves is reported
                return replace(again, iterations=res.iterations + again.iterations, time_s=res.time_s + again.time_s,
                               notes=res.notes + (f"{ended}; solved again from there",) + again.notes)
            return replace(res, notes=res.notes + (f"{ended}; solving again from there failed ({again.status}: "
                                                   + "; ".join(again.notes) + ")",))
        return res

    def _start(self, scene: Scene, reference: Configuration, ev: Evaluation, theta: np.ndarray,
               red: Reduction | None) -> tuple[Mechanism, np.ndarray, list]:
        """The mechanism the evaluation chose (its slip signs, as the evaluator classified them) and the
        NLP start vector from it."""
        frictional = scene.walls.frictional
        mech = Mechanism(tuple(ev.segment_signs),
                         tuple(ev.contact_signs) if frictional else (0,) * len(reference.contacts), frictional)
        lay = ev.force_layout
        if lay is None:  # not realizable: the evaluator has no force layout; the statics gives it
            from sbopt.statics import statics_system

            _, lay = statics_system(reference.topology, reference.normals, reference.tangents,
                                    reference.contact_lengths, mech.segment_signs, mech.contact_signs,
                                    scene.mu, scene.wall_friction, scene.sigma_xx, mech.frictional)
        start = theta if red is None else red.restrict(theta)
        n_th, n_v = len(start), 2 * len(reference.domains)
        x0 = np.zeros(n_th + n_v + lay.size)
        x0[:n_th] = start
        # the NLP works at unit strain rate: velocities scale with it
        x0[n_th : n_th + n_v] = ev.velocities.ravel() / scene.loading.strain_rate
        notes = []
        if ev.realizable:
            K = lay.n_segments
            x0[n_th + n_v : n_th + n_v + K] = ev.segment_force
            x0[n_th + n_v + K : n_th + n_v + K + len(lay.comp)] = [ev.contact_normal_force[c] for c in lay.comp]
            x0[n_th + n_v + K + len(lay.comp) :] = [
                ev.contact_friction[i] if kind == "contact" else 0.0 for kind, i in lay.static
            ]
        else:
            notes.append("the start is not realizable; the NLP started from zero forces")
        return mech, x0, notes

    def _rebuild(self, scene: Scene, theta: np.ndarray, reference: Configuration, start: tuple | None, lean: bool,
                 notes: list) -> tuple:
        """``(configuration, topology preserved, evaluation)`` at ``theta*`` (the evaluation None when ``lean``).

        ``start = (theta_start, evaluation)``: the reference's own parameters and its evaluation in this
        scene with these tolerances. When ``theta*`` is exactly ``theta_start`` (a family without
        parameters, or IPOPT did not move them) the configuration is the reference and the evaluator's
        answer is that evaluation: building and evaluating it again would repeat the same computation.
        """
        if start is not None and np.array_equal(theta, start[0]):
            ev = start[1]
            if not lean and ev.admissible and not ev.realizable and ev.violation is None:
                ev = evaluate(scene, reference, self.tol)  # the start skipped its least violation
            return reference, True, None if lean else ev
        cfg, preserved, check = None, False, None
        try:
            cfg = self.family.configuration(theta, scene.box)
            preserved = cfg.is_isomorphic(reference)
            check = None if lean else evaluate(scene, cfg, self.tol)
        except ConfigurationError as exc:
            notes.append(f"the optimum does not rebuild: {exc}")
        return cfg, preserved, check

    def _finish(self, scene: Scene, nlp: FamilyNLP, raw: dict, reference: Configuration, mech: Mechanism,
                notes: list, red: Reduction | None, start: tuple | None = None) -> OptimizationResult:
        """The result of one NLP solve: rebuild, isomorphism check, evaluator check, boundary hand-on
        (``start``: see :meth:`_rebuild`)."""
        fam, tol = self.family, self.tol
        box = scene.box
        notes = list(notes)
        x = raw["x"]
        theta = nlp.theta_of(x)
        values = {name: x[sl] for name, sl in nlp.index.items()}
        values["theta"] = theta
        values["v"] = values["v"] * scene.loading.strain_rate
        values["slip"] = raw["slip"] * scene.loading.strain_rate
        values["angles"] = raw["angles"]
        lo, hi = np.array(fam.lower), np.array(fam.upper)
        at_bound = [fam.param_names[i] for i in range(fam.n_params)
                    if min(theta[i] - lo[i], hi[i] - theta[i]) <= tol.at_bound]
        success = raw["success"] and raw["violation"] <= tol.nlp_violation
        lean = not success and not self.check_failed
        if lean:
            notes.append("the NLP failed: the evaluator was not run at theta*")
        cfg, preserved, check = self._rebuild(scene, theta, reference, start, lean, notes)
        if not preserved:
            notes.append("the optimum's layout is not the family's topology (bands merged or crossed)")
        boundary = None
        if at_bound:
            notes.append("degenerate boundary solution: " + ", ".join(at_bound) + " at its bound "
                         "(a vertex ran into a corner or a cell vanished)")
        merged = None
        # also when the layout at theta* does not rebuild: bands that coincide exactly (a repeated
        # segment) are refused by the arrangement, and the layout they stand for is the merged one
        if not lean and not at_bound:
            bands = fam.bands(theta, box)
            merged = _merge_segments(bands, box.size * tol.merge)
            if len(merged) == sum(len(b) - 1 for b in bands):
                merged = None
            else:
                notes.append("degenerate solution: segments met (within "
                             f"{tol.merge:g} of the box size) and merged")
        if (at_bound or merged is not None or (cfg is not None and not preserved)) and not lean:
            # the layout it became: vertices at a bound moved into their corners, and segments that
            # coincide to the NLP's accuracy (a pattern and its mirror image meeting) merged
            near = 2 * max(np.max(lo), 1.0 - np.min(hi), tol.at_bound) if at_bound else 0.0
            snapped = np.where(theta <= near, 0.0, np.where(theta >= 1.0 - near, 1.0, theta))
            try:
                bcfg = Configuration.from_bands(box, merged if merged is not None else
                                                _merge_segments(fam.bands(snapped, box), tol.length(box)))
                bev = evaluate(scene, bcfg, tol)
                boundary = (bcfg, bev)
                notes.append(f"{'moved into the corners ' if at_bound else 'merged, '}it becomes a layout of "
                             f"{len(bcfg.domains)} domains and {len(bcfg.segments)} segment(s), e = {bev.dissipation}")
            except ConfigurationError as exc:
                notes.append(f"{'moved into the corner' if at_bound else 'merged'} it is no valid layout ({exc})")
        def agrees(e) -> bool:  # an evaluation's e and the NLP's
            return abs(e - raw["e"]) <= tol.agreement * max(1.0, abs(raw["e"]))

        if check is not None and check.realizable and success and not agrees(check.dissipation):
            notes.append(f"the evaluator's e = {check.dissipation:.12g} differs from the NLP's")
        if cfg is None and merged is not None and boundary is not None and success:
            bev = boundary[1]
            if bev.realizable and agrees(bev.dissipation):
                notes.append("the layout at theta* has coincident bands, so it stands for the merged layout, "
                             "whose evaluation agrees with the NLP's e")
            else:
                boundary = None  # not the layout the NLP's optimum is: nothing is handed on
                notes.append("the merged layout is not handed on: it is not realizable with the NLP's e")
        return OptimizationResult(
            family=fam.name, label=fam.label(theta), status=raw["status"], success=success,
            iterations=raw["iterations"], time_s=raw["time"], theta=theta, angles=raw["angles"],
            dissipation=raw["e"], stress_ratio=1.0 + raw["e"], stress_ratio_walls=raw["sigma_yy"] / scene.sigma_xx,
            n_vars=nlp.n_vars, n_cons=nlp.n_cons, values=values, check=check, configuration=cfg,
            topology_preserved=preserved, degenerate=bool(at_bound) or not preserved or merged is not None,
            notes=tuple(notes), x=x,
            boundary=boundary, symmetry=red.transforms if red is not None else (), reduction=red,
            reference=reference, mechanism=mech,
            start=None if start is None else (np.asarray(start[0], float).copy(),
                                              float(start[1].dissipation) if start[1].realizable else None),
        )


def _mode(symmetry) -> str:
    if symmetry not in SYMMETRY_MODES:
        raise InputError(f"symmetry must be one of {list(SYMMETRY_MODES)}, got {symmetry!r}")
    return symmetry


def optimize(family: Family, scene: Scene, **kw) -> OptimizationResult:
    """One-shot :meth:`FamilySolver.solve` (compiles the NLP; use a FamilySolver for sweeps)."""
    return FamilySolver(family).solve(scene, **kw)
