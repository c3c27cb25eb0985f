"""to_frame() agrees with the JSON value for value; --summary is stable and prints the JSON's numbers;
reprs are compact (issue 16)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sbopt.cli import main
from sbopt.scene import Scene

ROOT = Path(__file__).resolve().parents[1]
RANK = ["rank", "--aspect", "0.6", "--mu", "0.2176", "--max-cells", "2", "--max-reflections", "1", "--no-progress"]


@pytest.fixture(scope="module")
def ranking():
    from sbopt.ranking import rank

    return rank(Scene.from_aspect(0.6, mu=0.2176), max_cells=2, max_reflections=1, progress=False)


def test_ranking_frame_round_trips_to_json(ranking):
    df = ranking.to_frame()
    js = json.loads(json.dumps(ranking.to_dict()))["configurations"]
    assert len(df) == len(js)
    for k, c in enumerate(js):
        row = df.iloc[k]
        assert row["label"] == c["label"] and row["class"] == c["class"]
        assert row["dissipation"] == c["dissipation"] and row["stress_ratio"] == c["stress_ratio"]
        assert list(row["params"]) == c["params"]


def test_catalogue_frame_round_trips(tmp_path):
    from sbopt.catalogue import read_catalogue, sweep, write_catalogue

    cat = sweep(Scene.from_aspect(1.0, mu=0.3), [0.8, 1.2], max_cells=1, max_reflections=0, workers=1, progress=False)
    back = read_catalogue(write_catalogue(cat, tmp_path, figures=False)["json"])
    a, b = cat.to_frame(), back.to_frame()
    assert len(a) == sum(len(r.configurations) for r in cat.rankings)
    assert np.array_equal(a["dissipation"].to_numpy(), b["dissipation"].to_numpy())
    assert list(a["aspect"].unique()) == [0.8, 1.2]


def test_fit_frame(tmp_path):
    from sbopt.friction.fitting import fit, read_measurements

    r = fit(read_measurements(ROOT / "models" / "data" / "synthetic-frictional.csv"), "incomplete-x")
    df = r.to_frame()
    d = r.to_dict()
    assert df.loc["mu", "value"] == d["params"]["mu"]["value"] and df.loc["mu_w", "stderr"] == d["params"]["mu_w"]["stderr"]


def test_fit_diagnostics_reject_the_x_on_frictional_data(capsys):
    # issue 16: --model x on the frictional data has chi^2 = 2204 for 23 dof; independent check:
    # chi^2 recomputed here from the printed residuals and error bars
    assert main(["fit", str(ROOT / "models" / "data" / "synthetic-frictional.csv"), "--model", "x"]) == 0
    d = json.loads(capsys.readouterr().out)
    err = np.asarray(d["points"]["stress_ratio_err"])
    chi2 = float(np.sum((np.asarray(d["residuals"]) / err) ** 2))
    assert d["chi2"] == pytest.approx(chi2, rel=1e-9) and d["dof"] == d["n_points"] - 1
    assert d["reduced_chi2"] == pytest.approx(chi2 / d["dof"]) and d["p_value"] < 1e-3 and d["warnings"]


def test_fit_errors_column(tmp_path, capsys):
    f = tmp_path / "d.csv"
    t = np.array([0.6, 0.9, 1.3, 2.0, 3.0])
    from sbopt import theory

    f.write_text("aspect,stress_ratio,sigma\n" + "".join(f"{a},{theory.x_stress_ratio(a, 0.2)},0.01\n" for a in t))
    assert main(["fit", str(f), "--model", "x", "--errors", "sigma"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["stderr_from"] == "error bars" and d["params"]["mu"]["value"] == pytest.approx(0.2, abs=1e-9)
    assert main(["fit", str(f), "--model", "x", "--errors", "nope"]) == 2
    assert "--errors nope" in capsys.readouterr().err


def _summary(argv, capsys):
    assert main(argv + ["--summary"]) == 0
    return capsys.readouterr().out


def test_summary_is_stable_and_shows_the_json_numbers(capsys):
    a = _summary(RANK + ["--top", "3"], capsys)
    b = _summary(RANK + ["--top", "3"], capsys)
    assert a == b and len(a.splitlines()) < 20
    assert main(RANK + ["--top", "3"]) == 0
    d = json.loads(capsys.readouterr().out)
    for c in d["configurations"]:
        assert f"{c['dissipation']:.6g}" in a


def test_evaluate_summary(capsys):
    s = _summary(["evaluate", str(ROOT / "models" / "configurations" / "diagonal.json")], capsys)
    # the paper's frictionless scene at tan(beta) = tan(alpha_MC): s = 1.54
    assert "stress_ratio " in s and "1.54" in s and len(s.splitlines()) < 20


def test_rank_members_consistent_with_top(capsys):
    assert main(RANK + ["--top", "2"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert all(m < 2 for c in d["classes"] for m in c["members"])
    assert all(c["members_total"] >= len(c["members"]) for c in d["classes"])


def test_reprs_are_compact(ranking):
    from sbopt.catalogue import Catalogue
    from sbopt.configuration import Configuration

    c = Configuration.from_bands(ranking.scene.box, [[(0, 0), (1, 0.6)], [(0, 0.6), (1, 0)]])
    assert len(repr(c)) < 100 and len(repr(ranking)) < 250
    assert len(repr(Catalogue((ranking,) * 5, {}))) < 150
    assert "<table>" in ranking._repr_html_() and c._repr_svg_().startswith("<svg")


def test_summaries_name_the_failures_and_what_unique_compares(capsys, tmp_path):
    """The rank summary names the families that failed in the solver (the JSON's ``failures``); the
    catalogue summary says in which space ``unique`` holds and, where families are undecided, that it
    compares the decided ones only (both as the JSON's ``optimum`` says)."""
    argv = ["rank", "--aspect", "0.6", "--mu", "0.2176", "--no-progress", "--top", "2"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    s = _summary(argv, capsys)
    assert d["failures"] and all(f["family"] in s for f in d["failures"][:5])
    cat = ["catalogue", str(ROOT / "models" / "scenes" / "paper-frictional.toml"), "--aspect-range", "0.5:1.5:2",
           "--workers", "1", "--no-progress", "--out", str(tmp_path)]
    s = _summary(cat, capsys)
    assert "within the space searched (paper)" in s and "compare the decided families only" in s
