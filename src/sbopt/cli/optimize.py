"""``sbopt optimize FILE.json``: CasADi/IPOPT over the free vertices of a layout.

A vertex is ``[x, y]``, ``{"wall": W, "at": c, "free": true|false}`` with ``c`` the
coordinate along the wall in the units of the box (x on bottom and top, y on left and
right), ``{"at": [x, y], "free": ...}`` (interior) or ``{"on": [band, segment], "at": t,
"free": ...}`` (a junction at ``p + t (q - p)`` of that segment), see
:mod:`sbopt.families.custom`. The output uses the same meaning: ``free_vertices[].at`` is the
coordinate, the point or ``t``; ``solver.params`` are the NLP's parameters (fractions of the
walls, of the box, of the segments).

The start layout (free vertices where given) is checked like ``evaluate`` checks a
layout, so an invalid layout exits 2 before any solve. After the solve:

* IPOPT converged and the evaluator agrees at the optimum: ``outcome: "ok"``;
* the layout is not realizable (e.g. bands flatter than phi): ``outcome: "not realizable"``,
  with the solver's numbers withheld (``null``), exit 0;
* IPOPT failed, or its numbers contradict the evaluator's at the same vertices, or (a layout
  with interior vertices or junctions, whose NLP keeps the topology) the optimum's layout is
  not the start's: exit 1.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from sbopt.cli.evaluate import guard_configuration, guard_layout, load_layout
from sbopt.cli.validate import add_figure_args, integer, output_dir, write_figure
from sbopt.errors import NumericalError
from sbopt.tolerances import DEFAULT as TOLERANCES

__all__ = ["add_parser", "run", "start_bands"]

log = logging.getLogger("sbopt")


def add_parser(sub):
    o = sub.add_parser("optimize", help="minimise the dissipation over the free vertices of a layout (CasADi/IPOPT)")
    o.add_argument("file", help="like 'evaluate'; a vertex may be {\"wall\": W, \"at\": c, \"free\": true} "
                               "(c the coordinate along the wall in the units of the box), {\"at\": [x, y], "
                               "\"free\": true} (interior) or {\"on\": [band, segment], \"at\": t, \"free\": true} "
                               "(a junction at fraction t of another band's segment)")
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
    """The layout's family (:func:`sbopt.families.custom.free_vertex_family`), its start as points,
    and ``[(band, index, Vertex)]`` of the free vertices.

    A free vertex must keep ``margin`` from the ends of its range (the NLP's bounds: corners,
    walls, the ends of a junction's segment): it is refused, not moved, when it does not.
    """
    from sbopt.families.custom import free_vertex_family, free_vertices, parse_vertices

    fam = free_vertex_family(bands, box, margin, strict=True)
    spec, _ = parse_vertices(bands, box)
    return fam, fam.bands(fam.theta0, box), free_vertices(spec, bands)


def _free_vertex(b: int, i: int, v, final) -> dict:
    """Where a free vertex ended: ``at`` in the units of its input form (a coordinate along the wall,
    a point, a fraction of the junction's segment, measured on the final points)."""
    x, y = final[b][i]
    if v.kind == "wall":
        return {"band": b, "vertex": i, "wall": v.wall, "at": float(x if v.wall in ("bottom", "top") else y)}
    if v.kind == "interior":
        return {"band": b, "vertex": i, "at": [float(x), float(y)]}
    (p, q) = final[v.on[0]][v.on[1]], final[v.on[0]][v.on[1] + 1]
    d = (q[0] - p[0], q[1] - p[1])
    t = ((x - p[0]) * d[0] + (y - p[1]) * d[1]) / (d[0] ** 2 + d[1] ** 2)
    return {"band": b, "vertex": i, "on": list(v.on), "at": float(t)}


def _turned(start, final) -> str | None:
    """The first input segment whose direction changed the sign of a component between the start's and the
    optimum's polylines (``bands[i][j] -> bands[i][j + 1]``), or None."""
    for i, (a, b) in enumerate(zip(start, final)):
        for j in range(min(len(a), len(b)) - 1):
            d0 = np.sign(np.subtract(a[j + 1], a[j]))
            d1 = np.sign(np.subtract(b[j + 1], b[j]))
            if np.any(d0 != d1):
                return f"bands[{i}][{j}] -> bands[{i}][{j + 1}]"
    return None


def _consistent(res, scene) -> str | None:
    """Why the solver's numbers contradict the evaluator's at the same vertices, or None."""
    chk = res.check
    if chk is None and res.realized:
        bcfg, bev = res.boundary
        return (f"the optimised layout's bands coincide exactly: it merged into a layout of {len(bcfg.domains)} "
                f"domains and {len(bcfg.segments)} segments (e = {bev.dissipation:.10g}, as the solver's); "
                "start from that layout")
    if chk is None or not chk.realizable or chk.dissipation is None:
        return "the evaluator finds the optimised layout not realizable"
    e_s, e_c = res.dissipation, chk.dissipation
    if e_s is None or not (math.isfinite(e_s) and abs(e_s - e_c) <= TOLERANCES.agreement * (1.0 + abs(e_c))):
        return f"solver e = {e_s!r}, evaluator e = {e_c:.10g} at the same vertices"
    if res.stress_ratio_walls is not None and res.stress_ratio_walls < 1.0 - TOLERANCES.strict:
        return f"the wall stress ratio {res.stress_ratio_walls:.6g} is below 1"
    return None


def run(args) -> dict:
    from sbopt.configuration import Configuration
    from sbopt.families.base import CORNER_MARGIN
    from sbopt.nlp import FamilySolver

    scene, bands = load_layout(args.file)
    if args.out:
        output_dir(args.out)
    fam, pts, free = start_bands(bands, scene.box, CORNER_MARGIN)
    guard_layout(pts, "optimize")
    guard_configuration(Configuration.from_bands(scene.box, pts), "optimize")  # invalid start layout: exit 2
    res = FamilySolver(fam, symmetry=args.symmetry).solve(scene, multistart=args.multistart, seed=args.seed)
    if fam.keep_topology and res.success and not res.topology_preserved:
        turned = _turned(pts, fam.bands(res.theta, scene.box))
        where = (f"the segment {turned} turned through the vertical or horizontal" if turned else
                 "a segment may have turned through the vertical or horizontal")
        raise NumericalError("optimize: the optimum's layout is not the start's topology (domains by the walls they "
                             f"touch, segments by the sign of their slope); {where}: start from another layout")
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
    out["free_vertices"] = [_free_vertex(b, i, v, final) for b, i, v in free]
    out["solver"] = solver
    if args.out and res.configuration is not None:
        from sbopt.plot import plot_configuration

        out["figures"] = [write_figure(plot_configuration(res.configuration, scene, evaluation=res.check,
                                                          title="optimised"), args, "optimized")]
    return out
