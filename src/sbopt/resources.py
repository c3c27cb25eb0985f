"""Resource guards: estimate the memory of a request before allocating, and refuse what cannot fit.

A command estimates its memory from its input (grid nodes, segments, particles and
grid cells, families) and calls :func:`check_memory` before any large allocation.
The limit is :func:`current_limit`: by default a quarter of the machine's physical
memory, overridden for a block by :func:`memory_limit` (the command line's
``--max-memory``). A refusal is a :class:`sbopt.errors.ResourceError` (exit 2) that
names the estimate, the limit, and how to lower the request or raise the limit.

Threads: the search (:func:`sbopt.ranking.rank`, :func:`sbopt.search.run.solve_families` and its
workers) and every command of the command line run with the BLAS libraries that numpy and scipy load
on one thread (:func:`single_threaded_blas`, through threadpoolctl); the previous limits are restored
afterwards. The evaluator and the NLP builds make hundreds of thousands of small BLAS calls, where
OpenBLAS's further threads only compete for the cores: measured on 2 cores (2026-12-18),
``sbopt rank --aspect 0.6 --mu 0.2176 --max-cells 8 --max-reflections 6 --workers 2`` took 83.3 s
wall and 163 s CPU with OpenBLAS's default 2 threads per process, 47.1 s and 91 s with this limit
(47.3 s with ``OPENBLAS_NUM_THREADS=1`` set by hand), the same verdicts and optima (e to round-off:
another thread count sums in another order). CasADi ships an OpenBLAS of its own for IPOPT's linear
solver, which threadpoolctl does not detect; it keeps its threads (limiting it through ctypes made a
lattice 7x8 solve no faster: 1.27 s against 1.08 s).

Examples
--------
>>> parse_memory("1.5G") == int(1.5 * 2**30), parse_memory("500M") == 500 * 2**20
(True, True)
>>> with memory_limit(2**20):
...     check_memory(2**30, "layout --nodes 401 401", "use fewer --nodes")
Traceback (most recent call last):
...
sbopt.errors.ResourceError: layout --nodes 401 401: needs about 1.0 GiB, more than the memory limit of 1.0 MiB; use fewer --nodes, or raise the limit with --max-memory
"""

from __future__ import annotations

import contextlib
import contextvars
import ctypes
import ctypes.util
import functools
import os
import re
import threading

from sbopt.errors import InputError, ResourceError

__all__ = ["parse_memory", "default_limit", "current_limit", "memory_limit", "check_memory", "format_bytes",
           "single_threaded_blas", "on_single_threaded_blas", "limit_blas_for_process", "heap_bytes", "resident_bytes"]

