"""Where training runs live on disk, and how their files are written and read back.

Layout of a run (``<root>`` is ``runs/`` for training, ``training/agents/`` for the shipped
agents)::

    <root>/<env-short>/<algo>/seed<N>/
        model.zip              final SB3 model
        vecnormalize.pkl       its VecNormalize statistics (absent without normalisation)
        best_model.zip         best model by the periodic evaluation
        best_model_vecnormalize.pkl
        evaluations.npz        learning curve (timesteps, results, ep_lengths)
        config.json            everything needed to reproduce the run
        monitor/               SB3 Monitor logs of the training envs
        checkpoints/           <algo>_<steps>_steps.zip (+ _vecnormalize.pkl, _replay_buffer.pkl)
        tb/                    TensorBoard logs

``<env-short>`` is the id without its namespace, e.g. ``SeffTracking-v0``. Every model,
statistics and buffer file is written atomically (into memory, then a temporary file in
the same folder, then ``os.replace``), so a crash or a kill never leaves a torn file.
"""

from __future__ import annotations

import io
import pickle
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from seff_gym.io import atomic_write_bytes

__all__ = [
    "ALGOS",
    "env_short",
    "run_dir",
    "companion_paths",
    "save_model_atomic",
    "save_vecnormalize_atomic",
    "save_replay_buffer_atomic",
    "load_algo",
    "load_vecnormalize_stats",
    "ShippedAgent",
    "discover_agents",
    "latest_checkpoint",
    "SHIPPED_FILES",
    "ship_run",
]

ALGOS: tuple[str, ...] = ("ppo", "sac")
"""Algorithms the trainer supports (Stable-Baselines3 names, lower case)."""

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

    ``model.zip`` -> ``vecnormalize.pkl``, ``replay_buffer.pkl``; any other ``X.zip`` ->
    ``X_vecnormalize.pkl``, ``X_replay_buffer.pkl`` (checkpoints, ``best_model``).
    """
    p = Path(model_path)
    stem = p.name[:-4] if p.name.endswith(".zip") else p.name
    if stem == "model":
        return p.with_name("vecnormalize.pkl"), p.with_name("replay_buffer.pkl")
    return p.with_name(f"{stem}_vecnormalize.pkl"), p.with_name(f"{stem}_replay_buffer.pkl")


def save_model_atomic(model: Any, path: str | Path) -> Path:
    """``model.save`` into memory, then an atomic write to ``path`` (a ``.zip``)."""
    buf = io.BytesIO()
    model.save(buf)
    return atomic_write_bytes(path, buf.getvalue())


def save_vecnormalize_atomic(vec_normalize: Any, path: str | Path) -> Path:
    """Pickle a ``VecNormalize`` (its ``__getstate__`` drops the wrapped envs) atomically."""
    return atomic_write_bytes(path, pickle.dumps(vec_normalize))


def save_replay_buffer_atomic(model: Any, path: str | Path) -> Path:
    """``model.save_replay_buffer`` into memory, then an atomic write."""
    buf = io.BytesIO()
    model.save_replay_buffer(buf)
    return atomic_write_bytes(path, buf.getvalue())


def _algo_class(algo: str) -> Any:
    from stable_baselines3 import PPO, SAC

    classes = {"ppo": PPO, "sac": SAC}
    if algo not in classes:
        raise ValueError(f"unknown algo {algo!r}; choose from {', '.join(ALGOS)}")
    return classes[algo]


def load_algo(algo: str, path: str | Path, env: Any = None, device: str = "cpu") -> Any:
    """Load an SB3 model, turning every failure into a ``ValueError`` that names the file.

    Raises
    ------
    ValueError
        Unknown algo, missing file, or a file that is not a readable SB3 zip of ``algo``.
    """
    cls = _algo_class(algo)
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"model file not found: {p}")
    try:
        return cls.load(p, env=env, device=device)
    except Exception as exc:  # corrupt zip, wrong algo, incompatible spaces, ...
        raise ValueError(f"cannot load {algo.upper()} model {p}: {exc}") from exc


def load_vecnormalize_stats(path: str | Path) -> Any:
    """Unpickle a saved ``VecNormalize`` without attaching envs (for ``normalize_obs``).

    The object is put in evaluation mode (``training=False``, ``norm_reward=False``).
    """
    p = Path(path)
    try:
        with p.open("rb") as fh:
            vn = pickle.load(fh)
    except Exception as exc:
        raise ValueError(f"cannot read normalisation statistics {p}: {exc}") from exc
    vn.training = False
    vn.norm_reward = False
    return vn


@dataclass(frozen=True)
class ShippedAgent:
    """A trained agent found on disk.

    Attributes
    ----------
    env_id, algo, seed :
        What and how it was trained (from the folder names).
    model_path : Path
        ``model.zip``.
    vecnormalize_path : Path or None
        ``vecnormalize.pkl`` when present.
    evaluations_path : Path or None
        ``evaluations.npz`` when present.
    config_path : Path or None
        ``config.json`` when present.
    """

    env_id: str
    algo: str
    seed: int
    model_path: Path
    vecnormalize_path: Path | None
    evaluations_path: Path | None
    config_path: Path | None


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
                vn, _ = companion_paths(d / "model.zip")
                found.append(
                    ShippedAgent(
                        env_id=env_id,
                        algo=algo,
                        seed=int(m.group(1)),
                        model_path=d / "model.zip",
                        vecnormalize_path=vn if vn.is_file() else None,
                        evaluations_path=(d / "evaluations.npz")
                        if (d / "evaluations.npz").is_file()
                        else None,
                        config_path=(d / "config.json") if (d / "config.json").is_file() else None,
                    )
                )
    found.sort(key=lambda a: (env_ids.index(a.env_id), ALGOS.index(a.algo), a.seed))
    return found


def latest_checkpoint(folder: str | Path) -> Path | None:
    """The checkpoint with the most steps in ``folder`` (or its ``checkpoints/``), if any."""
    folder = Path(folder)
    cands = []
    for d in (folder, folder / "checkpoints"):
        if d.is_dir():
            for p in d.iterdir():
                m = _CKPT.match(p.name)
                if m:
                    cands.append((int(m.group("steps")), p))
    return max(cands)[1] if cands else None


SHIPPED_FILES: tuple[str, ...] = ("model.zip", "vecnormalize.pkl", "evaluations.npz", "config.json")
"""What of a run goes into the repository (no checkpoints, TensorBoard or monitor logs)."""


def ship_run(run: str | Path, agents_root: str | Path) -> Path:
    """Copy a finished run's :data:`SHIPPED_FILES` to ``<agents_root>/<env>/<algo>/seed<N>/``.

    The destination mirrors the run's last three folder names. Files are copied
    atomically; a missing ``vecnormalize.pkl`` (no normalisation) is allowed.

    Raises
    ------
    ValueError
        If the run has no ``model.zip`` or its folder is not ``<env>/<algo>/seed<N>``.
    """
    run = Path(run)
    if not (run / "model.zip").is_file():
        raise ValueError(f"no model.zip in {run} (is the run finished?)")
    if not (_SEED_DIR.match(run.name) and run.parent.name in ALGOS):
        raise ValueError(f"{run} is not a run folder <env-short>/<algo>/seed<N>")
    dest = Path(agents_root) / run.parent.parent.name / run.parent.name / run.name
    for name in SHIPPED_FILES:
        src = run / name
        if src.is_file():
            atomic_write_bytes(dest / name, src.read_bytes())
    return dest
