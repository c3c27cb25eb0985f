"""Hostile but realistic input to every command, through ``sbopt.cli.main`` in-process (issue 15).

Every run must end in one of two ways (the contract of ``sbopt.cli.app``):

* exit 0 with the whole of stdout one valid JSON document holding only finite numbers,
  nothing on stderr, and no negative normal force in a realizable result;
* exit 1 or 2 with nothing on stdout and exactly one line on stderr, starting ``sbopt:``.

Never a traceback, never a partial stdout. Hypothesis draws the inputs; the number of
examples is bounded so the module runs in well under a minute.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sbopt.cli import main

FUZZ = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture],
                derandomize=True)


def _strict_json(text: str):
    def refuse(name):
        raise AssertionError(f"non-finite number {name} in the JSON output")

    return json.loads(text, parse_constant=refuse)


def _forces_ok(obj) -> bool:
    if not isinstance(obj, dict) or not obj.get("realizable"):
        return True
    forces = [s.get("normal_force") for s in obj.get("segments", [])] + [c.get("normal_force") for c in obj.get("contacts", [])]
    return all(f is None or f >= -1e-9 * (1.0 + max(abs(g) for g in forces if g is not None)) for f in forces)


def check_contract(argv, capsys) -> tuple[int, str, str]:
    """Run ``argv``; assert the contract; return ``(code, stdout, stderr)``."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "Traceback" not in out
    if code == 0:
        assert err == "", err
        data = _strict_json(out)
        assert _forces_ok(data)
    else:
        assert code in (1, 2), (code, err)
        assert out == "", out[:200]
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("sbopt: "), err
    return code, out, err


# -- numbers as the command line sees them ------------------------------------------------------
NUMBER_TEXT = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e308", "1e-308", "-0", "0", "1e154", "abc", "", "0x10", "1_0"]),
    st.integers(-10**20, 10**20).map(str),
)


@FUZZ
@given(mu=NUMBER_TEXT, s=NUMBER_TEXT, which=st.sampled_from(["mu", "s", "both", "none"]))
def test_theory(mu, s, which, capsys):
    argv = ["theory"]
    if which in ("mu", "both"):
        argv += [f"--mu={mu}"]
    if which in ("s", "both"):
        argv += [f"--stress-ratio={s}"]
    code, out, _ = check_contract(argv, capsys)
    if code == 0:
        d = json.loads(out)
        assert d["stress_ratio"] >= 1.0 and d["mu"] >= 0.0


# -- JSON layouts -------------------------------------------------------------------------------
JSON_LEAF = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                      st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=5))
JSON_ANY = st.recursive(JSON_LEAF, lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=4), c, max_size=3),
                        max_leaves=12)
EXTREME = st.one_of(st.floats(min_value=-1e300, max_value=1e300, allow_nan=False),
                    st.sampled_from([0.0, 1e-300, 1e-12, 1.0, 2.0, 1e12, 1e150, -1.0]))
COORD = st.one_of(st.floats(min_value=-0.5, max_value=1.5, allow_nan=False), st.sampled_from([0.0, 0.5, 1.0]), JSON_LEAF)
VERTEX = st.one_of(
    st.tuples(COORD, COORD).map(list),
    st.fixed_dictionaries({"wall": st.sampled_from(["bottom", "top", "left", "right", "north", 3]),
                           "at": COORD}, optional={"free": st.one_of(st.booleans(), st.just("no")), "x": JSON_LEAF}),
    st.fixed_dictionaries({"at": st.one_of(st.tuples(COORD, COORD).map(list), COORD)},
                          optional={"free": st.one_of(st.booleans(), st.just("no")), "on": JSON_LEAF}),
    st.fixed_dictionaries({"on": st.one_of(st.tuples(st.integers(-1, 3), st.integers(-1, 3)).map(list), JSON_LEAF),
                           "at": COORD}, optional={"free": st.booleans()}),
    JSON_LEAF,
)
BANDS = st.one_of(st.lists(st.lists(VERTEX, min_size=0, max_size=4), min_size=0, max_size=3), JSON_ANY,
                  st.sampled_from([[[[0, 0], [1, 1]]], [[[0, 0], [1, 1]], [[0, 1], [1, 0]]]]))
