"""Every small LP of sbopt through one door: HiGHS by its public API, cvxpy with Clarabel as the fallback.

An LP is plain data (:class:`LP`): ``min c x`` subject to ``row_lower <= A x <= row_upper`` and
``col_lower <= x <= col_upper`` (infinite bounds allowed). :func:`solve` hands it to the first
backend of ``backends`` that answers and checks the answer itself: a point the backend calls
optimal must satisfy the rows and bounds to ``feas_tol`` (relative to the data; default
:attr:`sbopt.tolerances.Tolerances.lp_feasibility`), else the next
backend is asked. Backends declare what they can do (:data:`BACKENDS`), as linopy's do.

* ``"highs"``: ``highspy.Highs`` (dual simplex, no console output; presolve only above
  :data:`SMALL_LP` entries; one instance per process, its model cleared for each LP). Fast: a few
  hundred microseconds per small LP, which is what the slip-sign enumeration and the statics need.
  An answer it calls optimal that fails the check, or no verdict at all, gets a second HiGHS try with
  feasibility tolerances :data:`TIGHT_FEASIBILITY` and presolve, before Clarabel is asked.
* ``"clarabel"``: the same LP as a cvxpy problem solved by Clarabel (an interior-point method).
  cvxpy is imported only when this backend is used, so a ranking that never needs it does not
  pay for its import.

:func:`least_norm` is the one QP: the point of least norm among an LP's optimal points, unique where a
simplex vertex is not (Clarabel by its own API, polished on its active set; HiGHS's QP solver as the
fallback). The statics uses it for the forces of an indeterminate layout.

Statuses are ``"optimal"``, ``"infeasible"``, ``"unbounded"`` (a result, not an error) or
``"error"`` when no backend gave a usable answer (the ``message`` says why). An infeasible answer of
HiGHS carries its Farkas certificate (``LPResult.ray``) when :func:`proves_infeasible` confirms it:
a caller with many LPs that differ in a few coefficients (the statics of the slip-sign faces) tries
the certificates it has before it solves.

Examples
--------
>>> import numpy as np
>>> lp = LP(c=np.array([1.0, 1.0]), A=np.array([[1.0, 2.0]]), row_lower=np.array([2.0]),
...         row_upper=np.array([np.inf]), col_lower=np.zeros(2), col_upper=np.full(2, np.inf))
>>> r = solve(lp)
>>> r.status, [round(float(v), 9) for v in r.x], round(r.objective, 9)
('optimal', [0.0, 1.0], 1.0)
>>> solve(lp, backends=("clarabel",)).status
'optimal'
"""

from __future__ import annotations

import logging
import os
import sys
import warnings
from dataclasses import dataclass, field

import numpy as np

from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["LP", "LPResult", "Backend", "BACKENDS", "solve", "least_norm", "proves_infeasible", "first_proof",
           "DEFAULT_BACKENDS", "columns_of",
           "CERTIFICATE_GAP"]

log = logging.getLogger("sbopt")


@dataclass(frozen=True, eq=False)
class LP:
    """``min c x`` s.t. ``row_lower <= A x <= row_upper``, ``col_lower <= x <= col_upper``.

    ``columns``: ``A``'s nonzeros column by column, ``(start, index, value)`` as :func:`columns_of` gives
    them, when the builder has ``A`` as triplets (the statics): HiGHS is then handed these instead of
    reading them from the dense ``A`` (on a 626 x 602 balance, 2330 nonzeros, that reading was two thirds
    of an LP's time). They must be ``A``'s: the same model either way."""

    c: np.ndarray
    A: np.ndarray
    row_lower: np.ndarray
    row_upper: np.ndarray
    col_lower: np.ndarray
    col_upper: np.ndarray
    columns: tuple[np.ndarray, np.ndarray, np.ndarray] | None = field(default=None, repr=False)

    @property
    def shape(self) -> tuple[int, int]:
        return int(len(self.row_lower)), int(len(self.c))

    def violation(self, x: np.ndarray) -> float:
        """Largest violation of a row or a bound at ``x`` (0 when feasible; inf when ``x`` is not finite).
        Infinite bounds give ``-inf`` terms, which never win the maximum."""
        x = np.asarray(x, float)
        if not np.all(np.isfinite(x)):
            return float("inf")
        r = self.A @ x if self.A.size else np.zeros(0)
        return float(max(0.0, np.max(self.row_lower - r, initial=0.0), np.max(r - self.row_upper, initial=0.0),
                         np.max(self.col_lower - x, initial=0.0), np.max(x - self.col_upper, initial=0.0)))

    def to_npz_dict(self) -> dict:
        """Plain arrays (to store reference LPs as data: ``np.savez(path, **lp.to_npz_dict())``)."""
        return {k: np.asarray(getattr(self, k), float) for k in ("c", "A", "row_lower", "row_upper",
                                                                   "col_lower", "col_upper")}

    @classmethod
    def from_npz(cls, data) -> "LP":
        return cls(**{k: np.asarray(data[k], float) for k in ("c", "A", "row_lower", "row_upper",
                                                               "col_lower", "col_upper")})


