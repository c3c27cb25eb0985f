"""``sbopt detect FILE --segment L [--kernel W]``: the band angle and width in a field.

Reads a gridded field (``.npz``) or particle data (CSV, ``.npz``, LAMMPS text
dump), coarse-grains particles with a Gaussian kernel, computes ``C_I`` and
prints the JSON
``{"angle_deg", "angle_err_deg", "width", "n_points"}``; writes the intensity map
and the ``C_I(alpha)`` curve as figures into ``--out DIR`` when it is given (never otherwise).

``add_parser(subparsers)`` registers ``detect``; ``run(args)`` returns the JSON-able
dict and raises :class:`sbopt.errors.InputError` on bad input.
"""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path

import numpy as np

from sbopt.detection.correlation import DetectionError
from sbopt.detection.detect import DetectionResult, detect
from sbopt.detection.fields import FieldError, VelocityField, is_grid_npz, load_field_npz
from sbopt.detection.particles import (
    ParticleError,
    Particles,
    coarse_grain,
    coarse_grain_each,
    read_lammps_dump,
    read_particles_csv,
    read_particles_npz,
)
from sbopt.cli.validate import add_figure_args, output_dir
from sbopt.errors import InputError
from sbopt.resources import check_memory

__all__ = ["add_parser", "run", "load_input", "parse_snapshots", "write_figures", "coarse_grain_memory"]

log = logging.getLogger("sbopt")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``detect`` sub-command on an ``argparse`` sub-parsers object."""
    p = subparsers.add_parser(
        "detect",
        help="detect the shear-band angle and width in a velocity field or particle data",
        description="Segment angular correlation C_I of the shear intensity |grad v|^2 "
        "(Gaussian fit of its peak), band angle folded into (0, 90] degrees.",
    )
    p.add_argument("file", help="input: gridded .npz (x, y, vx, vy), particle .npz/.csv, or LAMMPS text dump")
    p.add_argument("--segment", type=float, required=True, help="segment length L (units of the data)")
    p.add_argument("--kernel", type=float, default=None,
                   help="Gaussian coarse-graining width W (standard deviation, units of the data; "
                   "particle data only; default: the mean particle diameter)")
    p.add_argument("--spacing", type=float, default=None, help="coarse-graining grid spacing (default W/2)")
    p.add_argument("--box", type=float, nargs=4, metavar=("X0", "X1", "Y0", "Y1"), default=None,
                   help="box of the particle data (default: each frame's particle extent)")
    p.add_argument("--input-format", choices=("auto", "npz", "csv", "lammps"), default="auto",
                   help="format of FILE (default: from the suffix, or a LAMMPS dump by its first line)")
    p.add_argument("--snapshots", default=None, help="snapshot selection START:STOP[:STEP] (python slice)")
    p.add_argument("--step", type=float, default=1.0, help="angle step in degrees (divides 180; default 1)")
    add_figure_args(p, "the intensity map and the C_I(alpha) curve (<stem>_intensity, <stem>_correlation)")
    p.add_argument("--no-figures", action="store_true", help="do not write figures even with --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


def parse_snapshots(text: str | None):
    """``"a:b:c"`` -> ``slice(a, b, c)``; ``"7"`` -> ``[7]``; None -> all."""
    if text is None:
        return slice(None)
    try:
        parts = [int(p) if p.strip() else None for p in text.split(":")]
    except ValueError:
        raise InputError(f"--snapshots must be START:STOP[:STEP] or an index (integers), got {text!r}") from None
    if len(parts) == 1:
        return [parts[0]] if parts[0] is not None else slice(None)
    if len(parts) > 3 or (len(parts) == 3 and parts[2] == 0):
        raise InputError(f"--snapshots must be START:STOP[:STEP] with STEP != 0, got {text!r}")
    return slice(*parts)


def _format(path: Path, fmt: str) -> str:
    if fmt != "auto":
        return fmt
    suf = path.suffix.lower()
    if suf == ".npz":
        return "npz"
    if suf == ".csv":
        return "csv"
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            first = fh.readline()
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    if first.startswith("ITEM: TIMESTEP"):
        return "lammps"
    raise InputError(f"{path}: cannot tell the format; use --format npz, csv or lammps")


def load_input(path, fmt: str = "auto"):
    """A :class:`VelocityField` (gridded ``.npz``) or :class:`Particles` from a file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"FILE {path}: no such file")
    fmt = _format(path, fmt)
    if fmt == "npz":
        try:
            with np.load(path, allow_pickle=False) as data:
                grid = is_grid_npz(data)
        except (OSError, ValueError) as exc:
            raise InputError(f"{path}: cannot read as .npz ({exc})") from None
        return load_field_npz(path) if grid else read_particles_npz(path)
    if fmt == "csv":
        return read_particles_csv(path)
    return read_lammps_dump(path)


