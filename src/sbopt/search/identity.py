"""When two results are one entry of a ranking: the keys of their layout and of their mechanism.

Both keys are :meth:`sbopt.configuration.Configuration.canonical_key` (a graph hash, invariant under
relabelling and the box's symmetries), so they are computed once per result, where the result is
made (a search worker, in parallel), and kept with the family's outcome (and in the on-disk cache):
the ranking compares strings instead of hashing every graph again.

* :func:`layout_key`: the layout the result stands for (a degenerate boundary solution stands for the
  smaller layout it became: a 2x2 lattice whose offset ran to 0 is the X).
* :func:`skeleton_key`: its mechanism skeleton, the layout without its non-sliding segments (a branched
  layout whose lenses do not slide moves like the X).
"""

from __future__ import annotations

import numpy as np

from sbopt.nlp import OptimizationResult
from sbopt.tolerances import DEFAULT, TINY

__all__ = ["layout_of", "layout_key", "skeleton_key", "keys"]


def layout_of(res: OptimizationResult):
    """``(configuration, evaluation)`` of the layout a result stands for: a degenerate boundary solution
    stands for the smaller layout it became."""
    if res.degenerate and res.boundary is not None and res.boundary[1].realizable:
        return res.boundary
    return res.configuration, res.check


def layout_key(res: OptimizationResult) -> str | None:
    """The canonical key of the layout ``res`` stands for (None without a configuration)."""
    cfg = layout_of(res)[0]
    return cfg.canonical_key() if cfg is not None else None


def skeleton_key(res: OptimizationResult) -> str | None:
    """The key of the result's mechanism skeleton (:meth:`Configuration.canonical_key` with ``sliding``:
    a segment slides when its slip exceeds ``Tolerances.sliding`` times the largest)."""
    cfg, ev = layout_of(res)
    if cfg is None or ev is None or ev.segment_slip is None or len(ev.segment_slip) != len(cfg.segments):
        return None
    slip = np.abs(np.asarray(ev.segment_slip, float))
    return cfg.canonical_key(sliding=slip > DEFAULT.sliding * max(float(slip.max(initial=0.0)), TINY))


def keys(res: OptimizationResult) -> tuple[str | None, str | None]:
    """``(layout_key(res), skeleton_key(res))``."""
    return layout_key(res), skeleton_key(res)
