"""The families a ranking searches: the paper's class of layouts up to given limits, or more.

Two spaces (:data:`SPACES`):

* ``"paper"``: the diagonal, the X, every q x r lattice with ``q, r <= max_cells``, the reflecting
  paths with up to ``max_reflections`` vertices on walls (deduplicated under the box's symmetries,
  :func:`sbopt.families.reflecting_paths`) and each open path with its mirror image. Bands do not
  split or merge and every vertex lies on a wall (the paper's class).
* ``"branched"``: the paper's class and the branched templates of
  :mod:`sbopt.families.branched` (junctions inside the box). The ranking adds the layout LP's
  polished grid mechanism as a candidate (:mod:`sbopt.search.grid`).

>>> fams = generate_families(2, 1)
>>> [f.name for f in fams][:6]
['X', 'lattice 1x1', 'lattice 1x2', 'lattice 2x1', 'lattice 2x2', 'path BL-TR']
>>> estimate_families(8, 6)
229
>>> estimate_families(8, 6, space="branched") - estimate_families(8, 6)   # the templates
5
"""

from __future__ import annotations

from sbopt.errors import InputError
from sbopt.families import Family, diagonal, lattice, mirrored, reflecting_paths, x_pattern

__all__ = ["generate_families", "estimate_families", "estimate_memory", "check_size", "check_space", "PATH_COUNTS",
           "MAX_CELLS", "MAX_REFLECTIONS", "SPACES"]

#: The searchable spaces of layouts, smallest first (module docstring).
SPACES = ("paper", "branched")


def check_space(space) -> str:
    """``space`` if it is one of :data:`SPACES`, else ``InputError`` naming them."""
    if space not in SPACES:
        raise InputError(f"space must be one of {list(SPACES)}, got {space!r}")
    return space


def _check_limits(max_cells, max_reflections) -> None:
    for name, v in (("max_cells", max_cells), ("max_reflections", max_reflections)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or int(v) != v or v < 0:
            raise InputError(f"{name} must be an integer >= 0, got {v!r}")


def check_size(max_cells, max_reflections) -> int:
    """Refuse limits beyond :data:`MAX_CELLS` and :data:`MAX_REFLECTIONS` (``InputError`` naming the
    limit), before anything is built; returns the number of families."""
    n = estimate_families(max_cells, max_reflections)
    if max_cells > MAX_CELLS:
        raise InputError(f"max_cells must be <= {MAX_CELLS} (a q x r lattice has up to 2^gcd(q, r) slip-sign "
                         f"mechanisms to examine), got {max_cells}")
    return n


def generate_families(max_cells: int = 4, max_reflections: int = 3, mirrors: bool = True,
                      space: str = "paper") -> list[Family]:
    """The diagonal, the X, every q x r lattice with q, r <= max_cells, the reflecting paths up to
    ``max_reflections`` and (``mirrors``) each open path with its mirror image; with
    ``space="branched"`` also every branched template (:func:`sbopt.families.branched.branched_families`)."""
    check_space(space)
    check_size(max_cells, max_reflections)
    fams: list[Family] = [x_pattern()]
    fams += [lattice(q, r) for q in range(1, max_cells + 1) for r in range(1, max_cells + 1)]
    paths = list(reflecting_paths(max_reflections))
    fams += paths
    if mirrors:
        fams += [mirrored(p) for p in paths if dict(p.meta).get("start") is not None and p.n_params]
    if not any(f.kind == "diagonal" for f in fams):  # pragma: no cover - paths include it
        fams.append(diagonal())
    if space == "branched":
        from sbopt.families.branched import branched_families

        fams += branched_families()
    return fams


#: (reflecting paths, open ones with parameters) for each ``max_reflections``: counted once by
#: :func:`sbopt.families.reflecting_paths` (a test recounts them), so that a ranking's size is known
#: before anything is built.
PATH_COUNTS = {0: (1, 0), 1: (3, 2), 2: (6, 5), 3: (12, 11), 4: (24, 21), 5: (44, 41), 6: (86, 77), 7: (158, 149)}
#: The largest limits a ranking accepts: beyond them the families (paths grow about 2x per
#: reflection) or a lattice's slip-sign mechanisms (up to 2^gcd(q, r)) do not fit a run.
MAX_CELLS, MAX_REFLECTIONS = 16, max(PATH_COUNTS)


def estimate_memory(max_cells: int, workers: int) -> float:
    """Bytes a ranking needs at these limits: ``workers`` processes of at most
    ``min(16 n^2 - 80, 400 + 2 n^2)`` MB each for ``n = max_cells`` (at least 150 MB). The first term is
    the line through the peak RSS measured when every compiled solver was kept (177 MB at 4x4 / 3,
    948 at 8x8 / 6, 2133 at 12x12 / 6); the second the solvers' memory budget
    (:data:`sbopt.search.run.SOLVER_MEMORY`, 400 MB) plus the biggest lattice's NLP on top of it
    (measured with the budget: 475 MB at 8x8 / 6, 662 MB at 12x12 / 6; the line gives 528 and 688)."""
    n2 = int(max_cells) ** 2
    per = max(150.0, min(16.0 * n2 - 80.0, 400.0 + 2.0 * n2))
    return per * 2**20 * max(1, int(workers))


def estimate_families(max_cells: int, max_reflections: int, mirrors: bool = True, space: str = "paper") -> int:
    """How many families :func:`generate_families` makes, without building them."""
    check_space(space)
    _check_limits(max_cells, max_reflections)
    if max_reflections > MAX_REFLECTIONS:
        raise InputError(f"max_reflections must be <= {MAX_REFLECTIONS} (about 2x more paths per reflection: "
                         f"{PATH_COUNTS[MAX_REFLECTIONS][0]} at {MAX_REFLECTIONS}), got {max_reflections}")
    n_paths, n_open = PATH_COUNTS[int(max_reflections)]
    n = 2 + int(max_cells) ** 2 + n_paths + (n_open if mirrors else 0)  # X, diagonal, lattices, paths, mirrors
    if space == "branched":
        from sbopt.families.branched import TEMPLATES

        n += len(TEMPLATES)
    return n
