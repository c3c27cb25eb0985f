"""Memory budget: estimate before allocating, refuse what cannot fit.

:func:`available_bytes` is ``MemAvailable`` of ``/proc/meminfo`` (Linux), else the
physical memory; :func:`check_bytes` raises :class:`sbopt.errors.ResourceError` (an
``InputError``, exit 2) naming the parameter when an estimate exceeds half of it (the
machine is shared) or the package's limit ``--max-memory`` (:mod:`sbopt.resources`).

Examples
--------
>>> check_bytes(1024, "--spacing")
>>> check_bytes(10**18, "--spacing")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
sbopt.errors.ResourceError: --spacing: the estimated memory (9.09e+05 TiB) exceeds the memory limit ...
"""

from __future__ import annotations

import os

from sbopt.errors import ResourceError

__all__ = ["available_bytes", "check_bytes"]


def available_bytes() -> int:
    """Bytes of memory available now (``MemAvailable``), or the physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return 2**34


def check_bytes(n_bytes: float, what: str, hint: str = "") -> None:
    """Raise :class:`sbopt.errors.ResourceError` (an ``InputError``) if ``n_bytes`` exceeds the memory
    limit: half the available memory, or the package's limit (:func:`sbopt.resources.current_limit`,
    the command line's ``--max-memory``) when that is lower."""
    from sbopt.resources import current_limit, format_bytes

    half = 0.5 * available_bytes()
    limit = min(half, current_limit())
    if n_bytes > limit:
        which = "half the available memory" if limit == half else "--max-memory or its default"
        raise ResourceError(
            f"{what}: the estimated memory ({format_bytes(n_bytes)}) exceeds the memory limit "
            f"({format_bytes(limit)}, {which}){'; ' + hint if hint else ''}; or raise the limit with --max-memory"
        )
