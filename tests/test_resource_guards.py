"""Memory guards (issue 15): the requests that used to take 9-19 GB are refused at once, exit 2.

Each case is run through ``sbopt.cli.main`` in-process with the default limit (a quarter of
the machine's memory) and must be refused, with one line naming the limit and the flag to
lower it, in under 5 s. The estimates are checked against their own arithmetic, not against
measured memory (that lives with the measurements in the modules' docstrings).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from sbopt.cli import main
from sbopt.resources import check_memory, memory_limit, parse_memory

DUMP = Path(__file__).parent / "data" / "lammps_excerpt.dump"


def _refused(argv, capsys, hint: str) -> None:
    t0 = time.perf_counter()
    code = main([str(a) for a in argv])
    elapsed = time.perf_counter() - t0
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "memory limit" in err and hint in err and "--max-memory" in err
    assert elapsed < 5.0, elapsed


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
    # the excerpt at its default kernel needs a few MB: refused under a 1 kB limit, by the same guard
    _refused(["--max-memory", "1K", "detect", DUMP, "--segment", "6", "--kernel", "1.5", "--no-progress"], capsys,
             "--kernel")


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
