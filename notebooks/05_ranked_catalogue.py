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
# # 5. A ranked catalogue, read back into a DataFrame
#
# *Part 5 of the sbopt tutorials: the paper's selection by minimal dissipation, over many patterns and
# many boxes at once.*
#
# `sbopt.ranking.rank` solves every family of band patterns (the X, $q \times r$ lattices, reflecting
# paths, mirror pairs) for one scene, ranks their optima by $e$, and groups equal optima into classes:
# the paper's degeneracy appears as a class with several members. `sbopt.catalogue.sweep` ranks a sweep
# of scenes; `write_catalogue` stores it as JSON and CSV, and `read_catalogue` gives it back. Here the
# catalogue is written into a temporary directory (never the working directory) and read back into a
# pandas DataFrame.

# %%
import tempfile

import numpy as np

from sbopt import theory
from sbopt.catalogue import read_catalogue, sweep, write_catalogue
from sbopt.plot import plot_class_dissipation, plot_stress_ratio_curve
from sbopt.ranking import rank
from sbopt.scene import Scene

from IPython import get_ipython

if get_ipython() is not None:  # in Jupyter: show the Figures that sbopt.plot returns, inline
    get_ipython().run_line_magic("matplotlib", "inline")

mu = theory.mu_from_stress_ratio(1.54)
r = rank(Scene.from_aspect(0.6, mu=mu), max_cells=2, max_reflections=1, progress=False)
r

# %% [markdown]
# At $\tan\beta = 0.6$, $\tan\alpha_{MC}/\tan\beta \approx 2.07$ is close to 2: the $2 \times 1$ lattice
# and the reflecting path that is half of it tie, just above $s_{min} = 1.54$.

# %%
df = r.to_frame()
assert df["stress_ratio"].min() >= theory.stress_ratio_min(mu) - 1e-9
df[["family", "class", "dissipation", "stress_ratio"]].head(6)

# %% [markdown]
# ## A sweep over the aspect ratio and two values of $\mu$

# %%
base = Scene.from_aspect(1.0, mu=mu)
cat = sweep(base, np.linspace(0.4, 2.0, 5), [mu, 0.3], max_cells=2, max_reflections=1, workers=1, progress=False)
with tempfile.TemporaryDirectory() as tmp:
    write_catalogue(cat, tmp, figures=False)
    back = read_catalogue(tmp)
frame = back.to_frame()
best = frame[frame["rank"] == 0][["aspect", "mu", "family", "stress_ratio"]]
for _, row in best.iterrows():
    assert row["stress_ratio"] >= theory.stress_ratio_min(row["mu"]) - 1e-9  # the paper's lower bound
best

# %%
plot_stress_ratio_curve(back)

# %%
plot_class_dissipation(back)
