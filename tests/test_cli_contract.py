"""The exit codes and outcomes of the command line (issue 15), one behaviour per test.

Outcomes that are results ("not realizable", "infeasible", "no band found") exit 0 with an
``outcome`` field; bad input exits 2 with one line naming the field; numerical failure on
valid input exits 1 with one line.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sbopt import __version__
from sbopt.cli import main

ROOT = Path(__file__).resolve().parents[1]


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def layout_file(tmp_path, bands, mu=0.3, mu_w=0.0, width=1.0, height=1.0):
    f = tmp_path / "layout.json"
    f.write_text(json.dumps({"scene": {"width": width, "height": height, "mu": mu, "wall_friction": mu_w},
                             "bands": bands}))
    return f


def test_version_and_module(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"sbopt {__version__}"
    p = subprocess.run([sys.executable, "-m", "sbopt", "--version"], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == f"sbopt {__version__}"


@pytest.mark.parametrize("bands, word", [
    ([[[0, 0], [0.5, 0.5]]], "ends inside the box"),
    ([[[0, 0], [1, 0]], [[0, 0], [1, 1]]], "lies along the bottom wall"),
    ([[[0, 0]]], "at least 2 vertices"),
    ([[[0, 0], [2, 1]]], "outside the box"),
    ([[{"wall": "bottom", "at": 0, "free": True}, [1, 1]]], "from the corners"),
    ([[[0, 0], {"wall": "top", "at": 0.5, "free": "no"}, [1, 0]]], "free must be true or false"),
    ([[[0, 0], {"wall": "top", "at": 0.5, "fre": True}, [1, 0]]], "unknown key"),
    ([[["0", "0"], [1, 1]]], "must be a finite number"),
])
def test_optimize_invalid_layouts_exit_2(bands, word, tmp_path, capsys):
    code, out, err = run(["optimize", layout_file(tmp_path, bands)], capsys)
    assert code == 2 and out == "" and word in err and len(err.strip().splitlines()) == 1


def test_evaluate_refuses_string_coordinates(tmp_path, capsys):
    code, _, err = run(["evaluate", layout_file(tmp_path, [[["0", "0"], [1, 1]]])], capsys)
    assert code == 2 and "bands[0][0][0] (x)" in err and "np.float64" not in err


def test_optimize_not_realizable_is_a_result(tmp_path, capsys):
    # bands at atan(0.62 / 0.5) = 51 deg are flatter than phi = atan(5) = 79 deg: no mechanism can slide
    f = layout_file(tmp_path, [[[0, 0], {"wall": "top", "at": 0.3, "free": True}, [1, 0]]], mu=5.0, height=0.62)
    code, out, err = run(["optimize", f], capsys)
    d = json.loads(out)
    assert code == 0 and err == "" and d["outcome"] == "not realizable" and d["realizable"] is False
    assert d["solver"]["stress_ratio_walls"] is None and d["solver"]["dissipation"] is None


def test_optimize_at_is_a_coordinate_in_and_out(tmp_path, capsys):
    # a box 2 wide: 'at' = 1.0 is the middle of the top wall; by the mirror symmetry of the
    # corner-to-corner Lambda the optimum is the midpoint, at = Lx / 2 = 1.0 (fraction 0.5)
    f = layout_file(tmp_path, [[[0, 0], {"wall": "top", "at": 0.7, "free": True}, [2, 0]]], width=2.0, height=1.2)
    code, out, err = run(["optimize", f], capsys)
    d = json.loads(out)
    assert code == 0, err
    assert d["free_vertices"][0]["wall"] == "top" and d["free_vertices"][0]["at"] == pytest.approx(1.0, abs=1e-6)
    assert d["bands"][0][1][0] == pytest.approx(d["free_vertices"][0]["at"], abs=1e-12)


def test_layout_infeasible_is_a_result(capsys):
    # a box 1e-9 high: every band is flatter than phi = atan(0.3), no mechanism can be driven
    code, out, err = run(["layout", "--aspect", "1e-9", "--mu", "0.3", "--nodes", "3", "3"], capsys)
    d = json.loads(out)
    assert code == 0 and err == "" and d["outcome"] == "infeasible" and d["stress_ratio"] is None


def test_detect_no_band_is_a_result(tmp_path, capsys):
    f = tmp_path / "zero.npz"
    x = np.linspace(0, 1, 20)
    np.savez(f, x=x, y=x, vx=np.zeros((20, 20)), vy=np.zeros((20, 20)))
    code, out, _ = run(["detect", f, "--segment", "0.3", "--no-progress"], capsys)
    d = json.loads(out)
    assert code == 0 and d["outcome"] == "no band found" and d["angle_deg"] is None


def test_rank_not_realizable_is_a_result(capsys):
    code, out, _ = run(["rank", "--aspect", "1e-9", "--mu", "0.3", "--max-cells", "1", "--max-reflections", "0",
                        "--no-progress"], capsys)
    assert code == 0 and json.loads(out)["outcome"] == "not realizable"


def test_catalogue_checks_out_before_the_sweep(capsys):
    t0 = time.perf_counter()
    code, out, err = run(["catalogue", ROOT / "models" / "scenes" / "paper-frictional.toml", "--aspect-range", "0.5:3:40",
                          "--out", "/proc/x", "--no-progress"], capsys)
    assert code == 2 and out == "" and "--out /proc/x" in err and time.perf_counter() - t0 < 5.0


@pytest.mark.parametrize("path, word", [("/dev/null", "not a regular file"), ("-", "stdin"),
                                        ("/nonexistent/a.json", "no such file")])
def test_special_paths_are_named(path, word, capsys):
    code, _, err = run(["evaluate", path], capsys)
    assert code == 2 and word in err


def test_deep_json_is_bad_input(tmp_path, capsys):
    f = tmp_path / "deep.json"
    f.write_text("[" * 100000 + "]" * 100000)
    code, _, err = run(["evaluate", f], capsys)
    assert code == 2 and "nested" in err


def test_verbose_logs_caught_failures(tmp_path, capsys):
    f = tmp_path / "x.json"
    f.write_text("{")
    assert main(["evaluate", str(f)]) == 2
    quiet = capsys.readouterr().err.strip().splitlines()
    assert main(["-v", "evaluate", str(f)]) == 2
    loud = capsys.readouterr().err.strip().splitlines()
    assert len(quiet) == 1 and len(loud) > 1 and loud[-1] == quiet[0]


@pytest.mark.parametrize("argv", [["optimize", "x", "--multistart", "-3"], ["catalogue", "x", "--aspect-range", "1",
                                                                             "--out", "o", "--workers", "0"]])
def test_negative_counts_refused(argv, capsys):
    code, _, err = run(argv, capsys)
    assert code == 2 and ("--multistart" in err or "--workers" in err)
