"""Files in and out: atomic writes (nothing the user saved is lost to a crash half-way
through) and guarded reads of the user's data files (only regular files, a size limit,
decoding and parsing errors that name the file, YAML without code)."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "DATA_SUFFIXES",
    "MIN_FREE_BYTES",
    "OUTPUT_LOCK",
    "OUTPUT_MANIFEST",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_folder",
    "output_unit",
    "verify_output",
    "load_data_file",
    "parse_data",
    "read_text_file",
    "sha256_file",
]

DATA_SUFFIXES: tuple[str, ...] = (".yaml", ".yml", ".json")
"""Suffixes of the data files :func:`load_data_file` reads (JSON for ``.json``, else YAML)."""

OUTPUT_MANIFEST: str = "output-manifest.json"
"""Written last by :func:`output_unit`: the files of the last complete run, with their
SHA-256. A folder without it, or whose files differ from it, holds an unfinished run."""

OUTPUT_LOCK: str = ".output.lock"
"""The lock file :func:`output_unit` holds while a run writes the folder."""

MIN_FREE_BYTES: int = 16 * 2**20
"""Free space :func:`check_output_folder` asks for by default: ten times the ~1.5 MB a full
evaluation writes."""


_OPEN_UNITS: list[tuple[Path, set[Path]]] = []
"""The folders held by :func:`output_unit` in this process, each with the files written into
it (through :func:`atomic_write_bytes`) since it was opened."""


def _new_file_mode(path: Path) -> int:
    """The mode the file gets: an existing file's, else ``0o666`` less the umask (as ``open``)."""
    try:
        return path.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder + os.replace.

    The file keeps the usual permissions (``mkstemp`` alone would leave it 0600).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mode = _new_file_mode(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        if hasattr(os, "fchmod"):  # POSIX
            os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    target = path.resolve()
    for folder, written in _OPEN_UNITS:
        if target.is_relative_to(folder):
            written.add(target)
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Text version of :func:`atomic_write_bytes` (UTF-8)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def read_text_file(path: str | os.PathLike, max_bytes: int, limit_name: str = "the limit") -> str:
    """The UTF-8 text of the regular file ``path``, of at most ``max_bytes`` bytes.

    A FIFO, device or folder is refused before it is opened (reading a FIFO would wait for
    a writer forever); every refusal is a ValueError that names the file.
    """
    path = Path(path)
    try:
        info = path.stat()
    except OSError as exc:
        raise ValueError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(info.st_mode):
        raise ValueError(f"{path}: not a regular file (a folder, FIFO or device)")
    if info.st_size > max_bytes:
        raise ValueError(f"{path}: {info.st_size} bytes, more than {limit_name} = {max_bytes}")
    try:
        flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0)  # a FIFO swapped in cannot block
        fd = os.open(path, flags)
        with os.fdopen(fd, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) > max_bytes:
        raise ValueError(f"{path}: more than {limit_name} = {max_bytes} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None


def parse_data(text: str, name: str, json_format: bool = False) -> Any:
    """Plain data (dicts, lists, numbers, strings) from YAML or JSON text.

    YAML goes through the safe loader (libyaml's when present: a 3 MB file parses in a
    third of a second instead of 18 s), which builds no Python object beyond plain data.
    Errors, including nesting too deep for the parser, are ValueErrors naming ``name``.
    """
    try:
        if json_format:
            try:
                return json.loads(text)
            except json.JSONDecodeError as exc:
                raise ValueError(f"{name}: line {exc.lineno}: invalid JSON ({exc.msg})") from None
        import yaml

        loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        try:
            return yaml.load(text, Loader=loader)  # noqa: S506 - a safe loader
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f"line {mark.line + 1}: " if mark is not None else ""
            what = getattr(exc, "problem", None) or str(exc)
            raise ValueError(f"{name}: {where}invalid YAML ({what})") from None
    except RecursionError:
        raise ValueError(f"{name}: nested too deeply to parse") from None


def load_data_file(path: str | os.PathLike, max_bytes: int, limit_name: str = "the limit") -> Any:
    """:func:`read_text_file` then :func:`parse_data` (JSON for ``.json``, else YAML)."""
    path = Path(path)
    text = read_text_file(path, max_bytes, limit_name)
    return parse_data(text, str(path), json_format=path.suffix.lower() == ".json")


def check_output_folder(folder: str | Path, min_free: int = MIN_FREE_BYTES) -> Path:
    """Create ``folder`` if needed and check that files can be written into it.

    Raises
    ------
    ValueError
        When the folder cannot be created, is not a folder, is not writable, or has less
        than ``min_free`` bytes free.
    """
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ValueError(f"output folder {folder} exists and is not a folder") from None
    except OSError as exc:
        raise ValueError(f"cannot create output folder {folder}: {exc.strerror or exc}") from None
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-check.", suffix=".tmp")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(f"output folder {folder} is not writable: {exc.strerror or exc}") from None
    free = shutil.disk_usage(folder).free
    if free < min_free:
        raise ValueError(
            f"output folder {folder} has {free / 2**20:.1f} MiB free; "
            f"the evaluation needs {min_free / 2**20:.0f} MiB"
        )
    return folder


def sha256_file(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@contextlib.contextmanager
def output_unit(folder: str | os.PathLike, writer: str) -> Iterator[Path]:
    """Hold ``folder`` for one run's outputs and mark them as one unit.

    On entry: :func:`check_output_folder`, an exclusive lock (``fcntl.flock`` on
    :data:`OUTPUT_LOCK`; a second writer gets a ValueError at once, and a killed writer's
    lock is released by the system) and the previous :data:`OUTPUT_MANIFEST` removed, so
    that until this run completes the folder says it holds no complete run. On a normal
    exit: the manifest, listing every file the run wrote into the folder (through
    :func:`atomic_write_bytes` / :func:`atomic_write_text`) with its SHA-256, and a
    ``run_id`` hashing that list. Files of earlier runs left in the folder are not listed.
    An exception (or a kill) leaves no manifest: :func:`verify_output` then reports the
    folder incomplete.
    """
    folder = check_output_folder(folder)
    lock = folder / OUTPUT_LOCK
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            import fcntl

            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # no fcntl (Windows): no lock, the manifest still marks the unit
            pass
        except OSError:
            raise ValueError(
                f"output folder {folder} is being written by another run (it holds "
                f"{lock}); wait for it to finish or choose another output folder"
            ) from None
        (folder / OUTPUT_MANIFEST).unlink(missing_ok=True)
        unit: tuple[Path, set[Path]] = (folder.resolve(), set())
        _OPEN_UNITS.append(unit)
        try:
            yield folder
        finally:
            _OPEN_UNITS.remove(unit)
        files = sorted(p for p in unit[1] if p.is_file())
        listing = {p.relative_to(unit[0]).as_posix(): sha256_file(p) for p in files}
        run_id = hashlib.sha256(json.dumps(listing, sort_keys=True).encode()).hexdigest()[:16]
        record = {"writer": writer, "run_id": run_id, "complete": True, "files": listing}
        atomic_write_text(folder / OUTPUT_MANIFEST, json.dumps(record, indent=1) + "\n")
    finally:
        os.close(fd)


def verify_output(folder: str | os.PathLike) -> list[str]:
    """What is wrong with a folder written by :func:`output_unit` (empty: a complete run,
    every listed file present and unchanged)."""
    folder = Path(folder)
    path = folder / OUTPUT_MANIFEST
    if not path.is_file():
        return [f"{folder}: no {OUTPUT_MANIFEST}: the last run did not finish (or is running)"]
    try:
        record = json.loads(read_text_file(path, 16 * 2**20))
        listing = dict(record["files"])
    except (ValueError, KeyError, TypeError) as exc:
        return [f"{path}: unreadable ({exc})"]
    problems = []
    for rel, digest in listing.items():
        p = folder / rel
        if not p.is_file():
            problems.append(f"{p}: listed in {OUTPUT_MANIFEST} but missing")
        elif sha256_file(p) != digest:
            problems.append(f"{p}: changed since the run that wrote {OUTPUT_MANIFEST}")
    return problems
