"""Memory guards (issue 15): the requests that used to take 9-19 GB are refused at once, exit 2.

Each case is run through ``sbopt.cli.main`` in-process with the default limit (a quarter of
the machine's memory) and must be refused, with one line naming the limit and the flag to
lower it, in under 5 s. The estimates are checked against their own arithmetic, not against
measured memory (that lives with the measurements in the modules' docstrings).
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import numpy as np
import pytest

from sbopt.cli import main
from sbopt.resources import check_memory, memory_limit, parse_memory

DUMP = Path(__file__).parent / "data" / "lammps_excerpt.dump"


def _refused(argv, capsys, hint: str) -> str:
    t0 = time.perf_counter()
    code = main([str(a) for a in argv])
    elapsed = time.perf_counter() - t0
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "memory limit" in err and hint in err and "--max-memory" in err
    # one unit system in every refusal: binary (KiB, MiB, GiB), as --max-memory reads them
    assert not re.search(r"\d (kB|KB|MB|GB|TB)\b", err), err
    assert elapsed < 5.0, elapsed
    return err


def test_layout_401_nodes_refused(capsys):
    _refused(["layout", "--aspect", "1", "--mu", "0.3", "--nodes", "401", "401"], capsys, "--nodes")


def test_evaluate_ten_thousand_loops_refused(tmp_path, capsys):
    n = 100  # 10^4 small closed loops, 4 x 10^4 segments
    h = 0.5 / n
    bands = [[[x, y], [x + h, y], [x + h, y + h], [x, y + h], [x, y]]
             for x in (np.arange(n) + 0.25) / n for y in (np.arange(n) + 0.25) / n]
    f = tmp_path / "loops.json"
    f.write_text(json.dumps({"scene": {"width": 1, "height": 1, "mu": 0.3}, "bands": [[list(map(float, p)) for p in b] for b in bands]}))
    _refused(["evaluate", f], capsys, "fewer bands")


def test_detect_tiny_kernel_refused(capsys):
    _refused(["detect", DUMP, "--segment", "6", "--kernel", "1e-6", "--no-progress"], capsys, "--kernel")


def test_detect_honours_max_memory(capsys):
    # the excerpt at its default kernel needs a few MB: refused under a 1 KiB limit, by the same guard
    err = _refused(["--max-memory", "1K", "detect", DUMP, "--segment", "6", "--kernel", "1.5", "--no-progress"],
                   capsys, "--kernel")
    assert "(1.0 KiB, --max-memory" in err


def test_max_memory_lowers_the_limit(capsys):
    # a 5x5 layout fits the default limit but not 1 MB
    _refused(["--max-memory", "1M", "layout", "--aspect", "1", "--mu", "0.3", "--nodes", "5", "5"], capsys, "--nodes")
    assert main(["layout", "--aspect", "1", "--mu", "0.3", "--nodes", "5", "5", "--max-memory", "8G"]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("text", ["0", "-1G", "lots", "", "1Q"])
def test_bad_max_memory(text, capsys):
    assert main(["--max-memory", text, "theory", "--mu", "0.3"]) == 2
    assert "--max-memory" in capsys.readouterr().err


def test_check_memory_arithmetic():
    assert parse_memory("2K") == 2048 and parse_memory("1.5G") == 3 * 2**29
    with memory_limit(1000):
        check_memory(1000, "x", "y")  # at the limit: accepted
        with pytest.raises(Exception, match="more than the memory limit"):
            check_memory(1001, "x", "y")


SCENE = Path(__file__).resolve().parents[1] / "models" / "scenes" / "paper-frictionless.toml"


def test_catalogue_huge_sweep_refused(capsys):
    # 10^9 scenes x 22 families: the rankings held until the catalogue is written cannot fit
    _refused(["catalogue", SCENE, "--aspect-range", "0.5:2:1000000000", "--out", "unused", "--no-progress"], capsys,
             "--aspect-range")


def test_catalogue_honours_max_memory(tmp_path, capsys):
    argv = ["catalogue", SCENE, "--aspect-range", "0.8:1.2:2", "--max-cells", "1", "--max-reflections", "0",
            "--workers", "1", "--no-figures", "--no-progress", "--out", tmp_path / "cat"]
    # one ranking process needs at least 150 MB (sbopt.search.generate.estimate_memory): not within 1 MB
    _refused(["--max-memory", "1M"] + argv, capsys, "--max-cells")
    assert not (tmp_path / "cat").exists()
    # accepted at the default limit: two scenes ranked, the files written
    assert main([str(a) for a in argv]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["scenes"] == 2 and (tmp_path / "cat" / "catalogue.json").is_file()


@pytest.mark.parametrize("spec", ["1:2:inf", "1:2:nan", "1:2:1e12", "1:2:0", "1:2:2.5"])
def test_catalogue_range_counts_are_checked_before_anything_is_made(spec, capsys):
    # these were exit 1 (OverflowError, ValueError, a 7 TiB linspace): bad input, named, exit 2
    t0 = time.perf_counter()
    code = main(["catalogue", str(SCENE), "--aspect-range", spec, "--out", "unused", "--no-progress"])
    _, err = capsys.readouterr()
    assert code == 2 and "--aspect-range" in err and len(err.strip().splitlines()) == 1
    assert time.perf_counter() - t0 < 5.0


def test_catalogue_estimate_arithmetic():
    from sbopt.catalogue import ENTRY_BYTES, SCENE_BYTES, estimate_memory, processes, range_size
    from sbopt.search.generate import estimate_memory as ranking_memory

    # local processes: none with a scheduler, one when serial, else at most one per scene
    assert processes(None, "tcp://x:8786", 100) == 0 and processes(1, None, 100) == 1
    assert processes(8, None, 3) == 3 and processes(8, None, 1) == 1
    per = ranking_memory(3, 1)
    assert per == 150 * 2**20  # 16 * 3^2 - 80 = 64 MB < 150 MB: the floor
    n, fam = 1000, 22
    assert estimate_memory(n, fam, 3, workers=2) == 2 * per + n * (SCENE_BYTES + fam * ENTRY_BYTES)
    assert estimate_memory(n, fam, 3, scheduler="tcp://x:8786") == n * (SCENE_BYTES + fam * ENTRY_BYTES)
    assert range_size("0.5:2:7", "--aspect-range") == 7 and range_size("0.3", "--mu-range") == 1
