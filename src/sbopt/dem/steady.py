"""The steady-state stress ratio after the peak, chosen by a fixed rule (no hand-picked window).

The rule (documented in ``docs/dem-validation.md``, "Steady state"):

1. Blocks. The shearing stage is cut into consecutive blocks of ``block_strain``
   axial strain (default 0.5 %); a block's value is the mean of the per-row ratio
   ``s = syy / sxx`` of the rows in it. A trailing partial block is dropped.
2. Peak. The peak block is the block with the largest mean ``s``.
3. Window. Among the blocks from the peak block on, the first ``d`` blocks are
   discarded, with ``d`` chosen by the marginal standard error rule (MSER, White
   1997, the standard rule for truncating a transient): ``d`` minimises
   ``sum_{k >= d} (b_k - mean_d)^2 / (n - d)^2`` over ``0 <= d <= (n - 1) // 2``,
   where ``b_k`` are the ``n`` block means from the peak on. The steady-state window is
   every row of the kept blocks.
4. Value and error. The stress ratio is the mean of the ``m`` kept block means. Its
   standard error is their standard deviation over ``sqrt(m)``, multiplied by the
   AR(1) factor ``sqrt((1 + r) / (1 - r))`` when the lag-1 autocorrelation ``r`` of
   the kept block means is positive (``r`` capped at 0.9; blocks shorter than the
   correlation length of the stress signal would otherwise understate the error).
   ``r`` is reported (``lag1``).

At least ``MIN_BLOCKS`` kept blocks are required; otherwise the run is too short or
still hardening and :class:`SteadyStateError` says so.

Examples
--------
>>> import numpy as np

from sbopt.tolerances import DEFAULT as TOLERANCES
>>> eps = np.linspace(0, 0.1, 1001)
>>> s = 1.5 + 0.5 * np.exp(-eps / 0.01)        # relaxes to 1.5 after a peak at eps = 0
>>> st = steady_state(eps, s)
>>> round(st.value, 2), st.n_blocks >= 10
(1.5, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["SteadyState", "SteadyStateError", "steady_state", "block_means", "mser_truncation", "MIN_BLOCKS"]

MIN_BLOCKS = 4


class SteadyStateError(RuntimeError):
    """Valid data in which the rule finds no steady state (too short, still hardening)."""


@dataclass(frozen=True)
class SteadyState:
    """The steady-state window (rows ``start:stop`` of the input) and the stress ratio in it."""

    value: float
    stderr: float
    std: float
    lag1: float
    start: int
    stop: int
    strain_from: float
    strain_to: float
    n_blocks: int
    block_strain: float
    peak_value: float
    peak_strain: float
    discarded_blocks: int

    def to_dict(self) -> dict:
        return {
            "rule": "peak block, then MSER truncation over block means",
            "rows": [self.start, self.stop],
            "strain": [self.strain_from, self.strain_to],
            "n_blocks": self.n_blocks,
            "block_strain": self.block_strain,
            "discarded_blocks_after_peak": self.discarded_blocks,
            "peak": {"stress_ratio": self.peak_value, "strain": self.peak_strain},
            "row_std": self.std,
            "block_lag1_autocorrelation": self.lag1,
        }


def block_means(strain: np.ndarray, values: np.ndarray, block_strain: float) -> tuple[np.ndarray, np.ndarray]:
    """Means of ``values`` over consecutive blocks of ``block_strain`` of ``strain``; ``(means, first rows)``.

    Block ``k`` holds the rows with ``k * block_strain <= strain - strain[0] < (k + 1) * block_strain``;
    the last, partial block is dropped, and so are empty blocks (coarsely sampled data).
    """
    e = np.asarray(strain, float) - float(strain[0])
    k = np.floor(e / block_strain + TOLERANCES.grid).astype(int)
    n_full = int(np.floor(e[-1] / block_strain + TOLERANCES.grid))
    means, firsts = [], []
    for b in range(n_full):
        rows = np.flatnonzero(k == b)
        if rows.size:
            means.append(float(np.mean(values[rows])))
            firsts.append(int(rows[0]))
    return np.array(means), np.array(firsts, dtype=int)


def mser_truncation(x: np.ndarray) -> int:
    """The MSER truncation ``d`` of the series ``x`` (see the module docstring), ``0 <= d <= (n - 1) // 2``."""
    x = np.asarray(x, float)
    n = x.size
    best, best_d = math.inf, 0
    for d in range(0, (n - 1) // 2 + 1):
        tail = x[d:]
        v = float(np.sum((tail - tail.mean()) ** 2)) / tail.size**2
        if v < best - TOLERANCES.float_rounding * abs(best if math.isfinite(best) else 0.0):
            best, best_d = v, d
    return best_d


def steady_state(strain, sxx=None, syy=None, *, ratio=None, block_strain: float = 0.005) -> SteadyState:
    """Apply the rule of the module docstring to one shearing stage.

    Parameters
    ----------
    strain : array
        Axial strain ``|eps_yy|`` of each row, increasing.
    sxx, syy : arrays, optional
        Wall normal stresses (compressive positive); ``s = syy / sxx`` per row.
        Alternatively pass the ratio itself as the second argument or ``ratio=``.
    block_strain : float
        Block length in axial strain (default 0.005).
    """
    eps = np.asarray(strain, float)
    if ratio is None and syy is None:
        ratio, sxx = sxx, None
    s = np.asarray(ratio, float) if ratio is not None else np.asarray(syy, float) / np.asarray(sxx, float)
    if eps.ndim != 1 or s.shape != eps.shape or eps.size < 2:
        raise ValueError("strain and the stress ratio must be 1-d arrays of the same length (>= 2 rows)")
    if not (math.isfinite(block_strain) and block_strain > 0):
        raise ValueError(f"block_strain must be a finite number > 0, got {block_strain!r}")
    if np.any(np.diff(eps) < 0):
        raise ValueError("the axial strain must not decrease from row to row")
    means, firsts = block_means(eps, s, block_strain)
    if means.size < MIN_BLOCKS + 1:
        raise SteadyStateError(f"the shearing stage spans {means.size} blocks of {block_strain:g} strain; "
                               f"the steady-state rule needs at least {MIN_BLOCKS + 1}")
    kpk = int(np.argmax(means))
    after = means[kpk:]
    d = mser_truncation(after)
    kept = after[d:]
    if kept.size < MIN_BLOCKS:
        raise SteadyStateError(f"only {kept.size} blocks of {block_strain:g} strain after the stress-ratio peak "
                               f"(at strain {eps[firsts[kpk]]:.4g}); the sample may still be hardening: "
                               f"shear further (the rule needs {MIN_BLOCKS})")
    b0 = kpk + d
    start = int(firsts[b0])
    last_block = b0 + kept.size - 1
    stop = int(firsts[last_block + 1]) if last_block + 1 < firsts.size else int(
        np.flatnonzero(np.floor((eps - eps[0]) / block_strain + TOLERANCES.grid) <= last_block)[-1] + 1)
    c = kept - kept.mean()
    lag1 = float(np.sum(c[1:] * c[:-1]) / np.sum(c * c)) if np.sum(c * c) > 0 else 0.0
    factor = math.sqrt((1 + min(lag1, 0.9)) / (1 - min(lag1, 0.9))) if lag1 > 0 else 1.0
    return SteadyState(
        value=float(kept.mean()), stderr=float(factor * kept.std(ddof=1) / math.sqrt(kept.size)),
        std=float(np.std(s[start:stop], ddof=1)), lag1=lag1, start=start, stop=stop,
        strain_from=float(eps[start]), strain_to=float(eps[stop - 1]), n_blocks=int(kept.size),
        block_strain=float(block_strain), peak_value=float(means[kpk]), peak_strain=float(eps[firsts[kpk]]),
        discarded_blocks=int(d),
    )
