"""Build the notebooks from the cells below, without outputs (reviewable as plain Python).

    python notebooks/build.py

Each notebook regenerates one part of the paper with sbopt, writes its figures into
``$SBOPT_NOTEBOOK_OUT`` (default ``figures/`` next to where it runs) and checks its numbers
against the paper's closed forms with ``assert``, so that ``tests/test_notebooks.py``
fails when a result drifts. No IPython magics: the tests execute the code cells in-process.
"""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = '''import math, os
from pathlib import Path
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
OUT = Path(os.environ.get("SBOPT_NOTEBOOK_OUT", "figures"))
OUT.mkdir(parents=True, exist_ok=True)


def show(path):
    """The saved figure, inline in Jupyter (IPython.display); just the path elsewhere."""
    try:
        from IPython.display import Image
    except ImportError:
        return path
    return Image(filename=str(path))'''


def md(text):
    return new_markdown_cell(text.strip())


def code(text):
    return new_code_cell(text.strip())


NB = {}

NB["01_theory_and_degeneracy"] = [
    md("""
# 1. Theory and the degeneracy (frictionless walls)

The paper (Stegmann, Török, Brendel, Wolf, *Minimal dissipation theory and shear bands in biaxial
tests*) computes the dissipation of a straight shear band at angle `alpha` in a box with frictionless
walls, `e_d(alpha) = mu (tan^2 alpha + 1) / (tan alpha - mu)`, and finds its minimum at the
Mohr-Coulomb angle `alpha_MC = pi/4 + phi/2`, with the stress ratio `s = (mu + sqrt(1 + mu^2))^2`.
From the measured `s = 1.54` it infers the friction `mu` (the paper quotes 0.213; its own formula
gives 0.2176, see `docs/conventions-and-decisions.md`) and predicts `alpha_MC` = 51 degrees.

Here sbopt's **generic evaluator** (arrangement, kinematics, force-balance LP) computes these numbers
for actual layouts; the closed forms of `sbopt.theory` are only the check.
"""),
    code(SETUP + '''
from sbopt import theory
from sbopt.scene import Scene
from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.families import lattice, diagonal
from sbopt.plotting import plot_configuration

mu = theory.mu_from_stress_ratio(1.54)
a_mc = theory.alpha_mc(mu)
print(f"mu = {mu:.4f}, phi = {math.degrees(theory.phi(mu)):.2f} deg, alpha_MC = {math.degrees(a_mc):.2f} deg, "
      f"s_min = {theory.stress_ratio_min(mu):.4f}")
assert abs(math.degrees(a_mc) - 51.14) < 0.01 and abs(theory.stress_ratio_min(mu) - 1.54) < 1e-12'''),
    md("""
## The diagonal band: e against its angle

A diagonal band in a box of aspect `tan(beta)` has `alpha = beta`. The evaluator is run on the diagonal
of boxes of many aspect ratios; the curve is the paper's `e_d`.
"""),
    code('''
betas = np.radians(np.linspace(math.degrees(theory.phi(mu)) + 2, 85, 40))
e_eval = []
for b in betas:
    sc = Scene.from_aspect(math.tan(b), mu=mu)
    ev = evaluate(sc, diagonal().configuration((), sc.box))
    e_eval.append(ev.dissipation)
e_eval = np.array(e_eval)
assert np.allclose(e_eval, theory.diagonal_dissipation(betas, mu), rtol=1e-9)
fig, ax = plt.subplots(figsize=(5, 3.4))
fine = np.radians(np.linspace(math.degrees(theory.phi(mu)) + 1, 86, 300))
ax.plot(np.degrees(fine), theory.diagonal_dissipation(fine, mu), "k-", lw=1, label="paper: e_d(alpha)")
ax.plot(np.degrees(betas), e_eval, "o", ms=3, label="sbopt evaluator, diagonal")
ax.axvline(math.degrees(a_mc), ls=":", label="alpha_MC")
ax.set_ylim(0, 3); ax.set_xlabel("alpha (deg)"); ax.set_ylabel("e"); ax.legend(fontsize=8)
fig.tight_layout(); fig.savefig(OUT / "01_diagonal_dissipation.png", dpi=110); plt.close(fig)
print("minimum of the evaluated points at", round(math.degrees(betas[np.argmin(e_eval)]), 1), "deg")
show(OUT / "01_diagonal_dissipation.png")'''),
    md("""
## The elementary cell: a free reflection point

The paper's elementary cell (a closed band touching all four walls, sides parallel to the diagonals)
has the diagonal's dissipation for *every* reflection point `a`: the first degeneracy.
"""),
    code('''
t = math.tan(a_mc)
sc = Scene.from_aspect(t, mu=mu)
cell = lattice(1, 1)
rows = []
for a in (0.1, 0.3, 0.5, 0.8):
    ev = evaluate(sc, cell.configuration([a], sc.box))
    rows.append((a, ev.dissipation, ev.stress_ratio))
    assert abs(ev.dissipation - theory.diagonal_dissipation(a_mc, mu)) < 1e-9
for a, e, s in rows:
    print(f"a = {a:.1f}: e = {e:.10f}, s = {s:.6f}")
show(plot_configuration(cell.configuration([0.3], sc.box), sc, OUT / "01_elementary_cell.png", title="elementary cell a=0.3"))'''),
    md("""
## q x r lattices

Cells combine into q x r lattices (neighbours mirrored so that the reflection points match). All bands
of a lattice have the angle `atan((q/r) tan beta)`, so its `e` is `e_d` at that angle: any lattice with
`q/r = tan(alpha_MC)/tan(beta)` reaches the optimum. The evaluator on lattices with arithmetic vertices:
"""),
    code('''
t = 0.6
sc = Scene.from_aspect(t, mu=mu)
print(" q x r   angle (deg)   e (evaluator)   e_d(angle) (paper)")
for q, r in [(1, 1), (2, 1), (3, 2), (4, 2), (5, 3), (4, 3)]:
    fam = lattice(q, r)
    ev = evaluate(sc, fam.configuration(fam.theta0, sc.box))
    ang = theory.lattice_angle(q, r, t)
    ref = theory.diagonal_dissipation(ang, mu)
    assert abs(ev.dissipation - ref) < 1e-8 * ref
    print(f" {q} x {r}   {math.degrees(ang):8.3f}     {ev.dissipation:.8f}     {ref:.8f}")
fam = lattice(4, 2)
show(plot_configuration(fam.configuration(fam.theta0, sc.box), sc, OUT / "01_lattice_4x2.png", title="lattice 4x2"))'''),
    md("""
## A constant stress ratio

With lattices of more and more cells, some `q/r` comes close to `tan(alpha_MC)/tan(beta)` for any box,
so the best stress ratio is nearly independent of the aspect ratio: the paper's constant `s = 1.54`.
Below, for each aspect ratio, the evaluator's best lattice with `q, r <= N`.
"""),
    code('''
aspects = np.geomspace(0.25, 4.0, 15)
fig, ax = plt.subplots(figsize=(5.2, 3.4))
for N in (1, 2, 3):
    best = []
    for t in aspects:
        sc = Scene.from_aspect(t, mu=mu)
        vals = []
        for q in range(1, N + 1):
            for r in range(1, N + 1):
                if theory.lattice_angle(q, r, t) <= theory.phi(mu) + 1e-3:
                    continue
                fam = lattice(q, r)
                ev = evaluate(sc, fam.configuration(fam.theta0, sc.box))
                if ev.realizable:
                    vals.append(ev.stress_ratio)
        best.append(min(vals))
    ax.plot(np.degrees(np.arctan(aspects)), best, "o-", ms=3, label=f"best lattice, q, r <= {N}")
    assert min(best) >= theory.stress_ratio_min(mu) - 1e-9   # the paper's lower bound
ax.axhline(theory.stress_ratio_min(mu), color="k", ls=":", label="s_min = 1.54")
ax.set_ylim(1.4, 3.0); ax.set_xlabel("beta (deg)"); ax.set_ylabel("s"); ax.legend(fontsize=8)
fig.tight_layout(); fig.savefig(OUT / "01_constant_stress_ratio.png", dpi=110); plt.close(fig)
print("spread of the best s over the aspect ratios, N = 3:", round(max(best) - min(best), 4))
show(OUT / "01_constant_stress_ratio.png")'''),
]

