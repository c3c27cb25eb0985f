"""The ``sbopt detect`` command: ``sbopt detect FILE [FILE ...] --segment L [--kernel W] [--types T]``.

Argument handling only; the work is in the library (:func:`sbopt.detection.detect.detect`,
:func:`~sbopt.detection.detect.detect_samples` for gridded fields,
:func:`sbopt.detection.stream.detect_frames` / :func:`~sbopt.detection.stream.detect_runs`
for particle files, streamed frame by frame). Several files form an ensemble.
``run(args)`` returns the JSON-able dict of :meth:`DetectionResult.to_json` (with ``outcome``)
and raises :class:`sbopt.errors.InputError` on bad input; figures (:mod:`sbopt.plot`) are written
only with ``--out DIR``, in ``--format png|pdf|svg``; the input's format is ``--input-format``.
A field without a band is a result (``outcome: "no band found"``, exit 0). A kernel whose
coarse-graining grid would not fit in memory is refused before the frame is gridded
(:mod:`sbopt.detection.budget`, which honours ``--max-memory``).
``sbopt.cli.app`` registers it with ``add_parser(subparsers)``.
"""

from __future__ import annotations

import argparse
import logging
import warnings
from pathlib import Path

import numpy as np

from typing import TYPE_CHECKING

from sbopt.cli.validate import add_figure_args, input_file, number, output_dir
from sbopt.errors import InputError

if TYPE_CHECKING:  # the detection modules (scipy) are imported where used: ``sbopt rank`` starts without them
    from sbopt.detection.detect import DetectionResult
    from sbopt.detection.fields import VelocityField

__all__ = ["add_parser", "run", "analyse", "load_input", "parse_snapshots", "parse_types", "write_figures"]

