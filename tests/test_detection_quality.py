"""Smoothing, bootstrap error bars, the quality verdict, ensembles, and the command's bad input.

Independent truth: band angles of layouts from the core model in closed form
(atan((q / r) Ly / Lx), docs/conventions), the closed-form noise floor of a
Gaussian derivative (derived in sbopt.detection.smoothing and re-derived below), and
exit codes / stderr of the command line.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sbopt.detection.detect import detect, detect_samples
from sbopt.detection.fields import VelocityField, save_field_npz
from sbopt.detection.quality import peaks
from sbopt.detection.smoothing import default_kernel, noise_intensity, noise_level
from sbopt.detection.synthetic import domains_from_evaluation, synthetic_field

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


def _lattice_3x2(noise, width, seed=0, nt=3):
    """The issue's case: 3x2 lattice in a 1 x 0.8 box, 200 x 160 grid, noise in units of u_y = Ly / 2."""
    from sbopt.evaluate import evaluate
    from sbopt.families import lattice
    from sbopt.scene import Scene

    sc = Scene.from_aspect(0.8, mu=0.2, width=1.0)
    fam = lattice(3, 2)
    cfg = fam.configuration(fam.theta0, sc.box)
    doms = domains_from_evaluation(cfg, evaluate(sc, cfg))
    return synthetic_field(doms, (1.0, 0.8), 200, 160, width=width, noise=noise * 0.4, seed=seed, nt=nt)


TRUE_3x2 = math.degrees(math.atan(1.5 * 0.8))  # atan((q / r) Ly / Lx) = atan(1.2) = 50.19 deg


def test_noise_floor_of_a_gaussian_derivative():
    """E|grad v|^2 of white noise after a Gaussian of s cells: sigma^2 / (2 pi s^4 h^2).

    Re-derivation: d/dx of the smoothed field is white noise correlated with g'(x) g(y), whose
    squared L2 norm is (1 / (4 sqrt(pi) s^3)) (1 / (2 sqrt(pi) s)) / h^2; four components."""
    rng = np.random.default_rng(0)
    h, sigma = 0.01, 0.1
    x = y = np.arange(160) * h
    f = VelocityField(x, y, sigma * rng.standard_normal((3, 160, 160)), sigma * rng.standard_normal((3, 160, 160)))
    from sbopt.detection.intensity import shear_intensity

    for s in (2.0, 3.0):
        i_mean = shear_intensity(f, kernel=s * h)[:, 20:-20, 20:-20].mean()
        assert i_mean == pytest.approx(4 * sigma**2 / (8 * math.pi * s**4 * h * h), rel=0.05)
        assert noise_intensity(sigma, s * h, h) == pytest.approx(sigma**2 / (2 * math.pi * s**4 * h * h))
    assert noise_level(f) == pytest.approx(sigma, rel=0.03)


def test_the_issue_case_is_right_or_flagged():
    """Issue 14: 3x2 lattice, white noise 5 % of the wall speed, 3 snapshots, segment 0.06.

    On main this gave 44.96 +- 0.23 deg (the pixel diagonal). Now: within 1.5 deg of the truth, or
    flagged weak/none; and the 2-sigma bar covers the truth."""
    f = _lattice_3x2(0.05, 0.015)
    r = detect(f, 0.06)
    assert abs(r.angle_deg - TRUE_3x2) <= 1.5 or r.quality in ("weak", "none")
    assert abs(r.angle_deg - TRUE_3x2) <= 2 * r.angle_err_deg
    assert r.kernel.source == "default" and r.kernel.noise == pytest.approx(0.02, rel=0.1)
    js = r.to_json()
    assert js["frames"] == 3 and js["segment"] == 0.06 and js["kernel"] > 0 and js["spacing"] == [0.005, 0.005]


def test_clear_verdict_comes_with_a_covering_bar():
    f = _lattice_3x2(0.0, 0.01, nt=2)
    r = detect(f, 0.1)
    assert r.quality == "clear" and abs(r.angle_deg - TRUE_3x2) <= 2 * r.angle_err_deg < 2.0