@dataclass(frozen=True, eq=False)
class LPResult:
    status: str
    x: np.ndarray | None = field(default=None, repr=False)
    objective: float | None = None
    backend: str = ""
    message: str = ""
    #: for ``"infeasible"``: row multipliers ``y`` that prove it (:func:`proves_infeasible`), or None
    ray: np.ndarray | None = field(default=None, repr=False)


#: A certificate proves an LP infeasible only when it keeps every point within this of feasibility
#: (rows and bounds, in the LP's units) out too (:func:`proves_infeasible`;
#: :attr:`sbopt.tolerances.Tolerances.certificate_gap`).
CERTIFICATE_GAP = TOLERANCES.certificate_gap


def columns_of(rows, cols, vals, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The column-wise storage ``(start, index, value)`` of the matrix with entries ``vals`` at
    ``(rows, cols)`` (duplicates add up, in their order): what the dense matrix gives, column by column
    with rows ascending and zeros left out, without making it.

    >>> start, index, value = columns_of([0, 1, 0, 1], [1, 0, 1, 1], [2.0, 3.0, -2.0, 4.0], (2, 2))
    >>> start.tolist(), index.tolist(), value.tolist()
    ([0, 1, 2], [1, 1], [3.0, 4.0])
    """
    m, n = shape
    rows, cols = np.asarray(rows, np.int64), np.asarray(cols, np.int64)
    key, place = np.unique(cols * m + rows, return_inverse=True)  # sorted: column by column, rows ascending
    summed = np.zeros(len(key))
    np.add.at(summed, place, np.asarray(vals, float))  # as the dense matrix's np.add.at: from 0, in entry order
    keep = summed != 0.0
    key, vals = key[keep], summed[keep]
    col, row = np.divmod(key, m) if m else (key, key)
    start = np.searchsorted(col, np.arange(n + 1)).astype(np.int32)
    return start, row.astype(np.int32), vals


def _ranges(coef: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row of ``coef``, ``[min, max]`` of ``coef . x`` over ``lo <= x <= hi`` (a zero coefficient of an
    infinite bound adds 0)."""
    with np.errstate(invalid="ignore"):
        low = np.where(coef > 0, coef * lo, np.where(coef < 0, coef * hi, 0.0))
        high = np.where(coef > 0, coef * hi, np.where(coef < 0, coef * lo, 0.0))
    return low.sum(axis=-1), high.sum(axis=-1)


def first_proof(lp: LP, certificates, gap: float = CERTIFICATE_GAP) -> int | None:
    """The index of the first of ``certificates`` (row multiplier vectors) that proves ``lp`` infeasible
    (:func:`proves_infeasible`), or None; vectors of another length prove nothing."""
    m, n = lp.shape
    ys = [np.asarray(y, float) for y in certificates]
    idx = [i for i, y in enumerate(ys) if y.shape == (m,)]
    if not idx or m == 0:
        return None
    Y = np.array([ys[i] for i in idx])
    A = np.asarray(lp.A, float).reshape(m, n)
    R = Y @ A
    y1 = np.abs(Y).sum(axis=1)
    R = np.where(np.abs(R) <= TOLERANCES.roundoff * (np.abs(Y) @ np.abs(A)), 0.0, R)  # per column: y . A_j's round-off
    col_lo, col_hi = _ranges(R, np.asarray(lp.col_lower, float), np.asarray(lp.col_upper, float))
    row_lo, row_hi = _ranges(Y, np.asarray(lp.row_lower, float), np.asarray(lp.row_upper, float))
    with np.errstate(invalid="ignore"):  # inf - inf (e.g. a bound -inf above) is NaN: not apart
        apart = np.fmax(row_lo - col_hi, col_lo - row_hi)
        ok = np.isfinite(y1) & (y1 > 0) & (apart > gap * (y1 + np.abs(R).sum(axis=1)))
    hit = np.flatnonzero(ok)
    return idx[int(hit[0])] if hit.size else None


def proves_infeasible(lp: LP, y, gap: float = CERTIFICATE_GAP) -> bool:
    """Does ``y``, one multiplier per row, prove that no ``x`` meets ``lp``'s rows and bounds? (Farkas)

    For ``x`` inside the column bounds, ``y . (A x) = r . x`` with ``r = A^T y`` lies in the range of
    ``r . x`` over the bounds; for ``x`` that meets the rows it lies in the range of ``y . z`` over
    ``row_lower <= z <= row_upper``. When the two ranges are apart, no ``x`` does both. A point that
    misses the rows and bounds by at most ``gap`` moves each range by at most ``gap`` times ``|y|_1`` and
    ``|r|_1``, so the ranges must be apart by more than ``gap (|y|_1 + |r|_1)``: then such points are
    ruled out too. An ``|r_j|`` below ``roundoff |y| . |A_j|`` (1e-12; the round-off of ``y . A_j``) counts
    as zero: a column the certificate cancels, which would otherwise meet an infinite bound. That is the
    one approximation: the proof then holds for ``|x_j|`` up to the ranges' distance over that
    round-off, far beyond any force of the statics (in units of ``sigma_xx`` times the diagonal).

    Examples
    --------
    ``x1 + x2 = -1`` and ``x1 - x2 = 0`` with ``x >= 0``: ``y = (-1, 0)`` gives ``r = (-1, -1)``, so
    ``r . x <= 0 < 1 = y . (-1, 0)``; ``y = (0, 1)`` gives ``r = (1, -1)``, whose range over ``x >= 0``
    is everything.

    >>> lp = LP(np.zeros(2), np.array([[1.0, 1.0], [1.0, -1.0]]), np.array([-1.0, 0.0]), np.array([-1.0, 0.0]),
    ...         np.zeros(2), np.full(2, np.inf))
    >>> proves_infeasible(lp, np.array([-1.0, 0.0])), proves_infeasible(lp, np.array([0.0, 1.0]))
    (True, False)
    """
    return first_proof(lp, [y], gap) is not None  # a non-finite y has a non-finite |y|_1: no proof


def _dual_ray(h, lp: LP) -> np.ndarray | None:
    """HiGHS's Farkas certificate of the LP it just called infeasible, if it has one and it proves it."""
    try:
        out = h.getDualRay()
    except (TypeError, AttributeError, RuntimeError):  # pragma: no cover - highspy without this call
        return None
    if not (isinstance(out, tuple) and len(out) == 3 and out[1]):
        return None
    y = np.array(out[2], float)
    return y if proves_infeasible(lp, y) else None


@dataclass(frozen=True)
class Backend:
    """A solver backend and what it can do."""

    name: str
    method: str
    exact_vertices: bool  # returns a basic (vertex) solution
    detects_infeasibility: bool
    feas_tol: float  # the accuracy its optimal points reach (relative): the solver's own, declared here


BACKENDS = {
    "highs": Backend("highs", "simplex (HiGHS, public highspy API)", True, True, 1e-9),
    "clarabel": Backend("clarabel", "interior point (Clarabel through cvxpy)", False, True, 1e-7),
}
DEFAULT_BACKENDS = ("highs", "clarabel")

_HIGHS_READY = False
_HIGHS_INSTANCE: tuple[int, object] | None = None  # (pid, Highs): one instance per process, reused
#: LPs with at most this many matrix entries (rows x columns) are solved without presolve.
SMALL_LP = 20000


def _silence_banner() -> None:
    """HiGHS prints a copyright banner on stdout when its first instance is made; make that one
    with stdout pointed at /dev/null, so that the JSON the CLI prints stays clean."""
    global _HIGHS_READY
    if _HIGHS_READY:
        return
    import highspy

    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)
    _HIGHS_READY = True


