"""Every notebook in notebooks/ runs without error (so that none can rot).

How: the code cells of each notebook (read with nbformat) are executed in order, in-process, in
a fresh namespace, with the working directory and the figure directory in ``tmp_path``. Why not
a Jupyter kernel (nbclient): a kernel is a second process reached over ZeroMQ, which needs a kernel
spec, free ports and the package importable in the kernel's own environment; in-process execution
has none of these failure modes, uses the interpreter and ``sys.path`` of pytest itself (so it
works both in CI's fresh venv and from a source checkout with ``PYTHONPATH=src``), and an error
is a plain traceback naming the notebook and the cell. The notebooks use no IPython magics (checked
here and by ``notebooks/build.py``), so nothing is lost. Each notebook checks its own numbers against
the paper's closed forms with ``assert``; a failing assert fails this test.
"""

import os
from pathlib import Path

import matplotlib
import nbformat
import pytest

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def test_the_four_parts_of_the_paper_have_notebooks():
    names = {p.stem for p in NOTEBOOKS}
    assert names == {"01_theory_and_degeneracy", "02_detection", "03_frictional_walls", "04_layout_search"}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path, monkeypatch):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    cells = [c for c in nb.cells if c.cell_type == "code"]
    assert cells
    for c in cells:
        assert not c.get("outputs") and c.get("execution_count") is None, "commit notebooks without outputs"
        assert not any(line.lstrip().startswith(("%", "!")) for line in c.source.splitlines())
    out = tmp_path / "figures"
    monkeypatch.setenv("SBOPT_NOTEBOOK_OUT", str(out))
    monkeypatch.setenv("SBOPT_ROOT", str(ROOT))
    monkeypatch.chdir(tmp_path)
    matplotlib.use("Agg")
    ns = {"__name__": "__main__"}
    for k, c in enumerate(cells):
        try:
            exec(compile(c.source, f"{path.name}[cell {k}]", "exec"), ns)
        except Exception as exc:  # name the cell in the failure
            raise AssertionError(f"{path.name}, code cell {k} failed: {exc!r}") from exc
    import matplotlib.pyplot as plt

    plt.close("all")
    figs = list(out.glob("*.png"))
    assert figs and all(f.stat().st_size > 1000 for f in figs)
