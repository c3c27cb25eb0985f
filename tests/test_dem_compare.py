"""``sbopt compare`` on a user's files and on run directories, without LAMMPS.

Data: ``tests/data/dem_walls_excerpt.txt`` (every 10th stage-3 row of the project's real
LAMMPS biaxial run, 2000 discs, frictionless walls) and ``tests/data/lammps_excerpt.dump``
(three frames of the same run, one corner of the sample). The numbers asserted come from
closed forms (mu and alpha_MC of s), from the rule recomputed here with numpy on the
reported window, or from identities (the theory's s for frictionless walls is the
Mohr-Coulomb ``s = (mu + sqrt(1 + mu^2))^2``).
"""

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from derivations import cli_run


DATA = Path(__file__).parent / "data"
WALLS = DATA / "dem_walls_excerpt.txt"
DUMP = DATA / "lammps_excerpt.dump"
FAST = ("--max-cells", "2", "--max-reflections", "1")
COLS = "strain=eps_yy,sxx=sxx,syy=syy,step=step,xl=xl,xh=xh,yl=yl,yh=yh"


run = cli_run


def test_user_files_json_contract_and_numbers(capsys):
    code, out, err = run(capsys, "compare", "--walls", str(WALLS), "--columns", COLS, "--no-detection", *FAST)
    assert code == 0, err
    r = json.loads(out)
    assert len(r["runs"]) == 1
    for key in ("stress_ratio", "mu", "alpha_mc_deg", "angle_deg"):
        assert set(r[key]) == {"value", "stderr"}
    assert "window" in r and "prediction" in r
    # the rule, recomputed here: mean of the 0.5 %-strain block means inside the reported window
    t = np.loadtxt(WALLS)
    eps, s = np.abs(t[:, 3]), t[:, 10] / t[:, 9]
    a, b = r["runs"][0]["window"]["rows"]
    k = np.floor((eps - eps[0]) / 0.005 + 1e-9).astype(int)
    blocks = [s[a:b][k[a:b] == j].mean() for j in np.unique(k[a:b])]
    assert r["stress_ratio"]["value"] == pytest.approx(np.mean(blocks), rel=1e-12)
    assert r["stress_ratio"]["stderr"] >= np.std(blocks, ddof=1) / math.sqrt(len(blocks)) * (1 - 1e-12)
    # the window starts after the peak block (the largest block mean of the whole stage)
    kall = [s[k == j].mean() for j in range(int(k.max()))]
    assert eps[a] >= 0.005 * (int(np.argmax(kall)))
    # closed forms
    sv = r["stress_ratio"]["value"]
    mu = math.tan(math.asin((sv - 1) / (sv + 1)))
    assert r["mu"]["value"] == pytest.approx(mu, rel=1e-12)
    assert r["alpha_mc_deg"]["value"] == pytest.approx(45 + math.degrees(math.atan(mu)) / 2, rel=1e-12)
    # the theory, frictionless walls: the optimum reaches (from above, finite lattices) the Mohr-Coulomb s
    p = r["prediction"]
    assert p["scene"]["wall_friction"] == 0.0
    assert p["stress_ratio"] >= (mu + math.sqrt(1 + mu * mu)) ** 2 * (1 - 1e-6)
    # the aspect is the mean box aspect over the window
    box = t[a:b, 5:9]
    assert r["runs"][0]["aspect"] == pytest.approx(np.mean((box[:, 3] - box[:, 2]) / (box[:, 1] - box[:, 0])))


def test_columns_by_index_equal_columns_by_name(capsys):
    _, out1, _ = run(capsys, "compare", "--walls", str(WALLS), "--columns", "strain=eps_yy,sxx=sxx,syy=syy",
                     "--no-detection", *FAST, "--aspect", "1")
    _, out2, _ = run(capsys, "compare", "--walls", str(WALLS), "--columns", "strain=4,sxx=10,syy=11",
                     "--no-detection", *FAST, "--aspect", "1")
    assert json.loads(out1)["stress_ratio"] == json.loads(out2)["stress_ratio"]


def test_summary_table(capsys):
    code, out, err = run(capsys, "compare", "--walls", str(WALLS), "--columns", COLS, "--no-detection", *FAST, "--summary")
    assert code == 0, err
    assert "pooled" in out and "prediction" in out and not out.lstrip().startswith("{")


@pytest.mark.parametrize("cols, needle", [
    ("strain=eps_yy,sxx=sxx", "missing syy"),
    ("strain=eps,sxx=sxx,syy=syy", "strain=eps: no such column"),
    ("strain=4,sxx=10,syy=99", "index out of range 1..14"),
    ("strain=4,sxx=10,syy=11,foo=3", "unknown key 'foo'"),
    ("strain=4,sxx=10,syy=11,xl=6", "xl, xh, yl, yh"),
    ("strain=4,sxx=12,syy=11", "sxx (12) must be > 0"),  # a contact-count column is not a stress... when 0
])
def test_column_mapping_that_does_not_fit(capsys, cols, needle, tmp_path):
    walls = WALLS
    if "sxx=12" in cols:  # make the ncont_x column 0 on one row: sxx <= 0 must be refused
        lines = WALLS.read_text().splitlines()
        f = lines[5].split()
        f[11] = "0"
        lines[5] = " ".join(f)
        walls = tmp_path / "w.txt"
        walls.write_text("\n".join(lines) + "\n")
    code, out, err = run(capsys, "compare", "--walls", str(walls), "--columns", cols, "--no-detection", *FAST)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and needle in err, err