def test_ensemble_over_samples():
    samples = [_lattice_3x2(0.05, 0.01, seed=s, nt=1) for s in range(3)]
    r = detect_samples(samples, 0.1, width=False, n_boot=100, step_deg=2.0)
    assert r.curve.n_samples == 3 and len(r.sample_angles_deg) == 3
    assert all(abs(a - TRUE_3x2) < 1.5 for a in r.sample_angles_deg)
    assert abs(r.angle_deg - TRUE_3x2) <= 2 * r.angle_err_deg
    # pooled sums are the sums of the samples' sums (the paper's average over samples x time steps)
    single = [detect(s, 0.1, width=False, n_boot=10, step_deg=2.0).curve for s in samples]
    assert np.allclose(r.curve.folded_sums, sum(c.folded_sums for c in single))
    assert "sample_angles_deg" in r.to_json()


def test_default_kernel_grows_with_the_noise():
    quiet = default_kernel(_lattice_3x2(0.0, 0.01, nt=1), 0.12)
    loud = default_kernel(_lattice_3x2(0.4, 0.01, nt=1), 0.12)
    assert quiet.kernel <= loud.kernel <= 0.12 / 6 + 1e-12


def test_peaks_find_the_runner_up():
    a = np.arange(0.0, 91.0)
    v = 1 + 4 * np.exp(-((a - 30) ** 2) / 20) + 3 * np.exp(-((a - 70) ** 2) / 20)
    p = peaks(a, v)
    assert [q[0] for q in p[:2]] == [30.0, 70.0]
    assert p[1][1] == pytest.approx(3.0, abs=0.01)  # prominence above the col between them (~1)