NB["02_detection"] = [
    md("""
# 2. Detection: the segment angular correlation

The paper detects bands in a simulated velocity field: the shear intensity `I = |grad v|^2` of the
coarse-grained field, then the correlation `C_I(alpha, l)` of high-intensity points along segments of
length `l` at angle `alpha`; its peak is the band angle (51.5 +- 1 degrees in the paper's simulations,
predicted 51 from the stress ratio).

First a **synthetic** field: the domains and velocities of a 3 x 2 lattice computed by sbopt's evaluator,
smoothed and with noise; the detected angle must be the lattice angle. Then the LAMMPS excerpt shipped
with the tests (3 frames of a real biaxial run, 596 discs).
"""),
    code(SETUP + '''
from sbopt import theory
from sbopt.scene import Scene
from sbopt.evaluate import evaluate
from sbopt.families import lattice
from sbopt.detection.synthetic import domains_from_evaluation, synthetic_field
from sbopt.detection.detect import detect

sc = Scene.from_aspect(1.0, mu=0.3, width=1.5)
fam = lattice(3, 2)
cfg = fam.configuration(fam.theta0, sc.box)
ev = evaluate(sc, cfg)
field = synthetic_field(domains_from_evaluation(cfg, ev), (sc.box.width, sc.box.height), nx=90, ny=60,
                        width=0.02, noise=0.02, seed=1, nt=2, noise_width=0.02)
res = detect(field, segment=0.25, progress=False)
expected = math.degrees(theory.lattice_angle(3, 2, sc.box.aspect))
print(f"detected {res.angle_deg:.2f} +- {res.angle_err_deg:.2f} deg, lattice angle {expected:.2f} deg")
assert abs(res.angle_deg - expected) < 1.0'''),
    code('''
from sbopt.detection.intensity import shear_intensity
I = shear_intensity(field)[0]
fig, axs = plt.subplots(1, 2, figsize=(9, 3.2))
axs[0].imshow(I, origin="lower", extent=field.extent, cmap="magma")
axs[0].set_title("shear intensity I (synthetic 3x2 lattice)", fontsize=9)
c = res.curve
axs[1].plot(c.folded_angles_deg, c.folded_values, "k.-", ms=3)
axs[1].axvline(expected, ls=":", label="lattice angle")
axs[1].set_xlabel("alpha (deg)"); axs[1].set_ylabel("C_I"); axs[1].legend(fontsize=8)
fig.tight_layout(); fig.savefig(OUT / "02_synthetic_correlation.png", dpi=110); plt.close(fig)
show(OUT / "02_synthetic_correlation.png")'''),
    md("""
## The LAMMPS excerpt

`tests/data/lammps_excerpt.dump`: three frames of a LAMMPS biaxial run (frictional discs, frictionless
walls), cut to 596 discs, a window about 27 x 22 diameters. Each frame is coarse-grained with a Gaussian
kernel on its own particle extent and the curves are pooled. **An excerpt this small does not determine
the angle**: the statistical errors below are 13 to 27 degrees, and the result moves with the kernel and
the segment length by more than that. It shows that the pipeline runs on real DEM output; the full run
(2000 discs, all frames after the peak) gives 50.2 +- 2.1 degrees against 53.9 predicted from its stress
ratio (`docs/lammps-report.md`, `benchmarks/lammps_report.py`).
"""),
    code('''
from sbopt.detection.particles import read_lammps_dump, coarse_grain_each
ROOT = Path(os.environ.get("SBOPT_ROOT", Path.cwd().parent if Path.cwd().name == "notebooks" else Path.cwd()))
parts = read_lammps_dump(ROOT / "tests" / "data" / "lammps_excerpt.dump")
d = parts.mean_diameter
print(f"{parts.nt} frames, {parts.frames[0].n} discs, mean diameter {d:.3f}")
print(" kernel (d)  segment (d)  angle (deg)  error (deg)")
results = {}
for k in (1.0, 1.5, 2.0):
    fields = coarse_grain_each(parts, k * d)
    for l in (8, 10, 12):
        r = detect(fields, l * d, progress=False, width=False)
        results[(k, l)] = r
        print(f" {k:6.1f}      {l:6d}       {r.angle_deg:6.1f}       {r.angle_err_deg:5.1f}")
        assert 0 <= r.angle_deg <= 90 and r.n_points > 0 and r.angle_err_deg > 5   # honest: noisy
lam = results[(1.5, 10)]
fig, ax = plt.subplots(figsize=(4.5, 3.2))
ax.plot(lam.curve.folded_angles_deg, lam.curve.folded_values, "k.-", ms=3)
ax.axvline(lam.angle_deg, ls=":", label=f"fit {lam.angle_deg:.1f} +- {lam.angle_err_deg:.1f} deg")
ax.set_xlabel("alpha (deg)"); ax.set_ylabel("C_I"); ax.legend(fontsize=8)
fig.tight_layout(); fig.savefig(OUT / "02_lammps_correlation.png", dpi=110); plt.close(fig)
show(OUT / "02_lammps_correlation.png")'''),
]

