"""Ranking: solve every family of a scene, sort by dissipation, group equal optima into classes.

Classes: results are sorted by ``e``; a result joins the current class when its ``e`` is
within ``atol + rtol * |e_first|`` of the class's first (lowest) member, so that a class
never drifts. Within a class the entries are ordered by family name (and each entry's aliases too):
their ``e`` are equal to the tolerance, and an order by round-off would change with the machine.
Defaults ``rtol = 1e-7``, ``atol = 1e-10``: the NLP reaches ``e`` to about
1e-10 and distinct patterns of the paper differ by far more (documented in
``docs/ranking.md``). Only realizable results are ranked; every other family is accounted for
in ``Ranking.outcomes`` with its verdict and reason (:mod:`sbopt.search.run`).

Examples
--------
>>> import math
>>> from sbopt.scene import Scene
>>> from sbopt import theory
>>> sc = Scene.from_aspect(math.tan(theory.alpha_mc(0.3)), mu=0.3)
>>> r = rank(sc, max_cells=2, max_reflections=1, progress=False)
>>> best = r.classes[0]
>>> math.isclose(best.dissipation, theory.diagonal_dissipation(theory.alpha_mc(0.3), 0.3), rel_tol=1e-9)
True
>>> r.optimum["unique"]   # frictionless walls: the diagonal, the 1x1 cell, X, 2x2 ... all tie
False
>>> r.optimum["flat_params"]["lattice 1x1 (a=0.5)"]   # the cell's reflection point is free (paper)
['a']
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable, Sequence

import numpy as np

from sbopt.families import Family, lattice
from sbopt.families.spec import family_spec
from sbopt.nlp import OptimizationResult
from sbopt.resources import on_single_threaded_blas
from sbopt.search.generate import generate_families
from sbopt.search.identity import keys as result_keys
from sbopt.search.identity import layout_of as _layout_of
from sbopt.search.run import DEFAULT_RETRIES, VERDICTS, Outcome, solve_families
from sbopt.scene import Scene
from sbopt.tolerances import DEFAULT, TINY

__all__ = ["RankedConfiguration", "OptimumClass", "Ranking", "generate_families", "rank", "group_classes",
           "flat_parameters", "lattice_gap", "RTOL", "ATOL", "Outcome"]

#: The class tolerances, :attr:`sbopt.tolerances.Tolerances.e_rtol` and ``e_atol``.
RTOL, ATOL = DEFAULT.e_rtol, DEFAULT.e_atol


@dataclass(frozen=True)
class RankedConfiguration:
    """One family's optimum in the ranking."""

    family: str
    spec: dict
    label: str
    params: tuple[float, ...]
    angles_deg: tuple[float, ...]
    dissipation: float
    stress_ratio: float
    realizable: bool
    class_id: int
    degenerate: bool = False
    nlp: dict = field(default_factory=dict)
    aliases: tuple[str, ...] = ()
    flat_params: tuple[str, ...] = ()
    bands: tuple = ()

    def to_dict(self) -> dict[str, Any]:
        return {"family": self.family, "spec": self.spec, "label": self.label, "params": list(self.params),
                "angles_deg": list(self.angles_deg), "dissipation": self.dissipation,
                "stress_ratio": self.stress_ratio, "realizable": self.realizable, "class": self.class_id,
                "degenerate": self.degenerate, "nlp": self.nlp, "aliases": list(self.aliases),
                "flat_params": list(self.flat_params), "bands": [[list(p) for p in b] for b in self.bands]}

    def layout(self, scene: Scene) -> dict[str, Any]:
        """The layout JSON (``{"scene", "bands"}``) of this optimum: ``sbopt evaluate`` and ``sbopt
        optimize`` read it as it is."""
        return {"scene": scene.to_dict(), "bands": [[list(p) for p in b] for b in self.bands]}

    @classmethod
    def from_dict(cls, d) -> "RankedConfiguration":
        return cls(d["family"], d["spec"], d["label"], tuple(d["params"]), tuple(d["angles_deg"]),
                   float(d["dissipation"]), float(d["stress_ratio"]), bool(d["realizable"]), int(d["class"]),
                   bool(d.get("degenerate", False)), dict(d.get("nlp", {})), tuple(d.get("aliases", ())),
                   tuple(d.get("flat_params", ())),
                   tuple(tuple(tuple(float(c) for c in p) for p in b) for b in d.get("bands", ())))


