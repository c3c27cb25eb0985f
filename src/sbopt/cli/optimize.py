"""``sbopt optimize FILE.json``: CasADi/IPOPT over the free vertices of a layout.

A vertex is ``[x, y]`` or ``{"wall": W, "at": c, "free": true|false}``, with ``c`` the
coordinate along the wall in the units of the box (x on bottom and top, y on left and
right). The output uses the same meaning: ``free_vertices[].at`` is that coordinate;
``solver.params`` are the NLP's parameters, the fractions ``c / L`` of the walls.

The start layout (free vertices where given) is checked like ``evaluate`` checks a
layout, so an invalid layout exits 2 before any solve. After the solve:

* IPOPT converged and the evaluator agrees at the optimum: ``outcome: "ok"``;
* the layout is not realizable (e.g. bands flatter than phi): ``outcome: "not realizable"``,
  with the solver's numbers withheld (``null``), exit 0;
* IPOPT failed, or its numbers contradict the evaluator's at the same vertices: exit 1.
"""

from __future__ import annotations

import logging
import math

from sbopt.cli.evaluate import guard_configuration, guard_layout, load_layout
from sbopt.cli.validate import add_figure_args, integer, output_dir, write_figure
from sbopt.errors import InputError, NumericalError
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["add_parser", "run", "start_bands"]

log = logging.getLogger("sbopt")


def add_parser(sub):
    o = sub.add_parser("optimize", help="minimise the dissipation over the free vertices of a layout (CasADi/IPOPT)")
    o.add_argument("file", help="like 'evaluate'; a vertex may be {\"wall\": W, \"at\": c, \"free\": true}, "
                               "c the coordinate along the wall in the units of the box")
    o.add_argument("--multistart", type=integer("--multistart", low=0, high=1000), default=0,
                   help="extra random starts, 0..1000 (default 0)")
    o.add_argument("--seed", type=integer("--seed", low=0), default=0,
                   help="seed of the random starts (and of the symmetry check)")
    o.add_argument("--symmetry", choices=["auto", "require", "off"], default="auto",
                   help="a symmetric start is solved on the fixed points of its symmetries, then checked from a "
                        "perturbed start (auto, default); without the check (require); never reduced (off)")
    add_figure_args(o, "the optimised layout's figure (optimized.FORMAT)")
    o.set_defaults(func=run)
    return o


def start_bands(bands, box, margin: float):
    """The start layout as points, and ``[(band, vertex, wall)]`` of the free vertices.

    A free vertex must keep ``margin`` of its wall from the corners (the NLP's bounds):
    it is refused, not moved, when it does not.
    """
    pts, free = [], []
    for b, band in enumerate(bands):
        row = []
        for i, v in enumerate(band):
            if not isinstance(v, dict):
                row.append(v)
                continue
            wall, at = v["wall"], v["at"]
            L = box.width if wall in ("bottom", "top") else box.height
            where = f"bands[{b}][{i}].at"
            if not 0.0 <= at <= L:
                raise InputError(f"{where} must lie on the {wall} wall, in [0, {L:g}], got {at!r}")
            if v.get("free", False):
                lo, hi = margin * L, (1.0 - margin) * L
                if not lo <= at <= hi:
                    raise InputError(f"{where}: a free vertex must keep {margin:g} of the wall from the corners, "
                                     f"'at' in [{lo:g}, {hi:g}], got {at!r}; fix a vertex at a corner as [x, y]")
                free.append((b, i, wall))
            row.append({"bottom": (at, 0.0), "top": (at, box.height), "left": (0.0, at), "right": (box.width, at)}[wall])
        pts.append(row)
    return pts, free


def _consistent(res, scene) -> str | None:
    """Why the solver's numbers contradict the evaluator's at the same vertices, or None."""
    chk = res.check
    if chk is None or not chk.realizable or chk.dissipation is None:
        return "the evaluator finds the optimised layout not realizable"
    e_s, e_c = res.dissipation, chk.dissipation
    if e_s is None or not (math.isfinite(e_s) and abs(e_s - e_c) <= 1e-6 * (1.0 + abs(e_c))):
        return f"solver e = {e_s!r}, evaluator e = {e_c:.10g} at the same vertices"
    if res.stress_ratio_walls is not None and res.stress_ratio_walls < 1.0 - TOLERANCES.strict:
        return f"the wall stress ratio {res.stress_ratio_walls:.6g} is below 1"
    return None


def run(args) -> dict:
    from sbopt.configuration import Configuration
    from sbopt.families.base import CORNER_MARGIN
    from sbopt.families.custom import free_vertex_family
    from sbopt.nlp import FamilySolver

    scene, bands = load_layout(args.file, wall_vertices=True)
    if args.out:
        output_dir(args.out)
    pts, free = start_bands(bands, scene.box, CORNER_MARGIN)
    guard_layout(pts, "optimize")
    guard_configuration(Configuration.from_bands(scene.box, pts), "optimize")  # invalid start layout: exit 2
    fam = free_vertex_family(bands, scene.box)
    res = FamilySolver(fam, symmetry=args.symmetry).solve(scene, multistart=args.multistart, seed=args.seed)
    out = {"scene": scene.to_dict()}
    final = fam.bands(res.theta, scene.box)
    solver = res.to_dict()
    if res.success:
        why = _consistent(res, scene)
        if why is not None:
            raise NumericalError(f"optimize: IPOPT reported {res.status} but its optimum fails the independent check: {why}")
        outcome = "ok"
    else:
        chk = res.check
        if chk is not None and chk.realizable:
            e_c = f"{chk.dissipation:.10g}" if chk.dissipation is not None else "none"
            e_s = f"{res.dissipation:.10g}" if res.dissipation is not None else "none"
            raise NumericalError(f"optimize: no verified optimum (IPOPT status {res.status}; solver e = {e_s}, "
                                 f"evaluator e = {e_c} at the same vertices)")
        outcome = "not realizable"
        log.info("optimize: not realizable (IPOPT status %s); solver numbers withheld", res.status)
        for k in ("dissipation", "stress_ratio", "stress_ratio_walls"):
            solver[k] = None
        solver["notes"] = list(solver.get("notes", [])) + [
            f"IPOPT status {res.status}: the layout is not realizable in this scene; the solver's values are not reported"]
    out["outcome"] = outcome
    if res.check is not None and res.configuration is not None:
        out.update(res.check.to_dict(res.configuration))
    out["bands"] = [[[float(c) for c in p] for p in band] for band in final]
    out["free_vertices"] = [{"band": b, "vertex": i, "wall": w,
                             "at": float(final[b][i][0] if w in ("bottom", "top") else final[b][i][1])}
                            for b, i, w in free]
    out["solver"] = solver
    if args.out and res.configuration is not None:
        from sbopt.plot import plot_configuration

        out["figures"] = [write_figure(plot_configuration(res.configuration, scene, evaluation=res.check,
                                                          title="optimised"), args, "optimized")]
    return out
