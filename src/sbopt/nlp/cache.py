"""An on-disk cache of compiled NLPs, so that a second run rebuilds nothing.

What is stored for one problem (one family, reference topology, mechanism and reduction; the key
also holds the solver options, the sbopt and CasADi versions): the CasADi functions of the NLP
(objective and kept constraints, all constraints, the reported quantities), serialised by CasADi,
and the plain arrays around them (bounds, variable slices, the force layout). Loading them skips
the symbolic assembly and the choice of independent rows; IPOPT's solvers are made from the
loaded functions.

The search (:mod:`sbopt.search.run`) also keeps each family's *outcome* in a scene (its verdict,
reason and result; key: the family's plain-data form, the scene, the retries, the seed and the
search's solver options), so that a second ``sbopt rank`` or ``sbopt catalogue`` on the same input
reads its answers instead of solving again. Outcomes are deterministic (fixed seeds, no
dependence on workers or order), so a reused one is the one a new run would compute. Off on its own
with ``SBOPT_NO_RESULT_CACHE=1`` (the test suite does this: a test that patches the solver must not
read another test's outcome); ``--no-cache`` turns off both.

Where: ``$SBOPT_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/sbopt`` or ``~/.cache/sbopt``, one
folder per sbopt and CasADi version and per digest of sbopt's source files (an edited checkout
never reads what another version of the code stored). Nothing prunes old folders: delete
``~/.cache/sbopt`` to reclaim the space. Off with ``SBOPT_NO_CACHE=1``, :func:`disable` or
``sbopt rank --no-cache``. Safe under concurrent processes: an entry is written to a temporary
file in the same folder and renamed into place (atomic on POSIX), so a reader sees a whole entry
or none; a damaged entry is ignored and rewritten. Nothing is written to the working directory.

>>> import tempfile, os
>>> d = tempfile.mkdtemp()
>>> os.environ["SBOPT_CACHE_DIR"] = d
>>> store("k", b"payload"); load("k")
b'payload'
>>> del os.environ["SBOPT_CACHE_DIR"]
"""

from __future__ import annotations

import hashlib
import logging
import os
import tempfile
from pathlib import Path

__all__ = ["directory", "enabled", "results_enabled", "disable", "enable", "load", "store", "key_of",
           "source_digest", "fetch", "keep", "remember"]

log = logging.getLogger("sbopt")

_STATE = {"enabled": None, "digest": None}


def source_digest() -> str:
    """The first 12 hex digits of the sha256 of sbopt's ``.py`` files (their paths and contents), computed
    once per process (about 100 files, a few ms)."""
    if _STATE["digest"] is None:
        root = Path(__file__).resolve().parents[1]
        h = hashlib.sha256()
        for path in sorted(root.rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
        _STATE["digest"] = h.hexdigest()[:12]
    return _STATE["digest"]


def _versions() -> str:
    import casadi

    from sbopt import __version__

    return f"sbopt-{__version__}-casadi-{casadi.__version__}-{source_digest()}"


def directory() -> Path:
    """The cache folder of this sbopt and CasADi version (not created until something is stored)."""
    base = os.environ.get("SBOPT_CACHE_DIR")
    if not base:
        base = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
                            "sbopt")
    return Path(base) / _versions()


def _switched_off(variable: str) -> bool:
    return os.environ.get(variable, "") in ("1", "true", "yes")


def enabled() -> bool:
    if _STATE["enabled"] is not None:
        return bool(_STATE["enabled"])
    return not _switched_off("SBOPT_NO_CACHE")


def results_enabled() -> bool:
    """Whether the search reads and writes family outcomes (the cache on, and no ``SBOPT_NO_RESULT_CACHE``)."""
    return enabled() and not _switched_off("SBOPT_NO_RESULT_CACHE")


def disable() -> None:
    """Neither read nor write the cache in this process."""
    _STATE["enabled"] = False


def enable() -> None:
    _STATE["enabled"] = True


def key_of(*parts) -> str:
    """A file name from the ``repr`` of ``parts`` (sha256)."""
    return hashlib.sha256(repr(parts).encode()).hexdigest()


def load(key: str) -> bytes | None:
    if not enabled():
        return None
    path = directory() / key
    try:
        return path.read_bytes()
    except FileNotFoundError:
        return None
    except OSError as exc:  # unreadable: go on without the cache
        log.info("cache: cannot read %s (%s)", path, exc)
        return None


def store(key: str, data: bytes) -> None:
    if not enabled():
        return
    folder = directory()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-")
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, folder / key)
    except OSError as exc:  # a full disk or a read-only home: go on without the cache
        log.info("cache: cannot write %s (%s)", folder, exc)


def fetch(key: str | None, decode):
    """``decode(data)`` of the entry stored under ``key``, or None: no key, nothing stored, or an entry
    ``decode`` rejects by raising (damaged, or not what the key promised; then it is computed and
    stored again by the caller)."""
    data = load(key) if key is not None else None
    if data is None:
        return None
    try:
        return decode(data)
    except Exception as exc:  # noqa: BLE001 - a damaged entry: computed again and rewritten
        log.info("cache: unreadable entry %s (%s)", key[:12], exc)
        return None


def keep(key: str | None, value, encode) -> None:
    """Store ``encode(value)`` under ``key`` (nothing without a key; a value that cannot be encoded is
    logged and not stored: the caller keeps its answer)."""
    if key is None:
        return
    try:
        data = encode(value)
    except Exception as exc:  # noqa: BLE001 - e.g. a value that does not pickle
        log.info("cache: cannot store entry %s (%s)", key[:12], exc)
        return
    store(key, data)


def remember(key: str | None, compute, encode, decode):
    """``compute()`` through the cache: the stored value when :func:`fetch` finds one, else computed and
    :func:`keep`-ed."""
    value = fetch(key, decode)
    if value is None:
        value = compute()
        keep(key, value, encode)
    return value