SCENE = st.one_of(
    st.fixed_dictionaries({"width": EXTREME, "height": EXTREME, "mu": EXTREME},
                          optional={"wall_friction": EXTREME, "sigma_xx": EXTREME, "strain_rate": EXTREME}),
    JSON_ANY,
)


@FUZZ
@given(scene=SCENE, bands=BANDS, extra=st.booleans())
@pytest.mark.parametrize("command", ["evaluate", "optimize"])
def test_layout_files(command, scene, bands, extra, tmp_path_factory, capsys):
    f = tmp_path_factory.mktemp("fuzz") / "layout.json"
    doc = {"scene": scene, "bands": bands}
    if extra:
        doc["extra"] = 1
    f.write_text(json.dumps(doc))
    check_contract([command, f], capsys)


@pytest.mark.parametrize("text", ["", "   ", "{", "[]", "null", '{"scene": {}}', '{"scene": {"mu": NaN}, "bands": []}',
                                  "[" * 5000 + "]" * 5000, '{"a":' * 3000 + "1" + "}" * 3000, "\xff\xfe"])
def test_malformed_json(text, tmp_path, capsys):
    f = tmp_path / "bad.json"
    f.write_text(text, encoding="latin-1")
    assert check_contract(["evaluate", f], capsys)[0] == 2


@pytest.mark.parametrize("path", ["/dev/null", "-", "/nonexistent/x.json", "/tmp"])
def test_special_files(path, capsys):
    code, _, err = check_contract(["evaluate", path], capsys)
    assert code == 2 and "no such file" not in err or path.startswith("/nonexistent")


# -- the commands with flags only ---------------------------------------------------------------
@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(aspect=NUMBER_TEXT, mu=NUMBER_TEXT, nodes=st.tuples(st.integers(-2, 6), st.integers(-2, 6)),
       rounds=st.integers(-1, 3))
def test_layout_command(aspect, mu, nodes, rounds, capsys):
    check_contract(["layout", f"--aspect={aspect}", f"--mu={mu}", "--nodes", *nodes, "--max-rounds", rounds], capsys)


