"""Tolerances live in one place (sbopt.tolerances) and the geometric ones are relative to the box.

Sources: the source text itself (a scan of the number literals), and an identity: scaling the box
and every vertex by k scales lengths and velocities by k and leaves every dimensionless verdict
(admissible, realizable, the slip signs, the number of domains) and ``e = Edot / (|eps| sigma_xx V)``
unchanged, so tolerances relative to the box give the same answers at every scale.
"""

from __future__ import annotations

import io
import math
import re
import tokenize
from dataclasses import fields
from pathlib import Path

import pytest

import layouts
from sbopt.arrangement import ConfigurationError
from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.scene import Scene
from sbopt.tolerances import DEFAULT, Tolerances

SRC = Path(__file__).resolve().parents[1] / "src" / "sbopt"

#: Every module of the package (issue 15), found rather than listed, so that a new module is scanned
#: too. The one exception is the home of the tolerances, whose field defaults are the literals.
SCANNED = sorted(p.relative_to(SRC).as_posix() for p in SRC.rglob("*.py") if p != SRC / "tolerances.py")

#: The literals in the package that are not tolerances, each with the reason (file, literal): count.
ALLOWED = {
    # solvers' own options
    ("nlp/solver.py", "1e-12"): 4,  # IPOPT's options tol, constr_viol_tol and the warm-start bound pushes
    ("nlp/solver.py", "1e-10"): 1,  # IPOPT's mu_init of a warm start
    ("friction/incomplete_x.py", "1e-13"): 2,  # IPOPT's options tol and constr_viol_tol
    ("friction/fitting.py", "1e-14"): 3,  # scipy least_squares' xtol, ftol, gtol
    ("friction/x_curve.py", "1e-5"): 1,  # scipy minimize_scalar's xatol (x_curve_minimum's keyword)
    ("lp.py", "1e-9"): 1,  # Backend.feas_tol of HiGHS: the accuracy the solver declares, not sbopt's threshold
    ("lp.py", "1e-7"): 2,  # Backend.feas_tol of Clarabel: likewise; and HiGHS's default feasibility, restored
    ("lp.py", "1e-10"): 1,  # TIGHT_FEASIBILITY: HiGHS's feasibility options on its second try (a solver option)
    ("lp.py", "1e-12"): 1,  # CLARABEL_TOL: Clarabel's tolerances for a least-norm point (a solver option)
    ("mechanisms.py", "1e-5"): 1,  # _ALLCLOSE_RTOL: numpy.isclose's default rtol, written out where it was used
    ("mechanisms.py", "1e-4"): 1,  # FACE_PROOF_CLEARANCE: a proof's safety margin, far above the tolerances
    ("mechanisms.py", "1e-3"): 1,  # FACE_PROOF_STEP: how far the proof's points step from a vertex (a probe)
    # weights, steps and start points
    ("nlp/projection.py", "1e-10"): 1,  # VELOCITY_WEIGHT: a regularisation weight in the objective
    ("ranking.py", "1e-2"): 1,  # flat_parameters' step delta (a probe distance, not a tolerance)
    ("friction/incomplete_x.py", "1e-6"): 2,  # start points of the incomplete X's NLP just above beta
    # bounds of a domain and physical ranges
    ("families/base.py", "1e-3"): 1,  # CORNER_MARGIN: the distance of a free vertex from a corner (a bound)
    ("dem/params.py", "1e-6"): 3,  # RANGES: lower ends of strain rate, pressure, time step (input ranges)
    ("dem/params.py", "1e-4"): 1,  # RANGES: the lower end of dump_strain
    ("dem/params.py", "1e-3"): 2,  # SimParams defaults: strain rate and time step (physical parameters)
    ("dem/params.py", "0.3e-6"): 1,  # estimated_cpu_s: 0.3 us per disc and step (a measured cost)
    # statistics and drawing
    ("friction/fitting.py", "1e-3"): 1,  # REJECT_P: a significance level
    ("plot/catalogue.py", "1e-6"): 1,  # the X curve is drawn from just above its divergence (a drawing range)
}

_SMALL = re.compile(r"\d+(\.\d*)?[eE]-\d+|0\.0*[1-9]\d*")


def _small_literals(path: Path) -> list[str]:
    """Number tokens below 1 written as ``1e-9`` or ``0.000...``: code only, never docstrings or comments."""
    toks = tokenize.generate_tokens(io.StringIO(path.read_text()).readline)
    return [t.string for t in toks if t.type == tokenize.NUMBER and _SMALL.fullmatch(t.string)
            and (t.string.lower().count("e-") or float(t.string) < 1e-3)]


def test_no_literal_tolerances_outside_tolerances_py():
    found: dict[tuple[str, str], int] = {}
    for rel in SCANNED:
        for lit in _small_literals(SRC / rel):
            found[(rel, lit)] = found.get((rel, lit), 0) + 1
    assert found == ALLOWED


