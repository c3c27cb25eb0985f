r"""Synthetic velocity fields from a layout of rigid domains, and particles sampled from them.

:func:`synthetic_field` takes the domains of any band layout as
``[(shapely Polygon, (vx, vy)), ...]`` (the core model gives each domain's polygon
and rigid velocity), rasterises the piecewise-constant velocity on a grid of cell
centres (a point on a band gets the mean velocity of the domains that meet there), smooths it with a Gaussian of standard deviation ``width`` (so a jump
``dv`` becomes ``dv Phi(n / width)`` across a band) and adds white Gaussian
noise of standard deviation ``noise`` to each component of each grid value.
Near the walls the smoothing continues the edge values outward
(:func:`scipy.ndimage.gaussian_filter`, ``mode="nearest"``), so the walls add no
gradient of their own.

:func:`domains_from_lines` builds the domains of a layout of straight bands (a
diagonal, an X, a lattice): the box is cut by the lines, and each line adds a
tangential slip to the domains on its left, so every band carries a pure
tangential jump.

Examples
--------
>>> import shapely
>>> box = (2.0, 1.0)
>>> doms = domains_from_lines(box, [((0, 0), (2, 1))], [1.0])
>>> len(doms)
2
>>> f = synthetic_field(doms, box, nx=40, ny=20, width=0.05, noise=0.0, seed=1)
>>> f.vx.shape
(1, 20, 40)
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import shapely
from scipy.ndimage import gaussian_filter
from shapely.geometry import LineString, Polygon
from shapely.ops import polygonize, unary_union

from sbopt.detection.fields import VelocityField
from sbopt.detection.particles import ParticleFrame, Particles
from sbopt.errors import InputError
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["SyntheticError", "synthetic_field", "domains_from_lines", "sample_particles"]


class SyntheticError(InputError):
    """Bad parameters of a synthetic field."""


def _box(box) -> tuple[float, float]:
    try:
        lx, ly = (float(v) for v in box)
    except (TypeError, ValueError):
        raise SyntheticError(f"box must be (Lx, Ly), got {box!r}") from None
    if not (lx > 0 and ly > 0 and math.isfinite(lx) and math.isfinite(ly)):
        raise SyntheticError(f"box must be (Lx, Ly) with finite Lx, Ly > 0, got {box!r}")
    return lx, ly


def synthetic_field(domains, box, nx: int, ny: int, width: float, noise: float = 0.0,
                    seed=None, nt: int = 1, noise_width: float = 0.0) -> VelocityField:
    """A gridded field from rigid domains, smoothed across the bands, plus noise.

    Parameters
    ----------
    domains : sequence of (shapely.Polygon, (vx, vy))
        The domains of a layout in the box ``[0, Lx] x [0, Ly]``.
    box : (Lx, Ly)
    nx, ny : int
        Grid size; the grid points are the cell centres ``(i + 1/2) Lx / nx``.
    width : float
        Standard deviation of the Gaussian smoothing (units of the box), ``>= 0``.
    noise : float
        Standard deviation of the white noise added to each velocity component, ``>= 0``.
    seed : int or numpy.random.Generator, optional
    nt : int
        Number of snapshots (the same layout, independent noise).
    noise_width : float
        If > 0, the noise is smoothed by a Gaussian of this standard deviation
        (units of the box) and rescaled to standard deviation ``noise``: noise
        correlated like that of a coarse-grained particle field. White noise
        (``0``) makes ``C_I`` prefer the grid directions 0, 45 and 90 degrees,
        because ``np.gradient`` correlates ``I`` along the grid axes.

    Grid points covered by no domain (outside all polygons) are an error.
    """
    lx, ly = _box(box)
    for name, n in (("nx", nx), ("ny", ny), ("nt", nt)):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < (3 if name != "nt" else 1):
            raise SyntheticError(f"{name} must be an integer >= {3 if name != 'nt' else 1}, got {n!r}")
    for name, v in (("width", width), ("noise", noise)):
        if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v >= 0):
            raise SyntheticError(f"{name} must be a finite number >= 0, got {v!r}")
    if len(domains) == 0:
        raise SyntheticError("domains must hold at least one (polygon, (vx, vy)) pair")
    x = (np.arange(nx) + 0.5) * lx / nx
    y = (np.arange(ny) + 0.5) * ly / ny
    X, Y = np.meshgrid(x, y)
    sx = np.zeros((ny, nx))
    sy = np.zeros((ny, nx))
    cnt = np.zeros((ny, nx))
    for k, (poly, vel) in enumerate(domains):
        if not isinstance(poly, Polygon):
            raise SyntheticError(f"domains[{k}] must hold a shapely Polygon, got {type(poly).__name__}")
        ux, uy = (float(c) for c in vel)
        inside = shapely.intersects_xy(poly, X, Y)
        sx[inside] += ux
        sy[inside] += uy
        cnt[inside] += 1
    if np.any(cnt == 0):
        raise SyntheticError(
            f"{int((cnt == 0).sum())} grid point(s) lie in no domain: the domains must cover the box"
        )
    # a grid point on a band (in several closed polygons) gets their mean velocity
    vx, vy = sx / cnt, sy / cnt
    if width > 0:
        sig = (width / (lx / nx), width / (ly / ny))
        vx = gaussian_filter(vx, sigma=(sig[1], sig[0]), mode="nearest", truncate=5.0)
        vy = gaussian_filter(vy, sigma=(sig[1], sig[0]), mode="nearest", truncate=5.0)
    if not (isinstance(noise_width, (int, float, np.floating)) and math.isfinite(noise_width) and noise_width >= 0):
        raise SyntheticError(f"noise_width must be a finite number >= 0, got {noise_width!r}")
    rng = np.random.default_rng(seed)

    def noise_field():
        z = rng.standard_normal((nt, ny, nx))
        if noise_width > 0:
            z = gaussian_filter(z, sigma=(0, noise_width / (ly / ny), noise_width / (lx / nx)), mode="wrap")
            z /= z.std()
        return noise * z

    vx = np.broadcast_to(vx, (nt, ny, nx)) + noise_field()
    vy = np.broadcast_to(vy, (nt, ny, nx)) + noise_field()
    return VelocityField(x, y, vx, vy)


def domains_from_lines(box, lines: Sequence, slips: Sequence[float]):
    """Domains of the box cut by straight bands, each band a pure tangential slip.

    Parameters
    ----------
    box : (Lx, Ly)
    lines : sequence of ((x0, y0), (x1, y1))
        Two points of each band's line; the line is extended across the box.
    slips : sequence of float
        Slip of each band: the domains on the left of the directed line
        ``(x0, y0) -> (x1, y1)`` move by ``slip`` along it relative to those on the right.

    Returns
    -------
    list of (shapely.Polygon, (vx, vy))
        Velocity of a domain: the sum of ``slip * t`` over the lines it is left of.
    """
    lx, ly = _box(box)
    if len(lines) != len(slips):
        raise SyntheticError(f"lines and slips must have the same length, got {len(lines)} and {len(slips)}")
    outline = Polygon([(0, 0), (lx, 0), (lx, ly), (0, ly)])
    big = 4.0 * math.hypot(lx, ly)
    cuts, dirs = [], []
    for k, ((x0, y0), (x1, y1)) in enumerate(lines):
        t = np.array([x1 - x0, y1 - y0], dtype=float)
        nrm = float(np.hypot(*t))
        if not nrm > 0:
            raise SyntheticError(f"lines[{k}] needs two distinct points")
        t /= nrm
        p0 = np.array([x0, y0], float) - big * t
        p1 = np.array([x0, y0], float) + big * t
        cuts.append(LineString([p0, p1]).intersection(outline))
        dirs.append((np.array([x0, y0], float), t))
    # snap to a tolerance relative to the box so that shared crossing points match
    tol = TOLERANCES.geometry * math.hypot(lx, ly)
    net = unary_union([outline.boundary] + [c for c in cuts if not c.is_empty])
    net = shapely.set_precision(net, tol)
    polys = [p for p in polygonize(net) if p.area > TOLERANCES.roundoff * lx * ly]  # no slivers
    out = []
    for p in polys:
        q = p.representative_point()
        v = np.zeros(2)
        for (o, t), slip in zip(dirs, slips):
            side = t[0] * (q.y - o[1]) - t[1] * (q.x - o[0])  # > 0: left of the line
            if side > 0:
                v += float(slip) * t
        out.append((p, (float(v[0]), float(v[1]))))
    return out


def sample_particles(field: VelocityField, n: int, seed=None, noise: float = 0.0,
                     radius: float | None = None, snapshot: int | None = None) -> Particles:
    """Particles at uniform random positions with the field's velocity (bilinear), plus noise.

    One frame per snapshot of ``field`` (or only ``snapshot``). Positions lie in the
    span of the grid points. ``radius`` defaults to half the mean spacing
    ``sqrt(area / n) / 2``; all particles have that radius and unit mass.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise SyntheticError(f"n must be an integer >= 1, got {n!r}")
    if not (math.isfinite(noise) and noise >= 0):
        raise SyntheticError(f"noise must be a finite number >= 0, got {noise!r}")
    rng = np.random.default_rng(seed)
    x0, x1, y0, y1 = field.extent
    r = 0.5 * math.sqrt((x1 - x0) * (y1 - y0) / n) if radius is None else float(radius)
    frames = []
    idx = range(field.nt) if snapshot is None else [int(snapshot)]
    for t in idx:
        px = rng.uniform(x0, x1, n)
        py = rng.uniform(y0, y1, n)
        fi = np.clip((px - x0) / field.dx, 0, field.nx - 1 - TOLERANCES.grid)  # inside the last cell
        fj = np.clip((py - y0) / field.dy, 0, field.ny - 1 - TOLERANCES.grid)
        i, j = np.floor(fi).astype(int), np.floor(fj).astype(int)
        wx, wy = fi - i, fj - j

        def interp(a):
            return ((1 - wx) * (1 - wy) * a[j, i] + wx * (1 - wy) * a[j, i + 1]
                    + (1 - wx) * wy * a[j + 1, i] + wx * wy * a[j + 1, i + 1])

        vx = interp(field.vx[t]) + noise * rng.standard_normal(n)
        vy = interp(field.vy[t]) + noise * rng.standard_normal(n)
        frames.append(ParticleFrame(px, py, vx, vy, radius=np.full(n, r), mass=np.ones(n), timestep=t))
    return Particles(tuple(frames), box=(x0, x1, y0, y1))


def domains_from_evaluation(config, evaluation):
    """``[(polygon, (vx, vy)), ...]`` of an evaluated layout, the input of :func:`synthetic_field`.

    ``config`` is a :class:`sbopt.configuration.Configuration`, ``evaluation`` its
    :class:`sbopt.evaluate.Evaluation` (admissible, so that velocities exist).
    """
    if evaluation.velocities is None:
        raise InputError("the layout has no domain velocities (not kinematically admissible)")
    return [(d.polygon, tuple(float(c) for c in evaluation.velocities[d.index])) for d in config.domains]