@settings(max_examples=6, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(aspect=st.sampled_from(["1e-9", "0.6", "5", "1e6", "-1", "nan"]), mu=st.sampled_from(["0", "0.3", "5", "1e9"]),
       top=st.sampled_from(["1", "0", "-3", "2"]))
def test_rank_command(aspect, mu, top, capsys):
    check_contract(["rank", "--aspect", aspect, "--mu", mu, "--max-cells", "1", "--max-reflections", "0",
                    "--top", top, "--no-progress"], capsys)


# -- CSV measurements for fit -------------------------------------------------------------------
CELL = st.one_of(EXTREME.map(repr), st.sampled_from(["1", "1e308", "nan", "inf", "", "x", "1.54"]))


@FUZZ
@given(rows=st.lists(st.tuples(CELL, CELL, CELL), max_size=6), header=st.sampled_from(
    ["aspect,stress_ratio,stress_ratio_err", "aspect,stress_ratio", "a,b,c", ""]),
    model=st.sampled_from(["x", "incomplete-x", "constant"]))
def test_fit(rows, header, model, tmp_path_factory, capsys):
    f = tmp_path_factory.mktemp("fuzz") / "data.csv"
    n = len(header.split(",")) if header else 3
    f.write_text("\n".join([header] + [",".join(r[:n]) for r in rows]) + "\n")
    check_contract(["fit", f, "--model", model], capsys)


@pytest.mark.parametrize("values", [[1.0, 1.0, 1.0], [1e308, 1e308], [1e308, 1.7e308], [1.5, 1.6, 1.7]])
@pytest.mark.parametrize("model", ["x", "incomplete-x", "constant"])
def test_fit_edge_cases(values, model, tmp_path, capsys):
    # equal stress ratios of 1, the largest floats, and aspect ratios of 1e-12 (tiny boxes)
    f = tmp_path / "d.csv"
    aspects = [1e-12 * (i + 1) for i in range(len(values))] if values[0] == 1.5 else [0.5 * (i + 1) for i in range(len(values))]
    f.write_text("aspect,stress_ratio\n" + "".join(f"{a!r},{s!r}\n" for a, s in zip(aspects, values)))
    check_contract(["fit", f, "--model", model], capsys)


# -- fields and particles for detect ------------------------------------------------------------
@settings(max_examples=15, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(nx=st.integers(0, 12), ny=st.integers(0, 12), fill=st.sampled_from([0.0, 1.0, np.nan, np.inf, 1e300, "rand"]),
       segment=st.sampled_from(["0.3", "0", "-1", "nan", "100"]))
def test_detect_grid(nx, ny, fill, segment, tmp_path_factory, capsys):
    f = tmp_path_factory.mktemp("fuzz") / "field.npz"
    rng = np.random.default_rng(nx * 13 + ny)
    vx = rng.normal(size=(ny, nx)) if fill == "rand" else np.full((ny, nx), fill)
    np.savez(f, x=np.linspace(0, 1, nx), y=np.linspace(0, 1, ny), vx=vx, vy=np.zeros((ny, nx)))
    check_contract(["detect", f, "--segment", segment, "--no-progress"], capsys)


@pytest.mark.parametrize("text", ["", "\n\n\n", "x,y,vx,vy\n", "x,y,vx,vy\n0,0,0,0\n", "x,y,vx,vy\n0,0,nan,0\n1,1,0,0\n",
                                  "a,b\n1,2\n", "ITEM: TIMESTEP\n", "\x00\x01\x02"])
def test_detect_particles(text, tmp_path, capsys):
    f = tmp_path / "p.csv"
    f.write_text(text, encoding="latin-1")
    check_contract(["detect", f, "--segment", "1", "--kernel", "0.5", "--no-progress"], capsys)


def test_detect_lammps_excerpt_is_a_result(capsys):
    from pathlib import Path

    dump = Path(__file__).parent / "data" / "lammps_excerpt.dump"
    code, out, _ = check_contract(["detect", dump, "--segment", "6", "--kernel", "1.5", "--no-progress"], capsys)
    assert code == 0 and 0.0 <= json.loads(out)["angle_deg"] <= 90.0


# -- the stream itself --------------------------------------------------------------------------
def test_closed_pipe_is_quiet():
    import subprocess
    import sys

    p = subprocess.run(f"{sys.executable} -m sbopt evaluate models/configurations/diagonal.json | head -c 10",
                       shell=True, capture_output=True, text=True, cwd=__import__("pathlib").Path(__file__).parents[1])
    assert p.stderr == "" and len(p.stdout) == 10


def test_nonfinite_result_is_one_line_exit_1(capsys):
    # s = (mu + sqrt(1 + mu^2))^2 = 4e308 overflows: a numerical failure on valid input, no partial JSON
    code, _, err = check_contract(["theory", "--mu", "1e154"], capsys)
    assert code == 1 and "stress_ratio" in err


def test_huge_box_is_a_result(tmp_path, capsys):
    # was exit 1 (the centroid overflowed); the same layout on a unit box scaled: tests/test_box_scale.py
    f = tmp_path / "big.json"
    f.write_text(json.dumps({"scene": {"width": 1e150, "height": 1e150, "mu": 0.3},
                             "bands": [[[0, 0], [1e150, 1e150]]]}))
    code, out, _ = check_contract(["evaluate", f], capsys)
    assert code == 0 and json.loads(out)["outcome"] == "ok"


@pytest.mark.parametrize("text", [
    "ITEM: TIMESTEP\n",
    "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n-5\n",
    "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y vx vy\n1 0 0 0 0\n",
    "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y\n1 0 0\n",
    "ITEM: TIMESTEP\nabc\n",
])
def test_detect_hostile_dumps(text, tmp_path, capsys):
    f = tmp_path / "run.dump"
    f.write_text(text)
    check_contract(["detect", f, "--segment", "1", "--kernel", "0.5", "--no-progress"], capsys)
