"""Synthetic fields: domains, tangential slips, smoothing and noise."""

import math

import numpy as np
import pytest
from _detection_layouts import diagonal, lattice_lines
from scipy.special import erf

from sbopt.detection.synthetic import SyntheticError, domains_from_lines, sample_particles, synthetic_field


def test_domains_tile_the_box_and_slips_are_tangential():
    lines, _ = lattice_lines(1.5, 1.0, 3, 2)
    doms = domains_from_lines((1.5, 1.0), lines, [0.7] * len(lines))
    assert sum(p.area for p, _ in doms) == pytest.approx(1.5, rel=1e-9)
    for (p, v), (q, w) in ((a, b) for i, a in enumerate(doms) for b in doms[i + 1 :]):
        shared = p.intersection(q)
        if shared.length > 1e-6:  # neighbours across a band: the jump is along the shared edge
            (x0, y0), (x1, y1) = shared.coords[0], shared.coords[-1]
            t = np.array([x1 - x0, y1 - y0]) / math.hypot(x1 - x0, y1 - y0)
            jump = np.subtract(w, v)
            assert abs(jump @ np.array([-t[1], t[0]])) < 1e-9 and abs(jump @ t) == pytest.approx(0.7)


def test_smoothed_profile_is_an_error_function():
    """A jump dv smoothed by a Gaussian of std w is dv Phi(n / w) across the band."""
    doms, _ = diagonal(1.0, 1.0)
    w = 0.03
    f = synthetic_field(doms, (1.0, 1.0), 200, 200, width=w)
    j = i = np.arange(60, 140)
    n = (f.x[i] - f.y[j[::-1]]) / math.sqrt(2)  # signed distance to the diagonal, along an anti-diagonal
    vx = f.vx[0, j[::-1], i]
    expected = -0.5 + 1.0 * 0.5 * (1 + erf(n / (w * math.sqrt(2))))  # from -u_x to +u_x, u_x = 1/2
    assert np.allclose(vx, expected, atol=1e-3)


def test_noise_level_and_seed():
    doms, _ = diagonal(1.0, 1.0)
    clean = synthetic_field(doms, (1, 1), 64, 64, 0.02)
    a = synthetic_field(doms, (1, 1), 64, 64, 0.02, noise=0.1, seed=3, nt=5)
    b = synthetic_field(doms, (1, 1), 64, 64, 0.02, noise=0.1, seed=3, nt=5)
    assert np.array_equal(a.vx, b.vx)
    assert np.std(a.vx - clean.vx) == pytest.approx(0.1, rel=0.02)  # 20480 samples: 0.5 % std error
    c = synthetic_field(doms, (1, 1), 64, 64, 0.02, noise=0.1, seed=3, nt=5, noise_width=0.05)
    assert np.std(c.vx - clean.vx) == pytest.approx(0.1, rel=1e-6)


def test_bad_parameters():
    doms, _ = diagonal(1.0, 1.0)
    with pytest.raises(SyntheticError, match="width"):
        synthetic_field(doms, (1, 1), 16, 16, -0.1)
    with pytest.raises(SyntheticError, match="cover the box"):
        synthetic_field(doms[:1], (1, 1), 16, 16, 0.1)
    with pytest.raises(SyntheticError, match="nx"):
        synthetic_field(doms, (1, 1), 2, 16, 0.1)


def test_sample_particles_interpolates():
    doms, _ = diagonal(1.0, 1.0)
    f = synthetic_field(doms, (1, 1), 32, 32, 0.1)
    p = sample_particles(f, 500, seed=0)
    fr = p.frames[0]
    far = np.abs(fr.x - fr.y) > 0.5  # far from the band: the domain velocities
    lower = far & (fr.x > fr.y)
    assert np.allclose(fr.vx[lower], 0.5, atol=1e-3) and np.allclose(fr.vy[~lower & far], -0.5, atol=1e-3)


@pytest.mark.parametrize("q, r", [(3, 2), (1, 1)])
def test_end_to_end_from_the_core_model(q, r):
    # the core model's evaluation of a lattice (domain polygons and velocities) -> synthetic
    # field -> detector: the angle is the lattice angle atan((q/r) tan beta) (conventions)
    from sbopt.detection.detect import detect
    from sbopt.detection.synthetic import domains_from_evaluation
    from sbopt.evaluate import evaluate
    from sbopt.families import lattice as lattice_family
    from sbopt.scene import Scene

    sc = Scene.from_aspect(0.8, mu=0.2, width=1.5)
    fam = lattice_family(q, r)
    cfg = fam.configuration(fam.theta0, sc.box)
    ev = evaluate(sc, cfg)
    field = synthetic_field(domains_from_evaluation(cfg, ev), (sc.box.width, sc.box.height), 150, 120,
                            width=0.01, noise=0.0, seed=0)
    res = detect(field, segment=0.12, width=False)
    expected = math.degrees(math.atan(q / r * 0.8))
    assert abs(res.angle_deg - expected) < 1.0