# --------------------------------------------------------------------------- command line
def _cli(args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.run([sys.executable, "-m", "sbopt.cli", "detect", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=120)


@pytest.fixture(scope="module")
def small_npz(tmp_path_factory):
    path = tmp_path_factory.mktemp("q") / "f.npz"
    save_field_npz(path, _lattice_3x2(0.05, 0.01, nt=1))
    return path


def _bad_grid(tmp_path, x, name):
    p = tmp_path / name
    np.savez(p, x=x, y=np.arange(5.0), vx=np.zeros((5, x.size)), vy=np.zeros((5, x.size)))
    return p


@pytest.mark.parametrize("case, word", [
    ("segment0", "--segment must be a finite number > 0"),
    ("segment_long", "shorter than the grid span"),
    ("kernel_big", "--kernel must be"),
    ("nonmono", "field.x must be strictly increasing"),
    ("onepoint", "field.x must have at least 3 grid points"),
    ("truncated", "frame 3 (timestep 470000): truncated frame"),
    ("spacing_memory", "--kernel/--spacing: the estimated memory"),
    ("types", "--types must be comma-separated integers"),
])
def test_bad_input_is_exit_2_and_one_line(case, word, small_npz, tmp_path, capsys):
    excerpt = str(DATA / "lammps_excerpt.dump")
    if case == "truncated":
        lines = (DATA / "lammps_excerpt.dump").read_text().splitlines()
        (tmp_path / "cut.dump").write_text("\n".join(lines[:-100]) + "\n")
    args = {
        "segment0": [str(small_npz), "--segment", "0"],
        "segment_long": [str(small_npz), "--segment", "5"],
        "kernel_big": [str(small_npz), "--segment", "0.1", "--kernel", "0.3"],
        "nonmono": [str(_bad_grid(tmp_path, np.array([0.0, 2.0, 1.0, 3.0]), "m.npz")), "--segment", "1.5"],
        "onepoint": [str(_bad_grid(tmp_path, np.array([0.0]), "o.npz")), "--segment", "1.5"],
        "truncated": [str(tmp_path / "cut.dump"), "--segment", "6", "--kernel", "1.5"],
        "spacing_memory": [excerpt, "--segment", "6", "--kernel", "1.5", "--spacing", "1e-5"],
        "types": [excerpt, "--segment", "6", "--types", "walls"],
    }[case]
    from sbopt.cli import main

    capsys.readouterr()
    code = main(["detect", *args])  # main returns the exit code (sbopt.cli.app)
    out, err = capsys.readouterr()
    assert code == 2 and out == "", err
    assert len(err.strip().splitlines()) == 1 and word in err, err
    assert list(tmp_path.glob("*.png")) == []


@pytest.mark.slow
def test_cli_ensemble_and_formats(tmp_path):
    lig = str(DATA / "liggghts_excerpt.dump.gz")
    p = _cli([str(DATA / "lammps_excerpt.dump"), lig, "--segment", "6", "--kernel", "1.5", "--types", "1",
              "--bootstrap", "20"], tmp_path)
    assert p.returncode == 2 and "--types needs a 'type' column" in p.stderr  # the LAMMPS excerpt has none
    one = _cli([str(DATA / "lammps_excerpt.dump"), "--segment", "6", "--kernel", "1.5", "--bootstrap", "20"],
               tmp_path)
    two = _cli([lig, "--segment", "6", "--kernel", "1.5", "--types", "1", "--bootstrap", "20"], tmp_path)
    assert one.returncode == 0 and two.returncode == 0 and one.stderr == "" and two.stderr == ""
    a, b = json.loads(one.stdout), json.loads(two.stdout)
    assert a["angle_deg"] == b["angle_deg"] and a["frames"] == 3  # walls dropped: the same particles
    ens = _cli([str(DATA / "lammps_excerpt.dump"), str(DATA / "yade_excerpt.txt"), "--segment", "6",
                "--kernel", "1.5", "--bootstrap", "20"], tmp_path)
    assert ens.returncode == 0 and ens.stderr == "", ens.stderr
    e = json.loads(ens.stdout)
    assert e["samples"] == 2 and e["frames"] == 4 and len(e["sample_angles_deg"]) == 2
    assert list(tmp_path.iterdir()) == []  # nothing written without --out


def test_cli_in_process_echoes_parameters_and_keeps_stderr_empty(small_npz, tmp_path, capsys, monkeypatch):
    from sbopt.cli import main

    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    assert main(["detect", str(small_npz), "--segment", "0.1", "--kernel", "0.01", "--bootstrap", "20"]) == 0
    out, err = capsys.readouterr()
    js = json.loads(out)
    assert err == "" and js["kernel"] == 0.01 and js["kernel_source"] == "user" and js["segment"] == 0.1
    assert js["quality"] in ("clear", "weak", "none", "multiple") and abs(js["angle_deg"] - TRUE_3x2) < 1.5
    assert main(["detect", str(DATA / "lammps_excerpt.dump"), "--segment", "6", "--kernel", "1.5",
                 "--snapshots", "1:3", "--bootstrap", "20", "--no-progress"]) == 0
    out, err = capsys.readouterr()
    js = json.loads(out)
    assert err == "" and js["frames"] == 2 and js["kernel_source"] == "coarse graining"
    assert js["spacing"] is not None and list(tmp_path.iterdir()) == []


def test_two_band_directions_are_multiple():
    """Two families of bands at 30 and 65 deg (lines put in by hand): the verdict names both."""
    from sbopt.detection.synthetic import domains_from_lines

    def line(x0, y0, a):
        return (x0, y0), (x0 + math.cos(math.radians(a)), y0 + math.sin(math.radians(a)))

    lines = [line(0, 0.15, 30), line(0.35, 0, 65), line(0, 0.55, 30), line(0.65, 0, 65)]
    f = synthetic_field(domains_from_lines((1, 1), lines, [1.0] * 4), (1, 1), 128, 128, width=0.01, nt=2)
    r = detect(f, 0.15, n_boot=100, width=False)
    assert r.quality == "multiple"
    found = sorted([r.angle_deg, r.verdict.runner_up_deg])
    assert found == pytest.approx([30.0, 65.0], abs=1.0)