def _instance(hp):
    """This process's HiGHS instance, its model cleared (made anew in a forked child: an instance is
    not shared across processes). Reusing it saves the construction, a third of a small LP's time."""
    global _HIGHS_INSTANCE
    pid = os.getpid()
    if _HIGHS_INSTANCE is None or _HIGHS_INSTANCE[0] != pid:
        h = hp.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("log_to_console", False)
        _HIGHS_INSTANCE = (pid, h)
    h = _HIGHS_INSTANCE[1]
    h.clearModel()
    h.clearSolver()
    return h


#: HiGHS's primal and dual feasibility tolerances on the second try of an LP whose first answer was
#: "optimal" but violated the LP by more than the accepted tolerance, or ended without a verdict
#: (HiGHS's default is 1e-7, scaled; measured on an 8x8/6 mirror pair's 525-face evaluations: 123 such
#: answers, each re-solved to a violation below 1e-13 relative, instead of by Clarabel at 76 ms each).
TIGHT_FEASIBILITY = 1e-10
#: Clarabel's gap, feasibility and KKT-ratio tolerances for a least-norm point (its defaults are 1e-8,
#: 1e-8 and 1e-6): a solver option, tight so that the active set read from its answer is the QP's.
CLARABEL_TOL = 1e-12


def _highs(lp: LP, tight: bool = False, ray: bool = True) -> LPResult:
    import highspy as hp

    _silence_banner()
    m, n = lp.shape
    h = _instance(hp)
    # presolve costs more than it saves on the small LPs of the slip-sign enumeration and the statics
    # (measured: a 861-mechanism evaluation 6.5 s with it, 4.6 s without, the same e to 4e-16)
    h.setOptionValue("presolve", "off" if m * n <= SMALL_LP and not tight else "choose")
    feas = TIGHT_FEASIBILITY if tight else 1e-7  # 1e-7: HiGHS's default (the instance is reused)
    h.setOptionValue("primal_feasibility_tolerance", feas)
    h.setOptionValue("dual_feasibility_tolerance", feas)
    return _highs_run(h, hp, _highs_lp(hp, lp), lp, ray)


