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
# # 4. Layout search: one LP over all bands between grid nodes
#
# *Part 4 of the sbopt tutorials: a check of the paper's lower bound by a method that does not assume
# any band pattern.*
#
# The families of parts 1 and 3 only find what they contain. `sbopt.layout` searches all rigid-block
# mechanisms whose bands join nodes of an $n_x \times n_y$ grid (discontinuity layout optimisation,
# `docs/layout-lp.md`): a linear program in the slips of all candidate bands. The paper's statements it
# checks independently:
#
# * no mechanism beats $s_{min} = (\mu + \sqrt{1 + \mu^2})^2$;
# * at $\tan\beta = \tan\alpha_{MC}$ the optimum reaches it on every grid, with bands at $\alpha_{MC}$;
# * elsewhere the grid optimum approaches it as the grid is refined;
# * with frictional walls near $\tan\alpha_{MC}$ the X is selected (no wall slip), with $s = s_X(\beta)$.

# %%
import math

from matplotlib.figure import Figure

from sbopt import theory
from sbopt.layout import layout_search
from sbopt.plot import plot_layout
from sbopt.scene import Scene

from IPython import get_ipython

if get_ipython() is not None:  # in Jupyter: show the Figures that sbopt.plot returns, inline
    get_ipython().run_line_magic("matplotlib", "inline")

mu = 0.3
s_min = theory.stress_ratio_min(mu)
sc = Scene.from_aspect(math.tan(theory.alpha_mc(mu)), mu=mu)
r = layout_search(sc, (9, 9))
print(f"tan(beta) = tan(alpha_MC), 9x9: s = {r.stress_ratio:.10f}, s_min = {s_min:.10f}, {len(r.bands)} bands")
assert abs(r.stress_ratio - s_min) < 1e-8
assert all(abs(b.angle_deg - math.degrees(theory.alpha_mc(mu))) < 1e-6 for b in r.bands)
plot_layout(r, sc)

# %% [markdown]
# ## Refinement in a square box
#
# Nested grids (each contains the previous one's nodes) can only lower the optimum, and never below
# $s_{min}$.

# %%
sc1 = Scene.from_aspect(1.0, mu=mu)
rows = []
for n in (3, 5, 9, 17):
    res = layout_search(sc1, (n, n))
    rows.append((n, res.stress_ratio, res.stress_ratio - s_min, res.candidates_total, len(res.rounds)))
print(" grid   s              s - s_min    candidates   rounds")
for n, s, err, c, k in rows:
    print(f" {n:2d}x{n:<2d}  {s:.10f}   {err:.3e}   {c:9d}   {k}")
errs = [e for _, _, e, _, _ in rows]
assert min(errs) >= -1e-9  # the lower bound
assert all(b <= a + 1e-12 for a, b in zip(errs, errs[1:]))  # nested refinement never raises it
fig = Figure(figsize=(4.5, 3.2), layout="constrained")
ax = fig.add_subplot()
ax.loglog([n for n, *_ in rows], errs, "o-")
ax.set_xlabel("nodes per side")
ax.set_ylabel("s - s_min")
fig

# %%
plot_layout(res, sc1)

# %% [markdown]
# ## Frictional walls select the X

# %%
mu, mu_w = 0.226, 0.12
for factor in (0.85, 1.0, 1.15):
    t = factor * math.tan(theory.alpha_mc(mu))
    scf = Scene.from_aspect(t, mu=mu, wall_friction=mu_w)
    rf = layout_search(scf, (5, 5))
    print(f"tan(beta) = {t:.3f}: s = {rf.stress_ratio:.8f}, X curve {theory.x_stress_ratio(t, mu):.8f}, "
          f"wall slips: {len(rf.wall_slips)}")
    assert abs(rf.stress_ratio - theory.x_stress_ratio(t, mu)) < 1e-7 and rf.wall_slips == ()
plot_layout(rf, scf)
