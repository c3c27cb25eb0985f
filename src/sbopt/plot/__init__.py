"""Every figure of sbopt: each takes ``ax=None`` and returns the matplotlib Figure.

No function here calls ``matplotlib.use`` or pyplot: figures are made as
:class:`matplotlib.figure.Figure` objects, so a notebook's backend (``%matplotlib inline``)
is never switched and the Figure a function returns is the cell's output. Save one with
``fig.savefig(path)`` or :func:`save`; the command line alone writes files (``--out DIR``,
``--format png|pdf|svg``).

| function | figure |
|---|---|
| :func:`plot_configuration` | a layout: domains coloured by velocity direction, arrows, scene and s in the title |
| :func:`plot_stress_ratio_curve` | a catalogue's best class against tan(beta), one curve per (mu, mu_w) |
| :func:`plot_class_dissipation` | e of each layout in the best classes against tan(beta) |
| :func:`plot_layout` | the mechanism of the layout LP |
| :func:`plot_intensity`, :func:`plot_correlation` | the detection: shear intensity map, C_I(alpha) |
| :func:`plot_fit` | measured stress ratios, the fitted curve and the residuals |
| :func:`plot_frictional_curve` | the X and the incomplete X of frictional walls against beta |
| :func:`comparison_figure` | a DEM run against the theory: intensity map with the predicted pattern, s(strain) |
"""

from sbopt.plot._base import FORMATS, save
from sbopt.plot.catalogue import plot_class_dissipation, plot_stress_ratio_curve
from sbopt.plot.configuration import plot_configuration, quadrant_colour
from sbopt.plot.detection import plot_correlation, plot_intensity
from sbopt.plot.fit import plot_fit
from sbopt.plot.friction import plot_frictional_curve
from sbopt.plot.dem import comparison_figure
from sbopt.plot.layout import plot_layout

__all__ = ["FORMATS", "save", "plot_configuration", "quadrant_colour", "plot_stress_ratio_curve",
           "plot_class_dissipation", "plot_layout", "plot_intensity", "plot_correlation", "plot_fit",
           "plot_frictional_curve", "comparison_figure"]
