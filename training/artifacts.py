"""Where training runs and shipped agents live on disk, and how they are found and checked.

Layout of a run (``<root>`` is ``runs/`` for training, ``training/agents/`` for the shipped
agents)::

    <root>/<env-short>/<algo>/seed<N>/
        model.zip              final SB3 model
        vecnormalize.npz       its VecNormalize statistics (absent without normalisation)
        best_model.zip         best model by the periodic evaluation
        best_model_vecnormalize.npz
        evaluations.npz        learning curve (timesteps, results, ep_lengths)
        config.json            everything needed to reproduce the run
        monitor/               SB3 Monitor logs of the training envs (appended on resume)
        checkpoints/           <algo>_<steps>_steps.zip (+ _vecnormalize.npz, _replay_buffer.npz)
        tb/                    TensorBoard logs

``<env-short>`` is the id without its namespace, e.g. ``SeffTracking-v0``. No file of a run
is a pickle (:mod:`training.serialization`). The shipped agents' files are listed with
their SHA-256 in ``training/agents/MANIFEST.sha256`` (``sha256sum -c`` format), checked
before any of them is read (:func:`verify_manifest`).
"""

from __future__ import annotations

import json
import re
import shutil
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.io import atomic_write_bytes, atomic_write_text, sha256_file
from training.algorithms import ALGOS

__all__ = [
    "MANIFEST_NAME",
    "RUN_FILES",
    "SHIPPED_FILES",
    "env_short",
    "run_dir",
    "companion_paths",
    "ShippedAgent",
    "discover_agents",
    "checkpoints_newest_first",
    "latest_checkpoint",
    "holds_run",
    "clear_run",
    "sha256_file",
    "read_manifest",
    "verify_manifest",
    "write_manifest",
    "ship_destination",
    "ship_run",
]

MANIFEST_NAME: str = "MANIFEST.sha256"
"""File beside the shipped agents listing ``<sha256>  <relative path>`` per artefact."""

SHIPPED_FILES: tuple[str, ...] = ("model.zip", "vecnormalize.npz", "evaluations.npz", "config.json")
"""What of a run goes into the repository (no checkpoints, TensorBoard or monitor logs)."""

RUN_FILES: tuple[str, ...] = (
    *SHIPPED_FILES,
    "best_model.zip",
    "best_model_vecnormalize.npz",
    "checkpoints",
    "monitor",
    "tb",
)
"""Everything a training run writes into its folder (removed by ``--overwrite``)."""

_SEED_DIR = re.compile(r"^seed(\d+)$")
_CKPT = re.compile(r"^(?P<algo>[a-z0-9]+)_(?P<steps>\d+)_steps\.zip$")


def env_short(env_id: str) -> str:
    """``'seff_gym/SeffTracking-v0'`` -> ``'SeffTracking-v0'`` (the run folder name)."""
    return env_id.rsplit("/", 1)[-1]


def run_dir(root: str | Path, env_id: str, algo: str, seed: int) -> Path:
    """``<root>/<env-short>/<algo>/seed<seed>``."""
    return Path(root) / env_short(env_id) / algo / f"seed{int(seed)}"


def companion_paths(model_path: str | Path) -> tuple[Path, Path]:
    """VecNormalize and replay-buffer files that belong to a model file.

    ``model.zip`` -> ``vecnormalize.npz``, ``replay_buffer.npz``; any other ``X.zip`` ->
    ``X_vecnormalize.npz``, ``X_replay_buffer.npz`` (checkpoints, ``best_model``).
    """
    p = Path(model_path)
    stem = p.name[:-4] if p.name.endswith(".zip") else p.name
    if stem == "model":
        return p.with_name("vecnormalize.npz"), p.with_name("replay_buffer.npz")
    return p.with_name(f"{stem}_vecnormalize.npz"), p.with_name(f"{stem}_replay_buffer.npz")


def read_manifest(root: str | Path) -> dict[str, str] | None:
    """``{relative path: sha256}`` of ``<root>/MANIFEST.sha256``; None when there is none.

    Raises
    ------
    ValueError
        For a line that is not ``<64 hex digits>  <path>``.
    """
    path = Path(root) / MANIFEST_NAME
    if not path.is_file():
        return None
    out: dict[str, str] = {}
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        m = re.match(r"^([0-9a-f]{64}) [ *](.+)$", line)
        if not m or Path(m.group(2)).is_absolute() or ".." in Path(m.group(2)).parts:
            raise ValueError(f"{path}:{n}: not '<sha256>  <relative path>': {line!r}")
        out[m.group(2)] = m.group(1)
    return out