NB["03_frictional_walls"] = [
    md("""
# 3. Frictional walls: the X curve and the incomplete X

With wall friction the degeneracy is lifted. The X (both diagonals) does not slip on the walls, so its
stress ratio is the diagonal's `s(beta) = 1 + e_d(beta)` whatever `mu_w` is; the paper fits its
simulations with `mu = 0.226`, `mu_w = 0.12`. For flat samples it proposes an *incomplete X* (half X on
each confining wall, a middle X, grey regions slipping on the walls), written out in
`docs/incomplete-x.md`. Here the X curve comes from sbopt's NLP of the X family (generic machinery), the
incomplete X from its CasADi model, and the check from the closed forms.
"""),
    code(SETUP + '''
from sbopt import theory
from sbopt.friction import x_curve, x_curve_minimum, IncompleteXSolver, joining_aspect, locking_aspect
from sbopt.friction.plots import frictional_curves, frictional_curve_figure

mu, mu_w = 0.226, 0.12
aspects = np.linspace(0.35, 2.5, 12)
xs = x_curve(aspects, mu=mu, mu_w=mu_w)          # FamilySolver(x_pattern()) per aspect ratio
for t, s in xs:
    assert abs(s - theory.x_stress_ratio(t, mu)) < 1e-9 * s
t_min, s_min_x = x_curve_minimum(mu, mu_w)
print(f"X curve minimum at tan(beta) = {t_min:.4f} (beta = {math.degrees(math.atan(t_min)):.2f} deg), s = {s_min_x:.5f}")
assert abs(t_min - math.tan(theory.alpha_mc(mu))) < 1e-4   # the X's minimum is at beta = alpha_MC'''),
    code('''
tj, tl = joining_aspect(mu, mu_w), locking_aspect(mu, mu_w)
print(f"incomplete X joins the X at tan(beta) = {tj:.4f}; it locks at tan(beta) = {tl:.4f}")
inc = IncompleteXSolver().sweep([0.2, 0.3, 0.5, 0.7], mu, mu_w)
print(" tan(beta)   X            incomplete X   alpha2 (deg)")
for r in inc:
    xv = theory.x_stress_ratio(r.aspect, mu) if r.aspect > mu else float("nan")
    print(f" {r.aspect:8.3f}   {xv:10.4f}   {r.stress_ratio:10.4f}   {math.degrees(r.alpha2):8.3f}")
    if r.aspect > mu:
        assert r.stress_ratio <= xv + 1e-9     # below the X where both exist (flat boxes)
# docs/incomplete-x.md: 6.342 at 0.2, 2.796 at 0.3, 1.932 at 0.5, 1.706 at 0.7
assert [round(r.stress_ratio, 3) for r in inc] == [6.342, 2.796, 1.932, 1.706]'''),
    code('''
curves = frictional_curves(mu, mu_w, n=40)
show(frictional_curve_figure(OUT / "03_frictional_curve.png", mu, mu_w, curves=curves))'''),
]

