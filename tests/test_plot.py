"""sbopt.plot (issue 16): every figure function returns a Figure, accepts ax=, and no module
of the package switches matplotlib's backend."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from sbopt import theory
from sbopt.configuration import Configuration
from sbopt.scene import Scene

ROOT = Path(__file__).resolve().parents[1]


def test_importing_every_module_keeps_the_backend():
    # a backend chosen by the user (here 'svg') survives importing every module of sbopt
    code = (
        "import importlib, pkgutil, matplotlib\n"
        "matplotlib.use('svg')\n"
        "import sbopt\n"
        "for m in pkgutil.walk_packages(sbopt.__path__, 'sbopt.'):\n"
        "    if m.name not in ('sbopt.__main__', 'sbopt.cli.__main__'):\n"
        "        importlib.import_module(m.name)\n"
        "print(matplotlib.get_backend())\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "svg"


def test_no_matplotlib_use_in_the_library():
    bad = ("matplotlib.use(", "import matplotlib.pyplot", "from matplotlib import pyplot")
    hits = [str(f) for f in (ROOT / "src" / "sbopt").rglob("*.py") if any(b in f.read_text() for b in bad)]
    assert hits == []


def _scene_config():
    scene = Scene.from_aspect(1.0, mu=0.3)
    return scene, Configuration.from_bands(scene.box, [[(0, 0), (1, 1)], [(0, 1), (1, 0)]])


def _layout():
    from sbopt.layout import layout_search

    scene = Scene.from_aspect(1.0, 0.3)
    return layout_search(scene, (3, 3)), scene


def _fit():
    from sbopt.friction.fitting import Measurements, fit

    t = np.array([0.6, 0.9, 1.3, 2.0, 3.0])
    d = Measurements(t, theory.x_stress_ratio(t, 0.226) + 0.01 * np.array([1, -1, 1, -1, 1]), 0.01 + 0 * t)
    return d, fit(d, "x")


def _catalogue():
    from sbopt.catalogue import sweep

    return sweep(Scene.from_aspect(1.0, mu=0.3), [0.8, 1.2], [0.2, 0.3], max_cells=1, max_reflections=0,
                 workers=1, progress=False)


CASES = {
    "plot_configuration": lambda ax: __import__("sbopt.plot", fromlist=["x"]).plot_configuration(*_scene_config()[::-1], ax=ax),
    "plot_layout": lambda ax: __import__("sbopt.plot", fromlist=["x"]).plot_layout(*_layout(), ax=ax),
    "plot_fit": lambda ax: __import__("sbopt.plot", fromlist=["x"]).plot_fit(*_fit(), ax=ax),
    "plot_stress_ratio_curve": lambda ax: __import__("sbopt.plot", fromlist=["x"]).plot_stress_ratio_curve(_catalogue(), ax=ax),
    "plot_class_dissipation": lambda ax: __import__("sbopt.plot", fromlist=["x"]).plot_class_dissipation(_catalogue(), ax=ax),
    "plot_frictional_curve": lambda ax: __import__("sbopt.plot", fromlist=["x"]).plot_frictional_curve(0.226, 0.12, n=6, ax=ax),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_returns_a_figure_and_draws_on_a_given_axes(name):
    fig = CASES[name](None)
    assert isinstance(fig, Figure) and fig.axes
    own = Figure()
    ax = own.add_subplot()
    assert CASES[name](ax) is own and ax.has_data()


def test_detection_figures(tmp_path):
    from sbopt.detection.detect import detect
    from sbopt.detection.fields import load_field_npz
    from sbopt.plot import plot_correlation, plot_intensity

    x = np.linspace(0, 2, 48)
    y = np.linspace(0, 1, 24)
    X, Y = np.meshgrid(x, y)
    vx = np.where(Y > X / 2, 1.0, 0.0)[None].repeat(2, axis=0)  # a band along the diagonal y = x / 2
    f = tmp_path / "f.npz"
    np.savez(f, x=x, y=y, vx=vx, vy=np.zeros_like(vx))
    field = load_field_npz(f)
    res = detect(field, 0.25, progress=False)
    for fig in (plot_intensity(field), plot_correlation(res)):
        assert isinstance(fig, Figure)
    assert "2 snapshot(s)" in plot_intensity([field]).axes[0].get_title()


def test_resting_domain_is_drawn_resting():
    # the elementary cell at tan(beta) = 1: the central domain does not move (v ~ 1e-16 is round-off)
    from sbopt.evaluate import evaluate
    from sbopt.plot.configuration import RESTING, quadrant_colour

    scene = Scene.from_aspect(1.0, mu=0.3)
    cell = Configuration.from_bands(scene.box, [[(0.5, 0), (1, 0.5), (0.5, 1), (0, 0.5), (0.5, 0)]])
    ev = evaluate(scene, cell)
    scale = scene.loading.strain_rate * scene.box.size
    speeds = np.hypot(*ev.velocities.T)
    centre = int(np.argmin(speeds))
    assert speeds[centre] < 1e-12 * scale  # the paper: the centre of the cell rests
    assert quadrant_colour(ev.velocities[centre], scale) == RESTING
    assert quadrant_colour((1e-16, -1e-16), 1.0) == RESTING and quadrant_colour((0.0, 1.0), 1.0) != RESTING


def test_catalogue_figures_one_curve_per_mu():
    from sbopt.plot import plot_class_dissipation, plot_stress_ratio_curve

    cat = _catalogue()
    lines = plot_stress_ratio_curve(cat).axes[0].get_lines()
    assert sum(l.get_label().startswith("X: s(beta), mu = 0.2") for l in lines) == 1
    assert sum(l.get_label().startswith("X: s(beta), mu = 0.3") for l in lines) == 1
    for line in plot_class_dissipation(cat).axes[0].get_lines():
        t = np.asarray(line.get_xdata(), float)
        assert np.all(np.diff(t) > 0)  # a class curve never jumps back to the first aspect ratio


def test_cli_formats(tmp_path, capsys):
    from sbopt.cli import main

    for fmt, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF"), ("svg", b"<?xml")):
        assert main(["layout", "--aspect", "1", "--mu", "0.3", "--nodes", "3", "3", "--out", str(tmp_path),
                     "--format", fmt]) == 0
        out = json.loads(capsys.readouterr().out)
        assert Path(out["figures"][0]).read_bytes()[:5].startswith(magic)