def _highs_lp(hp, lp: LP):
    """``lp`` as a ``highspy.HighsLp`` (column-wise matrix, infinite bounds as HiGHS's infinity)."""
    m, n = lp.shape
    inf = hp.kHighsInf

    def fin(a):
        a = np.array(a, float)
        a[np.isposinf(a)] = inf
        a[np.isneginf(a)] = -inf
        return a

    model = hp.HighsLp()
    model.num_col_, model.num_row_ = n, m
    model.col_cost_ = np.asarray(lp.c, float)
    model.col_lower_, model.col_upper_ = fin(lp.col_lower), fin(lp.col_upper)
    model.row_lower_, model.row_upper_ = fin(lp.row_lower), fin(lp.row_upper)
    model.a_matrix_.format_ = hp.MatrixFormat.kColwise
    if lp.columns is not None:
        start, index, value = lp.columns
        if len(start) != n + 1 or len(index) != len(value) or (n and start[-1] != len(value)):
            raise ValueError(f"LP.columns do not fit a {m} x {n} matrix")
        model.a_matrix_.start_, model.a_matrix_.index_, model.a_matrix_.value_ = start, index, value
        return model
    A = np.asarray(lp.A, float).reshape(m, n)
    nz = A.T != 0.0  # column-wise storage
    counts = nz.sum(axis=1)
    model.a_matrix_.start_ = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    model.a_matrix_.index_ = np.nonzero(nz)[1].astype(np.int32)
    model.a_matrix_.value_ = A.T[nz]
    return model


def _highs_run(h, hp, model, lp: LP, ray: bool = True) -> LPResult:
    """Pass ``model`` (a ``HighsLp`` or ``HighsModel``) to ``h``, run it, and read the verdict; the
    objective reported is ``lp.c x``; an infeasible LP's Farkas certificate when ``ray``."""
    if h.passModel(model) == hp.HighsStatus.kError:
        return LPResult("error", backend="highs", message="HiGHS refused the model")
    try:
        h.run()
    except (ValueError, RuntimeError) as exc:  # pragma: no cover - defensive
        return LPResult("error", backend="highs", message=f"HiGHS: {exc}")
    st = h.getModelStatus()
    if st == hp.HighsModelStatus.kOptimal:
        x = np.array(h.getSolution().col_value, float)
        return LPResult("optimal", x, float(np.dot(lp.c, x)), "highs")
    if st == hp.HighsModelStatus.kInfeasible:
        return LPResult("infeasible", backend="highs", ray=_dual_ray(h, lp) if ray else None)
    if st == hp.HighsModelStatus.kUnbounded:
        return LPResult("unbounded", backend="highs")
    return LPResult("error", backend="highs", message=f"HiGHS ended with {h.modelStatusToString(st)}")


