"""Families and generators: symbolic geometry = numeric geometry, symmetry deduplication."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from sbopt import theory
from sbopt.families import diagonal, lattice, path_family, reflecting_paths, x_pattern
from sbopt.families.custom import free_vertex_family
from sbopt.geometry import geometry
from sbopt.scene import Box

ROOT = Path(__file__).parents[1]


def test_smallest_reflecting_paths_by_hand():
    # Up to one reflection, up to the symmetries of the box: the diagonal; from a corner to the
    # far wall and back to the neighbouring corner: BL-T-BR (reflect at the top) and BL-R-TL
    # (reflect at the right wall). Nothing else (leaving a corner along a wall is not a band).
    names = sorted(f.name for f in reflecting_paths(1))
    assert names == sorted(["path BL-TR", "path BL-T-BR", "path BL-R-TL"])
    closed = [f for f in reflecting_paths(4) if "closed" in f.name]
    assert "path B-R-T-L (closed)" in [f.name for f in closed]  # the elementary cell


def test_generator_has_no_mirror_duplicates():
    fams = list(reflecting_paths(3))
    keys = [f.configuration(f.theta0, Box(1.0, 0.7)).canonical_key() for f in fams if _valid(f)]
    names = [f.name for f in fams]
    assert len(set(names)) == len(names)
    # a path and its mirror image give the same symmetric key; the generator yields one of them
    assert "path BR-T-BL" not in names and "path BL-T-BR" in names
    assert len(keys) >= 3


def _valid(f):
    try:
        f.configuration(f.theta0, Box(1.0, 0.7))
        return True
    except ValueError:
        return False


@pytest.mark.parametrize("fam", [lattice(3, 2), lattice(2, 2), path_family(("top", "bottom"), "BL", "TR"),
                                 path_family(("bottom", "right", "top", "left")), x_pattern(), diagonal(False)])
def test_symbolic_geometry_equals_numeric(fam):
    # second method: the CasADi geometry evaluated at theta equals the arrangement's geometry
    box = Box(1.3, 0.8)
    rng = np.random.default_rng(0)
    th = fam.random_theta(rng) if fam.n_params else np.zeros(0)
    cfg = fam.configuration(th, box)
    sym = ca.SX.sym("t", fam.n_params)
    geo = geometry(cfg, fam.build([sym[i] for i in range(fam.n_params)], 1.3, 0.8), 1.3, 0.8)
    f = ca.Function("g", [sym], [ca.vertcat(*[c for n in geo.normals for c in n]), ca.vertcat(*geo.contact_lengths)])
    n, cl = (np.asarray(v).ravel() for v in f(th))
    assert n == pytest.approx(cfg.normals.ravel(), abs=1e-12)
    assert cl == pytest.approx(cfg.contact_lengths, abs=1e-12)


def test_invalid_families():
    with pytest.raises(ValueError, match="same wall"):
        path_family(("top", "top"), "BL", "BR")
    with pytest.raises(ValueError, match="along a wall"):
        path_family(("bottom",), "BL", "TR")
    with pytest.raises(ValueError):
        lattice(0, 2)
    with pytest.raises(ValueError):
        list(reflecting_paths(-1))


def test_free_vertex_family_errors():
    from sbopt.configuration import ConfigurationError

    with pytest.raises(ConfigurationError, match="'wall'"):
        free_vertex_family([[(0, 0), {"wall": "middle", "at": 0.3, "free": True}, (1, 0)]], Box(1, 1))
    with pytest.raises(ConfigurationError, match=r"bands\[0\]\[1\]\.at"):
        free_vertex_family([[(0, 0), {"wall": "top", "at": 3.0, "free": True}, (1, 0)]], Box(1, 1))


def test_optimize_cli_finds_midpoint():
    # models/configurations/lambda-free.json: tan(beta) = tan(alpha_MC)/2 for the paper's mu
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    r = subprocess.run([sys.executable, "-m", "sbopt", "optimize", "models/configurations/lambda-free.json"],
                       capture_output=True, text=True, cwd=ROOT, env=env)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    mu = out["scene"]["mu"]
    assert out["bands"][0][1][0] == pytest.approx(0.5, abs=1e-9)
    for s in out["segments"]:
        assert s["angle_deg"] == pytest.approx(math.degrees(theory.alpha_mc(mu)), abs=1e-6)
    assert out["stress_ratio"] == pytest.approx(theory.stress_ratio_min(mu), rel=1e-9)
    assert out["solver"]["nlp"]["variables"] > 0 and out["solver"]["success"]


def test_optimize_cli_symmetric_start_and_bad_symmetry_mode(tmp_path):
    # the Lambda of models/configurations/lambda-free.json started at the midpoint: the detected
    # mirror symmetry fixes the vertex; the stress ratio must still be the paper's s_min(mu)
    data = json.loads((ROOT / "models/configurations/lambda-free.json").read_text())
    data["bands"][0][1]["at"] = 0.5
    f = tmp_path / "sym.json"
    f.write_text(json.dumps(data))
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    r = subprocess.run([sys.executable, "-m", "sbopt", "optimize", str(f)], capture_output=True, text=True,
                       cwd=ROOT, env=env)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["solver"]["symmetry"] == {"transforms": ["mirror_x"], "check": "stable"}
    assert out["stress_ratio"] == pytest.approx(theory.stress_ratio_min(data["scene"]["mu"]), rel=1e-9)
    r = subprocess.run([sys.executable, "-m", "sbopt", "optimize", str(f), "--symmetry", "yes"],
                       capture_output=True, text=True, cwd=ROOT, env=env)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--symmetry" in r.stderr