log = logging.getLogger("sbopt")


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``detect`` sub-command on an ``argparse`` sub-parsers object."""
    p = subparsers.add_parser(
        "detect",
        help="detect the shear-band angle and width in velocity fields or particle data",
        description="Segment angular correlation C_I of the shear intensity |grad v|^2 "
        "(Gaussian fit of its peak), band angle folded into [0, 90] degrees, bootstrap error and a "
        "quality verdict. Several files: an ensemble (C_I averaged over all their snapshots).",
    )
    p.add_argument("file", nargs="+", help="input(s): gridded .npz (x, y, vx, vy), particle .npz/.csv, "
                   "LAMMPS/LIGGGHTS dump (plain or .gz), YADE/LIGGGHTS text table; several files: one sample each")
    p.add_argument("--segment", type=number("--segment", low=0, strict_low=True), required=True,
                   help="segment length L (> 0, units of the data)")
    p.add_argument("--kernel", type=number("--kernel", low=0), default=None,
                   help="Gaussian smoothing width W (standard deviation, units of the data). Particles: the "
                   "coarse-graining kernel (default: the mean particle diameter). Grids: smoothing before "
                   "differentiation (default: chosen from the noise level; 0: none)")
    p.add_argument("--spacing", type=float, default=None, help="coarse-graining grid spacing (default W/2)")
    p.add_argument("--box", type=float, nargs=4, metavar=("X0", "X1", "Y0", "Y1"), default=None,
                   help="box of the particle data (default: each frame's particle extent)")
    p.add_argument("--types", default=None,
                   help="particle types to keep, comma-separated integers (e.g. 1,2: drops wall particles)")
    p.add_argument("--input-format", dest="format", choices=("auto", "npz", "csv", "lammps", "table"),
                   default="auto", help="format of FILE (table: YADE/LIGGGHTS text export with a header line; "
                                        "default: from the suffix or the first line)")
    p.add_argument("--snapshots", default=None, help="snapshot selection START:STOP[:STEP] (python slice)")
    p.add_argument("--step", type=float, default=1.0, help="angle step in degrees (divides 180; default 1)")
    p.add_argument("--bootstrap", type=int, default=200, help="bootstrap replicates of the error (default 200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the bootstrap and the sub-cell dither")
    add_figure_args(p, "the C_I(alpha) curve and, for gridded input, the intensity map")
    p.add_argument("--no-figures", action="store_true", help="do not write figures (also without --out)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p


def parse_types(text: str | None):
    """``"1,2"`` -> ``{1, 2}``; None -> None (all types)."""
    if text is None:
        return None
    try:
        out = {int(t) for t in text.split(",") if t.strip()}
    except ValueError:
        raise InputError(f"--types must be comma-separated integers (e.g. 1,2), got {text!r}") from None
    if not out:
        raise InputError(f"--types must name at least one type, got {text!r}")
    return out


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
    from sbopt.detection.dumps import sniff_format

    if fmt != "auto":
        return fmt
    suf = path.suffix.lower()
    if suf == ".npz":
        return "npz"
    if suf == ".csv":
        return "csv"
    sniffed = sniff_format(path)
    if sniffed is None:
        raise InputError(f"{path}: cannot tell the format; use --input-format npz, csv, lammps or table")
    return sniffed


def _check_file(path) -> Path:
    """A readable, non-empty regular file (:func:`sbopt.cli.validate.input_file`)."""
    return input_file(str(path), "FILE")


def load_input(path, fmt: str = "auto", types=None):
    """A :class:`VelocityField` (gridded ``.npz``) or :class:`Particles` from a file (all frames in memory)."""
    from sbopt.detection.fields import is_grid_npz, load_field_npz
    from sbopt.detection.particles import Particles, read_particles_csv, read_particles_npz

    path = _check_file(path)
    fmt = _format(path, fmt)
    if fmt == "npz":
        try:
            with np.load(path, allow_pickle=False) as data:
                grid = is_grid_npz(data)
        except (OSError, ValueError) as exc:
            raise InputError(f"{path}: cannot read as .npz ({exc})") from None
        return load_field_npz(path) if grid else read_particles_npz(path)
    if fmt == "csv":
        try:
            return read_particles_csv(path)
        except (IndexError, ValueError) as exc:  # numpy's parser on a file without a header or rows
            if isinstance(exc, InputError):
                raise
            raise InputError(f"{path}: not a CSV of particles with a header line x, y, vx, vy ({exc})") from None
    return Particles(tuple(stream_input(path, fmt, types)))


def stream_input(path, fmt: str, types=None):
    """Frames of a DEM text file, one at a time (``fmt``: ``lammps`` or ``table``)."""
    from sbopt.detection.dumps import iter_lammps_frames, iter_table_frames

    if fmt == "lammps":
        return iter_lammps_frames(path, types)
    return iter_table_frames(path, types)


def _select(frames, sel):
    """The frames of an iterator picked by a slice or index list (``--snapshots``), lazily for a slice."""
    from sbopt.detection.particles import ParticleError

    if isinstance(sel, slice):
        if sel.step is not None and sel.step < 0 or (sel.start or 0) < 0 or (sel.stop or 0) < 0:
            frames = list(frames)
            yield from (frames[i] for i in range(len(frames))[sel])
            return
        import itertools

        yield from itertools.islice(frames, sel.start, sel.stop, sel.step)
        return
    frames = list(frames)
    for i in sel:
        try:
            yield frames[i]
        except IndexError:
            raise ParticleError(f"--snapshots {i} is out of range (the data has {len(frames)} frame(s))") from None


def _grid_fields(field: VelocityField, args) -> VelocityField:
    from sbopt.detection.fields import FieldError

    sel = parse_snapshots(getattr(args, "snapshots", None))
    try:
        return field.snapshots(sel)
    except IndexError:
        raise FieldError(f"--snapshots {args.snapshots!r} is out of range (the field has {field.nt})") from None


def _frames(path: Path, args):
    """The selected frames of one particle file (streamed for DEM text files)."""
    from sbopt.detection.fields import VelocityField

    fmt = _format(path, getattr(args, "format", "auto"))
    types = parse_types(getattr(args, "types", None))
    if fmt in ("lammps", "table"):
        frames = stream_input(path, fmt, types)
        box = None
    else:
        if types is not None:
            raise InputError("--types applies to LAMMPS/LIGGGHTS dumps and YADE/LIGGGHTS tables (a type column)")
        data = load_input(path, fmt)
        if isinstance(data, VelocityField):
            raise InputError(f"{path}: a gridded field cannot be mixed with particle files")
        frames, box = data.frames, data.box
    return _select(frames, parse_snapshots(getattr(args, "snapshots", None))), box


def _empty_guard(frames):
    from sbopt.detection.particles import ParticleError

    n = 0
    for f in frames:
        n += 1
        yield f
    if n == 0:
        raise ParticleError("--snapshots selects no frame")


def _common(args) -> dict:
    return {"step_deg": getattr(args, "step", 1.0), "n_boot": getattr(args, "bootstrap", 200),
            "seed": getattr(args, "seed", 0),
            "progress": False if getattr(args, "no_progress", False) else None}


def analyse(args) -> tuple[DetectionResult, VelocityField | None]:
    """Run the detection for parsed ``args``: the result, and a field for the figures (gridded input)."""
    from sbopt.detection.detect import detect, detect_samples
    from sbopt.detection.fields import load_field_npz
    from sbopt.detection.stream import detect_frames, detect_runs

    paths = [_check_file(p) for p in (args.file if isinstance(args.file, (list, tuple)) else [args.file])]
    kw = _common(args)
    if kw["n_boot"] < 2:
        raise InputError(f"--bootstrap must be an integer >= 2, got {kw['n_boot']}")
    grids = [_format(p, getattr(args, "format", "auto")) == "npz" and _is_grid(p) for p in paths]
    if any(grids):
        if not all(grids):
            raise InputError("FILE: gridded fields (.npz x, y, vx, vy) cannot be mixed with particle files")
        fields = [_grid_fields(load_field_npz(p), args) for p in paths]
        res = detect_samples(fields, args.segment, kernel=args.kernel, **kw) if len(fields) > 1 \
            else detect(fields[0], args.segment, kernel=args.kernel, **kw)
        return res, fields[0]
    box = getattr(args, "box", None)
    runs = []
    for p in paths:
        frames, file_box = _frames(p, args)
        runs.append((_empty_guard(frames), tuple(box) if box is not None else file_box))
    opts = {"kernel": args.kernel, "spacing": getattr(args, "spacing", None), **kw}
    if len(runs) == 1:
        return detect_frames(runs[0][0], args.segment, box=runs[0][1], **opts), None
    return detect_runs((r[0] for r in runs), args.segment, box=box, **opts), None


def _is_grid(path: Path) -> bool:
    from sbopt.detection.fields import is_grid_npz

    try:
        with np.load(path, allow_pickle=False) as data:
            return is_grid_npz(data)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read as .npz ({exc})") from None


def write_figures(result: DetectionResult, field: VelocityField | None, out: Path, stem: str,
                  fmt: str = "png") -> list[Path]:
    """``<stem>_correlation.<fmt>`` and, for gridded input, ``<stem>_intensity.<fmt>`` (mean ``I``)."""
    from sbopt.plot import plot_correlation, plot_intensity, save

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    if field is not None:
        kern = result.kernel.kernel if result.kernel and result.kernel.source != "coarse graining" else 0.0
        paths.append(save(plot_intensity(field, kernel=kern), out / f"{stem}_intensity.{fmt}"))
    paths.append(save(plot_correlation(result), out / f"{stem}_correlation.{fmt}"))
    return paths


def run(args) -> dict:
    """Run ``detect`` for parsed ``args``; return the JSON-able dict (see :meth:`DetectionResult.to_json`).

    Nothing goes to stderr but the one-line error: a numerical warning raised on the way is
    recorded and reported in the JSON (``"warnings"``), not printed.
    """
    from sbopt.detection.correlation import DetectionError

    out_dir = getattr(args, "out", None)
    if out_dir is not None:
        output_dir(out_dir)  # before the work: an unwritable --out is refused at once
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res, field = analyse(args)
        except DetectionError as exc:
            if "no band found" not in str(exc):
                raise
            log.info("detect: no band found: %s", exc)  # a valid field without a band is a result
            return {"outcome": "no band found", "reason": str(exc), "angle_deg": None, "angle_err_deg": None,
                    "width": None, "n_points": 0}
    out = {"outcome": "ok", **res.to_json()}
    if out_dir is not None and not getattr(args, "no_figures", False):
        files = args.file if isinstance(args.file, (list, tuple)) else [args.file]
        out["figures"] = [str(p) for p in write_figures(res, field, Path(out_dir), Path(files[0]).stem,
                                                        getattr(args, "figure_format", "png"))]
    if caught:
        out["warnings"] = sorted({f"{w.category.__name__}: {w.message}" for w in caught})
    return out
