# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 2. Detection: the segment angular correlation
#
# *Part 2 of the sbopt tutorials (the paper's section on simulations).*
#
# The paper detects bands in a simulated velocity field $\mathbf v(\mathbf r)$. It coarse-grains the
# particle velocities, takes the local shear intensity
#
# $$ I(\mathbf r) = |\nabla \mathbf v|^2, $$
#
# and correlates high-intensity points along segments of length $l$ at angle $\alpha$: $C_I(\alpha, l)$.
# The peak of $C_I$ is the band angle; the paper finds $51.5 \pm 1$ degrees, against 51 predicted from
# the measured stress ratio through $\alpha_{MC}$.
#
# First a **synthetic** field: the domains and velocities of a $3 \times 2$ lattice computed by sbopt's
# evaluator, smoothed and with noise, so the right answer is known. Then the LAMMPS excerpt shipped with
# the tests (3 frames of a real biaxial run, 596 discs).

# %%
import math
from pathlib import Path


import sbopt
from sbopt import theory
from sbopt.detection.detect import detect
from sbopt.detection.synthetic import domains_from_evaluation, synthetic_field
from sbopt.evaluate import evaluate
from sbopt.families import lattice
from sbopt.plot import plot_correlation, plot_intensity
from sbopt.scene import Scene

from IPython import get_ipython

if get_ipython() is not None:  # in Jupyter: show the Figures that sbopt.plot returns, inline
    get_ipython().run_line_magic("matplotlib", "inline")

sc = Scene.from_aspect(1.0, mu=0.3, width=1.5)
fam = lattice(3, 2)
cfg = fam.configuration(fam.theta0, sc.box)
ev = evaluate(sc, cfg)
field = synthetic_field(domains_from_evaluation(cfg, ev), (sc.box.width, sc.box.height), nx=90, ny=60,
                        width=0.02, noise=0.02, seed=1, nt=2, noise_width=0.02)
res = detect(field, segment=0.25, progress=False)
expected = math.degrees(theory.lattice_angle(3, 2, sc.box.aspect))
print(f"detected {res.angle_deg:.2f} +- {res.angle_err_deg:.2f} deg, lattice angle {expected:.2f} deg")
assert abs(res.angle_deg - expected) < 1.0
res.to_frame()

# %% [markdown]
# The intensity map shows the lattice's bands; $C_I(\alpha)$, folded so that $\alpha$ and
# $180^\circ - \alpha$ coincide, peaks at the lattice angle.

# %%
plot_intensity(field, kernel=res.kernel.kernel if res.kernel else 0.0)  # smoothed as the detection smoothed

# %%
plot_correlation(res)

# %% [markdown]
# ## The LAMMPS excerpt
#
# `tests/data/lammps_excerpt.dump`: three frames of a LAMMPS biaxial run (frictional discs,
# frictionless walls), cut to 596 discs in a window of about 27 x 22 diameters. Each frame is
# coarse-grained with a Gaussian kernel of width $W$ on its own particle extent, and the curves of the
# frames are pooled. **An excerpt this small does not determine the angle**: the statistical errors
# below are 13 to 27 degrees, and the result moves with the kernel and the segment length by more than
# that. It shows that the pipeline runs on real DEM output; the full run (2000 discs, all frames after
# the peak) gives $50.2 \pm 2.1$ degrees against 53.9 predicted from its stress ratio
# (`docs/lammps-report.md`).

# %%
from sbopt.detection.particles import coarse_grain_each, read_lammps_dump

DATA = Path(sbopt.__file__).resolve().parents[2] / "tests" / "data"
parts = read_lammps_dump(DATA / "lammps_excerpt.dump")
d = parts.mean_diameter
print(f"{parts.nt} frames, {parts.frames[0].n} discs, mean diameter {d:.3f}")
print(" kernel (d)  segment (d)  angle (deg)  error (deg)")
results = {}
for k in (1.0, 1.5, 2.0):
    fields = coarse_grain_each(parts, k * d)
    for l in (8, 10, 12):
        r = detect(fields, l * d, progress=False, width=False, kernel=0.0)  # coarse-grained: no second smoothing
        results[(k, l)] = (r, fields)
        print(f" {k:6.1f}      {l:6d}       {r.angle_deg:6.1f}       {r.angle_err_deg:5.1f}")
        assert 0 <= r.angle_deg <= 90 and r.n_points > 0 and r.angle_err_deg > 5  # honest: noisy
lam, lam_fields = results[(1.5, 10)]
plot_correlation(lam)