def _clarabel(lp: LP) -> LPResult:
    import cvxpy as cp

    m, n = lp.shape
    x = cp.Variable(n)
    cons = []
    A = np.asarray(lp.A, float).reshape(m, n)
    eq = np.isfinite(lp.row_lower) & (lp.row_lower == lp.row_upper)
    if eq.any():
        cons.append(A[eq] @ x == lp.row_lower[eq])
    for bound, sign in ((lp.row_lower, 1.0), (lp.row_upper, -1.0)):
        rows = np.isfinite(bound) & ~eq
        if rows.any():
            cons.append(sign * (A[rows] @ x) >= sign * bound[rows])
    for bound, sign in ((lp.col_lower, 1.0), (lp.col_upper, -1.0)):
        cols = np.flatnonzero(np.isfinite(bound))
        if len(cols):
            cons.append(sign * x[cols] >= sign * bound[cols])
    prob = cp.Problem(cp.Minimize(np.asarray(lp.c, float) @ x), cons)
    try:
        with warnings.catch_warnings(record=True) as caught:  # the answer is checked, not its warnings
            warnings.simplefilter("always")
            prob.solve(solver="CLARABEL")
        for w in caught:
            log.info("lp: clarabel: %s", w.message)
    except (cp.error.SolverError, ValueError) as exc:
        return LPResult("error", backend="clarabel", message=f"Clarabel: {str(exc).splitlines()[0][:120]}")
    if prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and x.value is not None:
        xv = np.asarray(x.value, float)
        return LPResult("optimal", xv, float(np.dot(lp.c, xv)), "clarabel")
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return LPResult("infeasible", backend="clarabel")
    if prob.status in (cp.UNBOUNDED, cp.UNBOUNDED_INACCURATE):
        return LPResult("unbounded", backend="clarabel")
    return LPResult("error", backend="clarabel", message=f"Clarabel ended with {prob.status}")


_SOLVE = {"highs": _highs, "clarabel": _clarabel}
#: A backend's second try before the next backend is asked (HiGHS: tight tolerances, presolve on).
_RETRY = {"highs": lambda lp, ray=True: _highs(lp, tight=True, ray=ray)}


def _bound_scale(lp: LP) -> float:
    """``max(1, |finite bounds|)``: the scale the answers' feasibility is checked relative to."""
    finite = [np.abs(a[np.isfinite(a)]) for a in (lp.row_lower, lp.row_upper, lp.col_lower, lp.col_upper)]
    return max([1.0] + [float(f.max()) for f in finite if f.size])


def solve(lp: LP, backends: tuple[str, ...] = DEFAULT_BACKENDS, feas_tol: float = TOLERANCES.lp_feasibility,
          ray: bool = True) -> LPResult:
    """Solve ``lp`` with the first backend that gives a usable answer (see the module docstring).

    An ``"optimal"`` answer is accepted only if its point satisfies the LP to ``feas_tol`` (or the
    backend's own accuracy, :attr:`Backend.feas_tol`, if larger) times ``max(1, |bounds|)``; an infeasible or unbounded verdict is accepted as it is. Unknown backend
    names raise ``ValueError``. ``ray``: an infeasible answer carries HiGHS's Farkas certificate (``ray``,
    checked by :func:`proves_infeasible`); False skips it, which on a large LP costs more than the solve.
    """
    for b in backends:
        if b not in _SOLVE:
            raise ValueError(f"unknown LP backend {b!r}; known: {sorted(_SOLVE)}")
    scale = _bound_scale(lp)
    messages = []
    for b in backends:
        own = _SOLVE[b] is _highs  # sbopt's HiGHS (a test may put a backend of its own in its place)
        tries = [_SOLVE[b]] + ([_RETRY[b]] if b in _RETRY and own else [])
        for attempt in tries:  # HiGHS: a second try with tight tolerances and presolve before the next backend
            res = attempt(lp, ray=ray) if own else attempt(lp)
            if res.status == "optimal" and lp.violation(res.x) > max(feas_tol, BACKENDS[b].feas_tol) * scale:
                messages.append(f"{b}: optimal point violates the LP by {lp.violation(res.x):.2e}")
                continue
            if res.status != "error":
                return res
            messages.append(res.message)
    return LPResult("error", message="; ".join(messages))