_LIMIT: contextvars.ContextVar[int | None] = contextvars.ContextVar("sbopt_memory_limit", default=None)
_UNITS = {"": 1, "B": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def parse_memory(text: str) -> int:
    """``"4G"``, ``"500M"``, ``"123456"`` (bytes) -> bytes; an InputError names ``--max-memory``."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([KMGT]?)(i?B)?\s*", str(text), flags=re.IGNORECASE)
    if not m or float(m.group(1)) <= 0:
        raise InputError(f"--max-memory must be a size > 0 such as 4G, 500M or 1048576 (bytes), got {text!r}")
    return int(float(m.group(1)) * _UNITS[m.group(2).upper()])


def default_limit() -> int:
    """A quarter of the machine's physical memory (8 GiB when it cannot be read)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 4
    except (ValueError, OSError, AttributeError):  # pragma: no cover - non-POSIX
        return 8 * 2**30


def current_limit() -> int:
    """The memory limit in force: the innermost :func:`memory_limit`, else :func:`default_limit`."""
    v = _LIMIT.get()
    return default_limit() if v is None else v


@contextlib.contextmanager
def memory_limit(limit: int | None):
    """Set the memory limit (bytes) for a block; ``None`` keeps the default."""
    token = _LIMIT.set(limit if limit is not None else _LIMIT.get())
    try:
        yield
    finally:
        _LIMIT.reset(token)


def format_bytes(n: float) -> str:
    if n >= 2**50:
        return f"{n / 2**40:.3g} TiB"
    for unit, f in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= f:
            return f"{n / f:.1f} {unit}"
    return f"{int(n)} B"


def check_memory(estimate: float, what: str, how_to_lower: str) -> None:
    """Refuse (ResourceError, exit 2) when ``estimate`` bytes exceed the limit in force."""
    limit = current_limit()
    if estimate > limit:
        raise ResourceError(f"{what}: needs about {format_bytes(estimate)}, more than the memory limit of "
                            f"{format_bytes(limit)}; {how_to_lower}, or raise the limit with --max-memory")


_BLAS = {"lock": threading.Lock(), "depth": 0, "limiter": None}


@contextlib.contextmanager
def single_threaded_blas():
    """A context in which the BLAS libraries that numpy and scipy load (OpenBLAS or MKL) use one thread;
    the limits from before are restored when the outermost such context of the process exits (a lock and
    a depth count: contexts that overlap in threads do not restore each other's limit). numpy and
    scipy.linalg are imported first: threadpoolctl limits the libraries loaded when it is called, and
    scipy's BLAS is loaded only with scipy.linalg. The OpenBLAS inside CasADi's IPOPT is one threadpoolctl
    does not see; it is left as it is (module docstring)."""
    with _BLAS["lock"]:
        if _BLAS["depth"] == 0:
            _BLAS["limiter"] = _limit_blas()
        _BLAS["depth"] += 1
    try:
        yield
    finally:
        with _BLAS["lock"]:
            _BLAS["depth"] -= 1
            if _BLAS["depth"] == 0 and _BLAS["limiter"] is not None:
                _BLAS["limiter"].restore_original_limits()
                _BLAS["limiter"] = None


def limit_blas_for_process() -> None:
    """One BLAS thread for the rest of this process's life: for a process of sbopt's own (a search
    worker), never for the user's."""
    _limit_blas()


def _limit_blas():
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def on_single_threaded_blas(fn):
    """``fn`` run inside :func:`single_threaded_blas` (a decorator; the signature and docstring are kept)."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with single_threaded_blas():
            return fn(*args, **kwargs)
    return wrapper


class _MallInfo2(ctypes.Structure):
    _fields_ = [(n, ctypes.c_size_t) for n in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks", "fsmblks",
                                               "uordblks", "fordblks", "keepcost")]


def _mallinfo2():
    try:
        fn = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").mallinfo2
    except (OSError, AttributeError):  # pragma: no cover - not glibc >= 2.33
        return None
    fn.restype = _MallInfo2
    return fn


_MALLINFO = []  # [glibc's mallinfo2 or None], looked up once


def heap_bytes() -> int:
    """The bytes this process's allocator holds in use now (glibc's ``mallinfo2``: small blocks plus mapped
    ones), else :func:`resident_bytes`. What the memory budget counts: unlike the resident size, it falls
    when kept solvers and problems are freed (the allocator keeps freed pages mapped, so the resident size
    of a process only grows; measured, a budget on it dropped the kept problems at every family of a
    catalogue after its first scene at 6x6 / 4, and the baseline taken again after that let the process grow
    by the budget once more at each drop)."""
    if not _MALLINFO:
        _MALLINFO.append(_mallinfo2())
    if _MALLINFO[0] is None:  # pragma: no cover
        return resident_bytes()
    m = _MALLINFO[0]()
    return int(m.uordblks + m.hblkhd)


def resident_bytes() -> int:
    """This process's resident memory now (Linux ``/proc/self/statm``; 0 where it cannot be read, and
    then only :data:`sbopt.search.run.MAX_SOLVERS` bounds the solvers kept)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):  # pragma: no cover - not Linux
        return 0
