"""``sbopt simulate`` end to end on ~100 discs (skipped without LAMMPS), and its bad-input errors.

Numbers asserted come from the inputs (the servo's target sigma_xx, the imposed strain
rate and strain, the dump interval) or from identities of the geometry (the true strain
is ln(Ly0 / Ly) of the recorded wall positions; the packing fraction is the disc area
over the box area).
"""

import json
import math

import numpy as np
import pytest
from derivations import cli_run

from sbopt.cli import main
from sbopt.dem import driver
from sbopt.dem.params import SimParams

HAVE_LAMMPS, WHY = driver.lammps_available()
needs_lammps = pytest.mark.skipif(not HAVE_LAMMPS, reason=f"LAMMPS not importable ({WHY}); "
                                                          'install the extra: pip install -e ".[dem]"')


run = cli_run


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """100 discs, 8 % axial strain (80000 shear steps plus the compaction; about 10 s on one core)."""
    if not HAVE_LAMMPS:
        pytest.skip(f"LAMMPS not importable ({WHY})")
    out = tmp_path_factory.mktemp("dem") / "run"
    code = main(["simulate", "--particles", "100", "--aspect", "1.2", "--strain", "0.08", "--seed", "5",
                 "--out", str(out), "--no-progress"])
    assert code == 0
    return out


@needs_lammps
def test_simulate_writes_a_complete_run_directory(small_run):
    for f in ("inputs.json", "initial.data", "commands.lammps", "walls.txt", "dump.txt", "run.json", "log.lammps"):
        assert (small_run / f).is_file(), f
    inputs = json.loads((small_run / "inputs.json").read_text())
    assert inputs["parameters"]["seed"] == 5 and inputs["parameters"]["particles"] == 100
    run = json.loads((small_run / "run.json").read_text())
    assert run["status"] == "complete"
    t = np.loadtxt(small_run / "walls.txt")
    assert t.shape[0] == run["rows"]
    st3 = t[t[:, 0] == 3]
    p = SimParams(**inputs["parameters"])
    # the imposed loading: true strain = rate * time, = ln(Ly0 / Ly) of the recorded walls, reaching --strain
    ly = st3[:, 8] - st3[:, 7]
    ly0 = ly[0] * math.exp(st3[0, 3])
    assert np.allclose(st3[:, 3], np.log(ly0 / ly), atol=1e-7)
    assert st3[-1, 3] == pytest.approx(0.08, abs=p.strain_rate * p.timestep * p.steps_per_row)
    assert np.allclose(np.diff(st3[:, 3]), p.strain_rate * p.timestep * p.steps_per_row, rtol=1e-3)
    # the servo holds sigma_xx at the target on average (1 = --pressure default), within 10 %
    assert np.mean(st3[:, 9]) == pytest.approx(p.pressure, rel=0.1)
    # the compaction: a dense packing (2D polydisperse discs jam between about 0.80 and 0.84)
    pf = run["start_of_shear"]["packing_fraction"]
    assert 0.78 < pf < 0.86
    # one dump frame every dump_steps during the shearing stage
    steps = st3[:, 1]
    expected = int(np.floor(steps[-1] / p.dump_steps) - np.ceil((steps[0] - p.steps_per_row) / p.dump_steps)) + 1
    assert run["frames"] == pytest.approx(expected, abs=1)
    assert run["inertial_number"] == pytest.approx(p.strain_rate * math.sqrt(1.0 / p.pressure))


@needs_lammps
def test_compare_on_the_simulated_run(small_run, capsys, tmp_path):
    fig = tmp_path / "cmp.png"
    code, out, err = run(capsys, "compare", str(small_run), "--block-strain", "0.004", "--max-cells", "2",
                         "--max-reflections", "1", "--figure", str(fig))
    assert code == 0, err
    r = json.loads(out)
    for key in ("stress_ratio", "mu", "alpha_mc_deg", "angle_deg"):
        assert set(r[key]) == {"value", "stderr"}
    assert {"runs", "window", "prediction"} <= set(r)
    assert r["stress_ratio"]["value"] >= 1 and r["stress_ratio"]["stderr"] > 0
    assert fig.is_file() and fig.stat().st_size > 0
    src = r["runs"][0]["source"]
    assert src["seed"] == 5 and src["particles"] == 100


@needs_lammps
def test_ensemble_on_two_workers(tmp_path, capsys):
    code, out, err = run(capsys, "simulate", "--particles", "50", "--aspect", "1", "--strain", "0.005",
                         "--seed", "1:3", "--workers", "2", "--out", str(tmp_path / "ens"), "--no-progress")
    assert code == 0, err
    r = json.loads(out)
    assert [x["parameters"]["seed"] for x in r["runs"]] == [1, 2]
    for x in r["runs"]:
        assert json.loads((tmp_path / "ens" / f"a1_s{x['parameters']['seed']}" / "run.json").read_text())["status"] \
            == "complete"
    # different seeds, different initial discs
    a = (tmp_path / "ens" / "a1_s1" / "initial.data").read_text()
    b = (tmp_path / "ens" / "a1_s2" / "initial.data").read_text()
    assert a != b


