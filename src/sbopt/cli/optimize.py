"""``sbopt optimize FILE.json``: CasADi/IPOPT over the free vertices of a layout."""

from __future__ import annotations

from sbopt.cli.evaluate import load_layout
from sbopt.cli.validate import integer

__all__ = ["add_parser", "run"]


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
    o.set_defaults(func=run)
    return o


def run(args) -> dict:
    from sbopt.families.custom import free_vertex_family
    from sbopt.nlp import FamilySolver

    scene, bands = load_layout(args.file, wall_vertices=True)
    fam = free_vertex_family(bands, scene.box)
    res = FamilySolver(fam, symmetry=args.symmetry).solve(scene, multistart=args.multistart, seed=args.seed)
    out = {"scene": scene.to_dict()}
    if res.check is not None and res.configuration is not None:
        out.update(res.check.to_dict(res.configuration))
    out["bands"] = [[list(p) for p in band] for band in fam.bands(res.theta, scene.box)]
    out["solver"] = res.to_dict()
    return out
