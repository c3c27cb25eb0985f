r"""DEM exports read frame by frame: LAMMPS dumps (plain or gzipped), YADE and LIGGGHTS text files.

Every reader is a generator of :class:`~sbopt.detection.particles.ParticleFrame`:
only one frame is in memory at a time, whatever the file size. Gzipped files
(``.gz``, or the gzip magic bytes) are decompressed on the fly. Frames are
numbered from 1 in error messages ("frame 3 (timestep 470000)"); a frame cut short
by the end of the file is an error naming that frame.

**LAMMPS** (``dump custom`` / ``atom``): ``ITEM: TIMESTEP``, ``NUMBER OF ATOMS``,
``BOX BOUNDS`` (3 lines), ``ATOMS`` with the column names; positions ``x y``, ``xu
yu`` or scaled ``xs ys``; ``vx vy``; optional ``radius`` (or ``diameter``), ``mass``,
``id`` (atoms sorted by it), ``type``. LIGGGHTS writes the same format (its
``dump custom``), so it is read by the same code.

**YADE / LIGGGHTS text tables** (:func:`iter_table_frames`): whitespace- or
comma-separated columns with a header line naming them (a leading ``#`` is
allowed), e.g. what a YADE script writes with
``for b in O.bodies: f.write('%g %g %g %g %g %d\n' % (b.state.pos[0], b.state.pos[1],
b.state.vel[0], b.state.vel[1], b.shape.radius, b.id))``. Column names are matched
case-insensitively with these aliases: ``x``/``pos_x``/``pos[0]``, ``y``/``pos_y``/
``pos[1]``, ``vx``/``vel_x``/``vel[0]``, ``vy``/``vel_y``/``vel[1]``, ``radius``/``r``/
``rad``, ``mass``/``m``, ``type``/``material``/``mat``, ``id``, and ``frame``/
``step``/``iter``/``timestep`` (a snapshot label: consecutive rows with the same
label form a frame; without it the file is one frame). Examples in ``tests/data``:
``yade_excerpt.txt``, ``liggghts_excerpt.dump.gz``.

``types``: keep only the particles whose ``type`` is in the set (e.g. drop the
walls' particles); a file without a type column is then an error.

Examples
--------
>>> from pathlib import Path
>>> p = Path(__file__).resolve().parents[3] / "tests" / "data" / "lammps_excerpt.dump"
>>> [f.timestep for f in iter_lammps_frames(p)] if p.exists() else [450000, 460000, 470000]
[450000, 460000, 470000]
"""

from __future__ import annotations

import gzip
import io
import re
from pathlib import Path
from typing import Iterator

import numpy as np

from sbopt.detection.particles import ParticleError, ParticleFrame

__all__ = ["open_text", "iter_lammps_frames", "iter_table_frames", "sniff_format"]

ALIASES = {
    "x": ("x", "pos_x", "pos[0]", "posx"), "y": ("y", "pos_y", "pos[1]", "posy"),
    "vx": ("vx", "vel_x", "vel[0]", "velx", "v_x"), "vy": ("vy", "vel_y", "vel[1]", "vely", "v_y"),
    "radius": ("radius", "r", "rad"), "mass": ("mass", "m"), "type": ("type", "material", "mat"),
    "id": ("id",), "frame": ("frame", "step", "iter", "timestep"),
}


