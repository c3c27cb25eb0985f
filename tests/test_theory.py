"""Closed forms of the paper: internal consistency and domain errors."""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from sbopt import theory
from sbopt.theory import TheoryDomainError


@given(st.floats(0.0, 3.0))
def test_alpha_mc_minimises_diagonal_dissipation(mu):
    # paper Eq. (MC): alpha_MC = pi/4 + phi/2 minimises e_d; check against a dense grid
    a = theory.alpha_mc(mu)
    grid = np.linspace(math.atan(mu) + 1e-6, math.pi / 2 - 1e-6, 20001)
    e = theory.diagonal_dissipation(grid, mu)
    assert theory.diagonal_dissipation(a, mu) <= e.min() + 1e-9 * max(1.0, e.min())


@given(st.floats(0.0, 5.0))
def test_min_stress_ratio_is_stress_ratio_at_alpha_mc(mu):
    # paper: s = (mu + sqrt(1 + mu^2))^2 = 1 + e_d(alpha_MC)
    assert theory.stress_ratio_min(mu) == pytest.approx(theory.stress_ratio(theory.alpha_mc(mu), mu), rel=1e-12)


@given(st.floats(0.0, 5.0))
def test_mu_from_stress_ratio_inverts(mu):
    assert theory.mu_from_stress_ratio(theory.stress_ratio_min(mu)) == pytest.approx(mu, abs=1e-10)


@given(st.floats(0.0, 2.0), st.floats(0.01, 1.55))
def test_two_forms_of_e_d_agree(mu, alpha):
    # paper Eq. (dissiprate): mu/(cos a sin a (1 - mu cot a)) = mu (tan^2 a + 1)/(tan a - mu)
    assume(alpha > math.atan(mu) + 1e-6)
    t = math.tan(alpha)
    assert theory.diagonal_dissipation(alpha, mu) == pytest.approx(mu * (t * t + 1) / (t - mu), rel=1e-10)


def test_normal_stress_force_balance():
    # derivation in the paper: P sin(a) - mu P cos(a) = sigma_xx on a unit length of band
    mu, a, sxx = 0.3, 1.0, 2.5
    P = theory.normal_stress(a, mu, sxx)
    assert P * math.sin(a) - mu * P * math.cos(a) == pytest.approx(sxx * math.sin(a))


def test_frictionless_limit():
    # mu = 0: no dissipation, s = 1, alpha_MC = 45 degrees
    assert theory.stress_ratio_min(0.0) == 1.0
    assert theory.alpha_mc(0.0) == pytest.approx(math.pi / 4)
    assert theory.diagonal_dissipation(0.7, 0.0) == 0.0


def test_paper_numbers():
    # the paper: s = 1.54 measured; alpha_MC predicted "51 degrees". (The paper's mu = 0.213
    # does not follow from its own formula, which gives 0.2176; see docs.)
    mu = theory.mu_from_stress_ratio(1.54)
    assert math.tan(math.asin(0.54 / 2.54)) == pytest.approx(mu)
    assert math.degrees(theory.alpha_mc(mu)) == pytest.approx(51.0, abs=0.5)


def test_lattice_angle():
    assert theory.lattice_angle(3, 2, 1.0) == pytest.approx(math.atan(1.5))


@pytest.mark.parametrize(
    "call",
    [
        lambda: theory.diagonal_dissipation(0.2, 0.3),  # alpha < phi
        lambda: theory.diagonal_dissipation(math.atan(0.3), 0.3),  # alpha = phi
        lambda: theory.diagonal_dissipation(math.pi / 2, 0.3),
        lambda: theory.stress_ratio(2.0, 0.3),
        lambda: theory.mu_from_stress_ratio(0.9),
        lambda: theory.mu_from_stress_ratio(float("nan")),
        lambda: theory.phi(-0.1),
        lambda: theory.normal_stress(1.0, 0.2, sigma_xx=0.0),
        lambda: theory.lattice_angle(0, 1, 1.0),
        lambda: theory.x_stress_ratio(-1.0, 0.2),
        lambda: theory.diagonal_dissipation(np.array([0.5, 0.1]), 0.2),
    ],
)
def test_domain_errors(call):
    with pytest.raises(TheoryDomainError):
        call()


def test_vectorised_no_nan():
    a = np.linspace(0.5, 1.5, 11)
    e = theory.diagonal_dissipation(a, 0.2)
    assert np.all(np.isfinite(e)) and np.all(e > 0)


@pytest.mark.parametrize("s", [1.0 + 1e-12, 1.54, 1e3, 1e15, 1e17, 1e300])
def test_mu_from_stress_ratio_without_cancellation(s):
    # independent derivation: s = (mu + sqrt(1 + mu^2))^2 is solved by mu = sinh(ln(s) / 2)
    # (sqrt(s) = e^u with mu = sinh u), which has no cancellation at large s
    import math

    expected = math.sinh(math.log(s) / 2.0)
    assert theory.mu_from_stress_ratio(s) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("mu", [0.0, 0.2, 3.0, 1e8, 1e15])
def test_stress_ratio_round_trip_at_large_mu(mu):
    # the round trip mu -> s -> mu is exact to rounding (the old formula was off by 8e-4 at s = 1e15)
    assert theory.mu_from_stress_ratio(theory.stress_ratio_min(mu)) == pytest.approx(mu, rel=1e-12, abs=1e-15)
