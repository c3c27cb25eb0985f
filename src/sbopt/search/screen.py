"""Exact, cheap verdicts on a family before any NLP.

Two tests, each a proof, not a heuristic; a family that passes both goes to the NLP.

* :func:`topology_verdict` (scene-independent). The NLP keeps the family's reference topology
  (the layout at its start ``theta0``; a result whose graph changed is reported as degenerate).
  A domain of that topology which touches two opposite walls cannot move: it translates rigidly
  (conventions, "Kinematics"), so its x velocity would have to be both ``-u_x`` and ``+u_x``
  (left and right walls), or its y velocity both ``+u_y`` and ``-u_y`` (bottom and top), with
  ``u_x, u_y > 0``. No parameter vector makes such a topology kinematically admissible. The
  topology of a layout given by wall fractions does not change when the box is stretched, so one
  computation in the unit box serves every scene.
* :func:`steepness_verdict` (per scene). A band segment can slide only if ``alpha > phi``, i.e.
  ``|dy| > mu |dx|`` for its direction ``(dx, dy)`` (conventions, "Bands and domains"). In a
  layout of the paper's class every segment slides: a segment that does not slide joins its two
  domains into one, and its band would then end inside the box or at a wall point that is not a
  corner, which the class does not allow (that layout is another one, without the segment). So a
  family is not realizable when no parameter vector makes every segment steeper than ``phi``.
  When the segment directions are affine in the parameters (paths, mirror pairs; lattices once
  the parameters that only slide vertices along their segments, the offset ``a``, declared in
  ``meta["slope_free"]``, are held fixed), that is, for each choice of the sign of each ``dy``
  that can change sign, a set of linear inequalities ``s dy - mu |dx| >= t`` in the parameters,
  with the family's bounds and (affine) constraints. One LP per sign choice maximises the margin
  ``t``; if no choice reaches ``t > 0``, the verdict is "not realizable". Families whose
  directions are not affine get no verdict (None), never a guess. Nor do families outside the
  paper's class (branched ones, user layouts): there a segment that does not slide may end at a
  junction, so the argument does not hold.

Examples
--------
>>> from sbopt.scene import Scene
>>> from sbopt.families import lattice, path_family
>>> topology_verdict(path_family(("right", "left"), "BL", "BR", folded=True))   # the top domain spans the width
'a domain touches the left and right walls (it cannot translate with both)'
>>> sc = Scene.from_aspect(0.6, mu=0.2176)
>>> steepness_verdict(lattice(1, 3), sc)[:44]   # cells of aspect 0.2: slope 0.2 < mu
'no parameters make every segment steeper tha'
>>> steepness_verdict(lattice(2, 1), sc) is None
True
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import numpy as np

from sbopt.arrangement import ConfigurationError
from sbopt.families.base import Family
from sbopt.lp import LP
from sbopt.lp import solve as solve_lp
from sbopt.scene import Box, Scene
from sbopt.tolerances import DEFAULT, Tolerances

__all__ = ["topology_verdict", "steepness_verdict", "segment_directions", "MAX_SIGN_CHOICES", "PAPER_KINDS"]

#: The steepness test enumerates the signs of the ``dy`` that can change sign; beyond this many
#: choices it gives no verdict (the NLP decides).
MAX_SIGN_CHOICES = 256
#: The kinds of family in the paper's class, where every segment of a realizable layout slides.
PAPER_KINDS = ("diagonal", "x", "lattice", "path", "mirrored")

_UNIT = Box(1.0, 1.0)


@lru_cache(maxsize=4096)
def _topology_verdict(name: str, family: Family) -> str | None:
    try:
        cfg = family.configuration(family.theta0, _UNIT)
    except ConfigurationError as exc:
        return f"no valid layout at the start ({exc})"
    for d in cfg.domains:
        walls = set(d.walls)
        if {"left", "right"} <= walls:
            return "a domain touches the left and right walls (it cannot translate with both)"
        if {"top", "bottom"} <= walls:
            return "a domain touches the top and bottom walls (it cannot translate with both)"
    return None


def topology_verdict(family: Family) -> str | None:
    """Why the family's reference topology can never be kinematically admissible, or None."""
    return _topology_verdict(family.name, family)


def _vectors(family: Family, theta, Lx: float, Ly: float) -> np.ndarray:
    bands = family.build(list(np.asarray(theta, float)), Lx, Ly)
    out = []
    for band in bands:
        pts = np.asarray(band, float)
        out.append(pts[1:] - pts[:-1])
    return np.concatenate(out) if out else np.zeros((0, 2))


def segment_directions(family: Family, Lx: float, Ly: float, free: np.ndarray, tol: Tolerances = DEFAULT):
    """``(d0, D)`` with the direction of every input segment ``d(theta) = d0 + D @ theta[free]``
    (``d0``: K x 2, ``D``: K x 2 x m), the other parameters held at ``theta0``; None when the
    directions are not affine in ``theta[free]`` (checked at two further points, to ``tol.roundoff`` of the
    longer side)."""
    th0 = np.asarray(family.theta0, float)
    base = th0.copy()
    base[free] = 0.0
    d0 = _vectors(family, base, Lx, Ly)
    cols = []
    for i in free:
        th = base.copy()
        th[i] = 1.0
        cols.append(_vectors(family, th, Lx, Ly) - d0)
    D = np.stack(cols, axis=-1) if cols else np.zeros(d0.shape + (0,))
    rng = np.random.default_rng(0)
    for th in (th0, np.asarray(family.random_theta(rng), float)):
        th = th.copy()
        mixed = base.copy()
        mixed[free] = th[free]
        if not np.allclose(_vectors(family, mixed, Lx, Ly), d0 + D @ th[free], atol=tol.roundoff * max(Lx, Ly)):
            return None
    return d0, D


