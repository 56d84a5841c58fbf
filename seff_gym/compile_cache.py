"""Numba's on-disk cache, keyed by the package's whole source, and a line while it fills.

Numba invalidates a cached function only when *its own* file changes. A compiled caller
keeps the code of the callees it inlined from other files (the environments' step inlines
the area engine and the physics primitives), so after an upgrade or an edit of a callee's
file it would run stale machine code against new data layouts, which can corrupt memory.
Keying the cache folder by a hash of every source file of the package makes any change of
the source start a fresh cache: ``<cache>/seff-gym/numba/<source hash>``, ``<cache>``
being ``$NUMBA_CACHE_DIR``, else ``$XDG_CACHE_HOME``, else ``~/.cache``.

Inside that folder numba would still file each function under a hash of its file's
absolute folder and check its file's own stamp (its modification time and size in older
numba, its content in newer), so a second clone of the same source, or a reinstall at
another path, compiled everything again. :class:`SourceKeyedLocator` (a numba cache
locator, tried before numba's own) files the package's functions under their path
relative to the package, ``<folder>/envs/attitude/kernel.*.nbi``, with the source hash as
their stamp: every copy of the same source shares one cache.

A project built on the package (the baselines, the training code, a user's own) keys its
kernels the same way with :func:`key_by_source`: its files are filed under
``<folder>/<its folder's name>-<hash of its own sources>`` and stamped with that hash, so an
edit of any of its files (a kernel that calls another file's kernel keeps a copy of that
code) starts a fresh cache for them.

While a kernel of the package actually compiles (not when it loads from the cache), one
line on stderr says so, once per process (:data:`PROGRESS_LINE`). Both hooks use numba
internals (``numba.core.caching``, ``numba.core.event``); where those differ, the hook is
left out and numba's default behaviour stays.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from typing import Any

__all__ = [
    "PROGRESS_LINE",
    "SourceKeyedLocator",
    "cache_folder",
    "key_by_source",
    "use_source_keyed_cache",
]

_PACKAGE = Path(__file__).resolve().parent

PROGRESS_LINE = (
    "seff-gym: compiling the numba kernels for this source (first run only, about {ideal} s "
    "for an ideal-tier environment and {flight} s for a flight-tier one on 2 cores); later "
    "runs load them from {folder}"
)
"""The line printed when a kernel of the package first compiles in a process (the seconds
are ``python -m seff_gym.bench.compile``'s cold starts on the 2-core development machine)."""

_COLD_START_SECONDS = {"ideal": 45, "flight": 100}

SourceKeyedLocator: Any = None
"""The cache locator class of the package's files (None where numba has no locator API)."""

_state: dict[str, Any] = {"folder": None, "printed": False, "listener": None, "trees": {}}


def _source_hash(root: Path | None = None) -> str:
    """A hash of every ``*.py`` under ``root`` (the package by default), path and bytes."""
    root = _PACKAGE if root is None else root
    h = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def key_by_source(root: str | Path) -> None:
    """Key the cache of the kernels in the files under ``root`` (another package, built on
    this one) by a hash of its sources, as the package's own are (module docstring)."""
    path = Path(root).resolve()
    if path not in _state["trees"] and path != _PACKAGE:
        _state["trees"][path] = _source_hash(path)


def _base() -> Path:
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return Path(user)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return Path(xdg) if xdg else Path.home() / ".cache"


def _in_package(py_file: str) -> Path | None:
    """``py_file``'s path relative to the package, None outside it."""
    try:
        return Path(py_file).resolve().relative_to(_PACKAGE)
    except (ValueError, OSError, RuntimeError):
        return None


def _locate(py_file: str) -> tuple[Path, Path, str] | None:
    """``(folder, path relative to it, stamp)`` that ``py_file``'s kernels are filed
    under: the package's source-keyed folder, or a registered tree's (:func:`key_by_source`)
    sub-folder; None for any other file."""
    folder = _state["folder"]
    if folder is None:
        return None
    relative = _in_package(py_file)
    if relative is not None:
        return folder, relative, folder.name
    try:
        resolved = Path(py_file).resolve()
    except (OSError, RuntimeError):
        return None
    for root, stamp in _state["trees"].items():
        if resolved.is_relative_to(root):
            return folder / f"{root.name}-{stamp}", resolved.relative_to(root), stamp
    return None


def cache_folder() -> Path | None:
    """The folder numba caches the package's kernels in (None before
    :func:`use_source_keyed_cache`, or where it kept numba's default)."""
    return _state["folder"]


def _make_locator_class() -> Any:
    """A subclass of numba's ``_CacheLocator`` for the package's files."""
    from numba.core import caching

    class _SourceKeyedLocator(caching._CacheLocator):
        """Files a function of the package under ``<folder>/<its folder relative to the
        package>`` and stamps it with the package's source hash, so that numba's cache
        index does not depend on where the source lies or when it was written."""

        def __init__(
            self, py_func: Any, py_file: str, folder: Path, relative: Path, stamp: str
        ) -> None:
            self._py_file = py_file  # numba's warnings name it
            self._lineno = py_func.__code__.co_firstlineno
            self._cache_path = str(folder.joinpath(*relative.parent.parts))
            self._stamp = stamp

        def get_cache_path(self) -> str:
            return self._cache_path

        def get_source_stamp(self) -> str:
            return self._stamp

        def get_disambiguator(self) -> str:
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            import numba

            located = _locate(py_file)
            # only while numba's cache is ours (a user may point it elsewhere later)
            if located is None or numba.config.CACHE_DIR != str(_state["folder"]):
                return None
            self = cls(py_func, py_file, *located)
            try:
                self.ensure_cache_path()
            except OSError:
                return None
            return self

    _SourceKeyedLocator.__name__ = _SourceKeyedLocator.__qualname__ = "SourceKeyedLocator"
    return _SourceKeyedLocator


def _install_locator() -> None:
    """Put :data:`SourceKeyedLocator` first in numba's locator list (once)."""
    global SourceKeyedLocator
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if not isinstance(classes, list):
        return
    if SourceKeyedLocator is None:
        SourceKeyedLocator = _make_locator_class()
    if SourceKeyedLocator not in classes:
        classes.insert(0, SourceKeyedLocator)


def _on_compile(dispatcher: Any) -> None:
    """Print :data:`PROGRESS_LINE` at the first compile of a kernel of the package or of a
    tree keyed by its source (:func:`key_by_source`)."""
    if _state["printed"]:
        return
    code = getattr(getattr(dispatcher, "py_func", None), "__code__", None)
    if code is None or _locate(code.co_filename) is None:  # the package's or a tree's
        return
    _state["printed"] = True
    folder = _state["folder"]
    line = PROGRESS_LINE.format(folder=folder, **_COLD_START_SECONDS)
    print(line, file=sys.stderr, flush=True)


def _install_progress_line() -> None:
    """Listen to numba's ``numba:compile`` events (sent only when a compile starts)."""
    if _state["listener"] is not None:
        return
    from numba.core import event

    class _Progress(event.Listener):
        def on_start(self, ev: Any) -> None:
            try:
                _on_compile((ev.data or {}).get("dispatcher"))
            except Exception:  # never let a progress line break a compile
                pass

        def on_end(self, ev: Any) -> None:
            pass

    listener = _Progress()
    event.register("numba:compile", listener)
    _state["listener"] = listener


def use_source_keyed_cache() -> None:
    """Point numba's cache at ``<cache>/seff-gym/numba/<source hash>``, file the package's
    functions there by their path in the package (:class:`SourceKeyedLocator`), and print
    a line when they compile. Numba's own default (next to the sources) stays where that
    folder cannot be written; a hook whose numba internals differ is left out."""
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
    _state["folder"] = folder
    for hook in (_install_locator, _install_progress_line):
        try:
            hook()
        except Exception:  # numba internals differ: its default behaviour stays
            pass
