r"""Particle snapshots: loaders (CSV, ``.npz``, LAMMPS text dump) and Gaussian coarse graining.

Coarse graining (Goldhirsch's scheme, as cited by the paper): with a normalised
Gaussian kernel ``phi(r) = exp(-|r|^2 / (2 w^2)) / (2 pi w^2)`` of standard
deviation ``w`` (the ``kernel`` width, units of the data),

``rho(r) = sum_p m_p phi(r - r_p)``,  ``p(r) = sum_p m_p v_p phi(r - r_p)``,
``v(r) = p(r) / rho(r)``.

The Gaussian factorises, ``phi = g(x) g(y)``, so on a grid both sums are exact
matrix products ``G_y^T diag(m) G_x`` (no binning error, vectorised; cost
``O(N nx ny)`` per snapshot). Where the mass density is below ``1e-9`` of its
maximum the velocity is computed with ``rho`` floored at that value, so it tends
to 0 there (such points are outside the material; they do not occur inside a
dense packing).

Masses: the ``mass`` column if given, else ``radius^2`` (discs of equal areal
density), else 1.

The LAMMPS reader accepts any ``dump custom`` column order; it needs ``x y`` (or
``xu yu``, or scaled ``xs ys``) and ``vx vy``, and uses ``radius`` (or
``diameter``), ``mass`` and ``id`` when present (atoms are sorted by ``id``).
``ITEM: BOX BOUNDS`` is kept in each frame as ``dump_box``; note that it is the
simulation box, which need not be the walls (in the LAMMPS run of ``docs/lammps-report.md``
it is not): the coarse-graining box comes from the walls or the particles.

Examples
--------
>>> import numpy as np
>>> f = ParticleFrame(np.array([0.0, 1.0]), np.array([0.0, 0.0]), np.array([1.0, 3.0]), np.zeros(2))
>>> float(f.mass.sum()), f.n
(2.0, 2)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from sbopt.detection.fields import VelocityField
from sbopt.errors import InputError
from sbopt.tolerances import DEFAULT as TOLERANCES, TINY

__all__ = [
    "ParticleError",
    "ParticleFrame",
    "Particles",
    "read_lammps_dump",
    "read_particles_csv",
    "read_particles_npz",
    "coarse_grain",
    "coarse_grain_frame",
    "coarse_grain_each",
    "grid_for_box",
]


class ParticleError(InputError):
    """Invalid particle data; the message names the field (or file, frame and line)."""


def _arr(name: str, a, n: int | None) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim != 1:
        raise ParticleError(f"particles.{name} must be a 1-d array (one value per particle), got shape {a.shape}")
    if n is not None and a.size != n:
        raise ParticleError(f"particles.{name} must have one value per particle ({n}), got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ParticleError(f"particles.{name} must be finite; found {int((~np.isfinite(a)).sum())} NaN/inf")
    return a


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class ParticleFrame:
    """One snapshot: positions ``x, y``, velocities ``vx, vy``, optional ``radius``, ``mass``."""

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    radius: np.ndarray | None = None
    mass: np.ndarray | None = None
    timestep: int | None = None
    dump_box: tuple | None = None

    def __post_init__(self) -> None:
        x = _arr("x", self.x, None)
        if x.size == 0:
            raise ParticleError(f"empty snapshot (timestep {self.timestep}): a frame needs at least 1 particle")
        n = x.size
        object.__setattr__(self, "x", x)
        for name in ("y", "vx", "vy"):
            object.__setattr__(self, name, _arr(name, getattr(self, name), n))
        if self.radius is not None:
            r = _arr("radius", self.radius, n)
            if np.any(r <= 0):
                raise ParticleError("particles.radius must be > 0")
            object.__setattr__(self, "radius", r)
        if self.mass is None:
            m = self.radius**2 if self.radius is not None else np.ones(n)
        else:
            m = _arr("mass", self.mass, n)
            if np.any(m <= 0):
                raise ParticleError("particles.mass must be > 0")
        object.__setattr__(self, "mass", m)

    @property
    def n(self) -> int:
        return int(self.x.size)

    def extent(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` of the discs (centres +- radius; centres if no radius)."""
        r = self.radius if self.radius is not None else 0.0
        return (float(np.min(self.x - r)), float(np.max(self.x + r)),
                float(np.min(self.y - r)), float(np.max(self.y + r)))


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class Particles:
    """Several snapshots; ``box = (x0, x1, y0, y1)`` if known (else taken from the data)."""

    frames: tuple
    box: tuple | None = None

    def __post_init__(self) -> None:
        frames = tuple(self.frames)
        if len(frames) == 0:
            raise ParticleError("particle data has no snapshots (at least 1 is needed)")
        for f in frames:
            if not isinstance(f, ParticleFrame):
                raise ParticleError("Particles.frames must hold ParticleFrame objects")
        object.__setattr__(self, "frames", frames)
        if self.box is not None:
            object.__setattr__(self, "box", _check_box(self.box))

    @property
    def nt(self) -> int:
        return len(self.frames)

    @property
    def mean_diameter(self) -> float | None:
        """Mean particle diameter over all frames (None without radii)."""
        if any(f.radius is None for f in self.frames):
            return None
        return float(2.0 * np.mean(np.concatenate([f.radius for f in self.frames])))

    def select(self, index) -> "Particles":
        idx = np.atleast_1d(np.arange(self.nt)[index])
        if idx.size == 0:
            raise ParticleError(f"snapshot selection {index!r} is empty; the data has {self.nt} snapshot(s)")
        return Particles(tuple(self.frames[i] for i in idx), self.box)


