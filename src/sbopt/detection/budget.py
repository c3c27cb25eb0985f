"""Memory budget: estimate before allocating, refuse what cannot fit.

:func:`available_bytes` is ``MemAvailable`` of ``/proc/meminfo`` (Linux), else the
physical memory; :func:`check_bytes` raises :class:`sbopt.errors.InputError` naming
the parameter when an estimate exceeds half of it (the machine is shared).

Examples
--------
>>> check_bytes(1024, "--spacing")
>>> check_bytes(10**18, "--spacing")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
sbopt.errors.InputError: --spacing: the estimated memory (1000000000.0 GB) exceeds half the available memory ...
"""

from __future__ import annotations

import os

from sbopt.errors import InputError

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
    """Raise :class:`InputError` if ``n_bytes`` exceeds half the available memory."""
    avail = available_bytes()
    if n_bytes > 0.5 * avail:
        raise InputError(
            f"{what}: the estimated memory ({n_bytes / 1e9:.1f} GB) exceeds half the available memory "
            f"({avail / 1e9:.1f} GB){'; ' + hint if hint else ''}"
        )
