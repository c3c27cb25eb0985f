"""Run a search: every family of a scene screened, then solved, in parallel, each with its outcome.

For each family, in this order (the first that applies decides):

1. :func:`sbopt.search.screen.topology_verdict`: ``"not_admissible"`` (a proof, no NLP).
2. :func:`sbopt.search.screen.steepness_verdict`: ``"not_realizable"`` (a proof, no NLP).
3. With frictionless walls, a q x r lattice with ``k = gcd(q, r) > 1``: one evaluation at its
   uniform cells (:func:`_evaluated_multiple`; the ranking compares it with lattice
   ``q/k x r/k``), instead of the NLP; if that layout is not realizable, the NLP decides.
4. The NLP (:class:`sbopt.nlp.FamilySolver`) from the family's start. A result counts when the
   NLP succeeded and the evaluator finds the layout at its optimum realizable.
5. Otherwise up to ``retries`` further starts (:meth:`sbopt.families.base.Family.retry_theta`: random
   points of the family, or near its start when the family says so), drawn with a seed
   fixed by ``seed`` and the family's name (so the outcome does not depend on the worker or the
   order), each solved the same way; the first that succeeds counts. With ``retries > 0``, a mirror
   pair whose base pattern is solved starts at the base's optimum first (:data:`BASE_START`), then at
   its default start, then at the retries but the last. When none does, the outcome is
   ``"solver_failed"`` with the reason and IPOPT's status of every attempt: a family the
   search could not decide, not a proof that it is not realizable.

Successful families come back as ``"solved"``; the ranking then calls each ``"optimal"`` or, when
its optimum is a layout that another family already reached, ``"alias"``.

Outcomes are kept in the on-disk cache (:mod:`sbopt.nlp.cache`; key: the family's plain-data form,
the scene, ``retries``, ``seed``, ``screen``, the search's IPOPT options and the mirror pairs' base start):
a family whose outcome a run with the same inputs stored is read back (``Outcome.cached``), not solved,
and a ranking whose every outcome is stored starts no worker. Each solved outcome carries the keys the ranking
compares layouts and mechanisms by (:mod:`sbopt.search.identity`), computed where it was solved.

Parallel runs (``workers > 1``) use a process pool; each task rebuilds its family from its plain
data form (:mod:`sbopt.families.spec`) and each worker keeps its compiled NLPs for the tasks it
gets. Outcomes come back in the order of the families, and every number in them is the same for
every number of workers (only timings differ).

The search runs with the BLAS libraries of numpy and scipy on one thread, in this process and in
every worker (:func:`sbopt.resources.single_threaded_blas`, where the measurement is).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import pickle
import sys
import time
import zlib
from collections import OrderedDict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from sbopt.arrangement import ConfigurationError
from sbopt.evaluate import evaluate
from sbopt.families.base import Family
from sbopt.families.basic import coincides_with_mirror
from sbopt.families.spec import family_from_spec, family_spec
from sbopt.nlp import FamilySolver, OptimizationResult, cache, pool
from sbopt.resources import heap_bytes, limit_blas_for_process, on_single_threaded_blas
from sbopt.scene import Scene
from sbopt.search.identity import keys as result_keys
from sbopt.search.screen import steepness_verdict, topology_verdict

__all__ = ["Outcome", "VERDICTS", "decide", "solve_families", "DEFAULT_RETRIES", "default_workers", "solvers", "clear_solvers"]

log = logging.getLogger("sbopt")

VERDICTS = ("optimal", "alias", "not_admissible", "not_realizable", "solver_failed")

#: Further starts a family gets before it is reported as ``solver_failed``.
DEFAULT_RETRIES = 2

#: IPOPT's iteration cap per pass, and the passes, in the search. Measured: every successful family
#: NLP of ``sbopt rank`` at 4x4/3 and at 8x8/6 (tan(beta) = 0.6, mu = 0.2176; 25 and 94 families) took
#: at most 143 iterations in all; a family still going after 400, or after a quasi-Newton and an
#: exact-Hessian pass, is failing (a single ``sbopt optimize`` keeps 1000 iterations and 3 passes).
SEARCH_OPTIONS = {"ipopt.max_iter": 400}
SEARCH_ROUNDS = 2

#: Compiled solvers kept per process (the most recently used families) within one :func:`solve_families`
#: call (each starts fresh): a family's further starts reuse its NLPs, and memory stays bounded however
#: many families a ranking has.
MAX_SOLVERS = 128
#: ... and fewer when the memory the process holds in use (:func:`heap_bytes`) has grown by more than this
#: many bytes since its first kept solver (a notebook or a test session that holds much else keeps its own
#: share): then the kept solvers and the problems kept across scenes (:mod:`sbopt.nlp.pool`) are dropped (a
#: dropped one is rebuilt from the on-disk cache when its family comes again).
#: Measured at 8x8 / 6 (two processes): 128 solvers, peak 890 MB per process; 8 solvers, 409 MB,
#: the same time; the big lattices' NLPs are what fills it.
SOLVER_MEMORY = 400 * 2**20

_SOLVERS: dict[str, FamilySolver] = {}  # per process: one solver (compiled NLPs) per family, in LRU order
_BASELINE: list[int] = []  # the memory this process held in use (heap_bytes) when its first solver was kept


@dataclass(frozen=True, eq=False)
class Outcome:
    """What the search found for one family: a verdict with its reason, and the result if any."""

    family: str
    verdict: str  # "solved" (then "optimal"/"alias" in a ranking), "not_admissible", ...
    reason: str = ""
    status: str = ""
    attempts: int = 0
    time_s: float = 0.0
    result: OptimizationResult | None = field(default=None, repr=False)
    keys: tuple | None = None  # a solved family's (layout key, skeleton key), sbopt.search.identity
    cached: bool = False  # read from the on-disk cache (``time_s`` is then that of the run that stored it)
    # a failed family with a realizable start: ``(theta, e)`` of the best one (the family is realizable, its
    # least e at most this; lost to the solver, not unrealizable)
    realizable: tuple | None = None

    def to_dict(self) -> dict:
        out = {"family": self.family, "verdict": self.verdict, "reason": self.reason, "status": self.status,
               "attempts": self.attempts}
        if self.realizable is not None:
            out["realizable_params"], out["realizable_e"] = list(self.realizable[0]), self.realizable[1]
        return out


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def solvers() -> dict[str, FamilySolver]:
    """The compiled solvers this process keeps, by family name (a copy; most recently used last)."""
    return dict(_SOLVERS)


def clear_solvers(replace: dict[str, FamilySolver] | None = None) -> None:
    """Forget this process's compiled solvers and kept problems (as a new process would start), or put
    ``replace`` in their place (a test's own solvers)."""
    pool.clear()
    _fresh_state(replace)


def _fresh_state(replace: dict[str, FamilySolver] | None = None) -> None:
    """The solver state a :func:`solve_families` call starts from: no solvers (or ``replace``), no base
    optima. The problems kept in :mod:`sbopt.nlp.pool` stay (one is reused only where it is the problem that
    would be made, so the outcomes are the same as a new process's), and so does the memory baseline while
    they do: what they hold counts against :data:`SOLVER_MEMORY` (measured, with the baseline taken afresh
    at every call: a serial 8-scene catalogue at 6x6 / 4 grew by about 155 MB a scene, to 1.4 GB). When it is
    spent already, they are dropped and the next solver takes the baseline again."""
    _SOLVERS.clear()
    _BASE_OPTIMA.clear()
    if not pool.stats()["kept"] or (_BASELINE and heap_bytes() - _BASELINE[0] > SOLVER_MEMORY):
        pool.clear()
        _BASELINE.clear()
    _SOLVERS.update(replace or {})


def _solver(family: Family) -> FamilySolver:
    if not _SOLVERS and not _BASELINE:
        _BASELINE.append(heap_bytes())
    solver = _SOLVERS.pop(family.name, None)
    if solver is None:
        # the search drops unsuccessful NLP results unread: no evaluator run at their theta*
        solver = FamilySolver(family, options=SEARCH_OPTIONS, check_failed=False, rounds=SEARCH_ROUNDS)
    _SOLVERS[family.name] = solver  # most recent last
    while len(_SOLVERS) > MAX_SOLVERS:
        del _SOLVERS[next(iter(_SOLVERS))]
    if ((len(_SOLVERS) > 1 or pool.stats()["kept"])
            and heap_bytes() - (_BASELINE[0] if _BASELINE else 0) > SOLVER_MEMORY):
        # a dropped solver is freed by reference counting (a test): no garbage collection is run, which
        # here cost 73 ms a time, on every family once the process's memory stays above the budget
        while len(_SOLVERS) > 1:
            del _SOLVERS[next(iter(_SOLVERS))]
        pool.clear()  # the problems kept for other scenes too, or the dropped solvers' problems stay
    return solver


def _usable(res: OptimizationResult) -> bool:
    """A successful NLP whose layout the evaluator confirms (:attr:`OptimizationResult.realized`)."""
    return bool(res.success and res.realized)


#: A failed NLP's notes that say nothing about this start (left out of the reason).
_UNINFORMATIVE = ("the NLP failed: the evaluator was not run at theta*",)


def _attempt(family: Family, scene: Scene, theta0) -> tuple[OptimizationResult | None, str, str, tuple | None]:
    """One start: ``(result or None, why it failed, IPOPT's status, (theta, e) of a realizable start or None)``.
    A realizable start of a failed NLP proves the family realizable at that ``e`` (an upper bound of its
    least e); the reason says so, with the notes of the NLP's pass."""
    try:
        res = _solver(family).solve(scene, theta0=theta0)
    except (RuntimeError, ConfigurationError) as exc:
        return None, str(exc), "no admissible start", None
    if _usable(res):
        return res, "", res.status, None
    why = f"the NLP failed ({res.status})" if not res.success else "the optimum is not realizable (evaluator)"
    bound = None
    if res.start is not None and res.start[1] is not None:
        bound = (tuple(float(t) for t in res.start[0]), float(res.start[1]))
    # "; " separates the starts in a failure's reason: a note's own clauses are joined by commas here
    details = [n.replace("; ", ", ") for n in res.notes if n not in _UNINFORMATIVE]
    if bound is not None:
        details.insert(0, f"its start was realizable (e = {bound[1]:.12g})")
    return None, why + (": " + ", ".join(details) if details else ""), res.status, bound


def _multiple_of(family: Family) -> tuple[int, int, int] | None:
    """``(k, q / k, r / k)`` for a q x r lattice with ``k = gcd(q, r) > 1``, else None."""
    if family.kind != "lattice":
        return None
    meta = dict(family.meta)
    q, r = int(meta["q"]), int(meta["r"])
    k = math.gcd(q, r)
    return (k, q // k, r // k) if k > 1 else None


def _evaluated_multiple(family: Family, scene: Scene, base: tuple[int, int, int]) -> OptimizationResult | None:
    """The lattice (kq, kr) with frictionless walls: its band angle is that of (q, r), and with uniform
    cells every offset gives e_d(atan(q/r tan beta)) (the paper's degeneracy), which (q, r) reaches at
    its optimum. One evaluation at the uniform cells stands in for the NLP over 2(kq + kr) - 3
    parameters; the ranking compares the value with lattice q x r's optimum. None when the
    evaluation is not realizable (then the NLP decides)."""
    theta = np.asarray(family.theta0, float)
    t0 = time.perf_counter()
    cfg = family.configuration(theta, scene.box)
    ev = evaluate(scene, cfg)
    if not ev.realizable:
        return None
    k, q, r = base
    note = (f"a multiple (k = {k}) of lattice {q}x{r}: evaluated at its uniform cells (offset a = {theta[-1]:g}) "
            "instead of solved; with frictionless walls every offset of the uniform cells gives the same e")
    return OptimizationResult(
        family=family.name, label=family.label(theta), status="evaluated at uniform cells", success=True,
        iterations=0, time_s=time.perf_counter() - t0, theta=theta, angles=np.asarray(cfg.angles),
        dissipation=float(ev.dissipation), stress_ratio=1.0 + float(ev.dissipation),
        stress_ratio_walls=float(ev.stress_ratio), n_vars=0, n_cons=0, values={"theta": theta}, check=ev,
        configuration=cfg, notes=(note,))


#: A mirror pair whose base pattern is solved starts at the base's optimum, each parameter kept at least
#: ``BASE_START_INSET`` inside its bounds (a base optimum with a vertex in a corner makes a pair with
#: slivers there), then at its default start, then at the random retries but the last. At 8x8 / 6
#: (tan(beta) = 0.6, mu = 0.2176) 12 of the 27 failing mirror pairs with a solved base were realizable at its
#: optimum: families lost to the solver. Measured against the default start and random retries only, and
#: against the base's optimum as the first retry instead (docs/ranking.md, "Session 14").
BASE_START = True
BASE_START_INSET = 0.03

#: Base patterns' optima found in this process: key -> parameters (None: not solved), most recent last.
_BASE_OPTIMA: "OrderedDict[tuple, np.ndarray | None]" = OrderedDict()
_BASE_OPTIMA_MAX = 4096


def _base_key(family: Family, scene: Scene, retries: int, seed: int, screen: bool) -> tuple:
    try:
        name = json.dumps(family_spec(family), sort_keys=True)  # the family itself, as the outcome cache keys it
    except Exception:  # noqa: BLE001 - no plain-data form: its name
        name = family.name
    return name, json.dumps(scene.to_dict(), sort_keys=True), int(retries), int(seed), bool(screen)


def _remember(family: Family, scene: Scene, retries: int, seed: int, screen: bool, oc: "Outcome") -> None:
    """Keep a reflecting path's optimum (what its mirror pair may start from)."""
    if family.kind == "path":
        theta = np.asarray(oc.result.theta, float) if oc.verdict == "solved" and oc.result is not None else None
        _BASE_OPTIMA[_base_key(family, scene, retries, seed, screen)] = theta
        while len(_BASE_OPTIMA) > _BASE_OPTIMA_MAX:
            _BASE_OPTIMA.popitem(last=False)


def _base_optimum(family: Family, scene: Scene, retries: int, seed: int, screen: bool) -> np.ndarray | None:
    """The start of a mirror pair at its base pattern's optimum in ``scene`` (a mirror pair has the base's
    parameters), moved ``BASE_START_INSET`` inside the bounds; None when the family is not a mirror pair or
    its base is not solved. The base's outcome is the one this process found, else :func:`decide`'s (read
    from the outcome cache when stored, else computed and stored), so the pair's outcome does not depend
    on which worker decided the base."""
    base = dict(family.meta).get("base") if family.kind == "mirrored" else None
    if base is None or not family.n_params or base.n_params != family.n_params:
        return None
    key = _base_key(base, scene, retries, seed, screen)
    if key not in _BASE_OPTIMA:
        try:
            _remember(base, scene, retries, seed, screen, decide(base, scene, retries, seed, screen))
        except (RuntimeError, ConfigurationError) as exc:  # the pair then starts as without its base
            log.warning("%s: its base pattern could not be decided (%s); no start at its optimum", family.name, exc)
            return None
    theta = _BASE_OPTIMA.get(key)
    if theta is None:
        return None
    lo, hi = np.asarray(family.lower, float), np.asarray(family.upper, float)
    theta = np.clip(theta, np.minimum(lo + BASE_START_INSET, hi), np.maximum(hi - BASE_START_INSET, lo))
    # a base optimum that is its own mirror image (a symmetric Lambda) makes no pair layout: no such start
    return None if coincides_with_mirror(base, theta) else theta


#: A random retry in a family's list of starts (drawn from the family's generator when it is reached).
_RETRY = object()


def _decide(family: Family, scene: Scene, retries: int, seed: int, screen: bool = True) -> Outcome:
    oc = _decide_once(family, scene, retries, seed, screen)
    _remember(family, scene, retries, seed, screen, oc)
    return oc


def _decide_once(family: Family, scene: Scene, retries: int, seed: int, screen: bool = True) -> Outcome:
    t0 = time.perf_counter()
    why = topology_verdict(family) if screen else None
    if why:
        return Outcome(family.name, "not_admissible", why, time_s=time.perf_counter() - t0)
    why = steepness_verdict(family, scene) if screen else None
    if why:
        return Outcome(family.name, "not_realizable", why, time_s=time.perf_counter() - t0)
    base = _multiple_of(family) if screen and not scene.walls.frictional else None
    if base is not None:
        try:
            res = _evaluated_multiple(family, scene, base)
        except RuntimeError as exc:  # e.g. more slip-sign mechanisms than the evaluator examines
            return Outcome(family.name, "solver_failed", f"the evaluation at its uniform cells: {exc}",
                           "evaluation failed", 1, time.perf_counter() - t0)
        if res is not None:
            keys = result_keys(res)
            return Outcome(family.name, "solved", status=res.status, attempts=1,
                           time_s=time.perf_counter() - t0, result=res, keys=keys)
    rng = np.random.default_rng([seed, zlib.crc32(family.name.encode())])
    n_retry = retries if family.n_params else 0
    based = _base_optimum(family, scene, retries, seed, screen) if retries and BASE_START else None
    # a mirror pair with a solved base: its base's optimum first, then its default start, then the retries
    # but the last (the same number of starts)
    starts = [None] + [_RETRY] * n_retry if based is None else [based, None] + [_RETRY] * (n_retry - 1)
    best, reasons, statuses, realizable = None, [], [], None
    # a random start is drawn when it is reached, in order: the same starts as drawing them all first, and
    # a family decided at its first start draws none (a rejection sampler: up to 10 ms on a 12x11 lattice)
    for k, th0 in enumerate(starts):
        if th0 is _RETRY:
            th0 = family.retry_theta(rng)
        best, why, status, bound = _attempt(family, scene, th0)
        statuses.append(status)
        if bound is not None and (realizable is None or bound[1] < realizable[1]):
            realizable = bound
        if best is not None:
            break  # the first usable start decides; the retries exist for failures
        where = " (the base pattern's optimum)" if k == 0 and based is not None else ""
        reasons.append(f"start {k + 1}{where}: {why}")
        log.info("%s: %s (%s)", family.name, why, status)
    if best is None:
        dt = time.perf_counter() - t0
        return Outcome(family.name, "solver_failed", "; ".join(reasons), "; ".join(statuses), len(starts), dt,
                       realizable=realizable)
    keys = result_keys(best)
    return Outcome(family.name, "solved", status=best.status, attempts=len(statuses),
                   time_s=time.perf_counter() - t0, result=best, keys=keys)


#: The version of the stored outcomes' form (part of their cache key).
OUTCOME_FORM = "Outcome/3"


def _outcome_key(family: Family, scene: Scene, retries: int, seed: int, screen: bool) -> str | None:
    """The cache key of a family's outcome in a scene; None for a family without a plain-data form."""
    if family.kind == "layout-lp" or not cache.results_enabled():
        return None
    try:
        spec = family_spec(family)
    except Exception:  # noqa: BLE001 - a user's layout: not cached
        return None
    return cache.key_of(OUTCOME_FORM, spec, scene.to_dict(), int(retries), int(seed), bool(screen),
                        sorted(SEARCH_OPTIONS.items()), SEARCH_ROUNDS, bool(BASE_START), float(BASE_START_INSET))


def _decoder(family: Family):
    """Reads a stored outcome of ``family`` (marked ``cached``); anything else is rejected."""
    def decode(data: bytes) -> Outcome:
        oc = pickle.loads(data)
        if not isinstance(oc, Outcome) or oc.family != family.name:
            raise ValueError(f"not an outcome of {family.name}")
        return dataclasses.replace(oc, cached=True)
    return decode


def _encode(oc: Outcome) -> bytes:
    return pickle.dumps(oc, protocol=pickle.HIGHEST_PROTOCOL)


def decide(family: Family, scene: Scene, retries: int = DEFAULT_RETRIES, seed: int = 0,
           screen: bool = True) -> Outcome:
    """One family's outcome in ``scene`` (module docstring), read from the on-disk cache when a run
    with the same inputs stored it (:mod:`sbopt.nlp.cache`), else computed and stored."""
    return cache.remember(_outcome_key(family, scene, retries, seed, screen),
                          lambda: _decide(family, scene, retries, seed, screen), _encode, _decoder(family))


def _solve_and_keep(family: Family, scene: Scene, retries: int, seed: int, screen: bool, key: str | None) -> Outcome:
    """A family whose stored outcome was looked for already (a miss): solved, then stored under ``key``. It
    is looked for once more first: a mirror pair decided in the meantime may have stored its base's."""
    return cache.remember(key, lambda: _decide(family, scene, retries, seed, screen), _encode, _decoder(family))


#: Rough work of a family per parameter, by kind (serial CPU per parameter at 8x8 / 6, session 19: a mirror
#: pair about twice a path, a path about one and a half lattices); only the order tasks are handed out in
#: depends on it (:func:`_hand_out_key`), never an outcome.
_WORK_PER_PARAMETER = {"mirrored": 3.0, "path": 1.5, "lattice": 1.0}


def _hand_out_key(family: Family, scene: Scene) -> tuple:
    """The order a process pool gets the families in: reflecting paths first (a mirror pair starts at its
    base path's optimum and would otherwise decide the base itself, :func:`_base_optimum`), then every
    other family, each group most work first (:data:`_WORK_PER_PARAMETER`; with frictionless walls a lattice
    multiple is one evaluation). Handing the long families out first leaves short ones for the end, where
    one worker would otherwise idle while the other finishes a mirror pair: the schedule of the measured
    times at 4x4 / 3 and 8x8 / 6 then takes as long as the longest-first schedule of the true times.
    The outcomes are the same in any order; they come back in the order of the families."""
    work = _WORK_PER_PARAMETER.get(family.kind, 0.5) * max(int(family.n_params), 1)
    if not scene.walls.frictional and _multiple_of(family) is not None:
        work *= 0.2
    return family.kind != "path", -work


def _task(args) -> Outcome:
    spec, scene_dict, retries, seed, screen, key = args
    return _solve_and_keep(family_from_spec(spec), Scene.from_dict(scene_dict), retries, seed, screen, key)


@on_single_threaded_blas
def solve_families(scene: Scene, families: Sequence[Family], workers: int | None = None, progress: bool = True,
                   retries: int = DEFAULT_RETRIES, seed: int = 0, screen: bool = True) -> list[Outcome]:
    """The outcome of every family in ``scene``, in the order of ``families`` (module docstring).

    ``workers``: processes (default: all cores; 1: this process). Families without a plain-data
    form (user layouts) are solved in this process. ``screen=False`` sends every family to the NLP
    (a second method for the tests: the screens must not change what is found). Each call starts from a
    fresh solver state: the outcomes do not depend on what the process solved
    before, so a catalogue's scene is what ``sbopt rank`` gives for it alone (the problems kept in
    :mod:`sbopt.nlp.pool` are reused only where they are exactly the problems made anew).
    """
    fams = list(families)
    workers = default_workers() if workers is None else int(workers)
    # every call starts from a fresh solver state, as a new process would: a family's outcome then depends on
    # the family, the scene and the settings only, never on what this process solved before (a reused NLP
    # keeps the independent rows chosen at another scene's start, and IPOPT's path depends on them: a
    # frictional 4x4 / 3 ranking at tan(beta) = 1.0 decided one family fewer after one at 0.8, and a
    # catalogue on a process pool changed from run to run with the order its workers took the scenes in). The
    # problems kept in sbopt.nlp.pool stay: they are reused only where they are the problems made anew
    _fresh_state()
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(fams), desc="families", leave=False, file=sys.stderr)
    out: list[Outcome | None] = [None] * len(fams)
    keys = [_outcome_key(fam, scene, retries, seed, screen) for fam in fams]
    for i, fam in enumerate(fams):  # the stored outcomes first: a repeated ranking starts no worker
        out[i] = cache.fetch(keys[i], _decoder(fam))
        if out[i] is not None and bar is not None:
            bar.update()
    specs = []
    for i, fam in enumerate(fams):
        if out[i] is not None:
            continue
        try:
            specs.append((i, family_spec(fam) if fam.kind != "layout-lp" else None))
        except Exception:  # noqa: BLE001 - no plain-data form: solved here
            specs.append((i, None))
    remote = [(i, s) for i, s in specs if s is not None] if workers > 1 and len(specs) > 1 else []
    remote.sort(key=lambda task: _hand_out_key(fams[task[0]], scene))
    local = [i for i, s in specs if s is None] if remote else [i for i, _ in specs]
    try:
        if remote:
            import multiprocessing as mp

            ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
            with ProcessPoolExecutor(max_workers=min(workers, len(remote)), mp_context=ctx,
                                     initializer=limit_blas_for_process) as executor:  # the worker's own BLAS
                tasks = [(s, scene.to_dict(), retries, seed, screen, keys[i]) for i, s in remote]
                for (i, _), oc in zip(remote, executor.map(_task, tasks, chunksize=1)):
                    out[i] = oc
                    if bar is not None:
                        bar.update()
        for i in local:
            out[i] = _solve_and_keep(fams[i], scene, retries, seed, screen, keys[i])
            if bar is not None:
                bar.update()
    finally:
        if bar is not None:
            bar.close()
    n_cached = sum(1 for oc in out if oc is not None and oc.cached)
    if n_cached:
        log.info("cache: %d of %d family outcomes read from %s", n_cached, len(out), cache.directory())
    return out  # type: ignore[return-value]