@dataclass(frozen=True)
class OptimumClass:
    id: int
    dissipation: float
    stress_ratio: float
    members: tuple[int, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "dissipation": self.dissipation, "stress_ratio": self.stress_ratio,
                "members": list(self.members)}


@dataclass(frozen=True)
class Ranking:
    """Configurations best first, their classes, the optimum (unique? margin to the runner-up) and
    the outcome of every family searched (``outcomes``: one :meth:`sbopt.search.run.Outcome.to_dict`
    each, in the order of the families, with ``verdict`` "optimal" or "alias" for the solved ones)."""

    scene: Scene
    configurations: tuple[RankedConfiguration, ...]
    classes: tuple[OptimumClass, ...]
    optimum: dict
    limits: dict
    outcomes: tuple[dict, ...] = ()

    def outcome_counts(self) -> dict[str, int]:
        counts = {v: 0 for v in VERDICTS}
        for o in self.outcomes:
            counts[o["verdict"]] += 1
        return counts

    def to_dict(self, top: int | None = None) -> dict[str, Any]:
        confs = self.configurations if top is None else self.configurations[:top]
        return {"scene": self.scene.to_dict(), "limits": self.limits,
                "configurations": [c.to_dict() for c in confs],
                "classes": [c.to_dict() for c in self.classes if top is None or min(c.members) < top],
                "optimum": self.optimum, "outcomes": self.outcome_counts(),
                "failures": [{"family": o["family"], "reason": o["reason"], "status": o["status"],
                              **{k: o[k] for k in ("realizable_e", "realizable_params") if k in o}}
                             for o in self.outcomes if o["verdict"] == "solver_failed"],
                "screened": [{"family": o["family"], "verdict": o["verdict"], "reason": o["reason"]}
                             for o in self.outcomes if o["verdict"] in ("not_admissible", "not_realizable")]}

    def to_frame(self):
        """The configurations as a pandas DataFrame (:func:`sbopt.frames.ranking_frame`)."""
        from sbopt.frames import ranking_frame

        return ranking_frame(self)

    def __repr__(self) -> str:
        from sbopt.reprs import ranking_repr

        return ranking_repr(self)

    def _repr_html_(self) -> str:
        from sbopt.reprs import ranking_html

        return ranking_html(self)

    @classmethod
    def from_dict(cls, d) -> "Ranking":
        outcomes = [dict(o, status="", attempts=0) for o in d.get("screened", ())]
        outcomes += [dict(o, verdict="solver_failed", attempts=0) for o in d.get("failures", ())]
        confs = tuple(RankedConfiguration.from_dict(c) for c in d["configurations"])
        outcomes += [{"family": c.family, "verdict": "optimal", "reason": "", "status": "", "attempts": 0}
                     for c in confs]
        outcomes += [{"family": a, "verdict": "alias", "reason": "", "status": "", "attempts": 0}
                     for c in confs for a in c.aliases]
        return cls(Scene.from_dict(d["scene"]), confs,
                   tuple(OptimumClass(c["id"], c["dissipation"], c["stress_ratio"], tuple(c["members"]))
                         for c in d["classes"]), _with_undecided(d), dict(d["limits"]), tuple(outcomes))


def _with_undecided(d: dict) -> dict:
    """The optimum of a ranking read back; files written before ``undecided`` existed get it from their
    failures (a grid candidate's failure is not a family's)."""
    opt = dict(d["optimum"])
    opt.setdefault("undecided", sum(1 for f in d.get("failures", ()) if not str(f["family"]).startswith("layout-lp")))
    return opt