def verify_manifest(root: str | Path, paths: list[Path], *, required: bool = True) -> None:
    """Check ``paths`` (files under ``root``) against ``root``'s manifest.

    Every file of ``paths`` must be listed with its SHA-256, and every file the manifest
    lists in the folders of ``paths`` must exist (a deleted ``vecnormalize.npz`` would
    otherwise have the agent scored unnormalised).

    Raises
    ------
    ValueError
        No manifest (unless ``required`` is false), a file missing from the manifest, a
        listed file missing from disk, or a SHA-256 that differs.
    """
    manifest = read_manifest(root)
    root = Path(root)
    if manifest is None:
        if required:
            raise ValueError(
                f"{root} has no {MANIFEST_NAME}, so its agents cannot be checked before they "
                "are loaded; write one (training.artifacts.write_manifest) or pass "
                "--unverified-agents to load them unchecked"
            )
        return
    folders = {p.parent.relative_to(root).as_posix() for p in paths}
    for rel in sorted(manifest):
        if Path(rel).parent.as_posix() in folders and not (root / rel).is_file():
            raise ValueError(
                f"{root / rel} is listed in {root / MANIFEST_NAME} but missing; "
                "refusing to load its agent without it"
            )
    for p in paths:
        rel = p.relative_to(root).as_posix()
        want = manifest.get(rel)
        if want is None:
            raise ValueError(f"{p} is not listed in {root / MANIFEST_NAME}; refusing to load it")
        got = sha256_file(p)
        if got != want:
            raise ValueError(
                f"{p} does not match {root / MANIFEST_NAME} (sha256 {got[:12]}..., "
                f"expected {want[:12]}...): the file was changed; refusing to load it"
            )


def write_manifest(root: str | Path) -> Path:
    """(Re)write ``<root>/MANIFEST.sha256`` over every run file below ``root``."""
    root = Path(root)
    files = sorted(
        p
        for p in root.glob("*/*/seed*/*")
        if p.is_file() and p.name in SHIPPED_FILES and _SEED_DIR.match(p.parent.name)
    )
    lines = [f"{sha256_file(p)}  {p.relative_to(root).as_posix()}" for p in files]
    return atomic_write_text(root / MANIFEST_NAME, "\n".join(lines) + "\n")


@dataclass(frozen=True)
class ShippedAgent:
    """A trained agent found on disk (or named with ``evaluate --model``).

    Attributes
    ----------
    env_id, algo, seed :
        What and how it was trained (from the folder names).
    model_path : Path
        ``model.zip``.
    vecnormalize_path : Path or None
        ``vecnormalize.npz`` when present.
    evaluations_path : Path or None
        ``evaluations.npz`` when present.
    config_path : Path or None
        ``config.json`` when present.
    label : str or None
        Row label of a user's model (``None``: a shipped agent, labelled by its algo).
    """

    env_id: str
    algo: str
    seed: int
    model_path: Path
    vecnormalize_path: Path | None
    evaluations_path: Path | None
    config_path: Path | None
    label: str | None = None

    @property
    def policy(self) -> str:
        """The row label: the algo for a shipped agent, else :attr:`label`."""
        return self.label or self.algo

    def files(self) -> list[Path]:
        """The files of this agent that exist."""
        paths = (self.model_path, self.vecnormalize_path, self.evaluations_path, self.config_path)
        return [p for p in paths if p is not None]

    def env_kwargs(self) -> dict[str, Any]:
        """The env kwargs it was trained with (``config.json``'s resolved section; ``{}``
        without a config). Raises ``OSError`` / ``ValueError`` on an unreadable file."""
        if self.config_path is None:
            return {}
        cfg = json.loads(self.config_path.read_text(encoding="utf-8"))
        return dict((cfg.get("resolved") or {}).get("env_kwargs") or {})

    def residual(self) -> tuple[str, float] | None:
        """``(law, scale)`` when it was trained as a residual on a law
        (:mod:`training.residual`; ``config.json``), else None."""
        from training.residual import residual_of

        if self.config_path is None:
            return None
        return residual_of(json.loads(self.config_path.read_text(encoding="utf-8")))

    def normalization_problem(self) -> str | None:
        """Why the agent's observation normalisation is unusable, or None: trained with
        normalisation (``config.json``) but no ``vecnormalize.npz`` beside it, or only a
        pickled ``vecnormalize.pkl`` (which seff-gym does not load)."""
        if self.vecnormalize_path is not None:
            return None
        npz = companion_paths(self.model_path)[0]
        pkl = npz.with_suffix(".pkl")
        if pkl.is_file():
            return (
                f"{pkl} is a pickle, which seff-gym does not load (docs/security.md); save "
                f"the statistics as {npz.name} (training.serialization.save_vecnormalize) "
                "in a trusted session"
            )
        try:
            cfg = {} if self.config_path is None else json.loads(self.config_path.read_text())
        except (OSError, ValueError) as exc:
            return f"unreadable config.json ({exc})"
        if (cfg.get("resolved") or {}).get("normalize"):
            return f"trained with observation normalisation, but {npz} is missing"
        return None

    def config_mismatch(self, config: Any, skip: Iterable[str]) -> str | None:
        """Why the agent cannot be scored fairly on an env built from ``config``, or None.

        Every training env kwarg outside ``skip`` (the keys that only shape training: the
        episode distribution, the reward) must equal ``config``'s field, numbers within
        ``np.allclose`` and a JSON list equal to a tuple.
        """
        try:
            kwargs = self.env_kwargs()
        except (OSError, ValueError) as exc:
            return f"unreadable config.json ({exc})"
        skipped = frozenset(skip)
        for key, value in kwargs.items():
            ours = getattr(config, key, None)
            if key not in skipped and not _same(value, ours):
                return f"trained with {key}={value!r}, evaluation uses {ours!r}"
        return None


