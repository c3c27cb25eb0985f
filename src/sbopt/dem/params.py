"""Parameters of a DEM biaxial test (``sbopt simulate``), validated, with a scene-file form.

A scene TOML (``models/scenes/*.toml``) may carry a ``[dem]`` table next to its ``[scene]``
table; the scene's aspect ratio (``height / width``) is used, and the ``[dem]`` keys are
the fields of :class:`SimParams` (``particles``, ``mu_micro``, ``wall_friction_micro``,
``kn``, ``damping``, ``strain``, ...). Command-line flags override the file.

Units are LAMMPS ``lj``: mean diameter 1, areal density 1, confining stress ``pressure``
(force per unit length). Ranges are checked with one error line naming the field.

Examples
--------
>>> p = SimParams(particles=100, strain=0.02)
>>> p.steps_per_row, p.shear_steps
(20, 20000)
>>> SimParams(particles=5)
Traceback (most recent call last):
...
sbopt.errors.InputError: --particles must be an integer in [50, 20000], got 5
"""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from sbopt.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["SimParams", "RANGES", "from_scene_file"]

#: field: (low, high, integer?) -- inclusive bounds
RANGES = {
    "particles": (50, 20000, True),
    "aspect": (0.2, 5.0, False),
    "mu_micro": (0.0, 2.0, False),
    "wall_friction_micro": (0.0, 2.0, False),
    "strain": (0.001, 0.4, False),
    "seed": (0, 2**31 - 1, True),
    "kn": (10.0, 1e7, False),
    "damping": (0.0, 1e4, False),
    "strain_rate": (1e-6, 0.05, False),
    "pressure": (1e-6, 1e6, False),
    "timestep": (1e-6, 0.1, False),
    "polydispersity": (0.0, 0.6, False),
    "dump_strain": (1e-4, 0.1, False),
}


@dataclass(frozen=True)
class SimParams:
    """One biaxial run. ``strain`` is the true axial strain ``ln(Ly0 / Ly)`` of the shearing stage;
    ``polydispersity``: diameters uniform in ``[1 - p/2, 1 + p/2]``."""

    particles: int = 400
    aspect: float = 1.0
    mu_micro: float = 0.3
    wall_friction_micro: float = 0.0
    strain: float = 0.15
    seed: int = 0
    kn: float = 1000.0
    damping: float = 50.0
    strain_rate: float = 1e-3
    pressure: float = 1.0
    timestep: float = 1e-3
    polydispersity: float = 0.4
    dump_strain: float = 0.005

    def __post_init__(self) -> None:
        for f in fields(self):
            lo, hi, integer = RANGES[f.name]
            v = getattr(self, f.name)
            flag = "--" + f.name.replace("_", "-")
            kind = "an integer" if integer else "a number"
            ok = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi
            if integer and ok and int(v) != v:
                ok = False
            if not ok:
                raise InputError(f"{flag} must be {kind} in [{lo:g}, {hi:g}], got {v!r}")
        # the collision time must be resolved: t_c = pi / sqrt(2 kn / m - damping^2 / 4), m of the smallest disc
        m_min = math.pi * (0.5 - self.polydispersity / 4) ** 2
        w2 = 2 * self.kn / m_min - self.damping**2 / 4
        if w2 <= 0:
            raise InputError(f"--damping {self.damping:g} overdamps the contacts of kn = {self.kn:g}; "
                             f"use damping < {2 * math.sqrt(2 * self.kn / m_min):.3g}")
        if self.timestep > math.pi / math.sqrt(w2) / 20:
            raise InputError(f"--timestep must be <= t_c / 20 = {math.pi / math.sqrt(w2) / 20:.3g} for kn = {self.kn:g}")

    @property
    def row_steps(self) -> int:
        return self.steps_per_row

    @property
    def steps_per_row(self) -> int:
        """Steps per servo chunk (one row of walls.txt): 0.02 time units."""
        return max(1, int(round(0.02 / self.timestep)))

    @property
    def shear_steps(self) -> int:
        """Steps of the shearing stage, a multiple of :attr:`steps_per_row`."""
        n = self.strain / self.strain_rate / self.timestep  # strain: true axial strain ln(Ly0 / Ly)
        c = self.steps_per_row
        return int(math.ceil(n / c)) * c

    @property
    def dump_steps(self) -> int:
        c = self.steps_per_row
        return max(c, int(round(self.dump_strain / self.strain_rate / self.timestep / c)) * c)

    @property
    def estimated_cpu_s(self) -> float:
        """Work estimate: ``particles x steps x 0.3 us`` (measured: 0.25 us per disc and step on one core,
        docs/dem-validation.md); the compaction is counted as 100 time units."""
        return self.particles * (self.shear_steps + 100.0 / self.timestep) * 0.3e-6

    @property
    def inertial_number(self) -> float:
        """``I = eps_dot d sqrt(rho / P)`` with mean diameter 1 and areal density 1."""
        return self.strain_rate * math.sqrt(1.0 / self.pressure)

    def to_dict(self) -> dict:
        return asdict(self)

    def replace(self, **kw) -> "SimParams":
        d = self.to_dict()
        d.update({k: v for k, v in kw.items() if v is not None})
        return SimParams(**d)


def from_scene_file(path: str | Path) -> dict:
    """The ``SimParams`` fields given by a scene TOML: ``aspect`` from ``[scene]``, the rest from ``[dem]``."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such file")
    try:
        with open(p, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    from sbopt.scene import Scene

    scene = Scene.from_dict(data.get("scene", {k: v for k, v in data.items() if k != "dem"}))
    out = {"aspect": scene.box.aspect}
    dem = data.get("dem", {})
    if not isinstance(dem, dict):
        raise InputError(f"{path}: [dem] must be a table")
    names = {f.name for f in fields(SimParams)}
    unknown = sorted(set(dem) - names)
    if unknown:
        raise InputError(f"{path}: [dem] has unknown key(s) {unknown}; allowed: {sorted(names)}")
    out.update(dem)
    return out
