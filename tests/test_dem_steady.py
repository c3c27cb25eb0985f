"""The steady-state rule on synthetic wall-stress series with a known steady state and noise.

Each series is built here: a rise to a peak, an exponential decay to the known ``S_SS``
and AR(1) noise. The tests check the rule against what the construction implies:
the window leaves the transient behind (its bias is below the error), the error bars
cover the known value at the stated rate, and the closed forms of mu and alpha_MC.
"""

import math

import numpy as np
import pytest

from sbopt.dem.compare import mu_alpha
from sbopt.dem.steady import SteadyStateError, block_means, mser_truncation, steady_state

S_SS, PEAK, DECAY, NOISE, RHO = 1.6, 0.5, 0.012, 0.08, 0.9


def transient(eps):
    """The deterministic part: a rise over 1 % strain, then a decay to S_SS with length DECAY."""
    rise = 1.0 + (S_SS + PEAK - 1.0) * np.clip(eps / 0.01, 0, 1)
    decay = S_SS + PEAK * np.exp(-(eps - 0.01) / DECAY)
    return np.where(eps < 0.01, rise, decay)


def series(seed, n=6000, eps_max=0.15):
    rng = np.random.default_rng(seed)
    eps = np.linspace(0.0, eps_max, n)
    z = np.empty(n)
    z[0] = rng.normal()
    w = rng.normal(size=n)
    for i in range(1, n):  # AR(1) noise of unit variance, correlation length ~ 10 rows << a block (200 rows)
        z[i] = RHO * z[i - 1] + math.sqrt(1 - RHO**2) * w[i]
    return eps, transient(eps) + NOISE * z


def test_window_leaves_the_transient_and_covers_the_known_value():
    hits, n = 0, 40
    for seed in range(n):
        eps, s = series(seed)
        st = steady_state(eps, s)
        bias = float(np.mean(transient(eps[st.start:st.stop]) - S_SS))  # the transient left in the window
        # MSER minimises an estimate of the mean squared error (bias^2 + variance): the bias it leaves
        # is of the order of the standard error, not many times it
        assert bias < 2.5 * st.stderr, (seed, bias, st.stderr)
        assert st.strain_from > 0.01  # after the peak
        hits += abs(st.value - S_SS) < 2 * st.stderr
    # without the transient, 2-sigma intervals would cover ~95 %; the residual bias of MSER (above) lowers
    # this (docs/dem-validation.md: 32 of 40 here); below 70 % the error bars would be misleading
    assert hits / n >= 0.7, hits


def test_error_shrinks_like_one_over_sqrt_length():
    # white noise, no transient: the standard error of a mean of m independent blocks is sigma_block / sqrt(m)
    rng = np.random.default_rng(3)
    eps = np.linspace(0, 0.4, 16000)
    s = S_SS + 0.1 * rng.normal(size=eps.size)
    st = steady_state(eps, s)
    rows_per_block = 16000 / 80
    expected = 0.1 / math.sqrt(rows_per_block) / math.sqrt(st.n_blocks)
    assert st.stderr == pytest.approx(expected, rel=0.5)
    assert abs(st.value - S_SS) < 4 * expected


def test_noiseless_relaxation_converges_to_the_plateau():
    eps = np.linspace(0, 0.2, 4001)
    st = steady_state(eps, transient(eps))
    assert abs(st.value - S_SS) < PEAK * math.exp(-(st.strain_from - 0.01) / DECAY)


def test_mser_of_a_step_discards_exactly_the_step():
    # three outliers then a constant: truncating the three leaves zero variance, the unique minimum
    assert mser_truncation(np.array([5.0, 5.0, 5.0] + [1.0] * 20)) == 3
    assert mser_truncation(np.ones(10)) == 0


def test_block_means_of_a_linear_series():
    eps = np.arange(0, 1000) * 1e-4  # blocks of 0.005 = 50 rows
    m, first = block_means(eps, eps, 0.005)
    assert m.size == 19  # 0.0999 / 0.005 = 19.98: the partial 20th block is dropped
    assert np.allclose(m, 0.005 * np.arange(19) + 49 * 1e-4 / 2)  # mean of an arithmetic block
    assert list(first[:3]) == [0, 50, 100]


def test_still_hardening_and_too_short_are_reported():
    eps = np.linspace(0, 0.1, 2000)
    with pytest.raises(SteadyStateError, match="hardening"):
        steady_state(eps, 1.0 + eps)  # peak in the last block
    with pytest.raises(SteadyStateError, match="at least"):
        steady_state(eps[:300], np.ones(300))  # 0.015 strain: 2 blocks


def test_bad_arrays():
    with pytest.raises(ValueError, match="decrease"):
        steady_state(np.array([0.0, 0.2, 0.1]), np.ones(3))
    with pytest.raises(ValueError, match="same length"):
        steady_state(np.zeros(3), np.ones(4))


def test_mu_and_alpha_closed_forms():
    # s = 3: sin(phi) = 1/2, phi = 30 deg, mu = 1/sqrt(3), alpha_MC = 45 + 15 = 60 deg
    (mu, se_mu), (a, se_a) = mu_alpha(3.0, 0.01)
    assert mu == pytest.approx(1 / math.sqrt(3))
    assert a == pytest.approx(60.0)
    # first-order errors against central differences of the closed forms
    h = 1e-6
    f_mu = lambda s: math.tan(math.asin((s - 1) / (s + 1)))  # noqa: E731
    f_a = lambda s: 45 + math.degrees(math.asin((s - 1) / (s + 1))) / 2  # noqa: E731
    assert se_mu == pytest.approx(0.01 * (f_mu(3 + h) - f_mu(3 - h)) / (2 * h), rel=1e-5)
    assert se_a == pytest.approx(0.01 * (f_a(3 + h) - f_a(3 - h)) / (2 * h), rel=1e-5)