def test_truncated_and_missing_user_files(capsys, tmp_path):
    lines = WALLS.read_text().splitlines()
    bad = tmp_path / "w.txt"
    bad.write_text("\n".join(lines[:-1] + [" ".join(lines[-1].split()[:5])]) + "\n")  # last row cut
    code, out, err = run(capsys, "compare", "--walls", str(bad), "--columns", COLS)
    assert code == 2 and out == "" and "truncated" in err and err.count("\n") == 1
    code, out, err = run(capsys, "compare", "--walls", str(tmp_path / "none.txt"), "--columns", COLS)
    assert code == 2 and "no such file" in err
    code, out, err = run(capsys, "compare", "--walls", str(WALLS), "--columns", COLS, "--dump", str(tmp_path / "x"))
    assert code == 2 and "--dump" in err


def test_too_short_is_a_numerical_failure(capsys, tmp_path):
    lines = WALLS.read_text().splitlines()
    short = tmp_path / "w.txt"
    short.write_text("\n".join(lines[:60]) + "\n")  # 1.5 % strain: 2 blocks
    code, out, err = run(capsys, "compare", "--walls", str(short), "--columns", COLS, "--no-detection", *FAST)
    assert code == 1 and out == "" and err.startswith("sbopt: failed:") and err.count("\n") == 1


def make_run_dir(path: Path) -> Path:
    """A run directory in the layout of sbopt simulate, from the real-data excerpts."""
    path.mkdir()
    shutil.copy(WALLS, path / "walls.txt")
    shutil.copy(DUMP, path / "dump.txt")
    (path / "inputs.json").write_text(json.dumps({"parameters": {"aspect": 1.0, "particles": 2000, "seed": 0,
                                                                 "mu_micro": 0.3, "wall_friction_micro": 0.0}}))
    rows = sum(1 for ln in WALLS.read_text().splitlines() if ln.strip() and not ln.startswith("#"))
    (path / "run.json").write_text(json.dumps({"status": "complete", "rows": rows, "frames": 3}))
    return path


def test_run_directory(capsys, tmp_path):
    d = make_run_dir(tmp_path / "run")
    code, out, err = run(capsys, "compare", str(d), "--no-detection", *FAST)
    assert code == 0, err
    direct = run(capsys, "compare", "--walls", str(WALLS), "--columns", COLS, "--no-detection", *FAST)[1]
    assert json.loads(out)["stress_ratio"] == json.loads(direct)["stress_ratio"]


def test_two_runs_pool_by_inverse_variance(capsys, tmp_path):
    d1 = make_run_dir(tmp_path / "r1")
    code, out, err = run(capsys, "compare", str(d1), str(d1), "--no-detection", *FAST)
    assert code == 0, err
    r = json.loads(out)
    one = r["runs"][0]["stress_ratio"]
    # the same run twice: the weighted mean is the value, its error the error / sqrt(2), chi^2 = 0
    assert r["stress_ratio"]["value"] == pytest.approx(one["value"])
    assert r["stress_ratio"]["stderr"] == pytest.approx(one["stderr"] / math.sqrt(2))
    assert r["constant_stress_ratio"]["chi2"] == pytest.approx(0.0, abs=1e-20)


@pytest.mark.parametrize("damage, needle", [
    ("no_run_json", "missing run.json (the run did not finish)"),
    ("no_dump", "missing dump.txt"),
    ("short_walls", "truncated"),
    ("short_dump", "frames, run.json records 3"),
    ("bad_json", "not valid JSON"),
])
def test_broken_run_directory(capsys, tmp_path, damage, needle):
    d = make_run_dir(tmp_path / "run")
    if damage == "no_run_json":
        (d / "run.json").unlink()
    elif damage == "no_dump":
        (d / "dump.txt").unlink()
    elif damage == "short_walls":
        lines = (d / "walls.txt").read_text().splitlines()
        (d / "walls.txt").write_text("\n".join(lines[:-50]) + "\n")
    elif damage == "short_dump":
        text = (d / "dump.txt").read_text()
        (d / "dump.txt").write_text(text[: text.rindex("ITEM: TIMESTEP")])
    elif damage == "bad_json":
        (d / "run.json").write_text('{"status": "comp')
    code, out, err = run(capsys, "compare", str(d))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert needle in err, err
    assert "Traceback" not in err


def test_no_input(capsys):
    code, out, err = run(capsys, "compare")
    assert code == 2 and "give run directories" in err