def _linear_constraints(family: Family, free: np.ndarray):
    """The family's constraints ``lo <= g(theta) <= hi`` as rows in ``theta[free]`` (None if any is
    not affine)."""
    th0 = np.asarray(family.theta0, float)
    base = th0.copy()
    base[free] = 0.0
    rows, lo, hi = [], [], []
    at_base = family.constraints(list(base))
    g0 = [float(g) for g, _, _ in at_base]
    for k, (_, l_, h_) in enumerate(at_base):
        row = []
        for i in free:
            th = base.copy()
            th[i] = 1.0
            row.append(float(family.constraints(list(th))[k][0]) - g0[k])
        rows.append(row)
        lo.append(float(l_) - g0[k])
        hi.append(float(h_) - g0[k])
    return np.array(rows, float).reshape(len(rows), len(free)), np.array(lo), np.array(hi)


def _dy_signs(family: Family):
    """The sign of each input segment's ``dy`` when the family fixes it (a reflecting path's
    directions, :func:`sbopt.families.paths.reflection_directions`; a mirror pair: the same twice;
    a lattice: those of its start)."""
    meta = dict(family.meta)
    if family.kind == "lattice":
        # every cell keeps a positive width and height (the family's constraints), so no segment's
        # direction changes sign: the signs at the start hold everywhere
        return tuple(int(np.sign(d)) for d in _vectors(family, family.theta0, 1.0, 1.0)[:, 1])
    if family.kind == "mirrored":
        base = _dy_signs(meta["base"])
        return None if base is None else base + base
    dirs = meta.get("directions") if family.kind == "path" else None
    return None if dirs is None else tuple(d[1] for d in dirs)


def steepness_verdict(family: Family, scene: Scene, tol: Tolerances = DEFAULT) -> str | None:
    """Why no parameter vector of ``family`` makes every segment steeper than ``phi`` in ``scene``
    (then it is not realizable), or None (some does, or the test does not apply). A largest margin
    above ``tol.roundoff`` times the longer side counts as some parameters doing it."""
    if family.kind not in PAPER_KINDS:
        return None  # the argument needs the paper's class (module docstring)
    Lx, Ly, mu = scene.box.width, scene.box.height, scene.mu
    n = family.n_params
    slope_free = set(dict(family.meta).get("slope_free", ()))
    free = np.array([i for i in range(n) if i not in slope_free], int)
    dirs = segment_directions(family, Lx, Ly, free, tol)
    if dirs is None:
        return None
    d0, D = dirs
    lo, hi = np.asarray(family.lower, float)[free], np.asarray(family.upper, float)[free]
    C, clo, chi = _linear_constraints(family, free)
    # the sign of dy over the parameter box (interval arithmetic on an affine function)
    dy_lo = d0[:, 1] + np.minimum(D[:, 1] * lo, D[:, 1] * hi).sum(axis=1)
    dy_hi = d0[:, 1] + np.maximum(D[:, 1] * lo, D[:, 1] * hi).sum(axis=1)
    options = [[s for s in (1, -1) if (s > 0 and h > 0) or (s < 0 and l_ < 0)] for l_, h in zip(dy_lo, dy_hi)]
    known = _dy_signs(family)
    if known is not None and len(known) == len(options):
        options = [[s] if s in o else [] for s, o in zip(known, options)]
    if any(not o for o in options):
        return "a segment is horizontal for every parameter vector"
    n_choices = int(np.prod([len(o) for o in options], dtype=float))
    if n_choices > MAX_SIGN_CHOICES:
        return None
    m = len(free)
    scale = max(Lx, Ly)
    best = -np.inf
    for signs in itertools.product(*options):
        A, rhs = [], []
        for k, s in enumerate(signs):
            for sx in (1.0, -1.0):
                # s dy - mu sx dx - t >= 0  <=>  (s Dy - mu sx Dx) theta - t >= -(s d0y - mu sx d0x)
                A.append(np.append(s * D[k, 1] - mu * sx * D[k, 0], -1.0))
                rhs.append(-(s * d0[k, 1] - mu * sx * d0[k, 0]))
        if len(C):
            A += [np.append(row, 0.0) for row in C]
        A = np.array(A, float)
        row_lo = np.concatenate([rhs, clo])
        row_hi = np.concatenate([np.full(len(rhs), np.inf), chi])
        c = np.zeros(m + 1)
        c[-1] = -1.0
        res = solve_lp(LP(c, A, row_lo, row_hi, np.append(lo, -np.inf), np.append(hi, scale)))
        if res.status == "optimal":
            best = max(best, -res.objective)
            if best > tol.roundoff * scale:
                return None
        elif res.status == "error":
            return None  # no verdict without an answer
    return (f"no parameters make every segment steeper than phi = atan(mu) = {np.degrees(np.arctan(mu)):.4g} deg "
            f"(largest margin s|dy| - mu|dx| = {best:.3g} over {n_choices} sign choice(s))")
