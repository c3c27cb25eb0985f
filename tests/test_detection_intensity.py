"""I_vg and the paper's decomposition 2 lambda^2 + (div v)^2 / 2 + (curl v)^2 / 2."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sbopt.detection.fields import VelocityField
from sbopt.detection.intensity import decompose, shear_intensity, velocity_gradient

X = np.linspace(0.0, 1.5, 16)
Y = np.linspace(0.0, 1.0, 11)
XX, YY = np.meshgrid(X, Y)


def _linear(a):
    """v = A r: np.gradient is exact for a linear field, so each part has a closed form."""
    return VelocityField(X, Y, a[0, 0] * XX + a[0, 1] * YY + 0.3, a[1, 0] * XX + a[1, 1] * YY - 1.0)


def test_linear_field_closed_forms():
    a = np.array([[0.7, -1.3], [2.1, -0.4]])  # a[i, j] = d v_i / d x_j
    p = decompose(_linear(a))
    assert np.allclose(p.total, np.sum(a**2))  # Frobenius norm squared
    assert np.allclose(p.volumetric, 0.5 * np.trace(a) ** 2)
    assert np.allclose(p.vorticity, 0.5 * (a[1, 0] - a[0, 1]) ** 2)
    # second method for lambda: eigenvalues of the deviatoric strain rate, by numpy
    e = 0.5 * (a + a.T)
    lam = np.linalg.eigvalsh(e - 0.5 * np.trace(e) * np.eye(2))
    assert np.allclose(lam, [-lam[1], lam[1]])  # lambda_pm = +- lambda
    assert np.allclose(p.shear, 2 * lam[1] ** 2)


def test_gradient_components_of_a_linear_field():
    a = np.array([[0.7, -1.3], [2.1, -0.4]])
    dvx_dx, dvy_dy, dvx_dy, dvy_dx = velocity_gradient(_linear(a))
    assert np.allclose(dvx_dx, a[0, 0]) and np.allclose(dvy_dy, a[1, 1])
    assert np.allclose(dvx_dy, a[0, 1]) and np.allclose(dvy_dx, a[1, 0])


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(1e-3, 1e3))
def test_identity_holds_to_rounding(seed, scale):
    rng = np.random.default_rng(seed)
    f = VelocityField(X, Y, scale * rng.normal(size=(2, 11, 16)), scale * rng.normal(size=(2, 11, 16)))
    p = decompose(f)
    assert np.allclose(p.shear + p.volumetric + p.vorticity, p.total, rtol=1e-12, atol=0)
    assert np.allclose(shear_intensity(f), p.total, rtol=1e-14, atol=0)


def test_shear_part_matches_eigenvalues_pointwise():
    rng = np.random.default_rng(7)
    f = VelocityField(X, Y, rng.normal(size=(11, 16)), rng.normal(size=(11, 16)))
    a, b, c, d = (g[0] for g in velocity_gradient(f))
    grad = np.stack([np.stack([a, c], -1), np.stack([d, b], -1)], -2)  # [i][j] = d v_i / d x_j
    e = 0.5 * (grad + np.swapaxes(grad, -1, -2))
    dev = e - 0.5 * np.trace(e, axis1=-2, axis2=-1)[..., None, None] * np.eye(2)
    lam = np.linalg.eigvalsh(dev)[..., 1]
    assert np.allclose(decompose(f).shear[0], 2 * lam**2, rtol=1e-10, atol=1e-12)
