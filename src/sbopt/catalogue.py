"""Catalogues: rankings over a sweep of scenes, written as JSON + CSV + figures and read back.

A sweep runs one :func:`sbopt.ranking.rank` per scene, on a local process pool by
default or on a Dask distributed cluster (``scheduler=ADDRESS``). Each worker keeps
its compiled NLPs between scenes. The JSON catalogue holds, for every configuration,
its family as plain data (:mod:`sbopt.families.spec`) and its parameters, so
:func:`rebuild` gives back the layout.

Examples
--------
>>> from sbopt.scene import Scene
>>> cat = sweep(Scene.from_aspect(1.0, mu=0.3), [0.8, 1.2], max_cells=1, max_reflections=0,
...             workers=1, progress=False)
>>> [round(r.scene.box.aspect, 3) for r in cat.rankings]
[0.8, 1.2]
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from sbopt.configuration import Configuration
from sbopt.errors import InputError
from sbopt.families.spec import family_from_spec
from sbopt.ranking import RankedConfiguration, Ranking, rank
from sbopt.scene import Scene

__all__ = ["Catalogue", "sweep", "write_catalogue", "read_catalogue", "rebuild", "parse_range", "range_size",
           "processes", "estimate_memory", "SCHEMA", "SCENE_BYTES", "ENTRY_BYTES"]

SCHEMA = "sbopt.catalogue/2"
#: Older schemas read as they are (/1: configurations without their bands, rebuilt from the family spec;
#: settings without the searched space, which was the paper's).
READABLE = ("sbopt.catalogue/1", SCHEMA)


@dataclass(frozen=True)
class Catalogue:
    rankings: tuple[Ranking, ...]
    settings: dict

    def to_dict(self) -> dict[str, Any]:
        return {"schema": SCHEMA, "settings": self.settings, "rankings": [r.to_dict() for r in self.rankings]}

    def to_frame(self):
        """One row per (scene, configuration) as a pandas DataFrame (:func:`sbopt.frames.catalogue_frame`)."""
        from sbopt.frames import catalogue_frame

        return catalogue_frame(self)

    def __repr__(self) -> str:
        from sbopt.reprs import catalogue_repr

        return catalogue_repr(self)

    @classmethod
    def from_dict(cls, d) -> "Catalogue":
        if d.get("schema") not in READABLE:
            raise InputError(f"not a sbopt catalogue (schema {d.get('schema')!r}, expected one of {list(READABLE)})")
        return cls(tuple(Ranking.from_dict(r) for r in d["rankings"]), dict(d["settings"]))


#: The most points a range may have (the memory estimate refuses far fewer; this keeps the counts finite).
MAX_POINTS = 10**9


def _range_parts(text: str, name: str) -> tuple[float, float, int]:
    """``"A:B:N"`` -> ``(A, B, N)`` checked (``"A"`` alone: ``(A, A, 1)``), nothing allocated."""
    try:
        parts = [float(p) for p in text.split(":")]
    except ValueError:
        raise InputError(f"{name} must be A:B:N or a single number, got {text!r}") from None
    if not all(np.isfinite(parts)):
        raise InputError(f"{name} must hold finite numbers, got {text!r}")
    if len(parts) == 1:
        return parts[0], parts[0], 1
    if len(parts) != 3 or parts[2] != int(parts[2]) or not 1 <= parts[2] <= MAX_POINTS:
        raise InputError(f"{name} must be A:B:N with N an integer from 1 to {MAX_POINTS:.0e}, got {text!r}")
    return parts[0], parts[1], int(parts[2])


def range_size(text: str, name: str) -> int:
    """How many points :func:`parse_range` gives, without making them.

    >>> range_size("0.5:2:1000000000", "--aspect-range"), range_size("0.3", "--mu-range")
    (1000000000, 1)
    """
    return _range_parts(text, name)[2]


def parse_range(text: str, name: str) -> np.ndarray:
    """``"A:B:N"`` -> N points from A to B (``"A"`` alone: one point)."""
    a, b, n = _range_parts(text, name)
    return np.linspace(a, b, n)


#: Bytes a sweep holds per scene (the scene, its task and its ranking's frame) and per (scene, family)
#: entry of the rankings, until the catalogue is written: the rankings as returned, as objects, as
#: dicts again and as JSON text, 7.6 to 9.5 kB per entry measured with tracemalloc (1x1 / 1, 2x2 / 0,
#: 3x3 / 2); 12 kB leaves a margin.
SCENE_BYTES, ENTRY_BYTES = 4096, 12288


def processes(workers: int | None, scheduler: str | None, n_scenes: int) -> int:
    """Local processes that rank at once: none with a Dask ``scheduler`` (the cluster ranks), one when
    serial, else the pool's size (``workers``, default all cores) but no more than the scenes."""
    if scheduler:
        return 0
    if workers == 1 or n_scenes == 1:
        return 1
    return max(1, min(int(workers or os.cpu_count() or 1), int(n_scenes)))


def estimate_memory(n_scenes: int, n_families: int, max_cells: int, workers: int | None = None,
                    scheduler: str | None = None) -> float:
    """Peak bytes of a sweep of ``n_scenes`` rankings of ``n_families`` families: each local process's
    ranking (:func:`sbopt.search.generate.estimate_memory`) and everything held until the catalogue is
    written (:data:`SCENE_BYTES`, :data:`ENTRY_BYTES`). Its work is ``n_scenes * n_families`` solves.

    >>> round(estimate_memory(10**6, 22, 3, workers=2) / 2**30, 1)   # the rankings held dominate
    255.9
    """
    from sbopt.search.generate import estimate_memory as ranking_memory

    per = ranking_memory(max_cells, 1)
    return per * processes(workers, scheduler, n_scenes) + float(n_scenes) * (SCENE_BYTES + n_families * ENTRY_BYTES)


