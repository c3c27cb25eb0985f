"""Run directories written by ``sbopt simulate``, and reading them back with checks.

Layout of ``DIR``::

    inputs.json   the exact parameters (seed included), the LAMMPS version, the servo constants
    initial.data  the LAMMPS data file of the generated discs (positions, diameters)
    commands.lammps  the LAMMPS set-up commands issued (the servo's per-chunk updates are not listed)
    walls.txt     one row per servo chunk, columns ``HEADER`` of :mod:`sbopt.dem.series`
    dump.txt      LAMMPS text dump of the shearing stage (id radius mass x y vx vy omegaz fx fy)
    run.json      written last: {"status": "complete", "rows": ..., "frames": ..., "inertial_number": ...}

A directory without ``run.json``, or whose ``walls.txt`` / ``dump.txt`` hold fewer rows or
frames than ``run.json`` records, is incomplete (a killed or truncated run): :func:`read_run_dir`
raises :class:`InputError` naming the file.
"""

from __future__ import annotations

import json
from pathlib import Path

from sbopt.dem.series import WallSeries, read_table, read_walls
from sbopt.errors import InputError

__all__ = ["RUN_FILES", "read_run_dir", "count_frames", "write_json"]

RUN_FILES = ("inputs.json", "walls.txt", "dump.txt", "run.json")


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")
    tmp.replace(path)


def count_frames(path: Path) -> int:
    """Number of ``ITEM: TIMESTEP`` lines of a LAMMPS text dump (cheap: no parsing of atoms)."""
    n = 0
    with open(path, "rb") as fh:
        for line in fh:
            if line.startswith(b"ITEM: TIMESTEP"):
                n += 1
    return n


def _json(path: Path) -> dict:
    try:
        d = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise InputError(f"{path}: not valid JSON (truncated run directory?)") from None
    if not isinstance(d, dict):
        raise InputError(f"{path}: expected a JSON object")
    return d


def read_run_dir(path: str | Path) -> tuple[WallSeries, Path, dict]:
    """``(shearing-stage series, dump path, info)`` of a run directory; InputError if it is incomplete."""
    d = Path(path)
    if not d.is_dir():
        raise InputError(f"{d}: no such run directory")
    missing = [f for f in RUN_FILES if not (d / f).is_file()]
    if missing:
        hint = " (the run did not finish)" if "run.json" in missing and len(missing) == 1 else ""
        raise InputError(f"{d}: missing {', '.join(missing)}{hint}; a run directory of sbopt simulate "
                         f"holds {', '.join(RUN_FILES)}")
    run, inputs = _json(d / "run.json"), _json(d / "inputs.json")
    if run.get("status") != "complete":
        raise InputError(f"{d / 'run.json'}: status is {run.get('status')!r}, not 'complete'")
    for key in ("rows", "frames"):
        if not isinstance(run.get(key), int):
            raise InputError(f"{d / 'run.json'}: field '{key}' must be an integer")
    _, table = read_table(d / "walls.txt")
    if table.shape[0] != run["rows"]:
        raise InputError(f"{d / 'walls.txt'}: {table.shape[0]} rows, run.json records {run['rows']} (truncated?)")
    nf = count_frames(d / "dump.txt")
    if nf != run["frames"]:
        raise InputError(f"{d / 'dump.txt'}: {nf} frames, run.json records {run['frames']} (truncated?)")
    series = read_walls(d / "walls.txt")
    params = inputs.get("parameters", {})
    info = {"run_dir": str(d), "aspect_initial": params.get("aspect"), "aspect": params.get("aspect"),
            "particles": params.get("particles"), "seed": params.get("seed"),
            "mu_micro": params.get("mu_micro"), "wall_friction_micro": params.get("wall_friction_micro"),
            "inertial_number": run.get("inertial_number")}
    return series, d / "dump.txt", info