def group_classes(values: Sequence[float], rtol: float = RTOL, atol: float = ATOL) -> list[list[int]]:
    """Group sorted ``values`` into classes (indices), each within tolerance of its first member.

    >>> group_classes([1.0, 1.0 + 1e-12, 1.5, 2.0, 2.0])
    [[0, 1], [2], [3, 4]]
    """
    classes: list[list[int]] = []
    for i, v in enumerate(values):
        if classes and abs(v - values[classes[-1][0]]) <= atol + rtol * abs(values[classes[-1][0]]):
            classes[-1].append(i)
        else:
            classes.append([i])
    return classes


def flat_parameters(family: Family, theta, scene: Scene, e: float, delta: float = 1e-2,
                    rtol: float = RTOL, atol: float = ATOL) -> tuple[str, ...]:
    """Parameters along which the optimum is flat: moving each by ``+-delta`` (inside the bounds)
    keeps the layout realizable with the same ``e`` (the evaluator decides). A continuous family of
    optima, such as the paper's elementary cell with its free reflection point."""
    from sbopt.arrangement import ConfigurationError
    from sbopt.evaluate import evaluate

    flat = []
    theta = np.asarray(theta, float)
    for i, name in enumerate(family.param_names):
        ok = True
        for sgn in (1.0, -1.0):
            th = theta.copy()
            th[i] = np.clip(th[i] + sgn * delta, family.lower[i], family.upper[i])
            if th[i] == theta[i] or not all(lo <= float(g) <= hi for g, lo, hi in family.constraints(list(th))):
                ok = False
                break
            try:
                ev = evaluate(scene, family.configuration(th, scene.box))
            except ConfigurationError:
                ok = False
                break
            if not ev.realizable or abs(ev.dissipation - e) > atol + rtol * abs(e):
                ok = False
                break
        if ok:
            flat.append(name)
    return tuple(flat)


def _flat_cached(fam: Family, res: OptimizationResult, scene: Scene, rtol: float, atol: float) -> tuple[str, ...]:
    """:func:`flat_parameters` of an optimum, kept in the on-disk outcome cache (:mod:`sbopt.nlp.cache`)
    with the family's outcome: the same inputs give the same evaluations."""
    import json

    from sbopt.nlp import cache

    key = None
    if cache.results_enabled():
        try:
            key = cache.key_of("Flat/1", family_spec(fam), scene.to_dict(), tuple(float(t) for t in res.theta),
                               float(res.dissipation), float(rtol), float(atol))
        except Exception:  # noqa: BLE001 - no plain-data form: computed, not kept
            key = None
    return cache.remember(key, lambda: flat_parameters(fam, res.theta, scene, res.dissipation, rtol=rtol, atol=atol),
                          lambda flat: json.dumps(list(flat)).encode(), lambda data: tuple(json.loads(data)))


#: Which of two equal entries is shown: the family of the smaller space first (module docstring).
_KIND_ORDER = {"diagonal": 0, "x": 0, "lattice": 0, "path": 0, "mirrored": 0, "branched": 1, "custom": 2,
               "layout-lp": 3}


def _simpler(a, b) -> bool:
    """Is entry ``a`` (family, result) to be shown instead of ``b`` when both stand for one layout or
    mechanism: fewer segments, then the family of the smaller space (the X before a grid layout that
    reproduces it), then the family name (the diagonal before ``path BL-TR``, whichever came out lower in
    the last digits)."""
    def rank_of(fr):
        cfg = _layout_of(fr[1])[0]
        return (len(cfg.segments) if cfg is not None else 0, _KIND_ORDER.get(fr[0].kind, 2), fr[0].name)
    return rank_of(a) < rank_of(b)


