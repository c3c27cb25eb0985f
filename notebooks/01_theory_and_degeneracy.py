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
# # 1. Theory and the degeneracy (frictionless walls)
#
# *Part 1 of the sbopt tutorials, after Stegmann, Török, Brendel and Wolf, "Minimal dissipation theory
# and shear bands in biaxial tests", Granular Matter. The conventions are in `docs/model-conventions.md`.*
#
# A biaxial sample fills the box $[0, L_x] \times [0, L_y]$ with aspect ratio $\tan\beta = L_y / L_x$.
# The compressing walls (bottom, top) move inwards at the strain rate $|\dot\varepsilon_{yy}|$, the
# confining walls (left, right) outwards under the stress $\sigma_{xx}$. Shear bands cut the sample into
# rigid domains sliding along the bands with Coulomb friction $\mu$. The principle of minimal dissipation
# selects the band pattern whose dissipation rate is least. sbopt reports it as
#
# $$ e = \frac{\dot E}{|\dot\varepsilon_{yy}|\, \sigma_{xx}\, V}, \qquad s = \frac{\sigma_{yy}}{\sigma_{xx}} = 1 + e, $$
#
# the second equation being the energy balance (the work of the walls equals the dissipation).
#
# For a single straight band at angle $\alpha$ (between the band's normal and the $y$ axis) with
# frictionless walls, the paper finds
#
# $$ e_d(\alpha) = \frac{\mu\,(\tan^2\alpha + 1)}{\tan\alpha - \mu}, $$
#
# least at the Mohr-Coulomb angle $\alpha_{MC} = \pi/4 + \varphi/2$, $\varphi = \arctan\mu$, where
# $s_{min} = (\mu + \sqrt{1 + \mu^2})^2$. From the measured $s = 1.54$ follows $\mu$ and the predicted
# band angle. Here sbopt's **generic evaluator** (noding of the bands, kinematics, force-balance LP)
# computes these numbers for actual layouts; the closed forms of `sbopt.theory` are only the check.

# %%
import math

import numpy as np
from matplotlib.figure import Figure

from sbopt import theory
from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.families import diagonal, lattice
from sbopt.plot import plot_configuration
from sbopt.scene import Scene

from IPython import get_ipython

if get_ipython() is not None:  # in Jupyter: show the Figures that sbopt.plot returns, inline
    get_ipython().run_line_magic("matplotlib", "inline")

mu = theory.mu_from_stress_ratio(1.54)
a_mc = theory.alpha_mc(mu)
print(f"mu = {mu:.4f}, phi = {math.degrees(theory.phi(mu)):.2f} deg, alpha_MC = {math.degrees(a_mc):.2f} deg, "
      f"s_min = {theory.stress_ratio_min(mu):.4f}")
assert abs(math.degrees(a_mc) - 51.14) < 0.01 and abs(theory.stress_ratio_min(mu) - 1.54) < 1e-12

# %% [markdown]
# ## The diagonal band: $e$ against its angle
#
# A diagonal band in a box of aspect $\tan\beta$ has $\alpha = \beta$. We run the evaluator on the
# diagonal of boxes of many aspect ratios and compare with the paper's $e_d(\alpha)$.

# %%
betas = np.radians(np.linspace(math.degrees(theory.phi(mu)) + 2, 85, 40))
e_eval = []
for b in betas:
    sc = Scene.from_aspect(math.tan(b), mu=mu)
    e_eval.append(evaluate(sc, diagonal().configuration((), sc.box)).dissipation)
e_eval = np.array(e_eval)
assert np.allclose(e_eval, theory.diagonal_dissipation(betas, mu), rtol=1e-9)

fig = Figure(figsize=(5, 3.4), layout="constrained")
ax = fig.add_subplot()
fine = np.radians(np.linspace(math.degrees(theory.phi(mu)) + 1, 86, 300))
ax.plot(np.degrees(fine), theory.diagonal_dissipation(fine, mu), "k-", lw=1, label="paper: $e_d(\\alpha)$")
ax.plot(np.degrees(betas), e_eval, "o", ms=3, label="sbopt evaluator, diagonal")
ax.axvline(math.degrees(a_mc), ls=":", label="$\\alpha_{MC}$")
ax.set_ylim(0, 3)
ax.set_xlabel("alpha (deg)")
ax.set_ylabel("e")
ax.legend(fontsize=8)
print("minimum of the evaluated points at", round(math.degrees(betas[np.argmin(e_eval)]), 1), "deg")
fig

# %% [markdown]
# ## The elementary cell: a free reflection point
#
# The paper's elementary cell is a closed band touching all four walls, its sides parallel to the
# diagonals. At $\tan\beta = \tan\alpha_{MC}$ it has the diagonal's dissipation for *every* position $a$
# of its reflection points: the first degeneracy. The central domain rests (drawn white and hatched).

# %%
t = math.tan(a_mc)
sc = Scene.from_aspect(t, mu=mu)
cell = lattice(1, 1)
for a in (0.1, 0.3, 0.5, 0.8):
    ev = evaluate(sc, cell.configuration([a], sc.box))
    print(f"a = {a:.1f}: e = {ev.dissipation:.10f}, s = {ev.stress_ratio:.6f}")
    assert abs(ev.dissipation - theory.diagonal_dissipation(a_mc, mu)) < 1e-9
plot_configuration(cell.configuration([0.3], sc.box), sc, title="elementary cell, a = 0.3")

# %% [markdown]
# ## $q \times r$ lattices
#
# Cells combine into $q \times r$ lattices, neighbours mirrored so that the reflection points match.
# All bands of a lattice have the angle $\alpha = \arctan\big((q/r)\tan\beta\big)$, so its $e$ is
# $e_d$ at that angle: any lattice with $q/r = \tan\alpha_{MC}/\tan\beta$ reaches the optimum.

# %%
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
plot_configuration(fam.configuration(fam.theta0, sc.box), sc, title="lattice 4x2")

# %% [markdown]
# ## A constant stress ratio
#
# With more and more cells, some $q/r$ comes close to $\tan\alpha_{MC}/\tan\beta$ in any box, so the
# best stress ratio is nearly independent of the aspect ratio: the paper's constant $s = 1.54$.
# Below, for each aspect ratio, the evaluator's best lattice with $q, r \le N$; no lattice goes below
# $s_{min}$.

# %%
aspects = np.geomspace(0.25, 4.0, 15)
fig = Figure(figsize=(5.2, 3.4), layout="constrained")
ax = fig.add_subplot()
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
    assert min(best) >= theory.stress_ratio_min(mu) - 1e-9  # the paper's lower bound
ax.axhline(theory.stress_ratio_min(mu), color="k", ls=":", label="$s_{min}$ = 1.54")
ax.set_ylim(1.4, 3.0)
ax.set_xlabel("beta (deg)")
ax.set_ylabel("s")
ax.legend(fontsize=8)
print("spread of the best s over the aspect ratios, N = 3:", round(max(best) - min(best), 4))
fig