@pytest.mark.parametrize("argv, needle", [
    (["--particles", "10"], "--particles must be an integer in [50, 20000], got 10"),
    (["--particles", "100", "--strain", "0.9"], "--strain must be a number in [0.001, 0.4], got 0.9"),
    (["--particles", "100", "--strain", "-1"], "--strain must be"),
    (["--aspect", "0"], "--aspect must be a number in [0.2, 5]"),
    (["--mu-micro", "-0.1"], "--mu-micro must be"),
    (["--seed", "a"], "--seed must be an integer"),
    (["--workers", "0"], "--workers must be >= 1"),
])
def test_simulate_bad_input(capsys, tmp_path, argv, needle):
    code, out, err = run(capsys, "simulate", *argv, "--out", str(tmp_path / "x"))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert needle in err, err
    assert not (tmp_path / "x").exists()


def test_lammps_missing_names_the_install_command(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(driver, "lammps_available", lambda: (False, "ImportError: No module named 'lammps'"))
    code, out, err = run(capsys, "simulate", "--particles", "100", "--out", str(tmp_path / "x"))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert 'pip install -e ".[dem]"' in err and "LAMMPS is not available" in err


@needs_lammps
def test_existing_out_is_refused(capsys, tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "f").write_text("keep me")
    code, out, err = run(capsys, "simulate", "--particles", "100", "--out", str(tmp_path / "x"))
    assert code == 2 and "not empty" in err
    assert (tmp_path / "x" / "f").read_text() == "keep me"


def test_ensemble_plumbing_on_a_dask_cluster(capsys, tmp_path, monkeypatch):
    """--scheduler: every (aspect, seed) pair goes to the cluster once, results come back in order (no LAMMPS:
    the run itself is replaced by a stand-in that records its parameters)."""
    from dask.distributed import LocalCluster

    from sbopt.dem import command

    monkeypatch.setattr(driver, "require_lammps", lambda: "stand-in")
    monkeypatch.setattr(command, "_one", lambda p, out, progress: {"out": out, "parameters": p.to_dict()})
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster:
        code, out, err = run(capsys, "simulate", "--particles", "60", "--aspect", "0.5,2", "--seed", "0:2",
                             "--out", str(tmp_path / "ens"), "--scheduler", cluster.scheduler_address)
    assert code == 0, err
    got = [(r["parameters"]["aspect"], r["parameters"]["seed"]) for r in json.loads(out)["runs"]]
    assert got == [(0.5, 0), (0.5, 1), (2.0, 0), (2.0, 1)]


def test_scene_file_feeds_simulate(tmp_path, capsys):
    from pathlib import Path

    from sbopt.dem.params import from_scene_file

    scene = Path(__file__).parents[1] / "models" / "scenes" / "dem-biaxial.toml"
    p = SimParams(**from_scene_file(scene))
    assert (p.particles, p.aspect, p.mu_micro, p.wall_friction_micro) == (400, 1.0, 0.3, 0.0)
    # a flag overrides the file; a bad value is named with its flag
    code, out, err = run(capsys, "simulate", "--scene", str(scene), "--particles", "20000000", "--out", str(tmp_path / "x"))
    assert code == 2 and "--particles must be an integer in [50, 20000]" in err
    bad = tmp_path / "bad.toml"
    bad.write_text('[scene]\nwidth = 1\nheight = 2\nmu = 0.3\n[dem]\nparticle = 100\n')
    code, out, err = run(capsys, "simulate", "--scene", str(bad), "--out", str(tmp_path / "y"))
    assert code == 2 and "unknown key(s) ['particle']" in err and err.count("\n") == 1


def test_a_failed_ensemble_member_is_reported_after_the_others_ran(capsys, tmp_path, monkeypatch):
    from sbopt.dem import command

    ran = []

    def fake(p, out, progress):
        ran.append(p.seed)
        if p.seed == 1:
            raise RuntimeError("isotropic compaction did not reach the pressure")
        return {"out": out, "parameters": p.to_dict()}

    monkeypatch.setattr(driver, "require_lammps", lambda: "stand-in")
    monkeypatch.setattr(command, "_one", fake)
    code, out, err = run(capsys, "simulate", "--particles", "60", "--seed", "0:3", "--out", str(tmp_path / "e"))
    assert ran == [0, 1, 2]
    assert code == 1 and out == "" and err.count("\n") == 1
    assert "1 of 3 runs failed" in err and "compaction" in err


def test_work_estimate_refuses_what_cannot_finish(capsys, tmp_path):
    # 20000 discs to 40 % strain at the strain rate 1e-5: 4e7 steps each, about 67 CPU hours by the estimate
    p = SimParams(particles=20000, strain=0.4, strain_rate=1e-5)
    assert p.estimated_cpu_s == pytest.approx(20000 * (0.4 / 1e-5 / 1e-3 + 1e5) * 0.3e-6, rel=1e-3)
    code, out, err = run(capsys, "simulate", "--particles", "20000", "--strain", "0.4", "--strain-rate", "1e-5",
                         "--out", str(tmp_path / "x"))
    assert code == 2 and "CPU hours" in err and "--max-hours 24" in err and err.count("\n") == 1
