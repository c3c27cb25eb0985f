"""Fitting mu (and mu_w) to stress-ratio data, and the `sbopt fit` command.

Synthetic data are made from the models with known parameters (seeded noise); the truth is
the independent source. The incomplete-X data come from the CasADi solver (a second
method), the fit uses the closed form.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sbopt import theory
from sbopt.errors import InputError
from sbopt.friction.fitting import Measurements, fit, read_measurements
from sbopt.friction import IncompleteXSolver

ROOT = Path(__file__).parents[1]
MU, MU_W = 0.226, 0.12


def frictional_truth(t, mu, mu_w):
    # the frictional curve from the CasADi solver below tan(alpha_MC), the paper's X formula above
    t_mc = math.tan(math.pi / 4 + math.atan(mu) / 2)
    solver = IncompleteXSolver()
    return np.array([solver.solve(x, mu, mu_w).stress_ratio if x < t_mc else 1 + mu * (x * x + 1) / (x - mu) for x in t])


def write_csv(path, t, s, e=None):
    with open(path, "w") as fh:
        fh.write("# synthetic\naspect,stress_ratio" + (",stress_ratio_err" if e is not None else "") + "\n")
        for i in range(len(t)):
            fh.write(f"{float(t[i])!r},{float(s[i])!r}" + (f",{float(e[i])!r}" if e is not None else "") + "\n")
    return path


def sbopt(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.run([sys.executable, "-m", "sbopt", *args], capture_output=True, text=True, cwd=ROOT, env=env)


T_X = np.linspace(0.5, 3.0, 15)
T_F = np.linspace(0.22, 2.5, 16)


def test_noise_free_fits_recover_parameters():
    r = fit(Measurements(T_X, 1 + MU * (T_X**2 + 1) / (T_X - MU)), "x")
    assert r.params["mu"][0] == pytest.approx(MU, rel=1e-10)
    r = fit(Measurements(T_F, frictional_truth(T_F, MU, MU_W)), "incomplete-x")
    assert r.params["mu"][0] == pytest.approx(MU, rel=1e-7)
    assert r.params["mu_w"][0] == pytest.approx(MU_W, rel=1e-7)
    s = (0.3 + math.sqrt(1.09)) ** 2  # the paper's constant for mu = 0.3
    r = fit(Measurements(T_X, np.full(T_X.size, s)), "constant")
    assert r.params["mu"][0] == pytest.approx(0.3, rel=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("with_errors", [True, False])
def test_noisy_x_fit_within_three_sigma(seed, with_errors):
    rng = np.random.default_rng(seed)
    err = np.full(T_X.size, 0.01)
    s = 1 + 0.25 * (T_X**2 + 1) / (T_X - 0.25) + rng.normal(0, err)
    r = fit(Measurements(T_X, s, err if with_errors else None), "x")
    v, se = r.params["mu"]
    assert abs(v - 0.25) < 3 * se and 0 < se < 0.01
    assert r.stderr_from == ("error bars" if with_errors else "residual variance")


@pytest.mark.parametrize("seed", [3, 4])
def test_noisy_incomplete_x_fit_within_three_sigma(seed):
    rng = np.random.default_rng(seed)
    err = np.full(T_F.size, 0.02)
    s = frictional_truth(T_F, MU, MU_W) + rng.normal(0, err)
    r = fit(Measurements(T_F, s, err), "incomplete-x")
    for name, truth in (("mu", MU), ("mu_w", MU_W)):
        v, se = r.params[name]
        assert abs(v - truth) < 3 * se and 0 < se < 0.02
    assert r.residual_kind == "chi2" and r.dof == T_F.size - 2


def test_constant_fit_error_propagation():
    # stderr by propagation: compare with a finite difference of the paper's formula
    rng = np.random.default_rng(7)
    s = 1.54 + rng.normal(0, 0.02, 40)
    r = fit(Measurements(np.linspace(0.3, 3, 40), s), "constant")
    mean, se = s.mean(), s.std(ddof=1) / math.sqrt(40)
    h = 1e-6
    dmu = (math.tan(math.asin((mean + h - 1) / (mean + h + 1))) - math.tan(math.asin((mean - h - 1) / (mean - h + 1)))) / (2 * h)
    assert r.params["mu"][0] == pytest.approx(math.tan(math.asin((mean - 1) / (mean + 1))), rel=1e-12)
    assert r.params["mu"][1] == pytest.approx(abs(dmu) * se, rel=1e-6)


@pytest.mark.parametrize("model", ["constant", "x"])
def test_standard_errors_have_the_right_coverage(model):
    # 300 seeded replicates: the truth lies within 1 stderr in ~68.3 % of them (binomial sd 2.7 %)
    rng = np.random.default_rng(5)
    mu, t, err = 0.25, np.linspace(0.5, 3.0, 12), 0.02
    truth = theory.stress_ratio_min(mu) if model == "constant" else 1 + mu * (t**2 + 1) / (t - mu)
    hits = 0
    for _ in range(300):
        r = fit(Measurements(t, truth + rng.normal(0, err, t.size)), model)
        hits += abs(r.params["mu"][0] - mu) < r.params["mu"][1]
    assert 0.683 - 0.09 < hits / 300 < 0.683 + 0.09


def test_mu_w_undetermined_without_flat_points():
    # all points above the joining aspect (0.787): the curve is the X, mu_w does not enter
    t = np.linspace(0.9, 2.5, 8)
    with pytest.raises(InputError, match="do not determine"):
        fit(Measurements(t, 1 + MU * (t**2 + 1) / (t - MU)), "incomplete-x")


def test_cli_fit_prints_json(tmp_path):
    rng = np.random.default_rng(11)
    err = np.full(T_F.size, 0.02)
    p = write_csv(tmp_path / "d.csv", T_F, frictional_truth(T_F, MU, MU_W) + rng.normal(0, err), err)
    r = sbopt("fit", str(p), "--model", "incomplete-x")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["model"] == "incomplete-x" and set(out["params"]) == {"mu", "mu_w"}
    assert abs(out["params"]["mu_w"]["value"] - MU_W) < 3 * out["params"]["mu_w"]["stderr"]
    assert out["residual"] >= 0 and out["stderr_from"] == "error bars"


@pytest.mark.parametrize(
    "content, needle",
    [
        ("aspect,s\n1,1.5\n", "missing column 'stress_ratio'"),
        ("aspect,stress_ratio\n1,abc\n2,1.6\n", "not a number"),
        ("aspect,stress_ratio\n1,nan\n2,1.6\n", "finite"),
        ("aspect,stress_ratio\n-1,1.5\n2,1.6\n", "aspect must be > 0"),
        ("aspect,stress_ratio\n1,0.5\n2,1.6\n", "stress_ratio must be >= 1"),
        ("aspect,stress_ratio\n1,1.6\n", "too few points"),
        ("aspect,stress_ratio,stress_ratio_err\n1,1.6,0\n2,1.7,0.1\n", "stress_ratio_err"),
    ],
)
def test_cli_bad_input_one_line_exit_2(tmp_path, content, needle):
    p = tmp_path / "bad.csv"
    p.write_text(content)
    r = sbopt("fit", str(p), "--model", "x")
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.strip().splitlines()) == 1 and needle in r.stderr


def test_cli_missing_file_and_bad_model(tmp_path):
    r = sbopt("fit", str(tmp_path / "none.csv"), "--model", "x")
    assert r.returncode == 2 and "no such file" in r.stderr
    r = sbopt("fit", str(tmp_path / "none.csv"), "--model", "y")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_model_data_file_reads_and_fits():
    d = read_measurements(ROOT / "models" / "data" / "synthetic-frictional.csv")
    r = fit(d, "incomplete-x")
    # made by benchmarks/make_fit_data.py from mu = 0.226, mu_w = 0.12 (seeded noise)
    assert abs(r.params["mu"][0] - MU) < 3 * r.params["mu"][1]
    assert abs(r.params["mu_w"][0] - MU_W) < 3 * r.params["mu_w"][1]