def _highs_least_norm(lp: LP) -> LPResult:
    """``min |x|^2`` over the points of ``lp`` by HiGHS's QP solver (tight feasibility tolerances)."""
    import highspy as hp

    _silence_banner()
    n = lp.shape[1]
    h = _instance(hp)
    h.setOptionValue("presolve", "choose")
    h.setOptionValue("primal_feasibility_tolerance", TIGHT_FEASIBILITY)
    h.setOptionValue("dual_feasibility_tolerance", TIGHT_FEASIBILITY)
    model = hp.HighsModel()
    model.lp_ = _highs_lp(hp, LP(np.zeros(n), lp.A, lp.row_lower, lp.row_upper, lp.col_lower, lp.col_upper))
    H = model.hessian_  # HiGHS minimises 1/2 x' H x + c x: H = 2 I
    H.dim_, H.format_ = n, hp.HessianFormat.kTriangular
    H.start_ = np.arange(n + 1, dtype=np.int32)
    H.index_ = np.arange(n, dtype=np.int32)
    H.value_ = np.full(n, 2.0)
    return _highs_run(h, hp, model, lp)


def _clarabel_least_norm(lp: LP) -> LPResult:
    """``min |x|^2`` over the points of ``lp`` by Clarabel's own API (no cvxpy: a 6 ms import), then
    polished: the constraints active at Clarabel's point, taken as equalities, have one point of least
    norm (``lstsq``), the QP's minimiser to round-off when that active set is right. It is returned
    when it satisfies ``lp`` to :data:`TIGHT_FEASIBILITY` relative and lies within
    ``Tolerances.lp_active`` (relative) of Clarabel's point, whatever Clarabel's status (version 0.6
    stops some of these QPs with "insufficient progress" near the answer): a row taken as active that
    is not would move it further. Else Clarabel's own point if Clarabel calls it solved; else an error.
    (Checking the signs of the multipliers instead fails on these degenerate faces: their active rows
    are dependent, so the multipliers are not unique.)"""
    import clarabel
    from scipy import sparse

    m, n = lp.shape
    A = np.asarray(lp.A, float).reshape(m, n)
    I = np.eye(n)
    eq = np.isfinite(lp.row_lower) & (lp.row_lower == lp.row_upper)
    E, e = A[eq], lp.row_lower[eq]
    le, rhs = [np.zeros((0, n))], [np.zeros(0)]  # rows G x <= h
    for M, lo, up in ((A[~eq], lp.row_lower[~eq], lp.row_upper[~eq]), (I, lp.col_lower, lp.col_upper)):
        fin = np.isfinite(up)
        le.append(M[fin]), rhs.append(up[fin])
        fin = np.isfinite(lo)
        le.append(-M[fin]), rhs.append(-lo[fin])
    G, h = np.vstack(le), np.concatenate(rhs)
    try:
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas", "tol_ktratio"):
            setattr(settings, name, CLARABEL_TOL)
        cones = ([clarabel.ZeroConeT(len(e))] if len(e) else []) + (
            [clarabel.NonnegativeConeT(len(h))] if len(h) else [])
        solver = clarabel.DefaultSolver(sparse.csc_matrix(2.0 * I), np.zeros(n), sparse.csc_matrix(np.vstack([E, G])),
                                        np.concatenate([e, h]), cones, settings)
        sol = solver.solve()
    except BaseException as exc:  # noqa: BLE001 - Rust panics arrive as BaseException; an answer, not a crash
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            raise
        return LPResult("error", backend="clarabel", message=f"Clarabel: {str(exc).splitlines()[0][:120]}")
    status = str(sol.status)
    x = np.array(sol.x, float)
    if len(x) != n or not np.all(np.isfinite(x)):
        return LPResult("error", backend="clarabel", message=f"Clarabel ended with {status}")
    scale = max(1.0, float(np.abs(np.concatenate([e, h])).max(initial=0.0)))
    active = h - G @ x <= TOLERANCES.lp_active * scale
    K, k = np.vstack([E, G[active]]), np.concatenate([e, h[active]])
    xp = np.linalg.lstsq(K, k, rcond=None)[0] if len(k) else np.zeros(n)
    near = float(np.abs(xp - x).max(initial=0.0)) <= TOLERANCES.lp_active * max(1.0, float(np.abs(x).max(initial=0.0)))
    if near and lp.violation(xp) <= TIGHT_FEASIBILITY * scale:
        return LPResult("optimal", xp, float(np.dot(lp.c, xp)), "clarabel")
    if "Solved" not in status or "Almost" in status:  # not polished: only a point Clarabel calls solved
        return LPResult("error", backend="clarabel", message=f"Clarabel ended with {status}")
    return LPResult("optimal", x, float(np.dot(lp.c, x)), "clarabel")