def test_the_scan_covers_the_package():
    # every subpackage and the modules named in issue 15 are scanned; only tolerances.py is not
    pkgs = {p.parent.relative_to(SRC).as_posix() for p in SRC.rglob("__init__.py")}
    assert pkgs <= {str(Path(m).parent) for m in SCANNED}
    for m in ["theory.py", "geometry.py", "catalogue.py", "linear.py", "layout/lp.py", "cli/optimize.py",
              "friction/fitting.py", "families/symmetry.py", "dem/steady.py", "plot/layout.py", "kinematics.py"]:
        assert m in SCANNED
    assert "tolerances.py" not in SCANNED
    assert len(SCANNED) == len(list(SRC.rglob("*.py"))) - 1


def test_the_scan_sees_a_literal():
    # the scan itself: a literal in code counts, the same text in a docstring or comment does not
    src = 'def f(x):\n    """x below 1e-9."""\n    return x < 1e-9  # 1e-9\n'
    p = Path(__import__("tempfile").mkdtemp()) / "m.py"
    p.write_text(src)
    assert _small_literals(p) == ["1e-9"]


def test_every_field_has_a_docstring_entry():
    doc = Tolerances.__doc__
    for f in fields(Tolerances):
        assert re.search(rf"^\s+{f.name}\b.*:", doc, re.M) or f.name in ("e_rtol", "e_atol"), f.name
    assert "e_rtol, e_atol :" in doc


def _verdict(scene: Scene, bands):
    """Everything dimensionless the arrangement and the evaluator decide about ``bands``."""
    try:
        cfg = Configuration.from_bands(scene.box, bands)
    except ConfigurationError as exc:
        return ("refused", re.sub(r"\(.*?\)", "(...)", str(exc))), None
    ev = evaluate(scene, cfg)
    return ((len(cfg.domains), len(cfg.segments), ev.admissible, ev.realizable, ev.kinematic_dof,
             ev.mechanisms_examined, ev.statically_determinate, ev.segment_signs, ev.contact_signs), ev.dissipation)


def _near_corner(offset):
    """A diagonal ending ``offset`` (times the diagonal) below the top right corner: snapped into the
    corner within the geometric tolerance (1e-9), a band ending on a wall beyond it."""
    return lambda a, b: [[(0.0, 0.0), (a, b - offset * math.hypot(a, b))]]


CASES = {
    "diagonal": (lambda a, b: layouts.diagonal(a, b), 0.3, 0.0),
    "X, frictional walls (free mode, static friction)": (layouts.x_pattern, 0.3, 0.2),
    "2x2 lattice": (lambda a, b: layouts.lattice(a, b, 2, 2), 0.3, 0.0),
    "flatter than phi (not realizable)": (lambda a, b: layouts.diagonal(a, b), 5.0, 0.0),
    "vertex 0.4e-9 off the corner (snapped)": (_near_corner(0.4e-9), 0.3, 0.0),
    "vertex 3e-9 off the corner (refused)": (_near_corner(3e-9), 0.3, 0.0),
}


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("k", [1e3, 1e-3])
def test_scaling_the_box_keeps_every_verdict(name, k):
    make, mu, mu_w = CASES[name]
    unit = Scene.from_aspect(1.2, mu=mu, wall_friction=mu_w)
    scaled = Scene.from_aspect(1.2, mu=mu, wall_friction=mu_w, width=k)
    v1, e1 = _verdict(unit, make(unit.box.width, unit.box.height))
    vk, ek = _verdict(scaled, make(scaled.box.width, scaled.box.height))
    assert vk == v1
    if e1 is not None:
        assert math.isclose(ek, e1, rel_tol=1e-12)


def test_the_snapping_cases_differ():
    # the two near-corner cases straddle the tolerance: one is snapped, the other refused
    sc = Scene.from_aspect(1.2, mu=0.3)
    snapped, _ = _verdict(sc, _near_corner(0.4e-9)(1.0, 1.2))
    refused, _ = _verdict(sc, _near_corner(3e-9)(1.0, 1.2))
    assert snapped[0] == 2 and refused[0] == "refused"
    assert DEFAULT.geometry == 1e-9


def test_tolerances_can_be_passed():
    # a looser geometric tolerance snaps what the default refuses (the tolerance is an argument)
    sc = Scene.from_aspect(1.2, mu=0.3)
    bands = _near_corner(3e-9)(1.0, 1.2)
    cfg = Configuration.from_bands(sc.box, bands, tol=Tolerances(geometry=1e-8).geometry)
    assert len(cfg.domains) == 2
    ev = evaluate(sc, cfg, Tolerances(slip_sign=1e-7, balance=1e-7))
    assert ev.realizable
