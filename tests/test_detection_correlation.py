"""Segment angular correlation C_I, peak fit and band width on synthetic layouts.

Expected angles come from the geometry built in ``_detection_layouts`` (slopes of the
lines put in), never from the detector. Tolerances: 0.5 degree without noise (the
systematic error measured in docs/detection.md is <= 0.25 degree at these resolutions),
1 degree with noise.
"""

import math

import numpy as np
import pytest
from _detection_layouts import diagonal, lattice_lines, x_layout

from sbopt.detection.correlation import (
    DetectionError,
    accumulate_correlation,
    correlation_from_intensity,
    segment_correlation,
)
from sbopt.detection.detect import detect
from sbopt.detection.fields import VelocityField
from sbopt.detection.intensity import shear_intensity
from sbopt.detection.peak import fit_peak, fold_angle
from sbopt.detection.synthetic import domains_from_lines, synthetic_field
from sbopt.detection.width import band_width


def _field(doms, lx, ly, n=96, width=0.02, noise=0.0, nt=1, seed=1):
    return synthetic_field(doms, (lx, ly), int(n * lx), int(n * ly), width, noise, seed=seed, nt=nt)


@pytest.mark.parametrize("lx, ly", [(1.0, 1.0), (2.0, 1.0), (1.0, 2.0)])
def test_diagonal(lx, ly):
    doms, expected = diagonal(lx, ly)
    r = detect(_field(doms, lx, ly), segment=0.15)
    assert r.angle_deg == pytest.approx(expected, abs=0.5)
    # the 2-sigma bar covers the truth and stays informative
    assert abs(r.angle_deg - expected) <= 2 * r.angle_err_deg < 4.0 and r.n_points > 0


@pytest.mark.parametrize("lx, ly", [(1.5, 1.0), (1.0, 1.5)])
def test_x(lx, ly):
    doms, expected = x_layout(lx, ly)
    assert detect(_field(doms, lx, ly), segment=0.15).angle_deg == pytest.approx(expected, abs=0.5)


@pytest.mark.parametrize("lx, ly, q, r", [(1.0, 1.0, 3, 2), (1.0, 1.5, 2, 1), (1.5, 1.0, 4, 3), (1.0, 1.0, 6, 4)])
def test_lattice_crossing_bands(lx, ly, q, r):
    lines, expected = lattice_lines(lx, ly, q, r)
    # the geometry's own closed form, atan((q / r) tan beta), as a check of the builder
    assert expected == pytest.approx(math.degrees(math.atan(q / r * ly / lx)))
    doms = domains_from_lines((lx, ly), lines, [1.0] * len(lines))
    assert len(doms) > 2 * q * r  # many crossings
    res = detect(_field(doms, lx, ly, n=128, width=0.01), segment=0.08)
    assert res.angle_deg == pytest.approx(expected, abs=0.5)


@pytest.mark.parametrize("noise", [0.01, 0.03])
def test_noise(noise):
    doms, expected = diagonal(1.0, 2.0)
    dv = math.hypot(1.0, 2.0)  # the slip across the band, |(2 u_x, 2 u_y)|
    r = detect(_field(doms, 1.0, 2.0, noise=noise * dv, nt=4, seed=5), segment=0.15, chunk=1)
    assert r.angle_deg == pytest.approx(expected, abs=1.0)
    # same seed, same answer; other seed, a different one
    r2 = detect(_field(doms, 1.0, 2.0, noise=noise * dv, nt=4, seed=5), segment=0.15, chunk=1)
    r3 = detect(_field(doms, 1.0, 2.0, noise=noise * dv, nt=4, seed=6), segment=0.15, chunk=1)
    assert r2.angle_deg == r.angle_deg and r3.angle_deg != r.angle_deg


def test_correlated_noise_alone_has_no_direction():
    """Noise smoothed over 2.5 cells (like a coarse-grained field) has no direction: C_I flat within 1.5x."""
    from shapely.geometry import box

    f = synthetic_field([(box(0, 0, 1, 1), (0.0, 0.0))], (1, 1), 64, 64, 0.0, 1.0, seed=0, nt=4,
                        noise_width=0.04)
    v = segment_correlation(f, 0.1, step_deg=5.0).folded_values
    assert np.nanmax(v) / np.nanmin(v) < 1.5