#: Backends of :func:`least_norm`: Clarabel first (HiGHS's QP solver ended in "Solve error" on 6 of the
#: 43 optimal reference LPs' faces, whatever its presolve and tolerances).
_LEAST_NORM = {"clarabel": _clarabel_least_norm, "highs": _highs_least_norm}
LEAST_NORM_BACKENDS = ("clarabel", "highs")


def least_norm(lp: LP, objective: float, backends: tuple[str, ...] = LEAST_NORM_BACKENDS,
               feas_tol: float = TOLERANCES.lp_feasibility) -> LPResult:
    """The point of least Euclidean norm among the optimal points of ``lp``, whose optimal value
    ``objective`` is known (from :func:`solve`).

    Solves the strictly convex QP ``min |x|^2`` over the points of ``lp`` with
    ``c x <= objective + s max(1, |objective|)``, ``s`` = :attr:`~sbopt.tolerances.Tolerances.lp_cost_slack`. Its minimiser is unique, so the answer does
    not depend on which vertex a simplex method would have returned, on the order of the columns or on
    the backend. Each answer is checked as in :func:`solve`, and its cost to twice the slack plus
    ``feas_tol``; the next backend is asked when a check fails. An LP without columns has the empty point. ``status`` is ``"error"`` when no backend gave a usable point (the
    ``message`` says why).

    Examples
    --------
    >>> import numpy as np
    >>> lp = LP(c=np.array([1.0, 1.0]), A=np.array([[1.0, 1.0]]), row_lower=np.array([2.0]),
    ...         row_upper=np.array([np.inf]), col_lower=np.zeros(2), col_upper=np.full(2, np.inf))
    >>> r = least_norm(lp, 2.0)  # every point of the segment x0 + x1 = 2 is optimal
    >>> [round(float(v), 6) for v in r.x]
    [1.0, 1.0]
    """
    for b in backends:
        if b not in _LEAST_NORM:
            raise ValueError(f"unknown LP backend {b!r}; known: {sorted(_LEAST_NORM)}")
    if lp.shape[1] == 0:
        return LPResult("optimal", np.zeros(0), 0.0, backends[0] if backends else "")
    slack = TOLERANCES.lp_cost_slack * max(1.0, abs(objective))
    face = LP(lp.c, np.vstack([np.asarray(lp.A, float).reshape(lp.shape), np.asarray(lp.c, float)[None, :]]),
              np.concatenate([lp.row_lower, [-np.inf]]), np.concatenate([lp.row_upper, [objective + slack]]),
              lp.col_lower, lp.col_upper)
    scale = _bound_scale(face)
    messages = []
    for b in backends:
        res = _LEAST_NORM[b](face)
        if res.status == "optimal" and face.violation(res.x) > max(feas_tol, BACKENDS[b].feas_tol) * scale:
            messages.append(f"{b}: least-norm point violates the LP by {face.violation(res.x):.2e}")
            continue
        if res.status == "optimal" and res.objective > objective + 2 * slack + feas_tol * max(1.0, abs(objective)):
            messages.append(f"{b}: least-norm point costs {res.objective - objective:.2e} above the optimum")
            continue
        if res.status == "optimal":
            return res
        messages.append(res.message or f"{b}: {res.status}")
    return LPResult("error", message="; ".join(messages))