def _dedupe(solved, rtol: float = RTOL, atol: float = ATOL, known: dict | None = None):
    """One entry per layout, then one per mechanism.

    Layout: a degenerate boundary solution counts as the smaller layout it became (a 2x2 lattice
    whose offset ran to 0 is the X), and families that reach the same layout (the 1x1 lattice and the
    closed path B-R-T-L) count once, the others being aliases of the entry (the lowest e found for the
    layout stands for it). Mechanism: entries with the same skeleton (their non-sliding segments
    removed) and the same ``e`` within the class tolerance count once: a branched layout whose lenses
    do not slide moves like the X, and is the X's alias. Among members with the same ``e`` the entry
    shown is the simplest (:func:`_simpler`), so the X stands for the grid layout that reproduces it,
    whichever of the two came out lower in the last digits.

    ``known``: the keys (:func:`sbopt.search.identity.keys`) already computed, by family name (the
    search's outcomes carry them); the others are computed here."""
    known = dict(known or {})

    def keys_of(fr):
        if fr[0].name not in known:
            known[fr[0].name] = result_keys(fr[1])
        return known[fr[0].name]

    def same_e(a, b):
        return abs(a[1].dissipation - b[1].dissipation) <= atol + rtol * abs(b[1].dissipation)

    entries = [((fam, res), []) for fam, res in solved]
    layout_key = lambda fr: keys_of(fr)[0] or fr[0].name  # noqa: E731
    # the same layout is one entry whatever its e (the lowest found stands for it); the same mechanism
    # only with the same e
    for key_of, need_e in ((layout_key, False), (lambda fr: keys_of(fr)[1], True)):
        groups: dict[str, int] = {}
        merged: list = []
        for fr, al in entries:
            k = key_of(fr)
            j = groups.get(k) if k is not None else None
            if j is not None and (not need_e or same_e(fr, merged[j][0])):
                if same_e(fr, merged[j][0]) and _simpler(fr, merged[j][0]):
                    merged[j] = (fr, [merged[j][0][0].name] + merged[j][1] + al)
                else:
                    merged[j][1].extend([fr[0].name] + al)
                continue
            if k is not None and j is None:
                groups[k] = len(merged)
            merged.append((fr, list(al)))
        entries = merged
    return [fr for fr, _ in entries], [al for _, al in entries]


def _fold_grid(solved, aliases, rtol: float, atol: float):
    """A grid layout whose e equals a family's within the class tolerance is that family's alias: it is
    a discretised copy of the same mechanism (measured at tan(beta) = 0.7, mu = 0.226, mu_w = 0.12: the
    polished 11 x 11 layout has 39 domains, slivers of area 1.7e-8 and near-duplicate nodes, and
    reproduces x-half-x's 10-domain optimum to 3.4e-9), a confirmation of the family's optimum, not a
    second one."""
    keep, keep_aliases = [], []
    grid = [(fr, al) for fr, al in zip(solved, aliases) if fr[0].kind == "layout-lp"]
    for fr, al in zip(solved, aliases):
        if fr[0].kind != "layout-lp":
            keep.append(fr)
            keep_aliases.append(list(al))
    for fr, al in grid:
        e = fr[1].dissipation
        # of the families within the tolerance the first by name (not by e, which ties to round-off)
        near = [j for j, (_, res) in enumerate(keep) if abs(res.dissipation - e) <= atol + rtol * abs(e)]
        j = min(near, key=lambda j: keep[j][0].name) if near else None
        if j is None:
            keep.append(fr)
            keep_aliases.append(list(al))
        else:
            keep_aliases[j] += [fr[0].name] + list(al)
    order = sorted(range(len(keep)), key=lambda i: (keep[i][1].dissipation, keep[i][0].name))
    return [keep[i] for i in order], [keep_aliases[i] for i in order]