NB["04_layout_search"] = [
    md("""
# 4. Layout search: one LP over all bands between grid nodes

The families above only find what they contain. `sbopt.layout` searches all rigid-block mechanisms whose
bands join nodes of a grid (discontinuity layout optimisation, `docs/layout-lp.md`). The paper's
statements it can check independently: no mechanism beats `s_min = (mu + sqrt(1 + mu^2))^2`; at
`tan(beta) = tan(alpha_MC)` the optimum reaches it on every grid (bands at alpha_MC); elsewhere the grid
optimum approaches it as the grid is refined; and with frictional walls near `tan(alpha_MC)` the X is
selected (no wall slip), with `s = s(beta)`.
"""),
    code(SETUP + '''
from sbopt import theory
from sbopt.scene import Scene
from sbopt.layout import layout_search
from sbopt.cli.layout import plot_layout

mu = 0.3
s_min = theory.stress_ratio_min(mu)
sc = Scene.from_aspect(math.tan(theory.alpha_mc(mu)), mu=mu)
r = layout_search(sc, (9, 9))
print(f"tan(beta) = tan(alpha_MC), 9x9: s = {r.stress_ratio:.10f}, s_min = {s_min:.10f}, {len(r.bands)} bands")
assert abs(r.stress_ratio - s_min) < 1e-8
assert all(abs(b.angle_deg - math.degrees(theory.alpha_mc(mu))) < 1e-6 for b in r.bands)
show(plot_layout(r, sc, OUT / "04_layout_alpha_mc.png"))'''),
    code('''
sc1 = Scene.from_aspect(1.0, mu=mu)
rows = []
for n in (3, 5, 9, 17):   # nested grids: each contains the previous one's nodes
    res = layout_search(sc1, (n, n))
    rows.append((n, res.stress_ratio, res.stress_ratio - s_min, res.candidates_total, len(res.rounds)))
print(" grid   s              s - s_min    candidates   rounds")
for n, s, err, c, k in rows:
    print(f" {n:2d}x{n:<2d}  {s:.10f}   {err:.3e}   {c:9d}   {k}")
errs = [e for _, _, e, _, _ in rows]
assert min(errs) >= -1e-9                                    # the lower bound
assert all(b <= a + 1e-12 for a, b in zip(errs, errs[1:]))   # nested refinement never raises it
plot_layout(res, sc1, OUT / "04_layout_square_17.png")
fig, ax = plt.subplots(figsize=(4.5, 3.2))
ax.loglog([n for n, *_ in rows], errs, "o-"); ax.set_xlabel("nodes per side"); ax.set_ylabel("s - s_min")
fig.tight_layout(); fig.savefig(OUT / "04_layout_convergence.png", dpi=110); plt.close(fig)
show(OUT / "04_layout_convergence.png")'''),
    code('''
mu, mu_w = 0.226, 0.12
for factor in (0.85, 1.0, 1.15):
    t = factor * math.tan(theory.alpha_mc(mu))
    scf = Scene.from_aspect(t, mu=mu, wall_friction=mu_w)
    rf = layout_search(scf, (5, 5))
    print(f"tan(beta) = {t:.3f}: s = {rf.stress_ratio:.8f}, X curve {theory.x_stress_ratio(t, mu):.8f}, "
          f"wall slips: {len(rf.wall_slips)}")
    assert abs(rf.stress_ratio - theory.x_stress_ratio(t, mu)) < 1e-7 and rf.wall_slips == ()
show(plot_layout(rf, scf, OUT / "04_layout_frictional_x.png"))'''),
]


def main():
    for name, cells in NB.items():
        for c in cells:
            if c.cell_type == "code":
                assert not any(line.lstrip().startswith(("%", "!")) for line in c.source.splitlines()), name
        nb = new_notebook(cells=cells, metadata={
            "kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"},
            "language_info": {"name": "python"}})
        nbformat.validate(nb)
        path = HERE / f"{name}.ipynb"
        nbformat.write(nb, path)
        print("wrote", path.relative_to(HERE.parent))


if __name__ == "__main__":
    main()
