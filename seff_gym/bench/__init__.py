"""Benchmarks that print figures against same-run references (``seff-gym bench``,
``python -m seff_gym.bench``).

One registry holds every part, the layers' above the core included: the entry-point group
``seff_gym.bench`` (:data:`GROUP`), declared in pyproject.toml's
``[project.entry-points."seff_gym.bench"]`` table as ``name = "module:function"``. The core
thus names the baselines' and training's parts without importing them. A part is a
function ``(quick: bool = False) -> list[row]`` with rows of
:func:`seff_gym.bench.core.figure_row`.

:func:`registry` reads the group from the installed metadata; an install whose metadata
predates the group (an editable install made before it, until ``pip install -e .`` is run
again) reads the source checkout's pyproject.toml instead. :func:`run` measures parts,
each in a fresh Python process; :func:`main` is the command line.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from seff_gym.bench.core import print_rows, write_rows

__all__ = [
    "GROUP",
    "SOURCE_PYPROJECT",
    "MISSING_PART_STATUS",
    "PartError",
    "pyproject_parts",
    "registry",
    "load_part",
    "run_part",
    "run",
    "main",
]

GROUP: str = "seff_gym.bench"
"""The entry-point group of the benchmark parts."""

SOURCE_PYPROJECT: Path = Path(__file__).resolve().parents[2] / "pyproject.toml"
"""pyproject.toml of the source checkout this package runs from (none in a wheel install)."""

MISSING_PART_STATUS: int = 3
"""Exit status of ``--target`` when the part cannot be loaded."""


class PartError(RuntimeError):
    """A benchmark part that is not registered, cannot be loaded, or whose process failed."""


def pyproject_parts(path: str | Path) -> dict[str, str]:
    """The ``seff_gym.bench`` entry points of a seff-gym pyproject.toml: name ->
    ``module:function``, in file order; empty if the file is missing or not seff-gym's
    (or on Python 3.10, which has no ``tomllib``)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        return {}
    try:
        project = tomllib.loads(Path(path).read_text()).get("project", {})
    except OSError:
        return {}
    if project.get("name") != "seff-gym":
        return {}
    return dict(project.get("entry-points", {}).get(GROUP, {}))


def registry() -> dict[str, str]:
    """Every registered part: name -> ``module:function``, sorted by name (the order they
    run and print in, whichever source they come from).

    From the installed entry points of :data:`GROUP`; when there are none, from
    :data:`SOURCE_PYPROJECT` (see the module docstring).
    """
    parts = {ep.name: ep.value for ep in importlib.metadata.entry_points(group=GROUP)}
    return dict(sorted((parts or pyproject_parts(SOURCE_PYPROJECT)).items()))


def load_part(target: str) -> Callable[..., list[dict[str, Any]]]:
    """The function ``module:function`` names; PartError if it cannot be imported."""
    module, _, attr = target.partition(":")
    if not module or not attr:
        raise PartError(f"a part must look like 'module:function', got {target!r}")
    try:
        fn = importlib.metadata.EntryPoint(name="", value=target, group=GROUP).load()
    except (ImportError, AttributeError) as exc:
        raise PartError(f"cannot load {target}: {type(exc).__name__}: {exc}") from exc
    if not callable(fn):
        raise PartError(f"{target} is not callable")
    return fn


def run_part(target: str, quick: bool = False) -> list[dict[str, Any]]:
    """The rows of the part ``module:function``, measured in a fresh Python process.

    Fresh processes, because what one part leaves behind (OpenMP worker threads spinning
    after the vector environment, a heap after thousands of GEOS unions) slowed the next
    part's timings by up to 40 % here. PartError if the process fails (its own message is
    on stderr).
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rows.json"
        cmd = [sys.executable, "-m", "seff_gym.bench", "--target", target]
        cmd += ["--json", str(out), "--silent"] + (["--quick"] if quick else [])
        status = subprocess.run(cmd).returncode
        if status == MISSING_PART_STATUS:
            raise PartError(f"{target} cannot be loaded")
        if status != 0:
            raise PartError(f"{target} failed (exit status {status})")
        return json.loads(out.read_text())


def run(names: Iterable[str] | None = None, quick: bool = False) -> list[dict[str, Any]]:
    """The rows of the registered parts ``names`` (default: all), each measured by
    :func:`run_part`; PartError at the first part that is unknown or fails."""
    parts = registry()
    rows: list[dict[str, Any]] = []
    for name in parts if names is None else names:
        if name not in parts:
            raise PartError(f"no bench part {name!r}; registered: {', '.join(parts)}")
        rows += run_part(parts[name], quick)
    return rows


def _parser(parts: dict[str, str]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="seff-gym bench", description="Print speed figures against same-run references."
    )
    parser.add_argument(
        "--only",
        choices=list(parts),
        action="append",
        metavar="PART",
        help=f"run only this part (repeatable): {', '.join(parts)}",
    )
    parser.add_argument("--quick", action="store_true", help="fewer repeats (noisier)")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    parser.add_argument("--list", action="store_true", help="list the registered parts")
    parser.add_argument(
        "--target",
        metavar="MODULE:FUNCTION",
        help="measure this one function, in this process (what each part's process runs)",
    )
    parser.add_argument("--silent", action="store_true", help=argparse.SUPPRESS)
    return parser


def _measure(parts: dict[str, str], names: Iterable[str], quick: bool) -> tuple[list, list]:
    """Rows of the parts ``names`` and the names of those that failed (each reported on
    stderr; the others still run)."""
    rows: list[dict[str, Any]] = []
    failed: list[str] = []
    for name in names:
        try:
            rows += run_part(parts[name], quick)
        except PartError as exc:
            print(f"seff-gym bench: part {name!r}: {exc}", file=sys.stderr)
            failed.append(name)
    return rows, failed


def main(argv: list[str] | None = None) -> int:
    """``seff-gym bench``: measure the registered parts (or ``--only`` some), each in a fresh
    process, and print the figures. Exit status 1 if a part failed (after the others ran),
    2 if no part is registered."""
    parts = registry()
    args = _parser(parts).parse_args(argv)
    if args.target:
        try:
            rows, failed = load_part(args.target)(quick=args.quick), []
        except PartError as exc:
            print(f"seff-gym bench: {exc}", file=sys.stderr)
            return MISSING_PART_STATUS
    elif not parts:
        print(
            f"seff-gym bench: no part is registered in the entry-point group {GROUP!r}; "
            "re-install seff-gym (pip install -e .)",
            file=sys.stderr,
        )
        return 2
    elif args.list:
        for name, target in parts.items():
            print(f"{name:12s} {target}")
        return 0
    else:
        rows, failed = _measure(parts, args.only or parts, args.quick)
    if not args.silent:
        print_rows(rows)
    if args.json:
        write_rows(args.json, rows)
    if failed:
        print(f"seff-gym bench: failed parts: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0