def _nlp_summary(fam: Family, res: OptimizationResult, base_e: dict, rtol: float, atol: float) -> dict:
    out = {"variables": res.n_vars, "constraints": res.n_cons, "iterations": res.iterations, "time_s": res.time_s,
           "status": res.status}
    if res.status == "evaluated at uniform cells":
        meta = dict(fam.meta)
        k = math.gcd(int(meta["q"]), int(meta["r"]))
        base = f"lattice {int(meta['q']) // k}x{int(meta['r']) // k}"
        out["base"] = base
        if base in base_e:  # the independent check: the base lattice's own NLP optimum
            out["agrees_with_base"] = bool(abs(res.dissipation - base_e[base]) <= atol + rtol * abs(base_e[base]))
    return out


def _bands(res: OptimizationResult) -> tuple:
    """The polylines of the layout a result stands for (the smaller layout of a degenerate one)."""
    cfg = res.configuration
    if res.degenerate and res.boundary is not None and res.boundary[1].realizable:
        cfg = res.boundary[0]
    if cfg is None:
        return ()
    return tuple(tuple((float(x), float(y)) for x, y in band) for band in cfg.bands)


def _space_text(space: str, fams, families, max_cells, max_reflections, grid: int) -> str:
    if families is not None:
        return f"the {len(fams)} given families" + (f" and the {grid} x {grid} grid layout" if grid else "")
    text = (f"the paper's class up to {max_cells} x {max_cells} lattices and {max_reflections} reflections "
            f"({len(fams)} families")
    if space == "branched":
        n_br = sum(1 for f in fams if f.kind == "branched")
        text = text.replace("the paper's class", "the paper's class and the branched templates")
        text += f", {n_br} of them branched" + (f", and the polished {grid} x {grid} grid layout" if grid else "")
    return text + ")"