@pytest.mark.parametrize("seed", [0, 1])
def test_pure_noise_gives_a_flat_correlation(seed):
    """White noise has no direction: with the default pipeline (Gaussian derivatives, dithered bilinear
    segment test, edge margin) C_I(alpha) is constant within its bootstrap error. Independent truth:
    isotropy of white noise (|grad v|^2 is rotation invariant). chi^2 per angle of the deviations from
    the weighted mean is O(1) (the bootstrap errors of neighbouring angles are correlated, so the
    bound is loose), and no angle, in particular none of 0, 45, 90, deviates by more than 3.5 sigma.
    """
    from sbopt.detection.bootstrap import bootstrap

    rng = np.random.default_rng(seed)
    n = 128
    x = y = np.arange(n) * 1.0
    f = VelocityField(x, y, rng.normal(size=(4, n, n)), rng.normal(size=(4, n, n)))
    c = segment_correlation(f, 6.0, step_deg=5.0, kernel=2.0, tiles=(4, 4), seed=seed)
    e = bootstrap(c, 200, seed=seed).value_err
    v = c.folded_values
    z = (v - np.average(v, weights=e**-2)) / e
    assert np.all(np.isfinite(z))
    assert np.mean(z**2) < 2.0
    assert np.max(np.abs(z)) < 3.5


def test_default_detection_of_pure_noise_is_not_clear():
    rng = np.random.default_rng(3)
    x, y = np.arange(100) * 0.01, np.arange(80) * 0.01
    f = VelocityField(x, y, rng.normal(size=(3, 80, 100)), rng.normal(size=(3, 80, 100)))
    r = detect(f, 0.06, width=False, n_boot=100)
    assert r.quality in ("none", "weak", "multiple")


def _reference_sums(i2, dx, dy, seg, theta):
    """The definition, by loops: nearest test points, bilinear end value (module docstring)."""
    ny, nx = i2.shape
    thr = i2.mean()
    n_s = math.ceil(seg / min(dx, dy)) + 1
    ox, oy = seg * math.cos(theta) / dx, seg * math.sin(theta) / dy
    s = n = starts = 0
    for j in range(ny):
        for i in range(nx):
            pts = [(j + oy * k / (n_s - 1), i + ox * k / (n_s - 1)) for k in range(n_s)]
            if any(math.floor(p) < 0 or math.ceil(p) > m - 1 for pt in pts for p, m in zip(pt, (ny, nx))):
                continue
            starts += 1
            if all(i2[round(py), round(px)] > thr for py, px in pts):
                py, px = pts[-1]
                fy, fx = math.floor(py), math.floor(px)
                wy, wx = py - fy, px - fx
                g = lambda a, b: i2[min(a, ny - 1), min(b, nx - 1)]  # noqa: E731
                end = ((1 - wy) * (1 - wx) * g(fy, fx) + (1 - wy) * wx * g(fy, fx + 1)
                       + wy * (1 - wx) * g(fy + 1, fx) + wy * wx * g(fy + 1, fx + 1))
                s += i2[j, i] * end
                n += 1
    return s, n, starts


def test_vectorised_sums_match_the_definition():
    rng = np.random.default_rng(11)
    i2 = rng.random((14, 17)) ** 3
    dx, dy, seg = 0.1, 0.13, 0.437  # no test point exactly half-way between cells (rounding ties)
    c = accumulate_correlation([i2[None]], dx, dy, seg, step_deg=15.0, normalize=False, mask="nearest")
    for k, a in enumerate(c.angles_deg):
        s, n, starts = _reference_sums(i2, dx, dy, seg, math.radians(a))
        assert c.sums[0, k] == pytest.approx(s, rel=1e-12, abs=1e-15)
        assert c.counts[0, k] == n and c.starts[0, k] == starts


