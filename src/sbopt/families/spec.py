"""A family as plain data (for catalogues): ``family_spec`` and its inverse ``family_from_spec``.

Examples
--------
>>> from sbopt.families import lattice, mirrored, path_family
>>> for f in (lattice(3, 2), path_family(("top",), "BL", "BR"), mirrored(path_family(("top", "bottom"), "BL", "TR"))):
...     assert family_from_spec(family_spec(f)).name == f.name
>>> family_spec(lattice(3, 2))
{'kind': 'lattice', 'q': 3, 'r': 2}
"""

from __future__ import annotations

from typing import Any, Mapping

from sbopt.errors import InputError
from sbopt.families.base import Family
from sbopt.families.basic import diagonal, mirrored, x_pattern
from sbopt.families.lattice import lattice
from sbopt.families.paths import path_family

__all__ = ["family_spec", "family_from_spec"]


def family_spec(family: Family) -> dict[str, Any]:
    meta = dict(family.meta)
    if family.kind == "lattice":
        return {"kind": "lattice", "q": int(meta["q"]), "r": int(meta["r"])}
    if family.kind == "path":
        out = {"kind": "path", "walls": list(meta["walls"]), "start": meta["start"], "end": meta["end"]}
        if meta.get("folded"):
            out["folded"] = True
        return out
    if family.kind == "x":
        return {"kind": "x"}
    if family.kind == "diagonal":
        return {"kind": "diagonal", "rising": bool(meta.get("rising", True))}
    if family.kind == "mirrored":
        return {"kind": "mirrored", "base": family_spec(meta["base"])}
    if family.kind == "branched":
        return {"kind": "branched", "template": meta["template"]}
    if family.kind == "layout-lp":  # scene-specific: rebuilt by sbopt.search.grid.grid_outcome, not here
        return {"kind": "layout-lp", "grid": int(meta["grid"])}
    raise InputError(f"family {family.name!r} of kind {family.kind!r} has no plain-data form")


def family_from_spec(spec: Mapping[str, Any]) -> Family:
    try:
        kind = spec["kind"]
        if kind == "lattice":
            return lattice(int(spec["q"]), int(spec["r"]))
        if kind == "path":
            return path_family(tuple(spec["walls"]), spec.get("start"), spec.get("end"),
                               folded=bool(spec.get("folded", False)))
        if kind == "x":
            return x_pattern()
        if kind == "diagonal":
            return diagonal(bool(spec.get("rising", True)))
        if kind == "mirrored":
            return mirrored(family_from_spec(spec["base"]))
        if kind == "branched":
            from sbopt.families.branched import branched_family

            return branched_family(str(spec["template"]))
        if kind == "layout-lp":
            raise InputError("a layout-lp family depends on its scene: rebuild it with "
                             "sbopt.search.grid.grid_outcome(scene, grid)")
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"invalid family spec {dict(spec)!r}: {exc}") from None
    raise InputError(f"unknown family kind {spec.get('kind')!r}; known: lattice, path, x, diagonal, mirrored, branched")