@on_single_threaded_blas  # as the families' search: also the grid candidate and the classes' checks
def rank(scene: Scene, max_cells: int = 4, max_reflections: int = 3, families: Iterable[Family] | None = None,
         rtol: float = RTOL, atol: float = ATOL, progress: bool = True, workers: int | None = 1,
         retries: int = DEFAULT_RETRIES, seed: int = 0, screen: bool = True, space: str = "paper",
         grid: int | None = None) -> Ranking:
    """Rank the optimal configurations of every family for ``scene`` (see the module docstring).

    ``workers``: processes for the search (None: all cores); the result is the same for any number.
    ``retries`` and ``seed``: further starts of a family whose NLP fails (:mod:`sbopt.search.run`);
    ``screen=False`` skips the exact screens (every family goes to the NLP). Every family's outcome
    is in ``Ranking.outcomes``.

    ``space``: ``"paper"`` (the paper's class) or ``"branched"`` (also the branched templates and the
    layout LP's polished grid mechanism as a candidate, :mod:`sbopt.search.grid`);
    ``optimum["space"]`` names it and ``optimum["unique"]`` refers to it, among the families the search
    decided (``optimum["undecided"]`` counts the others, and the note says so when there are any).
    ``grid``: the candidate's grid nodes per side (None: :data:`sbopt.search.grid.DEFAULT_GRID` in the
    branched space, none in the paper's; 0: none). In the paper's space a grid is a check only:
    ``optimum["global_check"]`` says whether the grid layout beats the best family, and the note says
    so when it does.
    """
    from sbopt.search.generate import check_space
    from sbopt.search.grid import DEFAULT_GRID, check_grid, global_check, grid_outcome

    check_space(space)
    grid = check_grid((DEFAULT_GRID if space == "branched" else 0) if grid is None else grid)
    fams = generate_families(max_cells, max_reflections, space=space) if families is None else list(families)
    outs = solve_families(scene, fams, workers=workers, progress=progress, retries=retries, seed=seed, screen=screen)
    grid_oc = grid_fam = None
    if grid:
        bar = None
        if progress:
            import sys

            from tqdm.auto import tqdm

            bar = tqdm(total=1, desc=f"{grid} x {grid} grid layout", leave=False, file=sys.stderr)
        grid_oc, grid_fam = grid_outcome(scene, grid)
        if bar is not None:
            bar.update()
            bar.close()
    solved = [(f, o.result) for f, o in zip(fams, outs) if o.verdict == "solved"]
    if grid_oc is not None and grid_oc.verdict == "solved" and space == "branched":
        solved.append((grid_fam, grid_oc.result))
    solved = sorted(solved, key=lambda fr: (fr[1].dissipation, fr[0].name))
    best_family = min((r.stress_ratio for f, r in solved if f.kind != "layout-lp"), default=None)
    solved, aliases = _dedupe(solved, rtol, atol, {o.family: o.keys for o in outs if o.keys is not None})
    solved, aliases = _fold_grid(solved, aliases, rtol, atol)
    alias_names = {a for al in aliases for a in al}
    if grid_oc is not None and space == "branched":
        outs = list(outs) + [grid_oc]
    verdict = {o.family: ("alias" if o.family in alias_names else "optimal") if o.verdict == "solved" else o.verdict
               for o in outs}
    outcomes = tuple(dict(o.to_dict(), verdict=verdict[o.family]) for o in outs)
    base_e = {fam.name: res.dissipation for fam, res in solved}
    groups = group_classes([r.dissipation for _, r in solved], rtol, atol)
    # within a class (equal e to the tolerance) the entries by family name, and each alias list by name:
    # the order of values equal to round-off would otherwise depend on the machine and the BLAS threads
    order: list[int] = []
    for c, g in enumerate(groups):
        groups[c] = list(range(len(order), len(order) + len(g)))  # the class's places in the new order
        order += sorted(g, key=lambda i: solved[i][0].name)
    solved, aliases = [solved[i] for i in order], [sorted(aliases[i]) for i in order]
    class_of = {i: c for c, g in enumerate(groups) for i in g}
    flat = {i: _flat_cached(solved[i][0], solved[i][1], scene, rtol, atol)
            for i in (groups[0] if groups else []) if solved[i][0].kind != "layout-lp"}
    confs = tuple(
        RankedConfiguration(
            family=fam.name, spec=family_spec(fam), label=fam.label(res.theta) if fam.kind != "layout-lp" else fam.name,
            params=tuple(float(t) for t in res.theta), angles_deg=tuple(float(np.degrees(a)) for a in res.angles),
            dissipation=float(res.dissipation), stress_ratio=float(res.stress_ratio),
            realizable=res.realized, class_id=class_of[i], degenerate=res.degenerate,
            nlp=_nlp_summary(fam, res, base_e, rtol, atol),
            aliases=tuple(aliases[i]), flat_params=flat.get(i, ()), bands=_bands(res),
        )
        for i, (fam, res) in enumerate(solved)
    )
    classes = tuple(
        OptimumClass(c, float(np.mean([confs[i].dissipation for i in g])),
                     float(np.mean([confs[i].stress_ratio for i in g])), tuple(g))
        for c, g in enumerate(groups)
    )
    optimum = _optimum(confs, classes, outcomes, fams, space,
                       _space_text(space, fams, families, max_cells, max_reflections, grid), rtol, atol)
    if grid_oc is not None:
        check = global_check(grid_oc, best_family, rtol, atol)
        optimum["global_check"] = check
        if check["below_best"] is None:
            _append_note(optimum, f"the global check on the {check['grid']} grid is undecided: "
                                  f"{check.get('reason', '')}")
        if check["below_best"]:
            _append_note(optimum, f"the {check['grid']} grid layout is below the best family: "
                                  + ("it is the optimum of this space" if space == "branched" else
                                     "the paper-class optimum is not the global one (rank in the branched space: "
                                     "--space branched, or space='branched')"))
    limits = {"max_cells": max_cells, "max_reflections": max_reflections, "rtol": rtol, "atol": atol,
              "families": len(fams), "retries": retries, "seed": seed, "space": space, "grid": grid}
    return Ranking(scene, confs, classes, optimum, limits, outcomes)