def test_folding_mirror_symmetry():
    """Mirroring the field (x -> Lx - x) maps alpha to 180 - alpha: the folded curve is unchanged."""
    doms, _ = diagonal(1.0, 1.0)
    f = _field(doms, 1.0, 1.0, n=48)
    i_arr = shear_intensity(f)
    a = correlation_from_intensity(i_arr, f.x, f.y, 0.2, step_deg=5.0, dither=False)
    b = correlation_from_intensity(i_arr[..., ::-1], f.x, f.y, 0.2, step_deg=5.0, dither=False)
    assert np.allclose(a.values[1:], b.values[1:][::-1], rtol=1e-9, equal_nan=True)
    assert np.allclose(a.folded_values, b.folded_values, rtol=1e-9, equal_nan=True)


def test_linear_mask_gives_the_same_peak():
    doms, expected = diagonal(2.0, 1.0)
    f = _field(doms, 2.0, 1.0, n=64)
    near = detect(f, 0.15, width=False, mask="nearest")
    lin = detect(f, 0.15, width=False, mask="linear")
    assert lin.angle_deg == pytest.approx(near.angle_deg, abs=0.3)
    assert lin.angle_deg == pytest.approx(expected, abs=0.5)


def test_fit_peak_on_exact_gaussians_and_near_the_fold():
    a = np.arange(0.0, 90.5, 0.5)
    for centre, s in ((51.5, 3.0), (88.0, 5.0), (1.5, 4.0)):
        # the folded curve of a Gaussian peak at `centre` (its mirror images add)
        v = sum(np.exp(-((a - c) ** 2) / (2 * s * s)) for c in (centre, -centre, 180 - centre))
        fit = fit_peak(a, v)
        assert fit.angle_deg == pytest.approx(centre, abs=0.05)
        assert fit.sigma_deg == pytest.approx(s, rel=0.05)
    assert fold_angle(120.0) == 60.0 and fold_angle(-30.0) == 30.0 and fold_angle(200.0) == 20.0


def test_no_band_is_an_error():
    x = y = np.linspace(0, 1, 32)
    f = VelocityField(x, y, np.zeros((32, 32)), np.zeros((32, 32)))  # uniform: I = 0
    with pytest.raises(DetectionError, match="no band"):
        detect(f, 0.2)


@pytest.mark.parametrize("seg, word", [(0.0, "> 0"), (-1.0, "> 0"), (float("nan"), "> 0"),
                                       (1.5, "shorter than"), (0.01, "longer than one grid cell"),
                                       ("a", "number")])
def test_bad_segment(seg, word):
    doms, _ = diagonal(1.0, 1.0)
    with pytest.raises(DetectionError, match=word):
        segment_correlation(_field(doms, 1.0, 1.0, n=32), seg)


@pytest.mark.parametrize("kw, word", [({"step_deg": 7.0}, "step_deg"), ({"chunk": 0}, "chunk"),
                                      ({"mask": "cubic"}, "mask"), ({"average": "median"}, "average")])
def test_bad_parameters(kw, word):
    doms, _ = diagonal(1.0, 1.0)
    with pytest.raises(DetectionError, match=word):
        segment_correlation(_field(doms, 1.0, 1.0, n=32), 0.2, **kw)


def test_width_of_a_smoothed_diagonal():
    """Chord of I > mean(I) across a band of smoothing width w: 2 w sqrt(ln(I_max / mean I)).

    Derivation: a slip dv smoothed by a Gaussian of std w gives I(n) = dv^2/(2 pi w^2) exp(-n^2/w^2);
    its integral across the band is dv^2 / (2 sqrt(pi) w), so mean(I) = L dv^2 / (2 sqrt(pi) w A)
    for a band of length L in a box of area A (ends neglected), and I_max / mean(I) = A / (sqrt(pi) w L).
    """
    lx, ly, w = 1.0, 1.0, 0.02
    doms, _ = diagonal(lx, ly)
    f = _field(doms, lx, ly, n=128, width=w)
    ratio = lx * ly / (math.sqrt(math.pi) * w * math.hypot(lx, ly))
    expected = 2 * w * math.sqrt(math.log(ratio))
    bw = band_width(shear_intensity(f), f.x, f.y, 45.0, 0.15)
    assert bw.width == pytest.approx(expected, rel=0.1)