def _check_box(box) -> tuple[float, float, float, float]:
    try:
        x0, x1, y0, y1 = (float(v) for v in box)
    except (TypeError, ValueError):
        raise ParticleError(f"box must be (x0, x1, y0, y1), got {box!r}") from None
    if not all(math.isfinite(v) for v in (x0, x1, y0, y1)) or x1 <= x0 or y1 <= y0:
        raise ParticleError(f"box must be finite with x0 < x1 and y0 < y1, got {box!r}")
    return x0, x1, y0, y1


# ----------------------------------------------------------------------------- readers
def read_lammps_dump(path: str | Path, types=None) -> Particles:
    """Read every frame of a LAMMPS text dump (``dump custom``/``atom``, any column order, plain or gzipped).

    All frames are held in memory; :func:`sbopt.detection.dumps.iter_lammps_frames`
    streams them one at a time. ``types``: keep only these particle types.
    """
    from sbopt.detection.dumps import iter_lammps_frames

    return Particles(tuple(iter_lammps_frames(path, types)))


def read_particles_csv(path: str | Path) -> Particles:
    """CSV with a header: ``x, y, vx, vy`` and optionally ``radius``, ``mass``, ``frame`` (snapshot label)."""
    path = Path(path)
    try:
        data = np.genfromtxt(path, delimiter=",", names=True, dtype=float, encoding="utf-8")
    except (OSError, ValueError) as exc:
        raise ParticleError(f"{path}: cannot read as CSV ({exc})") from None
    names = data.dtype.names or ()
    missing = [k for k in ("x", "y", "vx", "vy") if k not in names]
    if missing:
        raise ParticleError(f"{path}: CSV needs columns x, y, vx, vy (header line); missing {missing}")
    data = np.atleast_1d(data)
    if data.size == 0:
        raise ParticleError(f"{path}: no particle rows")
    label = data["frame"] if "frame" in names else np.zeros(data.size)
    if not np.all(np.isfinite(label)):
        raise ParticleError(f"{path}: column frame must be finite")
    frames = []
    for lab in dict.fromkeys(label.tolist()):
        sel = label == lab
        try:
            frames.append(ParticleFrame(
                data["x"][sel], data["y"][sel], data["vx"][sel], data["vy"][sel],
                radius=data["radius"][sel] if "radius" in names else None,
                mass=data["mass"][sel] if "mass" in names else None,
                timestep=int(lab),
            ))
        except ParticleError as exc:
            raise ParticleError(f"{path}: frame {lab:g}: {exc}") from None
    return Particles(tuple(frames))


def read_particles_npz(path: str | Path) -> Particles:
    """``.npz`` with ``x, y, vx, vy`` of shape ``(n,)`` or ``(nt, n)``; optional ``radius``, ``mass``, ``box``."""
    path = Path(path)
    try:
        npz = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ParticleError(f"{path}: cannot read as .npz ({exc})") from None
    with npz:
        d = {k: np.asarray(npz[k]) for k in npz.files}
    missing = [k for k in ("x", "y", "vx", "vy") if k not in d]
    if missing:
        raise ParticleError(f"{path}: particle .npz needs arrays x, y, vx, vy; missing {missing}")
    shape = d["x"].shape
    for k in ("y", "vx", "vy", "radius", "mass"):
        if k in d and d[k].shape != shape:
            raise ParticleError(f"{path}: array {k} must have the shape of x {shape}, got {d[k].shape}")
    if len(shape) not in (1, 2):
        raise ParticleError(f"{path}: x must have shape (n,) or (nt, n), got {shape}")

    def get(k, t):
        if k not in d:
            return None
        return d[k] if len(shape) == 1 else d[k][t]

    nt = 1 if len(shape) == 1 else shape[0]
    frames = tuple(ParticleFrame(get("x", t), get("y", t), get("vx", t), get("vy", t),
                                 radius=get("radius", t), mass=get("mass", t), timestep=t)
                   for t in range(nt))
    return Particles(frames, box=tuple(d["box"]) if "box" in d else None)