def _append_note(optimum: dict, text: str) -> None:
    """Add ``text`` to the optimum's note, after what it already says."""
    optimum["note"] = f"{optimum['note']}; {text}" if optimum.get("note") else text


def _optimum(confs, classes, outcomes, fams, space: str, text: str, rtol: float = RTOL,
             atol: float = ATOL) -> dict:
    """The optimum: its class, whether it is unique in the searched space, the margin to the runner-up,
    and how many families are undecided (``undecided``: solver_failed; "unique" and the margin compare
    the others)."""
    # the families' undecided outcomes (a grid candidate has one attempt, and the global check reports it)
    names = {f.name for f in fams}
    undecided = sum(1 for o in outcomes if o["verdict"] == "solver_failed" and o["family"] in names)
    if classes:
        margin = classes[1].dissipation - classes[0].dissipation if len(classes) > 1 else None
        best = classes[0].members
        out = {"unique": len(best) == 1 and not confs[best[0]].flat_params, "margin": margin, "class": 0,
               "labels": [confs[i].label for i in best],
               "flat_params": {confs[i].label: list(confs[i].flat_params) for i in best if confs[i].flat_params},
               "space": space, "space_description": text, "undecided": undecided}
        if undecided:
            # an undecided family is not a proof of anything (docs/ranking.md): say what "unique" rests on
            out["note"] = (f"unique and margin compare the decided families only: {undecided} of the "
                           f"{len(fams)} failed in the solver from every start (undecided, listed in failures), "
                           "and one of them may reach this e or a lower one")
            # an undecided family with a realizable start is realizable at that e: lost to the solver; one
            # below the optimum (beyond the ranking's class tolerance) proves the optimum is not the searched
            # space's least
            e0 = classes[0].dissipation
            lost = [o for o in outcomes if o["verdict"] == "solver_failed" and o["family"] in names
                    and o.get("realizable_e") is not None]
            below = sorted(o["family"] for o in lost if o["realizable_e"] < e0 - (atol + rtol * abs(e0)))
            out["undecided_realizable"] = len(lost)
            if lost:
                _append_note(out, f"{len(lost)} of the undecided are realizable (a start was: realizable_e in "
                                  "failures), so lost to the solver, not unrealizable")
            if below:
                out["undecided_below"] = below
                _append_note(out, f"{', '.join(below)} realizable below this e: the optimum is not the least e "
                                  "of the searched families")
        return out
    counts = {v: sum(1 for o in outcomes if o["verdict"] == v) for v in VERDICTS}
    # a result, not an error: say so instead of returning an empty list silently
    return {"unique": False, "margin": None, "class": None, "labels": [], "space": space, "space_description": text,
            "undecided": undecided,
            "note": f"no realizable optimum among the {len(fams)} families: {counts['not_admissible']} not "
                    f"admissible, {counts['not_realizable']} not realizable, {counts['solver_failed']} "
                    "failed in the solver (a common cause: a box too flat for bands steeper than "
                    "phi = atan(mu))"}


def lattice_gap(scene: Scene, max_cells: Sequence[int], progress: bool = False) -> list[dict]:
    """How the best lattice approaches the paper's optimum ``e_d(alpha_MC)`` as the limit grows.

    For each ``N`` the q x r lattices with ``q, r <= N`` are solved (the NLP) and the best is
    compared with ``e_d(alpha_MC)`` (a closed form, used here as the reference of the report).
    """
    from sbopt import theory

    ref = theory.diagonal_dissipation(theory.alpha_mc(scene.mu), scene.mu) if scene.mu > 0 else 0.0
    out = []
    for n in max_cells:
        r = rank(scene, families=[lattice(q, k) for q in range(1, n + 1) for k in range(1, n + 1)], progress=progress)
        best = r.configurations[0]
        out.append({"max_cells": int(n), "best": best.label, "dissipation": best.dissipation,
                    "gap": best.dissipation - ref, "stress_ratio": best.stress_ratio})
    return out
