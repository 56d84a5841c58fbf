"""Numba's on-disk cache, keyed by the package's whole source.

Numba invalidates a cached function only when *its own* file changes. A compiled caller
keeps the code of the callees it inlined from other files (the environments' step inlines
the area engine and the physics primitives), so after an upgrade or an edit of a callee's
file it would run stale machine code against new data layouts, which can corrupt memory.
Keying the cache folder by a hash of every source file of the package makes any change of
the source start a fresh cache.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["use_source_keyed_cache"]

_PACKAGE = Path(__file__).resolve().parent


def _source_hash() -> str:
    h = hashlib.sha1()
    for path in sorted(_PACKAGE.rglob("*.py")):
        h.update(path.relative_to(_PACKAGE).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _base() -> Path:
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return Path(user)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return Path(xdg) if xdg else Path.home() / ".cache"


def use_source_keyed_cache() -> None:
    """Point numba's cache at ``<cache>/seff-gym/numba/<source hash>`` (numba's own default,
    next to the sources, when that folder cannot be written)."""
    import numba

    folder = _base() / "seff-gym" / "numba" / _source_hash()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError:
        return
    numba.config.CACHE_DIR = str(folder)
