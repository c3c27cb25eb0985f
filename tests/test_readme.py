"""The README's command table renders (one contiguous Markdown table) and every command in it runs."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from sbopt.cli import main
from sbopt.cli.app import COMMANDS

ROOT = Path(__file__).resolve().parents[1]


def command_table() -> list[list[str]]:
    lines = (ROOT / "README.md").read_text().splitlines()
    start = lines.index("| command | what it does |")
    assert lines[start + 1].replace(" ", "") == "|---|---|"
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        assert len(cells) == 2, line
        rows.append(cells)
    # the table ends at a blank line followed by prose, not by another table row (a blank line inside it)
    rest = lines[start + 2 + len(rows):]
    assert not any(ln.startswith("| `sbopt") for ln in rest)
    return rows


def commands() -> list[list[str]]:
    out = []
    for cell, _ in command_table():
        m = re.fullmatch(r"`(sbopt [^`]+)`", cell)
        assert m, cell
        out.append(shlex.split(m.group(1))[1:])
    return out


def test_table_covers_every_command():
    names = {argv[0] for argv in commands()}
    assert names == {m.add_parser.__module__.split(".")[-1] for m in COMMANDS} - {"plot"}


@pytest.mark.slow
@pytest.mark.parametrize("argv", commands(), ids=lambda a: a[0])
def test_every_command_in_the_table_runs(argv, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    argv = [str(tmp_path / Path(a).name) if k and argv[k - 1] == "--out" else a for k, a in enumerate(argv)]
    code = main(argv + (["--no-progress"] if argv[0] in ("rank", "catalogue", "detect") else []))
    out, err = capsys.readouterr()
    assert code == 0, err
    if "--summary" not in argv:
        assert json.loads(out)["outcome"] == "ok"
    assert not any(ROOT.glob("out"))  # nothing written outside --out
