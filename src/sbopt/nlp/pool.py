"""Problems kept in memory across scenes, reused only where a fresh one would be the same problem.

A :class:`sbopt.nlp.problem.FamilyNLP` is two things: the family's constraints and objective for one
reference topology and mechanism (:func:`sbopt.nlp.problem.full_problem`, with the scene as the parameter
vector ``p``), and the equality rows kept, those independent at the point ``(x_ref, p_ref)`` where it was
made. The first does not depend on the scene nor on the reference's numbers, only on its combinatorial
layout (topology, the provenance of every node, the signs of the segments' tangents), for the families
whose vertices all sit on walls; a family that keeps its topology with rows along the reference's tangents
(``Family.keep_topology``) is never kept here. So the problem made at another point whose rank test keeps
the same rows is the same expression graph, and the same answers to the last bit.

:func:`find` runs the rank test at the new point with the kept problem's own Jacobian function (the
numbers the new problem's would give) and returns the kept problem only where the rows it chooses are the
kept problem's rows; otherwise the caller makes a new one and :func:`keep` adds it. A search that reuses
these problems therefore gives what it gives without them (measured on catalogues, ``docs/ranking.md``,
"Reuse across scenes, exactly"); it only does not make them again. That is the difference from reusing a
problem whatever its rows (which made a ranking depend on the scenes ranked before it in the process).

At most :data:`MAX_KEPT` problems of at most :data:`MAX_VARS` variables are kept, the most recently used;
:func:`clear` drops them (the search does when its process's memory grows past its budget,
:data:`sbopt.search.run.SOLVER_MEMORY`, which counts what the kept problems hold across scenes). Not
thread-safe (nor is the search's own solver store): one search at a time per process.
``REUSE = False`` turns the reuse off (a second method for the tests).

Examples
--------
>>> clear(); stats()["kept"]
0
"""

from __future__ import annotations

from collections import OrderedDict
from typing import NamedTuple

import numpy as np

__all__ = ["REUSE", "MAX_KEPT", "MAX_VARS", "Key", "key_of", "full_problem", "find", "keep", "clear", "stats"]

#: Reuse kept problems where the rows match (False: every problem is made anew, as before).
REUSE = True
#: Problems kept per process (the most recently used), and as many sets of expressions.
MAX_KEPT = 1024
#: Only problems of at most this many variables are kept: the rows of bigger ones rarely match at another
#: scene. Measured on 4x4 / 3 catalogues (8 frictionless and 6 frictional scenes): of the look-ups of
#: problems below 50 variables 113 of 401 found one, from 50 to 100 variables 12 of 158, above 100 2 of 64;
#: and a big lattice's problem holds megabytes (the search's memory budget is shared with its solvers).
MAX_VARS = 64

#: key -> problems of that key made at points with different kept rows, most recently used last
_KEPT: "OrderedDict[Key, list]" = OrderedDict()
#: Key.full -> the FullProblem, most recently used last
_FULL: "OrderedDict[tuple, object]" = OrderedDict()
#: counted over the process's life (``clear`` keeps them)
_STATS = {"hits": 0, "misses": 0}

#: The families whose problems depend on their reference only through its combinatorial layout (generated
#: families, vertices on the walls; ``keep_topology`` excluded below).
_KINDS = ("path", "lattice", "mirrored", "x", "diagonal")


class Key(NamedTuple):
    """What makes two problems the same apart from their kept rows."""

    family: tuple  # name, kind, parameter names and bounds
    layout: str  # topology, node provenance, segment nodes, contact edges
    signs: tuple  # the signs of the reference tangents' x and y (they enter the steepness rows)
    mechanism: object
    angle_margin: float
    objective: str
    reduction: tuple | None
    options: tuple

    @property
    def full(self) -> tuple:
        """The key of the expressions over the whole parameter vector (:class:`sbopt.nlp.problem.FullProblem`):
        without the reduction and the solver options."""
        return (self.family, self.layout, self.signs, self.mechanism, self.angle_margin, self.objective)


def key_of(family, reference, mechanism, reduction, angle_margin, options, objective) -> Key | None:
    """The :class:`Key` of a problem (None: never kept, module docstring)."""
    if not REUSE or family.kind not in _KINDS or family.keep_topology:
        return None
    t = np.asarray(reference.tangents, float).reshape(-1, 2)
    layout = repr((reference.topology, reference.node_origin, reference.input_segments,
                   tuple(s.nodes for s in reference.segments), tuple(tuple(c.edges) for c in reference.contacts)))
    red = None if reduction is None else (reduction.transforms, reduction.free, reduction.matrix, reduction.offset)
    return Key((family.name, family.kind, tuple(family.param_names), tuple(family.lower), tuple(family.upper)),
               layout, (tuple(np.sign(t[:, 0]).astype(int)), tuple(np.sign(t[:, 1]).astype(int))), mechanism,
               float(angle_margin), objective, red, tuple(sorted((options or {}).items())))


def full_problem(key: Key | None, make):
    """The :class:`sbopt.nlp.problem.FullProblem` of ``key.full`` kept from another scene, else ``make()``
    (kept). The same expressions a new one would be, made by the same code from the same combinatorial
    layout (module docstring)."""
    if key is None:
        return make()
    fk = key.full
    if fk in _FULL:
        _FULL.move_to_end(fk)
        return _FULL[fk]
    fp = make()
    if int(fp.theta.numel() + fp.v.numel() + fp.f.numel()) > MAX_VARS:
        return fp
    _FULL[fk] = fp
    while len(_FULL) > MAX_KEPT:
        del _FULL[next(iter(_FULL))]
    return fp


def find(key: Key | None, reference, x_ref, p_ref):
    """A kept problem of ``key`` whose rank test keeps its own rows at ``(x_ref, p_ref)``, moved there
    (:meth:`sbopt.nlp.problem.FamilyNLP.moved_to`); None when there is none. The problems of one key have
    the same expressions, so the rank test is run once, with the first one's function."""
    if key is None or key not in _KEPT:
        return None
    kept = _KEPT[key]
    if any(len(x_ref) != nlp.n_vars for nlp in kept):
        raise ValueError(f"a kept problem of {key.family[0]} has another size than the point asked for")
    try:
        rows = kept[0].rows_chosen_at(x_ref, p_ref)
    except RuntimeError as exc:
        if "not finite" not in str(exc):
            raise
        return None  # the new problem's own rank test says so when it is made
    for nlp in kept if rows is not None else ():
        if np.array_equal(rows, nlp.keep):
            _KEPT.move_to_end(key)
            _STATS["hits"] += 1
            return nlp.moved_to(reference, x_ref, p_ref)
    _STATS["misses"] += 1
    return None


def keep(key: Key | None, nlp) -> None:
    """Keep a problem made anew (not one read from the disk cache: its rows are not known)."""
    if key is None or getattr(nlp, "keep", None) is None or nlp.n_vars > MAX_VARS:
        return
    _KEPT.setdefault(key, []).append(nlp)
    _KEPT.move_to_end(key)
    while sum(len(v) for v in _KEPT.values()) > MAX_KEPT:
        oldest = next(iter(_KEPT))
        _KEPT[oldest].pop(0)
        if not _KEPT[oldest]:
            del _KEPT[oldest]


def clear() -> None:
    """Drop every kept problem and set of expressions."""
    _KEPT.clear()
    _FULL.clear()


def stats() -> dict:
    """How many :func:`find` calls found a problem (``hits``) and how many found only others (``misses``),
    over the process's life, and how many problems are kept now (``kept``)."""
    return dict(_STATS, kept=sum(len(v) for v in _KEPT.values()))
