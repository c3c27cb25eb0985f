"""Band layouts for the detection tests, built directly with shapely (not with sbopt's geometry).

Each builder returns ``(domains, expected_angle_deg)`` where the expected angle is
computed here from the geometry put in (the slope of the lines), never from the detector.
"""

import math

from shapely.geometry import Polygon


def diagonal(lx, ly, eps=1.0):
    """One band from (0, 0) to (Lx, Ly); domain velocities from the walls they touch (conventions)."""
    ux, uy = lx * eps / 2, ly * eps / 2
    upper_left = Polygon([(0, 0), (lx, ly), (0, ly)])  # touches top (vy = -uy) and left (vx = -ux)
    lower_right = Polygon([(0, 0), (lx, 0), (lx, ly)])  # touches bottom (+uy) and right (+ux)
    return [(upper_left, (-ux, -uy)), (lower_right, (ux, uy))], math.degrees(math.atan2(ly, lx))


def x_layout(lx, ly, eps=1.0):
    """Both diagonals: four triangles, each moving with the wall it touches."""
    ux, uy = lx * eps / 2, ly * eps / 2
    c = (lx / 2, ly / 2)
    doms = [
        (Polygon([(0, 0), (lx, 0), c]), (0.0, uy)),  # bottom
        (Polygon([(lx, 0), (lx, ly), c]), (ux, 0.0)),  # right
        (Polygon([(lx, ly), (0, ly), c]), (0.0, -uy)),  # top
        (Polygon([(0, ly), (0, 0), c]), (-ux, 0.0)),  # left
    ]
    return doms, math.degrees(math.atan2(ly, lx))


def lattice_lines(lx, ly, q, r):
    """Lines through the corners of q x r cells with slopes +-(Ly/r)/(Lx/q): bands at alpha and 180-alpha."""
    a, b = lx / q, ly / r
    lines = []
    for k in range(-(q + r), q + r + 1):
        c = k * b
        if -b * q < c < ly:  # y = (b/a) x + c meets the open box
            lines.append(((0.0, c), (a, c + b)))
        if 0 < c < ly + b * q:  # y = -(b/a) x + c
            lines.append(((0.0, c), (a, c - b)))
    return lines, math.degrees(math.atan2(b, a))
