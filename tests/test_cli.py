"""The command line: JSON on stdout; bad input is one line on stderr and exit code 2."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sbopt import theory
from sbopt.cli import main

ROOT = Path(__file__).parents[1]


def sbopt(*args, cwd=ROOT):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.run([sys.executable, "-m", "sbopt", *args], capture_output=True, text=True, cwd=cwd, env=env)


def test_theory_mu(capsys):
    assert main(["theory", "--mu", "0.3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["alpha_mc_deg"] == pytest.approx(45 + math.degrees(math.atan(0.3)) / 2)
    assert out["stress_ratio"] == pytest.approx((0.3 + math.sqrt(1.09)) ** 2)


def test_theory_stress_ratio(capsys):
    main(["theory", "--stress-ratio", "1.54"])
    out = json.loads(capsys.readouterr().out)
    assert out["mu"] == pytest.approx(math.tan(math.asin(0.54 / 2.54)))
    assert out["stress_ratio"] == pytest.approx(1.54)


def test_evaluate_model_file_is_clean_json():
    # the diagonal at tan(beta) = tan(alpha_MC) of the paper's frictionless mu: s = 1.54
    r = sbopt("evaluate", "models/configurations/diagonal.json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["stress_ratio"] == pytest.approx(1.54, rel=1e-6)
    assert out["stress_ratio_energy"] == pytest.approx(out["stress_ratio"], rel=1e-9)
    for key in ("admissible", "realizable", "dissipation", "domains", "segments", "kinematic_dof"):
        assert key in out
    assert len(out["domains"]) == 2 and len(out["segments"]) == 1
    assert out["segments"][0]["angle_deg"] == pytest.approx(math.degrees(theory.alpha_mc(out["scene"]["mu"])))


def test_evaluate_defaults(tmp_path):
    p = tmp_path / "c.json"
    p.write_text(json.dumps({"scene": {"width": 1, "height": 1.5, "mu": 0.2}, "bands": [[[0, 0], [1, 1.5]]]}))
    r = sbopt("evaluate", str(p))
    out = json.loads(r.stdout)
    assert out["scene"]["wall_friction"] == 0 and out["scene"]["sigma_xx"] == 1 and out["scene"]["strain_rate"] == 1
    assert out["dissipation"] == pytest.approx(theory.diagonal_dissipation(math.atan(1.5), 0.2))


@pytest.mark.parametrize(
    "content, needle",
    [
        (None, "no such file"),
        ("{bad json", "not valid JSON"),
        (json.dumps({"bands": []}), "missing field 'scene'"),
        (json.dumps({"scene": {"width": 1, "height": 1, "mu": 0.2}}), "missing field 'bands'"),
        (json.dumps({"scene": {"width": -1, "height": 1, "mu": 0.2}, "bands": [[[0, 0], [1, 1]]]}), "scene.width"),
        (json.dumps({"scene": {"width": 1, "height": 1, "mu": 0.2}, "bands": [[[0, 0], [0.5, 0.5]]]}), "ends inside"),
        (json.dumps({"scene": {"width": 1, "height": 1}, "bands": []}), "scene.mu"),
        (json.dumps([1, 2]), "expected an object"),
    ],
)
def test_evaluate_bad_input(tmp_path, content, needle):
    p = tmp_path / "in.json"
    if content is not None:
        p.write_text(content)
    r = sbopt("evaluate", str(p))
    assert r.returncode == 2
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "args",
    [["theory"], ["theory", "--mu", "abc"], ["theory", "--mu", "-1"], ["theory", "--stress-ratio", "0.5"],
     ["theory", "--mu", "nan"], ["nosuchcommand"], []],
)
def test_theory_bad_input(args):
    r = sbopt(*args)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_numerical_failure_is_one_line_exit_1(monkeypatch, capsys):
    # a RuntimeError from the numerics (valid input) is reported in one line with exit code 1
    import sbopt.cli
    import sbopt.cli.theory

    def boom(args):
        raise RuntimeError("more than 4096 slip-sign patterns")

    monkeypatch.setattr(sbopt.cli.theory, "run", boom)
    parser_args = ["theory", "--mu", "0.3"]
    assert sbopt.cli.main(parser_args) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "4096" in err[0]
