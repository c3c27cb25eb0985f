"""Execute the tutorials and write them as notebooks with their outputs: one command.

    python notebooks/build.py            # all notebooks
    python notebooks/build.py 03         # those whose name starts with 03

The jupytext-paired ``notebooks/NN_name.py`` files (percent format) are the source of truth:
edit them, or open them in Jupyter (with jupytext installed, edits of the ``.ipynb`` go back into
the ``.py``). This script reads each ``.py``, executes it in a Jupyter kernel (nbclient) in a
temporary working directory, and writes ``NN_name.ipynb`` with the outputs, figures inline, so
that a code host shows them. ``tests/test_notebooks.py`` checks that each ``.ipynb`` holds the
code of its ``.py`` and has outputs, and executes every ``.py``.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent


def sources() -> list[Path]:
    return sorted(p for p in HERE.glob("[0-9][0-9]_*.py"))


def build(path: Path, timeout: int = 900) -> Path:
    import jupytext
    from nbclient import NotebookClient

    nb = jupytext.read(path)
    with tempfile.TemporaryDirectory() as tmp:
        NotebookClient(nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": tmp}}).execute()
    out = path.with_suffix(".ipynb")
    jupytext.write(nb, out, fmt="ipynb")
    return out


def main(argv: list[str]) -> None:
    for path in sources():
        if argv and not any(path.stem.startswith(a) for a in argv):
            continue
        print("executed and wrote", build(path).relative_to(HERE.parent), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
