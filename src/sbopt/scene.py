"""The biaxial scene: box, material, walls and loading.

Frozen, validated dataclasses. Conventions (``docs/model-conventions.md``):
the box is ``[0, Lx] x [0, Ly]``; the compressing walls (bottom, top) move
inward with ``u_y = Ly |eps_yy| / 2``; the confining walls (left, right) move
outward with ``u_x = Lx |eps_yy| / 2`` and press with ``sigma_xx``.

Examples
--------
>>> s = Scene.from_aspect(1.0, mu=0.2)
>>> s.box.aspect
1.0
>>> s.u_x, s.u_y
(0.5, 0.5)
>>> Scene.from_dict({"width": -1, "height": 1, "mu": 0.2})
Traceback (most recent call last):
...
sbopt.scene.SceneError: scene.width must be a finite number > 0, got -1
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from sbopt.box import COMPRESSING_WALLS, CONFINING_WALLS, WALLS  # re-exported
from sbopt.box import wall_normal_velocity as _wall_normal_velocity
from sbopt.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "SceneError",
    "Box",
    "LENGTH_RANGE",
    "Material",
    "Walls",
    "Loading",
    "Scene",
    "WALLS",
    "COMPRESSING_WALLS",
    "CONFINING_WALLS",
]

#: The four walls, in a fixed order used everywhere.


class SceneError(InputError):
    """An invalid scene value; the message names the field and the allowed range."""


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        try:
            import numpy as np

            if isinstance(value, np.generic) and np.isreal(value):
                value = float(value)
            else:
                raise TypeError
        except TypeError:
            raise SceneError(f"{name} must be a finite number, got {value!r}") from None
    value = float(value)
    if not math.isfinite(value):
        raise SceneError(f"{name} must be a finite number, got {value!r}")
    return value


def _positive(name: str, value: Any) -> float:
    v = _number(name, value)
    if v <= 0:
        raise SceneError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _nonnegative(name: str, value: Any) -> float:
    v = _number(name, value)
    if v < 0:
        raise SceneError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


#: The sides a box may have (see :class:`Box`).
LENGTH_RANGE = (2.0**-500, 2.0**500)


def _length(name: str, value: Any) -> float:
    v = _positive(name, value)
    lo, hi = LENGTH_RANGE
    if not lo <= v <= hi:
        raise SceneError(f"{name} must lie within {lo:.3g} and {hi:.3g} (a product of two lengths stays a "
                         f"normal float), got {v:g}")
    return v


@dataclass(frozen=True)
class Box:
    """The sample ``[0, width] x [0, height]``; ``aspect = tan(beta) = height / width``.

    Each side lies within :data:`LENGTH_RANGE` (``2^-500`` to ``2^500``, about ``3e-151`` to ``3e150``):
    areas, centroids and crossings multiply two lengths, and such products then stay normal floats
    with room to spare (``2^-1000`` to ``2^1001``; a float holds ``2^-1022`` to ``2^1024``).
    """

    width: float = 1.0
    height: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "width", _length("scene.width", self.width))
        object.__setattr__(self, "height", _length("scene.height", self.height))

    @property
    def aspect(self) -> float:
        return self.height / self.width

    @property
    def beta(self) -> float:
        """Angle of the diagonal to the x axis, ``atan(Ly / Lx)``."""
        return math.atan2(self.height, self.width)

    @property
    def volume(self) -> float:
        return self.width * self.height

    @property
    def size(self) -> float:
        """A length scale of the box (the diagonal), used for tolerances."""
        return math.hypot(self.width, self.height)


@dataclass(frozen=True)
class Material:
    """Effective bulk friction ``mu = tan(phi)`` (``mu >= 0``)."""

    mu: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", _nonnegative("scene.mu", self.mu))

    @property
    def phi(self) -> float:
        return math.atan(self.mu)


@dataclass(frozen=True)
class Walls:
    """Coulomb friction ``wall_friction = mu_w >= 0`` of all four walls (0: frictionless)."""

    wall_friction: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "wall_friction", _nonnegative("scene.wall_friction", self.wall_friction)
        )

    @property
    def frictional(self) -> bool:
        return self.wall_friction > 0.0


@dataclass(frozen=True)
class Loading:
    """Confining stress ``sigma_xx > 0`` and compression rate ``strain_rate = |eps_yy| > 0``."""

    sigma_xx: float = 1.0
    strain_rate: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "sigma_xx", _positive("scene.sigma_xx", self.sigma_xx))
        object.__setattr__(self, "strain_rate", _positive("scene.strain_rate", self.strain_rate))


_FIELDS = ("width", "height", "mu", "wall_friction", "sigma_xx", "strain_rate")


@dataclass(frozen=True)
class Scene:
    """A biaxial scene: :class:`Box`, :class:`Material`, :class:`Walls`, :class:`Loading`."""

    box: Box
    material: Material
    walls: Walls = field(default_factory=Walls)
    loading: Loading = field(default_factory=Loading)

    def __post_init__(self) -> None:
        for name, cls in (("box", Box), ("material", Material), ("walls", Walls), ("loading", Loading)):
            if not isinstance(getattr(self, name), cls):
                raise SceneError(f"scene.{name} must be a {cls.__name__}")

    # -- constructors -------------------------------------------------------------
    @classmethod
    def from_aspect(
        cls,
        aspect: float,
        mu: float,
        wall_friction: float = 0.0,
        sigma_xx: float = 1.0,
        strain_rate: float = 1.0,
        width: float = 1.0,
    ) -> "Scene":
        """A scene of width ``width`` and height ``aspect * width``."""
        aspect = _positive("scene.aspect", aspect)
        return cls(
            Box(width, aspect * _positive("scene.width", width)),
            Material(mu),
            Walls(wall_friction),
            Loading(sigma_xx, strain_rate),
        )

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Scene":
        """From the flat mapping ``{"width", "height", "mu", "wall_friction", "sigma_xx", "strain_rate"}``.

        ``width``, ``height`` and ``mu`` are required; ``wall_friction``, ``sigma_xx``
        and ``strain_rate`` default to 0, 1 and 1. Unknown keys are an error.
        """
        if not isinstance(data, Mapping):
            raise SceneError("scene must be an object with fields " + ", ".join(_FIELDS))
        unknown = sorted(set(data) - set(_FIELDS) - {"name", "description", "aspect"})
        if unknown:
            raise SceneError(f"scene has unknown field(s) {unknown}; allowed: {list(_FIELDS)}")
        if "aspect" in data and "height" not in data:
            data = dict(data)
            data["height"] = _positive("scene.aspect", data["aspect"]) * _positive(
                "scene.width", data.get("width", 1.0)
            )
        for key in ("width", "height", "mu"):
            if key not in data:
                raise SceneError(f"scene.{key} is missing")
        return cls(
            Box(data["width"], data["height"]),
            Material(data["mu"]),
            Walls(data.get("wall_friction", 0.0)),
            Loading(data.get("sigma_xx", 1.0), data.get("strain_rate", 1.0)),
        )

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scene":
        """Read a scene file (``models/scenes/*.toml``): a ``[scene]`` table or top-level keys."""
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
        return cls.from_dict(data.get("scene", data))

    def to_dict(self) -> dict[str, float]:
        return {
            "width": self.box.width,
            "height": self.box.height,
            "mu": self.material.mu,
            "wall_friction": self.walls.wall_friction,
            "sigma_xx": self.loading.sigma_xx,
            "strain_rate": self.loading.strain_rate,
        }

    def replace(self, **changes: float) -> "Scene":
        """A copy with some flat fields changed (``aspect=`` keeps the width)."""
        d = self.to_dict()
        if "aspect" in changes:
            d["height"] = _positive("scene.aspect", changes.pop("aspect")) * d["width"]
        d.update(changes)
        return Scene.from_dict(d)

    # -- derived quantities -------------------------------------------------------
    @property
    def mu(self) -> float:
        return self.material.mu

    @property
    def wall_friction(self) -> float:
        return self.walls.wall_friction

    @property
    def sigma_xx(self) -> float:
        return self.loading.sigma_xx

    @property
    def u_x(self) -> float:
        """Outward speed of each confining wall, ``Lx |eps_yy| / 2``."""
        return self.box.width * self.loading.strain_rate / 2.0

    @property
    def u_y(self) -> float:
        """Inward speed of each compressing wall, ``Ly |eps_yy| / 2``."""
        return self.box.height * self.loading.strain_rate / 2.0

    def wall_normal_velocity(self, wall: str) -> tuple[int, float]:
        """``(axis, velocity)``: the wall's velocity component along its normal axis."""
        return _wall_normal_velocity(wall, self.u_x, self.u_y)

    @property
    def power_scale(self) -> float:
        """``|eps_yy| sigma_xx V``: the dissipation is reported as ``e = Edot / power_scale``."""
        return self.loading.strain_rate * self.loading.sigma_xx * self.box.volume
