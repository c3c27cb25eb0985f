"""The tutorials in notebooks/ run, and their committed notebooks hold their code and outputs.

The ``.py`` files (jupytext percent format) are the source; ``python notebooks/build.py``
executes them in a kernel and writes the ``.ipynb`` with outputs. Here each ``.py`` is executed
in-process, cell by cell, in a temporary working directory (no kernel: it uses pytest's own
interpreter and ``sys.path``, and a failure names the notebook and the cell), and each ``.ipynb``
must carry the same code cells as its ``.py``, each with outputs (so that a code host shows
them). Each notebook checks its own numbers against the paper's closed forms with ``assert``.
"""

from __future__ import annotations

from pathlib import Path

import jupytext
import matplotlib
import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted((ROOT / "notebooks").glob("[0-9][0-9]_*.py"))


def test_the_parts_of_the_paper_have_tutorials():
    assert {p.stem for p in SOURCES} == {"01_theory_and_degeneracy", "02_detection", "03_frictional_walls",
                                         "04_layout_search", "05_ranked_catalogue"}


def _code(nb) -> list[str]:
    return [c.source.strip() for c in nb.cells if c.cell_type == "code"]


@pytest.mark.parametrize("path", SOURCES, ids=[p.stem for p in SOURCES])
def test_committed_notebook_matches_its_source_and_has_outputs(path):
    ipynb = path.with_suffix(".ipynb")
    assert ipynb.exists(), f"run python notebooks/build.py to write {ipynb.name}"
    nb = nbformat.read(ipynb, as_version=4)
    nbformat.validate(nb)
    assert _code(nb) == _code(jupytext.read(path)), f"{ipynb.name} is stale: run python notebooks/build.py"
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("outputs") for c in code), f"{ipynb.name}: a code cell without output"
    assert any(o.get("data", {}).get("image/png") for c in code for o in c["outputs"]), "no inline figure"
    assert not any(o.get("output_type") == "error" for c in code for o in c["outputs"])
    assert sum(c.cell_type == "markdown" for c in nb.cells) >= 3  # a tutorial, not a check


@pytest.mark.slow
@pytest.mark.parametrize("path", SOURCES, ids=[p.stem for p in SOURCES])
def test_notebook_runs(path, tmp_path, monkeypatch):
    nb = jupytext.read(path)
    cells = [c for c in nb.cells if c.cell_type == "code"]
    assert cells and not any(line.lstrip().startswith(("%", "!")) for c in cells for line in c.source.splitlines())
    monkeypatch.chdir(tmp_path)
    matplotlib.use("Agg")  # the test's own choice; the notebooks and the library choose none
    ns = {"__name__": "__main__"}
    for k, c in enumerate(cells):
        try:
            exec(compile(c.source, f"{path.name}[cell {k}]", "exec"), ns)
        except Exception as exc:  # name the cell in the failure
            raise AssertionError(f"{path.name}, code cell {k} failed: {exc!r}") from exc
    assert list(tmp_path.iterdir()) == []  # nothing written to the working directory
