"""The evaluator on boxes 1e150 and 1e-150 wide, against the same layout on a unit box (issue 15).

Source: an identity. Scaling the box and every vertex by k (strain rate and sigma_xx fixed) scales
lengths, centroids, velocities and forces by k and areas by k^2, and leaves the dimensionless
results unchanged: ``e``, the stress ratio, the band angles, the slip signs. The comparison runs
through ``sbopt evaluate`` in-process, so the JSON a user reads is what is checked.
"""

from __future__ import annotations

import json
import math

import pytest

from layouts import diagonal, lattice, x_pattern
from sbopt.cli import main
from sbopt.scene import Box, SceneError

LAYOUTS = {
    "diagonal": (lambda a, b: diagonal(a, b), 0.0),
    "X, frictional walls": (x_pattern, 0.2),
    "2x2 lattice": (lambda a, b: lattice(a, b, 2, 2), 0.0),
}
#: k (the height is 1.2 k)
SCALES = [1e150, 1e-150, 2.7e150, 3.1e-151]  # the last two: at the ends of LENGTH_RANGE


def _evaluate(tmp_path, k, make, mu_w, capsys) -> dict:
    w, h = 1.0 * k, 1.2 * k
    f = tmp_path / f"layout-{k:g}.json"
    f.write_text(json.dumps({"scene": {"width": w, "height": h, "mu": 0.3, "wall_friction": mu_w},
                             "bands": [[list(p) for p in band] for band in make(w, h)]}))
    code = main(["evaluate", str(f)])
    out, err = capsys.readouterr()
    assert code == 0 and err == "", err
    return json.loads(out)


def _close(a, b, rel=1e-12):
    return math.isclose(a, b, rel_tol=rel)


def _scaled(xk, x1, k, rel=1e-12):
    """``xk == k x1`` to ``rel`` of the unit box's scale (its diagonal, its velocities and forces are
    about 1): an absolute tolerance, so that round-off zeros compare too."""
    return abs(xk - k * x1) <= rel * k


@pytest.mark.parametrize("name", list(LAYOUTS))
@pytest.mark.parametrize("k", SCALES)
def test_scaled_box_gives_the_unit_box_results_scaled(name, k, tmp_path, capsys):
    make, mu_w = LAYOUTS[name]
    one = _evaluate(tmp_path, 1.0, make, mu_w, capsys)
    big = _evaluate(tmp_path, k, make, mu_w, capsys)
    assert big["outcome"] == one["outcome"] == "ok"
    for key in ("dissipation", "stress_ratio", "stress_ratio_energy", "sigma_yy"):  # dimensionless, or a stress
        assert _close(big[key], one[key]), key
    assert len(big["domains"]) == len(one["domains"]) and len(big["segments"]) == len(one["segments"])
    for d1, dk in zip(one["domains"], big["domains"]):
        assert dk["contacts"].keys() == d1["contacts"].keys()
        assert all(_scaled(ck, c1, k) for c1, ck in zip(d1["centroid"], dk["centroid"]))  # linear
        assert _scaled(dk["area"] / k, d1["area"], k)  # k^2
        assert all(_scaled(vk, v1, k, rel=1e-9) for v1, vk in zip(d1["velocity"], dk["velocity"]))
    for s1, sk in zip(one["segments"], big["segments"]):
        assert math.isclose(sk["angle_deg"], s1["angle_deg"], abs_tol=1e-10)  # invariant
        assert _scaled(sk["length"], s1["length"], k)
        assert all(_scaled(pk, p1, k) for p1, pk in zip(s1["p"] + s1["q"], sk["p"] + sk["q"]))
        assert _scaled(sk["normal_force"], s1["normal_force"], k, rel=1e-9)  # sigma_xx times a length


def test_centroid_is_not_flushed_to_zero(tmp_path, capsys):
    # at 1e-150 the products of coordinates (1e-300 * 1e-150) underflow: the centroid used to be (-0, -0)
    d = _evaluate(tmp_path, 1e-150, *LAYOUTS["diagonal"], capsys)
    # the triangle below the rising diagonal of [0, 1e-150] x [0, 1.2e-150]: centroid (2/3, 1/3) of the sides
    below = [dom for dom in d["domains"] if "bottom" in dom["contacts"]][0]
    assert _close(below["centroid"][0], 2e-150 / 3) and _close(below["centroid"][1], 0.4e-150)


@pytest.mark.parametrize("w, h", [(4e150, 1.0), (1.0, 4e150), (2e-151, 1.0), (1e-200, 1e-120), (1e300, 1e10)])
def test_box_sides_beyond_the_length_range_are_refused(w, h):
    # 2^500 = 3.27e150 and 2^-500 = 3.05e-151: products of two lengths stay within 2^-1000 and 2^1001
    with pytest.raises(SceneError, match="must lie within 3.05e-151 and 3.27e\\+150"):
        Box(w, h)
    Box(3.2e150, 3.2e150)
    Box(3.1e-151, 3.1e-151)
