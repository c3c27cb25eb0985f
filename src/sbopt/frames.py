"""Results as pandas DataFrames: the tables behind ``to_frame()`` of rankings, catalogues and detections.

Each frame holds the numbers of the result's JSON, unrounded where the JSON is, so a
frame and its JSON agree value for value. pandas is imported only when a frame is made.

Examples
--------
>>> from sbopt.scene import Scene
>>> from sbopt.ranking import rank
>>> r = rank(Scene.from_aspect(1.0, mu=0.3), max_cells=1, max_reflections=0, progress=False)
>>> df = ranking_frame(r)
>>> list(df.columns[:4]), bool(df["dissipation"].is_monotonic_increasing)
(['family', 'label', 'class', 'dissipation'], True)
"""

from __future__ import annotations

__all__ = ["ranking_frame", "catalogue_frame", "detection_frame", "RANKING_COLUMNS"]

RANKING_COLUMNS = ["family", "label", "class", "dissipation", "stress_ratio", "realizable", "degenerate",
                   "params", "angles_deg"]


def _rows(ranking) -> list[dict]:
    return [{"family": c.family, "label": c.label, "class": c.class_id, "dissipation": c.dissipation,
             "stress_ratio": c.stress_ratio, "realizable": c.realizable, "degenerate": c.degenerate,
             "params": tuple(c.params), "angles_deg": tuple(c.angles_deg)} for c in ranking.configurations]


def ranking_frame(ranking):
    """One row per configuration, best first (index: rank)."""
    import pandas as pd

    df = pd.DataFrame(_rows(ranking), columns=RANKING_COLUMNS)
    df.index.name = "rank"
    return df


def catalogue_frame(catalogue):
    """One row per (scene, configuration): the scene's aspect, mu, mu_w and the ranking's columns."""
    import pandas as pd

    rows = []
    for r in catalogue.rankings:
        for k, row in enumerate(_rows(r)):
            rows.append({"aspect": r.scene.box.aspect, "mu": r.scene.mu, "wall_friction": r.scene.wall_friction,
                         "rank": k, **row})
    return pd.DataFrame(rows, columns=["aspect", "mu", "wall_friction", "rank"] + RANKING_COLUMNS)


def detection_frame(result):
    """One row: the angle, its error (and the jackknife's), the width and the pairs at the angle."""
    import pandas as pd

    return pd.DataFrame([{"angle_deg": result.angle_deg, "angle_err_deg": result.angle_err_deg,
                          "jackknife_err_deg": result.jackknife_err_deg, "width": result.width,
                          "n_points": result.n_points}])