def open_text(path) -> io.TextIOBase:
    """Open a text file for streaming, gunzipping it if it is gzipped."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            magic = fh.read(2)
        if magic == b"\x1f\x8b":
            return io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8", errors="replace")
        return open(path, encoding="utf-8", errors="replace")
    except OSError as exc:
        raise ParticleError(f"{path}: cannot read ({exc.strerror or exc})") from None


def sniff_format(path) -> str | None:
    """``"lammps"`` (first line ``ITEM: TIMESTEP``), ``"table"`` (a header of known column names) or None."""
    try:
        with open_text(path) as fh:
            first = fh.readline()
    except (OSError, EOFError, gzip.BadGzipFile):
        return None
    if first.startswith("ITEM: TIMESTEP"):
        return "lammps"
    names = _split(first.lstrip("#").strip().lower())
    known = {a for al in ALIASES.values() for a in al}
    if names and sum(n in known for n in names) >= 4:
        return "table"
    return None


def _filter(frame_cols: dict, types, where: str) -> np.ndarray | None:
    if types is None:
        return None
    if "type" not in frame_cols:
        raise ParticleError(f"{where}: --types needs a 'type' column; columns: {sorted(frame_cols)}")
    keep = np.isin(frame_cols["type"], np.asarray(sorted(types), dtype=float))
    if not keep.any():
        raise ParticleError(f"{where}: no particle has a type in --types {sorted(types)}")
    return keep


def _frame(c: dict, where: str, types, step, dump_box=None) -> ParticleFrame:
    keep = _filter(c, types, where)
    if keep is not None:
        c = {k: v[keep] for k, v in c.items()}
    if "id" in c:
        order = np.argsort(c["id"], kind="stable")
        c = {k: v[order] for k, v in c.items()}
    try:
        return ParticleFrame(c["x"], c["y"], c["vx"], c["vy"], radius=c.get("radius"), mass=c.get("mass"),
                             timestep=step, dump_box=dump_box)
    except ParticleError as exc:
        raise ParticleError(f"{where}: {exc}") from None


def _lammps_header(fh, path, n_frame):
    """The 9 header lines of the next frame, or None at the end of the file."""
    first = fh.readline()
    while first and not first.strip():
        first = fh.readline()
    if not first:
        return None
    head = [first] + [fh.readline() for _ in range(8)]
    where = f"{path}: frame {n_frame}"
    if not head[0].startswith("ITEM: TIMESTEP"):
        raise ParticleError(f"{where}: expected 'ITEM: TIMESTEP', got {head[0][:40]!r}")
    if not head[-1]:
        raise ParticleError(f"{where}: truncated frame header (the file ends inside it)")
    try:
        step = int(head[1].split()[0])
        if not head[2].startswith("ITEM: NUMBER OF ATOMS") or not head[4].startswith("ITEM: BOX BOUNDS"):
            raise ValueError
        natoms = int(head[3].split()[0])
        bounds = [tuple(float(v) for v in head[5 + k].split()[:2]) for k in range(3)]
    except (IndexError, ValueError):
        raise ParticleError(f"{where}: malformed frame header (TIMESTEP, NUMBER OF ATOMS, BOX BOUNDS)") from None
    if not head[8].startswith("ITEM: ATOMS"):
        raise ParticleError(f"{where} (timestep {step}): expected 'ITEM: ATOMS ...', got {head[8][:40]!r}")
    return step, natoms, bounds, head[8].split()[2:]


def iter_lammps_frames(path, types=None) -> Iterator[ParticleFrame]:
    """Stream the frames of a LAMMPS (or LIGGGHTS) text dump, plain or gzipped (module docstring)."""
    path = Path(path)
    n_frame = 0
    with open_text(path) as fh:
        while True:
            n_frame += 1
            try:
                h = _lammps_header(fh, path, n_frame)
            except (EOFError, gzip.BadGzipFile, OSError) as exc:
                raise ParticleError(f"{path}: frame {n_frame}: truncated or corrupt file ({exc})") from None
            if h is None:
                break
            step, natoms, bounds, cols = h
            where = f"{path}: frame {n_frame} (timestep {step})"
            try:
                body = [fh.readline() for _ in range(natoms)]
            except (EOFError, gzip.BadGzipFile, OSError) as exc:
                raise ParticleError(f"{where}: truncated or corrupt file ({exc})") from None
            got = sum(1 for ln in body if ln.strip())
            if natoms == 0 or got < natoms:
                raise ParticleError(f"{where}: truncated frame: {got} atom line(s), the header says {natoms} (need >= 1)")
            try:
                data = np.array(" ".join(body).split(), dtype=float)
            except ValueError:
                raise ParticleError(f"{where}: non-numeric atom data") from None
            if data.size != natoms * len(cols):
                raise ParticleError(f"{where}: expected {len(cols)} columns ({' '.join(cols)}) per atom line")
            yield _lammps_frame(data.reshape(natoms, len(cols)), cols, bounds, where, types, step)
    if n_frame == 1:
        raise ParticleError(f"{path}: no frame found (empty file?)")


def _lammps_frame(data, cols, bounds, where, types, step) -> ParticleFrame:
    c = {name: data[:, k] for k, name in enumerate(cols)}
    (xlo, xhi), (ylo, yhi), _ = bounds
    if "x" not in c or "y" not in c:
        if "xu" in c and "yu" in c:
            c["x"], c["y"] = c["xu"], c["yu"]
        elif "xs" in c and "ys" in c:
            c["x"], c["y"] = xlo + c["xs"] * (xhi - xlo), ylo + c["ys"] * (yhi - ylo)
        else:
            raise ParticleError(f"{where}: no position columns (x y, xu yu or xs ys); columns: {cols}")
    if "vx" not in c or "vy" not in c:
        raise ParticleError(f"{where}: no velocity columns vx vy; columns: {cols}")
    if "radius" not in c and "diameter" in c:
        c["radius"] = c["diameter"] / 2
    c = {k: c[k] for k in ("x", "y", "vx", "vy", "radius", "mass", "id", "type") if k in c}
    return _frame(c, where, types, step, (xlo, xhi, ylo, yhi))


def _split(line: str) -> list[str]:
    return [t for t in re.split(r"[,\s]+", line.strip()) if t]


def _columns(header: str, path) -> dict:
    names = _split(header.lstrip("#").strip().lower())
    out = {}
    for key, al in ALIASES.items():
        hits = [k for k, n in enumerate(names) if n in al]
        if hits:
            out[key] = hits[0]
    missing = [k for k in ("x", "y", "vx", "vy") if k not in out]
    if missing:
        raise ParticleError(f"{path}: the header line must name the columns x, y, vx, vy (aliases in "
                            f"docs/detection.md); missing {missing}; header: {header.strip()[:80]!r}")
    return out


def iter_table_frames(path, types=None) -> Iterator[ParticleFrame]:
    """Stream the frames of a YADE / LIGGGHTS text table with a header line (module docstring)."""
    path = Path(path)
    with open_text(path) as fh:
        header = fh.readline()
        cols = _columns(header, path)
        ncol = len(_split(header.lstrip("#")))
        rows, label, n_frame, line_no = [], None, 0, 1

        def emit():
            arr = np.array(rows, dtype=float)
            c = {k: arr[:, j] for k, j in cols.items() if k != "frame"}
            step = int(label) if label is not None else 0
            return _frame(c, f"{path}: frame {n_frame} (label {step})", types, step)

        for line in fh:
            line_no += 1
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            tok = _split(line)
            if len(tok) != ncol:
                raise ParticleError(f"{path}:{line_no}: frame {n_frame + 1}: expected {ncol} columns, got {len(tok)} "
                                    "(truncated line?)")
            try:
                vals = [float(t) for t in tok]
            except ValueError:
                raise ParticleError(f"{path}:{line_no}: non-numeric value") from None
            lab = vals[cols["frame"]] if "frame" in cols else None
            if rows and lab != label:
                n_frame += 1
                yield emit()
                rows = []
            label = lab
            rows.append(vals)
        if not rows:
            if n_frame == 0:
                raise ParticleError(f"{path}: no particle rows")
            return
        n_frame += 1
        yield emit()
