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
these problems therefore gives what it gives without them (measured: a catalogue's rankings, in
``docs/ranking.md``, "Catalogues"); it only does not make them again. That is the difference from reusing a
problem whatever its rows (which made a ranking depend on the scenes ranked before it in the process).

At most :data:`MAX_KEPT` problems are kept, the most recently used; :func:`clear` drops them (the search
does when its process's memory grows past its budget, :data:`sbopt.search.run.SOLVER_MEMORY`).
``REUSE = False`` turns the reuse off (a second method for the tests).

Examples
--------
>>> clear(); stats()["kept"]
0
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

__all__ = ["REUSE", "MAX_KEPT", "key_of", "full_key", "full_problem", "find", "keep", "clear", "stats"]

#: Reuse kept problems where the rows match (False: every problem is made anew, as before).
REUSE = True
#: Problems kept per process (the most recently used).
MAX_KEPT = 2048

#: key -> problems of that key made at points with different kept rows, most recently used last
_KEPT: "OrderedDict[tuple, list]" = OrderedDict()
#: full_key -> the FullProblem, most recently used last
_FULL: "OrderedDict[tuple, object]" = OrderedDict()
_STATS = {"hits": 0, "misses": 0}

#: The families whose problems depend on their reference only through its combinatorial layout (generated
#: families, vertices on the walls; ``keep_topology`` excluded below).
_KINDS = ("path", "lattice", "mirrored", "x", "diagonal")


def key_of(family, reference, mechanism, reduction, angle_margin, options, objective) -> tuple | None:
    """What makes two problems the same apart from their kept rows (None: never kept, module docstring)."""
    if not REUSE or family.kind not in _KINDS or family.keep_topology:
        return None
    t = np.asarray(reference.tangents, float).reshape(-1, 2)
    layout = repr((reference.topology, reference.node_origin, reference.input_segments,
                   tuple(s.nodes for s in reference.segments), tuple(tuple(c.edges) for c in reference.contacts)))
    red = None if reduction is None else (reduction.transforms, reduction.free, reduction.matrix, reduction.offset)
    return (family.name, family.kind, tuple(family.param_names), tuple(family.lower), tuple(family.upper), layout,
            tuple(np.sign(t[:, 0]).astype(int)), tuple(np.sign(t[:, 1]).astype(int)), mechanism, red,
            float(angle_margin), tuple(sorted((options or {}).items())), objective)


def full_key(key: tuple | None) -> tuple | None:
    """The key of the problem's constraints and objective over the whole parameter vector
    (:class:`sbopt.nlp.problem.FullProblem`): ``key`` without the reduction and the solver options."""
    return None if key is None else key[:9] + key[10:11] + key[12:]


def full_problem(key: tuple | None, make):
    """The :class:`sbopt.nlp.problem.FullProblem` of ``full_key(key)`` kept from another scene, else
    ``make()`` (kept). The same expressions a new one would be, made by the same code from the same
    combinatorial layout (module docstring)."""
    fk = full_key(key)
    if fk is None:
        return make()
    if fk in _FULL:
        _FULL.move_to_end(fk)
        return _FULL[fk]
    fp = _FULL[fk] = make()
    while len(_FULL) > MAX_KEPT:
        del _FULL[next(iter(_FULL))]
    return fp


def find(key: tuple | None, reference, x_ref, p_ref):
    """A kept problem of ``key`` whose rank test keeps its own rows at ``(x_ref, p_ref)``, moved there
    (:meth:`sbopt.nlp.problem.FamilyNLP.moved_to`); None when there is none."""
    if key is None or key not in _KEPT:
        return None
    for nlp in _KEPT[key]:
        try:
            rows = nlp.rows_chosen_at(x_ref, p_ref)
        except RuntimeError:  # not finite there: the new problem's own rank test says so
            return None
        if rows is not None and np.array_equal(rows, nlp.keep):
            _KEPT.move_to_end(key)
            _STATS["hits"] += 1
            return nlp.moved_to(reference, x_ref, p_ref)
    _STATS["misses"] += 1
    return None


def keep(key: tuple | None, nlp) -> None:
    """Keep a problem made anew (not one read from the disk cache: its rows are not known)."""
    if key is None or getattr(nlp, "keep", None) is None:
        return
    _KEPT.setdefault(key, []).append(nlp)
    _KEPT.move_to_end(key)
    while sum(len(v) for v in _KEPT.values()) > MAX_KEPT:
        oldest = next(iter(_KEPT))
        _KEPT[oldest].pop(0)
        if not _KEPT[oldest]:
            del _KEPT[oldest]


def clear() -> None:
    """Drop every kept problem."""
    _KEPT.clear()
    _FULL.clear()


def stats() -> dict:
    """How many :func:`find` calls found a problem (``hits``) and how many found only others (``misses``)."""
    return dict(_STATS, kept=sum(len(v) for v in _KEPT.values()))
