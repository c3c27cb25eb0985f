"""The box: its walls, corners, wall velocities and its symmetry group.

The sample is the rectangle ``[0, Lx] x [0, Ly]``. Its four walls are named
``bottom``, ``right``, ``top``, ``left``; the compressing walls (bottom, top) move
inwards at ``u_y = Ly |eps_yy| / 2`` and the confining walls (left, right) outwards at
``u_x = Lx |eps_yy| / 2`` (the conventions, "Kinematics"). The box's symmetry group has
three non-trivial elements: ``mirror_x`` (``x -> Lx - x``), ``mirror_y``
(``y -> Ly - y``) and ``half_turn`` (both). This module is the single home of these
tables; every other module imports them from here.

Examples
--------
>>> wall_velocity("top", u_x=0.5, u_y=0.25)
-0.25
>>> transform_point("half_turn", 0.2, 0.1, 1.0, 2.0)
(0.8, 1.9)
>>> WALL_MAP["mirror_x"]["left"], CORNER_MAP["mirror_y"]["BL"], SLOPE_SIGN["mirror_x"]
('right', 'TL', -1)
"""

from __future__ import annotations

__all__ = [
    "WALLS", "COMPRESSING_WALLS", "CONFINING_WALLS", "WALL_AXIS", "WALL_TANGENT_AXIS", "WALL_SHORT",
    "CORNERS", "CORNER_UNIT", "LEAVE", "ARRIVE", "CORNER_LEAVE", "TRANSFORMS", "GROUP", "WALL_MAP", "FLIP", "CORNER_MAP", "SLOPE_SIGN",
    "transform_point", "wall_velocity", "wall_normal_velocity", "corner_jump",
]

WALLS = ("bottom", "right", "top", "left")
COMPRESSING_WALLS = ("bottom", "top")
CONFINING_WALLS = ("left", "right")
#: Axis (0 = x, 1 = y) of each wall's normal, and of its tangent.
WALL_AXIS = {"bottom": 1, "top": 1, "left": 0, "right": 0}
WALL_TANGENT_AXIS = {"bottom": 0, "top": 0, "left": 1, "right": 1}
WALL_SHORT = {"bottom": "B", "right": "R", "top": "T", "left": "L"}

#: The corners, by the two walls that meet there, and their position in units of (Lx, Ly).
CORNERS = {"BL": ("bottom", "left"), "BR": ("bottom", "right"), "TR": ("top", "right"), "TL": ("top", "left")}
CORNER_UNIT = {"BL": (0, 0), "BR": (1, 0), "TR": (1, 1), "TL": (0, 1)}

#: Direction signs ``(sx, sy)`` of a band: leaving each wall into the box, arriving at it, and leaving
#: each corner (the reflecting paths' rule, ``families.paths.reflection_directions``; 0: either sign).
LEAVE = {"bottom": (0, 1), "top": (0, -1), "left": (1, 0), "right": (-1, 0)}
ARRIVE = {"bottom": (0, -1), "top": (0, 1), "left": (-1, 0), "right": (1, 0)}
CORNER_LEAVE = {"BL": (1, 1), "BR": (-1, 1), "TL": (1, -1), "TR": (-1, -1)}

#: The non-trivial elements of the box's symmetry group; ``GROUP`` adds the identity first.
TRANSFORMS = ("mirror_x", "mirror_y", "half_turn")
GROUP = ("identity",) + TRANSFORMS
#: Image of each wall under a transform (walls not listed are fixed).
WALL_MAP = {
    "identity": {},
    "mirror_x": {"left": "right", "right": "left"},
    "mirror_y": {"top": "bottom", "bottom": "top"},
    "half_turn": {"left": "right", "right": "left", "top": "bottom", "bottom": "top"},
}
#: Walls whose coordinate (x on bottom/top, y on left/right) is reversed by the transform.
FLIP = {"identity": set(), "mirror_x": {"bottom", "top"}, "mirror_y": {"left", "right"},
        "half_turn": {"bottom", "top", "left", "right"}}
#: Image of each corner under a transform.
CORNER_MAP = {
    "identity": {"BL": "BL", "BR": "BR", "TL": "TL", "TR": "TR"},
    "mirror_x": {"BL": "BR", "BR": "BL", "TL": "TR", "TR": "TL"},
    "mirror_y": {"BL": "TL", "TL": "BL", "BR": "TR", "TR": "BR"},
    "half_turn": {"BL": "TR", "TR": "BL", "BR": "TL", "TL": "BR"},
}
#: Factor on the sign of a segment's slope under a transform (a mirror reverses it).
SLOPE_SIGN = {"identity": 1, "mirror_x": -1, "mirror_y": -1, "half_turn": 1}


def transform_point(transform: str, x, y, Lx, Ly):
    """The image of the point ``(x, y)`` under a box transform (numbers or CasADi expressions)."""
    if transform == "identity":
        return (x, y)
    if transform == "mirror_x":
        return (Lx - x, y)
    if transform == "mirror_y":
        return (x, Ly - y)
    if transform == "half_turn":
        return (Lx - x, Ly - y)
    raise ValueError(f"unknown transform {transform!r}; known: {list(GROUP)}")


def wall_velocity(wall: str, u_x, u_y):
    """The wall's velocity component along its normal axis: bottom ``+u_y``, top ``-u_y``,
    left ``-u_x``, right ``+u_x`` (numbers or CasADi expressions)."""
    return {"bottom": u_y, "top": -u_y, "left": -u_x, "right": u_x}[wall]


def wall_normal_velocity(wall: str, u_x, u_y) -> tuple[int, float]:
    """``(axis, velocity)``: the axis of the wall's normal and its velocity along it."""
    return WALL_AXIS[wall], wall_velocity(wall, u_x, u_y)


def corner_jump(corner: str, u_x, u_y) -> tuple[float, float]:
    """The jump ``v_left - v_right`` of the wall velocities across the ray leaving ``corner`` outward,
    counter-clockwise from bottom-left: ``(u_x, u_y)``, ``(u_x, -u_y)``, ``(-u_x, -u_y)``, ``(-u_x, u_y)``.

    The two walls meeting at the corner move as rigid bodies; the jump has the velocity of the
    confining wall along x and of the compressing wall along y (both with their sign).

    >>> corner_jump("TR", 0.5, 0.5)
    (-0.5, -0.5)
    """
    return {"BL": (u_x, u_y), "BR": (u_x, -u_y), "TR": (-u_x, -u_y), "TL": (-u_x, u_y)}[corner]