def _fields(data, args) -> list[VelocityField]:
    sel = parse_snapshots(getattr(args, "snapshots", None))
    if isinstance(data, VelocityField):
        try:
            return [data.snapshots(sel)]
        except IndexError:
            raise FieldError(f"--snapshots {args.snapshots!r} is out of range (the field has {data.nt})") from None
    try:
        data = data.select(sel)
    except IndexError:
        raise ParticleError(f"--snapshots {args.snapshots!r} is out of range (the data has {data.nt})") from None
    kernel = args.kernel
    if kernel is None:
        kernel = data.mean_diameter
        if kernel is None:
            raise ParticleError("--kernel is required for particle data without radii")
    if not (math.isfinite(kernel) and kernel > 0):
        raise ParticleError(f"--kernel must be a finite length > 0, got {kernel!r}")
    spacing = getattr(args, "spacing", None)
    if spacing is not None and not (math.isfinite(spacing) and spacing > 0):
        raise ParticleError(f"--spacing must be a finite length > 0, got {spacing!r}")
    box = getattr(args, "box", None)
    check_memory(coarse_grain_memory(data, kernel, spacing, box), f"detect --kernel {kernel:g}",
                 "use a larger --kernel or --spacing, or fewer --snapshots")
    if box is not None:
        return [coarse_grain(Particles(data.frames, tuple(box)), kernel, spacing)]
    if data.box is not None:
        return [coarse_grain(data, kernel, spacing)]
    return coarse_grain_each(data, kernel, spacing)


def coarse_grain_memory(data: Particles, kernel: float, spacing: float | None, box=None) -> float:
    """Bytes of the coarse graining and the correlation, from the grid the kernel implies.

    Per frame the Gaussian weights are dense ``N x nx`` and ``N x ny`` arrays (N particles),
    three of each; the fields kept are ``vx, vy`` on ``nx x ny`` for every frame, and the
    intensity and correlation add about two more such arrays.
    """
    h = kernel / 2.0 if spacing is None else spacing
    total = 0.0
    for f in data.frames:
        if box is not None:
            x0, x1, y0, y1 = box
        elif data.box is not None:
            x0, x1, y0, y1 = data.box
        else:
            x0, x1 = float(np.min(f.x)), float(np.max(f.x))
            y0, y1 = float(np.min(f.y)), float(np.max(f.y))
        nx = max(3.0, abs(x1 - x0) / h)
        ny = max(3.0, abs(y1 - y0) / h)
        total += 8.0 * (4.0 * nx * ny + 3.0 * f.x.size * (nx + ny))
    return total


def write_figures(result: DetectionResult, fields, out: Path, stem: str, fmt: str = "png") -> list[Path]:
    """``<stem>_intensity.<fmt>`` (mean intensity over the pooled snapshots) and ``<stem>_correlation.<fmt>``."""
    from sbopt.plot import plot_correlation, plot_intensity, save

    out.mkdir(parents=True, exist_ok=True)
    return [save(plot_intensity(fields), out / f"{stem}_intensity.{fmt}"),
            save(plot_correlation(result), out / f"{stem}_correlation.{fmt}")]


def run(args) -> dict:
    """Run ``detect`` for parsed ``args``; return ``{"angle_deg", "angle_err_deg", "width", "n_points"}``."""
    data = load_input(args.file, getattr(args, "input_format", "auto"))
    fields = _fields(data, args)
    try:
        res = detect(fields, args.segment, step_deg=getattr(args, "step", 1.0),
                     progress=False if getattr(args, "no_progress", False) else None)
    except DetectionError as exc:
        if "no band found" not in str(exc):
            raise
        log.info("detect: no band found: %s", exc)  # a valid field without a band is a result
        return {"outcome": "no band found", "reason": str(exc), "angle_deg": None, "angle_err_deg": None,
                "width": None, "n_points": 0}
    out = {"outcome": "ok", **res.to_json()}
    if getattr(args, "out", None) and not getattr(args, "no_figures", False):
        output_dir(args.out)
        out["figures"] = [str(p) for p in write_figures(res, fields, Path(args.out), Path(args.file).stem,
                                                        getattr(args, "figure_format", "png"))]
    return out