def test_width_of_a_lattice_uses_both_families():
    lines, alpha = lattice_lines(1.0, 1.0, 3, 2)
    doms = domains_from_lines((1.0, 1.0), lines, [1.0] * len(lines))
    f = _field(doms, 1.0, 1.0, n=128, width=0.01)
    one = band_width(shear_intensity(f), f.x, f.y, alpha, 0.08, mirror=False)
    both = band_width(shear_intensity(f), f.x, f.y, alpha, 0.08)
    assert both.chords.size > 1.5 * one.chords.size
    # lower bound from the closed form at the band's own peak: the chord is at least the FWHM-scale 2 w
    assert 2 * 0.01 < both.width < 0.1


def _reference_dithered(i2, dx, dy, seg, theta, shift):
    """The dithered bilinear test by loops: all points shifted by ``shift`` = (sy, sx) cells."""
    ny, nx = i2.shape
    thr = i2.mean()
    n_s = math.ceil(seg / min(dx, dy)) + 1
    ox, oy = seg * math.cos(theta) / dx, seg * math.sin(theta) / dy

    def bil(py, px):
        fy, fx = math.floor(py), math.floor(px)
        wy, wx = py - fy, px - fx
        g = lambda a, b: i2[min(a, ny - 1), min(b, nx - 1)]  # noqa: E731
        return ((1 - wy) * (1 - wx) * g(fy, fx) + (1 - wy) * wx * g(fy, fx + 1)
                + wy * (1 - wx) * g(fy + 1, fx) + wy * wx * g(fy + 1, fx + 1))

    s = n = 0
    for j in range(ny):
        for i in range(nx):
            pts = [(j + shift[0] + oy * k / (n_s - 1), i + shift[1] + ox * k / (n_s - 1)) for k in range(n_s)]
            if any(p < 0 or math.ceil(p) > m - 1 for pt in pts for p, m in zip(pt, (ny, nx))):
                continue
            if all(bil(*p) > thr for p in pts):
                s += bil(*pts[0]) * bil(*pts[-1])
                n += 1
    return s, n


def test_dithered_bilinear_sums_match_the_definition():
    """Default test (bilinear, random sub-cell shift per angle drawn from default_rng(seed)) vs loops."""
    rng = np.random.default_rng(12)
    i2 = rng.random((13, 16)) ** 3
    dx, dy, seg = 0.1, 0.13, 0.437
    c = accumulate_correlation([i2[None]], dx, dy, seg, step_deg=30.0, normalize=False, seed=5)
    shifts = np.random.default_rng(5).random((c.angles_deg.size, 2))
    for k, a in enumerate(c.angles_deg):
        s, n = _reference_dithered(i2, dx, dy, seg, math.radians(a), shifts[k])
        assert c.sums[0, k] == pytest.approx(s, rel=1e-12, abs=1e-15) and c.counts[0, k] == n


def test_tiles_partition_the_sums():
    """Per-tile block sums add up to the untiled sums (the tiles partition the starting points)."""
    rng = np.random.default_rng(2)
    i3 = rng.random((2, 30, 40)) ** 2
    one = accumulate_correlation([i3], 0.1, 0.1, 0.45, step_deg=15.0, seed=1)
    many = accumulate_correlation([i3], 0.1, 0.1, 0.45, step_deg=15.0, seed=1, tiles=(2, 3))
    assert many.sums.shape[0] == 2 * 6 and many.n_tiles == 6 and many.n_snapshots == 2
    assert np.allclose(many.total_sums, one.total_sums, rtol=1e-12)
    assert np.array_equal(many.total_counts, one.total_counts) and np.array_equal(many.starts.sum(0), one.starts.sum(0))


def test_bootstrap_weights_are_hierarchical():
    """2 samples x 3 snapshots x 4 tiles: each replicate draws 24 blocks in all; each block weighs 1 on average."""
    from sbopt.detection.bootstrap import block_weights
    from sbopt.detection.correlation import CorrelationCurve

    smp, snp, til = np.meshgrid(np.arange(2), np.arange(3), np.arange(4), indexing="ij")
    z = np.zeros((24, 4))
    c = CorrelationCurve(np.arange(4) * 45.0, z, z, z + 1, 1.0, "all", smp.ravel(), snp.ravel(), til.ravel())
    w, levels = block_weights(c, 4000, seed=0)
    assert levels == ("sample", "snapshot", "tile")
    assert np.all(w.sum(axis=1) == 24)
    assert np.allclose(w.mean(axis=0), 1.0, atol=0.12)