# ----------------------------------------------------------------------- coarse graining
def grid_for_box(box, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centre grid of ``box = (x0, x1, y0, y1)`` with spacing close to ``spacing``."""
    x0, x1, y0, y1 = _check_box(box)
    if not (math.isfinite(spacing) and spacing > 0):
        raise ParticleError(f"spacing must be a finite length > 0, got {spacing!r}")
    nx = max(3, int(round((x1 - x0) / spacing)))
    ny = max(3, int(round((y1 - y0) / spacing)))
    return x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx, y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny


def _kernel_1d(grid: np.ndarray, pos: np.ndarray, w: float) -> np.ndarray:
    return np.exp(-0.5 * ((grid[None, :] - pos[:, None]) / w) ** 2) / (w * math.sqrt(2 * math.pi))


def coarse_grain_frame(frame: ParticleFrame, kernel: float, x: np.ndarray, y: np.ndarray):
    """``(rho, vx, vy)`` on the grid ``x``, ``y`` (each ``(ny, nx)``) for one frame."""
    if not (isinstance(kernel, (int, float, np.floating)) and math.isfinite(kernel) and kernel > 0):
        raise ParticleError(f"kernel width must be a finite length > 0, got {kernel!r}")
    gx = _kernel_1d(np.asarray(x, float), frame.x, kernel)  # (N, nx)
    gy = _kernel_1d(np.asarray(y, float), frame.y, kernel)  # (N, ny)
    m = frame.mass[:, None]
    rho = gy.T @ (m * gx)
    px = gy.T @ ((m * frame.vx[:, None]) * gx)
    py = gy.T @ ((m * frame.vy[:, None]) * gx)
    floor = TOLERANCES.density * float(rho.max()) if rho.max() > 0 else TINY
    den = np.maximum(rho, floor)
    return rho, px / den, py / den


def coarse_grain(particles: Particles, kernel: float, spacing: float | None = None, box=None,
                 progress: bool = False) -> VelocityField:
    """Coarse-grain all frames onto one common grid: a :class:`VelocityField` with ``nt`` snapshots.

    Parameters
    ----------
    particles : Particles
    kernel : float
        Standard deviation ``w`` of the Gaussian kernel, units of the data
        (``kernel = k * particles.mean_diameter`` for ``k`` diameters).
    spacing : float, optional
        Grid spacing; default ``kernel / 2``.
    box : (x0, x1, y0, y1), optional
        Default: ``particles.box``, else the intersection of the frames' particle
        extents (so every grid point lies inside the material in every frame).
    """
    if not (isinstance(kernel, (int, float, np.floating)) and math.isfinite(kernel) and kernel > 0):
        raise ParticleError(f"kernel width must be a finite length > 0, got {kernel!r}")
    if box is None:
        box = particles.box
    if box is None:
        ext = np.array([f.extent() for f in particles.frames])
        box = (ext[:, 0].max(), ext[:, 1].min(), ext[:, 2].max(), ext[:, 3].min())
    x, y = grid_for_box(box, kernel / 2 if spacing is None else spacing)
    vx = np.empty((particles.nt, y.size, x.size))
    vy = np.empty_like(vx)
    it = particles.frames
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc="coarse graining", unit="frame")
    for t, f in enumerate(it):
        _, vx[t], vy[t] = coarse_grain_frame(f, kernel, x, y)
    return VelocityField(x, y, vx, vy)


def coarse_grain_each(particles: Particles, kernel: float, spacing: float | None = None,
                      boxes: Sequence | None = None) -> list[VelocityField]:
    """Each frame on its own grid (its own box: ``boxes[t]`` or its particle extent), one field per frame.

    For a run whose box changes (a biaxial test), the correlation curves of the
    frames are then pooled with :func:`sbopt.detection.correlation.combine`.
    """
    out = []
    for t, f in enumerate(particles.frames):
        box = boxes[t] if boxes is not None else (particles.box or f.extent())
        x, y = grid_for_box(box, kernel / 2 if spacing is None else spacing)
        _, vx, vy = coarse_grain_frame(f, kernel, x, y)
        out.append(VelocityField(x, y, vx, vy))
    return out
