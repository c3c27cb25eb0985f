"""The detect command, through run(args) and through a subprocess with a tiny argparse harness."""

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _detection_layouts import diagonal

from sbopt.cli.detect import add_parser, run
from sbopt.detection.fields import save_field_npz
from sbopt.detection.synthetic import synthetic_field
from sbopt.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
EXCERPT = ROOT / "tests" / "data" / "lammps_excerpt.dump"
KEYS = {"outcome", "angle_deg", "angle_err_deg", "width", "n_points", "quality", "kernel", "segment", "spacing",
        "frames"}
HARNESS = """
import argparse, json, sys
from sbopt.cli.detect import add_parser
from sbopt.errors import InputError
ap = argparse.ArgumentParser(prog="sbopt"); add_parser(ap.add_subparsers())
a = ap.parse_args(sys.argv[1:])
try:
    print(json.dumps(a.func(a)))
except InputError as exc:
    print(f"sbopt: error: {exc}", file=sys.stderr); sys.exit(2)
"""


def _parse(argv):
    ap = argparse.ArgumentParser()
    add_parser(ap.add_subparsers())
    return ap.parse_args(argv)


@pytest.fixture(scope="module")
def diag_npz(tmp_path_factory):
    doms, expected = diagonal(2.0, 1.0)
    path = tmp_path_factory.mktemp("d") / "diag.npz"
    save_field_npz(path, synthetic_field(doms, (2.0, 1.0), 96, 48, 0.03, 0.0, seed=0, nt=2))
    return path, expected


def test_run_on_a_grid(diag_npz, tmp_path):
    path, expected = diag_npz
    out = run(_parse(["detect", str(path), "--segment", "0.25", "--out", str(tmp_path)]))
    assert KEYS | {"figures"} <= set(out)
    assert out["angle_deg"] == pytest.approx(expected, abs=0.5)
    json.dumps(out)
    for name in ("diag_intensity.png", "diag_correlation.png"):
        assert (tmp_path / name).stat().st_size > 1000
        assert str(tmp_path / name) in out["figures"]


def test_no_figures_without_out(diag_npz, tmp_path, monkeypatch):
    # figures only when asked for: nothing is written to the working directory
    path, _ = diag_npz
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)
    out = run(_parse(["detect", str(path), "--segment", "0.25"]))
    assert KEYS <= set(out) and "figures" not in out and list(work.iterdir()) == []


def test_run_on_lammps_excerpt(tmp_path):
    out = run(_parse(["detect", str(EXCERPT), "--segment", "6", "--kernel", "1.5"]))
    assert KEYS <= set(out) and 0 <= out["angle_deg"] <= 90 and out["n_points"] > 0


@pytest.mark.parametrize("argv, word", [
    # --segment <= 0 is refused by the flag itself (test_segment_and_kernel_out_of_range_...)
    (["--segment", "5"], "shorter than"),
    (["--segment", "0.25", "--snapshots", "5:9"], "empty"),
    (["--segment", "0.25", "--step", "7"], "step_deg"),
])
def test_bad_input_raises_input_error(diag_npz, tmp_path, argv, word):
    path, _ = diag_npz
    with pytest.raises(InputError, match=word):
        run(_parse(["detect", str(path), "--no-figures", *argv]))


def test_missing_file():
    with pytest.raises(InputError, match="no such file"):
        run(_parse(["detect", "/nonexistent/x.npz", "--segment", "1"]))


def _sub(args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    return subprocess.run([sys.executable, "-c", HARNESS, "detect", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=120)


def test_subprocess_json_and_errors(diag_npz, tmp_path):
    path, expected = diag_npz
    p = _sub([str(path), "--segment", "0.25", "--out", str(tmp_path)], tmp_path)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["angle_deg"] == pytest.approx(expected, abs=0.5)
    bad = tmp_path / "bad.npz"
    vx = np.zeros((4, 5))
    vx[1, 1] = np.nan
    np.savez(bad, x=np.arange(5.0), y=np.arange(4.0), vx=vx, vy=np.zeros((4, 5)))
    p = _sub([str(bad), "--segment", "2"], tmp_path)
    assert p.returncode == 2 and p.stdout == ""
    assert len(p.stderr.strip().splitlines()) == 1 and "field.vx must be finite" in p.stderr


def test_segment_and_kernel_out_of_range_on_a_streamed_dump_exit_2(capsys):
    """Regression: a LAMMPS dump (streamed) with --segment 0 ended in a ZeroDivisionError (exit 1); the
    range is now checked with the flags: exit 2, one line naming the flag, nothing on stdout."""
    from pathlib import Path

    from derivations import cli_run

    dump = str(Path(__file__).parent / "data" / "lammps_excerpt.dump")
    for argv in (["--segment", "0"], ["--segment", "-1"], ["--segment", "6", "--kernel", "-1"]):
        code, out, err = cli_run(capsys, "detect", dump, *argv)
        assert code == 2 and out == "" and len(err.strip().splitlines()) == 1, argv
        assert argv[-2] in err