def _rank_task(scene_dict: dict, max_cells: int, max_reflections: int, space: str = "paper",
               grid: int | None = None) -> dict:
    return rank(Scene.from_dict(scene_dict), max_cells=max_cells, max_reflections=max_reflections,
                progress=False, space=space, grid=grid).to_dict()


def sweep(base: Scene, aspects: Sequence[float], mus: Sequence[float] | None = None,
          wall_frictions: Sequence[float] | None = None, max_cells: int = 3, max_reflections: int = 2,
          workers: int | None = None, scheduler: str | None = None, progress: bool = True,
          space: str = "paper", grid: int | None = None) -> Catalogue:
    """Rank every combination of aspect ratio, ``mu`` and ``mu_w`` (defaults: those of ``base``), each in
    the searched ``space`` with the layout-LP candidate on ``grid`` (:func:`sbopt.ranking.rank`)."""
    from sbopt.search.generate import check_space
    from sbopt.search.grid import check_grid

    check_space(space)
    if grid is not None:
        check_grid(grid)
    scenes = [base.replace(aspect=float(a), mu=float(m), wall_friction=float(w))
              for m in (mus if mus is not None else [base.mu])
              for w in (wall_frictions if wall_frictions is not None else [base.wall_friction])
              for a in aspects]
    if not scenes:
        raise InputError("the sweep has no scenes (empty aspect range)")
    args = [(s.to_dict(), max_cells, max_reflections, space, grid) for s in scenes]
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(args), desc="scenes")
    results: list[dict | None] = [None] * len(args)
    if scheduler:
        from dask.distributed import Client, as_completed

        with Client(scheduler) as client:
            futs = {client.submit(_rank_task, *a, pure=False): i for i, a in enumerate(args)}
            for fut in as_completed(futs):
                results[futs[fut]] = fut.result()
                if bar:
                    bar.update()
    elif workers == 1 or len(args) == 1:
        for i, a in enumerate(args):
            results[i] = _rank_task(*a)
            if bar:
                bar.update()
    else:
        from concurrent.futures import ProcessPoolExecutor, as_completed as done

        with ProcessPoolExecutor(max_workers=processes(workers, None, len(args))) as pool:
            futs = {pool.submit(_rank_task, *a): i for i, a in enumerate(args)}
            for fut in done(futs):
                results[futs[fut]] = fut.result()
                if bar:
                    bar.update()
    if bar:
        bar.close()
    from sbopt.search.grid import DEFAULT_GRID

    effective = (DEFAULT_GRID if space == "branched" else 0) if grid is None else grid
    settings = {"max_cells": max_cells, "max_reflections": max_reflections, "space": space, "grid": effective,
                "base": base.to_dict(),
                "engine": "dask" if scheduler else ("serial" if workers == 1 else "processes")}
    return Catalogue(tuple(Ranking.from_dict(r) for r in results), settings)


def rebuild(conf: RankedConfiguration, scene: Scene) -> Configuration:
    """The layout of a catalogue entry: its bands, or (entries written before they carried bands) its
    family spec and parameters."""
    if conf.bands:
        return Configuration.from_bands(scene.box, [list(b) for b in conf.bands])
    return family_from_spec(conf.spec).configuration(conf.params, scene.box)


_CSV_FIELDS = ["aspect", "mu", "wall_friction", "rank", "family", "label", "class", "dissipation",
               "stress_ratio", "realizable", "optimum", "params", "angles_deg"]


def write_catalogue(cat: Catalogue, out: str | Path, figures: bool = True) -> dict[str, Path]:
    """Write ``catalogue.json``, ``summary.csv`` and (``figures``) PNG figures into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"json": out / "catalogue.json", "csv": out / "summary.csv"}
    paths["json"].write_text(json.dumps(cat.to_dict(), indent=1, allow_nan=False))
    with open(paths["csv"], "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=_CSV_FIELDS)
        w.writeheader()
        for r in cat.rankings:
            for k, c in enumerate(r.configurations):
                w.writerow({"aspect": r.scene.box.aspect, "mu": r.scene.mu, "wall_friction": r.scene.wall_friction,
                            "rank": k, "family": c.family, "label": c.label, "class": c.class_id,
                            "dissipation": repr(c.dissipation), "stress_ratio": repr(c.stress_ratio),
                            "realizable": c.realizable, "optimum": c.class_id == 0,
                            "params": " ".join(repr(p) for p in c.params),
                            "angles_deg": " ".join(f"{a:.12g}" for a in c.angles_deg)})
    if figures:
        from sbopt import plotting

        paths["stress_ratio"] = plotting.plot_stress_ratio_curve(cat, out / "stress_ratio.png")
        paths["classes"] = plotting.plot_class_dissipation(cat, out / "dissipation_classes.png")
        r0 = cat.rankings[len(cat.rankings) // 2]
        if r0.configurations:
            c0 = r0.configurations[0]
            paths["optimum"] = plotting.plot_configuration(rebuild(c0, r0.scene), r0.scene, out / "optimum.png",
                                                           title=c0.label)
    return paths


def read_catalogue(path: str | Path) -> Catalogue:
    """Read a catalogue written by :func:`write_catalogue` (its directory or its JSON file)."""
    p = Path(path)
    if p.is_dir():
        p = p / "catalogue.json"
    if not p.is_file():
        raise InputError(f"{path}: no catalogue.json there")
    try:
        return Catalogue.from_dict(json.loads(p.read_text()))
    except (json.JSONDecodeError, KeyError) as exc:
        raise InputError(f"{p}: not a readable catalogue ({exc})") from None