def _same(a: Any, b: Any) -> bool:
    """Equal as numbers (arrays, lists and tuples alike, within ``np.allclose``), else ==."""
    try:
        a_arr, b_arr = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    except (TypeError, ValueError):
        return a == b
    return a_arr.shape == b_arr.shape and bool(np.allclose(a_arr, b_arr))


def _maybe(path: Path) -> Path | None:
    return path if path.is_file() else None


def discover_agents(root: str | Path, env_ids: tuple[str, ...]) -> list[ShippedAgent]:
    """All ``<root>/<env-short>/<algo>/seed<N>/model.zip`` for the given env ids, sorted."""
    root = Path(root)
    found: list[ShippedAgent] = []
    for env_id in env_ids:
        for algo in ALGOS:
            base = root / env_short(env_id) / algo
            if not base.is_dir():
                continue
            for d in sorted(base.iterdir()):
                m = _SEED_DIR.match(d.name)
                if not (m and (d / "model.zip").is_file()):
                    continue
                found.append(
                    ShippedAgent(
                        env_id=env_id,
                        algo=algo,
                        seed=int(m.group(1)),
                        model_path=d / "model.zip",
                        vecnormalize_path=_maybe(companion_paths(d / "model.zip")[0]),
                        evaluations_path=_maybe(d / "evaluations.npz"),
                        config_path=_maybe(d / "config.json"),
                    )
                )
    found.sort(key=lambda a: (env_ids.index(a.env_id), ALGOS.index(a.algo), a.seed))
    return found


def checkpoints_newest_first(folder: str | Path) -> list[Path]:
    """The checkpoints in ``folder`` (or its ``checkpoints/``), most steps first."""
    folder = Path(folder)
    cands = []
    for d in (folder, folder / "checkpoints"):
        if d.is_dir():
            for p in d.iterdir():
                m = _CKPT.match(p.name)
                if m:
                    cands.append((int(m.group("steps")), p))
    return [p for _, p in sorted(cands, reverse=True)]


def latest_checkpoint(folder: str | Path) -> Path | None:
    """The checkpoint with the most steps in ``folder`` (or its ``checkpoints/``), if any."""
    ckpts = checkpoints_newest_first(folder)
    return ckpts[0] if ckpts else None


def holds_run(folder: str | Path) -> bool:
    """Whether ``folder`` already holds (part of) a training run."""
    folder = Path(folder)
    return any((folder / name).exists() for name in RUN_FILES)


def clear_run(folder: str | Path) -> None:
    """Remove a run's files (:data:`RUN_FILES`) from ``folder``; other files are kept."""
    folder = Path(folder)
    for name in RUN_FILES:
        p = folder / name
        if p.is_dir():
            shutil.rmtree(p)
        elif p.exists():
            p.unlink()


def ship_destination(run: str | Path, agents_root: str | Path) -> Path:
    """Where :func:`ship_run` copies ``run`` to.

    Raises
    ------
    ValueError
        If ``run`` is not a folder ``<env-short>/<algo>/seed<N>``.
    """
    run = Path(run)
    if not (_SEED_DIR.match(run.name) and run.parent.name in ALGOS):
        raise ValueError(f"{run} is not a run folder <env-short>/<algo>/seed<N>")
    return Path(agents_root) / run.parent.parent.name / run.parent.name / run.name


def ship_run(run: str | Path, agents_root: str | Path, *, force: bool = False) -> Path:
    """Copy a finished run's :data:`SHIPPED_FILES` to ``<agents_root>/<env>/<algo>/seed<N>/``.

    Files are copied atomically; a missing ``vecnormalize.npz`` (no normalisation) is
    allowed. ``agents_root``'s manifest is (re)written to list the new files.

    Raises
    ------
    ValueError
        If the run has no ``model.zip``, its folder is not ``<env>/<algo>/seed<N>``, or the
        destination already holds an agent and ``force`` is false.
    """
    run = Path(run)
    if not (run / "model.zip").is_file():
        raise ValueError(f"no model.zip in {run} (is the run finished?)")
    dest = ship_destination(run, agents_root)
    if (dest / "model.zip").exists() and not force:
        raise ValueError(f"{dest} already holds a shipped agent; pass --force to replace it")
    for name in SHIPPED_FILES:
        src = run / name
        if src.is_file():
            atomic_write_bytes(dest / name, src.read_bytes())
        else:
            (dest / name).unlink(missing_ok=True)
    write_manifest(agents_root)
    return dest
