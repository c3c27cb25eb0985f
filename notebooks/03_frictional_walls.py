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
# # 3. Frictional walls: the X curve and the incomplete X
#
# *Part 3 of the sbopt tutorials (the paper's section on frictional walls).*
#
# With wall friction $\mu_w > 0$ the degeneracy of part 1 is lifted: patterns that slip on the walls pay
# for it. The X (both diagonals) does not slip on the walls, so its stress ratio is the diagonal's
#
# $$ s_X(\beta) = 1 + e_d(\beta) = 1 + \frac{\mu\,(\tan^2\beta + 1)}{\tan\beta - \mu}, $$
#
# whatever $\mu_w$ is; it is least at $\beta = \alpha_{MC}$. The paper fits its simulations with
# $\mu = 0.226$, $\mu_w = 0.12$. For flat samples it proposes an *incomplete X* (half an X on each
# confining wall, a middle X, regions slipping on the walls), written out in `docs/incomplete-x.md`.
# Here the X curve comes from sbopt's NLP of the X family (the generic machinery), the incomplete X from
# its CasADi model, and the check from the closed forms.

# %%
import math

import numpy as np

from sbopt import theory
from sbopt.friction import IncompleteXSolver, joining_aspect, locking_aspect, x_curve, x_curve_minimum
from sbopt.friction.curves import frictional_curves
from sbopt.plot import plot_frictional_curve

from IPython import get_ipython

if get_ipython() is not None:  # in Jupyter: show the Figures that sbopt.plot returns, inline
    get_ipython().run_line_magic("matplotlib", "inline")

mu, mu_w = 0.226, 0.12
aspects = np.linspace(0.35, 2.5, 12)
xs = x_curve(aspects, mu=mu, mu_w=mu_w)  # FamilySolver(x_pattern()) per aspect ratio
for t, s in xs:
    assert abs(s - theory.x_stress_ratio(t, mu)) < 1e-9 * s
t_min, s_min_x = x_curve_minimum(mu, mu_w)
print(f"X curve minimum at tan(beta) = {t_min:.4f} (beta = {math.degrees(math.atan(t_min)):.2f} deg), s = {s_min_x:.5f}")
assert abs(t_min - math.tan(theory.alpha_mc(mu))) < 1e-4  # the X's minimum is at beta = alpha_MC

# %% [markdown]
# ## The incomplete X
#
# Below the joining aspect the incomplete X beats the X; it cannot be driven below the locking aspect,
# where the wall friction holds the wedges in place. The table compares both curves; the values at
# 0.2, 0.3, 0.5 and 0.7 are those derived in `docs/incomplete-x.md`.

# %%
tj, tl = joining_aspect(mu, mu_w), locking_aspect(mu, mu_w)
print(f"incomplete X joins the X at tan(beta) = {tj:.4f}; it locks at tan(beta) = {tl:.4f}")
inc = IncompleteXSolver().sweep([0.2, 0.3, 0.5, 0.7], mu, mu_w)
print(" tan(beta)   X            incomplete X   alpha2 (deg)")
for r in inc:
    xv = theory.x_stress_ratio(r.aspect, mu) if r.aspect > mu else float("nan")
    print(f" {r.aspect:8.3f}   {xv:10.4f}   {r.stress_ratio:10.4f}   {math.degrees(r.alpha2):8.3f}")
    if r.aspect > mu:
        assert r.stress_ratio <= xv + 1e-9  # below the X where both exist (flat boxes)
assert [round(r.stress_ratio, 3) for r in inc] == [6.342, 2.796, 1.932, 1.706]

# %%
plot_frictional_curve(mu, mu_w, curves=frictional_curves(mu, mu_w, n=40))

# %% [markdown]
# ## Fitting $\mu$ and $\mu_w$ to measurements
#
# `models/data/synthetic-frictional.csv` holds synthetic measurements drawn from the incomplete-X curve
# with $\mu = 0.226$, $\mu_w = 0.12$ and error bars. The X model alone is rejected by its $\chi^2$; the
# incomplete X recovers both coefficients.

# %%
from pathlib import Path

import sbopt
from sbopt.friction.fitting import fit, read_measurements
from sbopt.plot import plot_fit

data = read_measurements(Path(sbopt.__file__).resolve().parents[2] / "models" / "data" / "synthetic-frictional.csv")
for model in ("x", "incomplete-x"):
    print(fit(data, model))
best = fit(data, "incomplete-x")
assert abs(best.params["mu"][0] - 0.226) < 3 * best.params["mu"][1] + 1e-3
plot_fit(data, best)

# %% [markdown]
# ## Beyond the paper's class: branched layouts
#
# The paper ranks layouts whose bands neither split nor merge. `rank(..., space="branched")` also
# searches templates whose bands meet at interior junctions (`sbopt.families.branched`) and the layout
# LP's polished grid mechanism. At $\tan\beta = 0.7$ the paper's space picks the X; the branched space
# finds the middle X whose arms bend, with a half X on each confining wall (`x-half-x`), lower still
# and without wall slip (`docs/frictional-optimum.md`). `optimum["space"]` says which space
# "unique" refers to.

# %%
from sbopt.configuration import Configuration
from sbopt.evaluate import evaluate
from sbopt.plot import plot_configuration
from sbopt.ranking import rank
from sbopt.scene import Scene

flat = Scene.from_aspect(0.7, mu, wall_friction=mu_w)
paper = rank(flat, max_cells=2, max_reflections=1, progress=False)
branched = rank(flat, max_cells=2, max_reflections=1, progress=False, space="branched", grid=0)
for r in (paper, branched):
    best = r.configurations[0]
    print(f"{r.optimum['space']:9s} best: {best.family:20s} s = {best.stress_ratio:.6f} unique: {r.optimum['unique']}")
best = branched.configurations[0]
ev = evaluate(flat, Configuration.from_bands(flat.box, best.bands))  # the evaluator at the ranked bands
assert abs(ev.stress_ratio - best.stress_ratio) < 1e-7 and ev.stress_ratio <= 1.6956  # issue 13's bound
assert paper.configurations[0].family == "X" and abs(paper.configurations[0].stress_ratio
                                                      - theory.x_stress_ratio(0.7, mu)) < 1e-8
plot_configuration(Configuration.from_bands(flat.box, best.bands), flat, evaluation=ev, title=best.family)
