"""``seff-gym train``: PPO or SAC on a seff-gym environment with Stable-Baselines3.

Hyperparameters come from a zoo-format YAML file (:mod:`training.zoo_config`;
``training/hyperparams/<algo>.yml`` by default), the run from a :class:`TrainConfig`.
:func:`train` builds ``n_envs`` seeded, monitored training envs (``make_vec_env``,
``DummyVecEnv``), wraps them in ``VecNormalize`` when the section asks for it, and trains
with

* :class:`~training.callbacks.FixedEpisodeEvalCallback`: every ``eval_freq`` steps, the
  deterministic policy on the same ``eval_episodes`` episodes of a separate eval env
  (seed ``seed + EVAL_SEED_OFFSET``, same env kwargs as training) -> ``evaluations.npz``
  and ``best_model.zip``;
* :class:`~training.callbacks.AtomicCheckpointCallback`: every ``checkpoint_freq`` steps
  a checkpoint with its VecNormalize statistics (and the SAC replay buffer with
  ``save_replay_buffer``);
* TensorBoard logs in ``tb/`` and SB3's progress bar (tqdm + rich).

Everything lands in ``<out_dir>/<env-short>/<algo>/seed<N>/`` (:mod:`training.artifacts`):
``model.zip``, ``vecnormalize.pkl``, ``evaluations.npz``, ``config.json``, ``monitor/``,
``checkpoints/``, ``tb/``. ``--resume CKPT`` (a checkpoint zip, or a run folder: its newest
checkpoint) reloads the model, its statistics and replay buffer and continues the step
count (``reset_num_timesteps=False``) up to the total. Ctrl-C or SIGTERM writes a
checkpoint first.

CLI::

    seff-gym train --algo ppo --env seff_gym/SeffTracking-v0 --seed 0
    seff-gym train --algo sac --env seff_gym/SeffSunTracking-v0 --seed 1 \\
        --timesteps 300000 --resume runs/SeffSunTracking-v0/sac/seed1
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.io import atomic_write_text

from .artifacts import (
    ALGOS,
    companion_paths,
    latest_checkpoint,
    load_algo,
    load_vecnormalize_stats,
    run_dir,
    save_model_atomic,
    save_vecnormalize_atomic,
    ship_run,
)
from .zoo_config import ZooSection, load_section, parse_value

__all__ = [
    "DEFAULT_CONF_DIR",
    "EVAL_SEED_OFFSET",
    "TrainConfig",
    "ensure_registered",
    "resolve_section",
    "make_env",
    "train",
    "build_parser",
    "main",
]

DEFAULT_CONF_DIR: Path = Path(__file__).resolve().parent / "hyperparams"
"""Folder of the shipped ``ppo.yml`` and ``sac.yml``."""

EVAL_SEED_OFFSET: int = 1_000_000
"""The eval env of a run with seed ``s`` is seeded ``s + EVAL_SEED_OFFSET`` (disjoint from
the training envs' ``s .. s + n_envs - 1``)."""

MAX_SEED: int = 2**31 - 1 - EVAL_SEED_OFFSET

VEC_ENVS: tuple[str, ...] = ("native", "dummy")
"""Choices of ``TrainConfig.vec_env``."""


def ensure_registered(env_id: str) -> None:
    """Import seff-gym (which registers its ids) and check ``env_id`` is registered.

    Raises
    ------
    ValueError
        If ``env_id`` is not a registered Gymnasium id.
    """
    import gymnasium as gym

    import seff_gym  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        try:  # the package's __init__ may not import the envs subpackage eagerly
            from seff_gym.envs import register_envs

            register_envs()
        except ImportError:  # pragma: no cover - envs subpackage missing
            pass
    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("seff_gym/"))
        raise ValueError(f"unknown env id {env_id!r}; seff-gym ids: {', '.join(known)}")


@dataclass
class TrainConfig:
    """Everything that defines a training run (and goes into ``config.json``).

    Attributes
    ----------
    algo : str
        ``'ppo'`` or ``'sac'``.
    env_id : str
        Registered id, e.g. ``'seff_gym/SeffTracking-v0'``.
    seed : int
        Training seed (envs ``seed .. seed + n_envs - 1``, torch, numpy); >= 0.
    total_timesteps : int or None
        Budget in env steps; None: the file's ``n_timesteps``.
    conf_file : Path or None
        Zoo YAML; None: ``training/hyperparams/<algo>.yml``.
    out_dir : Path
        Root of the run folders (``runs/``).
    n_envs : int or None
        Training envs; None: the file's ``n_envs``.
    torch_threads : int
        ``torch.set_num_threads`` (1 so that two runs share a 2-core machine).
    resume : Path or None
        Checkpoint zip (or run folder) to continue from.
    eval_freq : int
        Env steps between evaluations (0: none).
    eval_episodes : int
        Episodes per evaluation.
    checkpoint_freq : int
        Env steps between checkpoints (0: none).
    keep_checkpoints : int
        Newest checkpoints kept (0: all).
    save_replay_buffer : bool
        Also checkpoint the replay buffer (off-policy algorithms).
    device : str
        Torch device (``'cpu'``).
    progress_bar : bool
        SB3's tqdm/rich progress bar.
    tensorboard : bool
        Write TensorBoard logs to ``tb/``.
    env_kwargs : dict
        Overrides of the file's ``env_kwargs`` (EnvConfig fields).
    hyperparams : dict
        Overrides of algorithm hyperparameters (zoo value syntax, e.g.
        ``{'learning_rate': 'lin_3e-4'}``).
    ship_to : Path or None
        When the run finishes, copy model, statistics, curve and config into this agents
        folder (e.g. ``training/agents``; :func:`training.artifacts.ship_run`).
    verbose : int
        SB3 verbosity.
    vec_env : str
        Training envs: ``'native'`` (the batched ``SeffVectorEnv`` through
        :class:`training.sb3_vec_env.SeffSb3VecEnv`, same trajectories, faster) or
        ``'dummy'`` (SB3's ``DummyVecEnv`` of single envs).
    """

    algo: str = "ppo"
    env_id: str = "seff_gym/SeffTracking-v0"
    seed: int = 0
    total_timesteps: int | None = None
    conf_file: Path | None = None
    out_dir: Path = Path("runs")
    n_envs: int | None = None
    torch_threads: int = 1
    resume: Path | None = None
    eval_freq: int = 20_000
    eval_episodes: int = 5
    checkpoint_freq: int = 50_000
    keep_checkpoints: int = 3
    save_replay_buffer: bool = False
    device: str = "cpu"
    progress_bar: bool = True
    tensorboard: bool = True
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    ship_to: Path | None = None
    verbose: int = 0
    vec_env: str = "native"

    def validate(self) -> None:
        """Raise ``ValueError`` for an unknown algo or env id, a bad seed or budget."""
        if self.algo not in ALGOS:
            raise ValueError(f"unknown algo {self.algo!r}; choose from {', '.join(ALGOS)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ValueError(f"seed must be an integer, got {self.seed!r}")
        if not 0 <= int(self.seed) <= MAX_SEED:
            raise ValueError(f"seed must be in [0, {MAX_SEED}], got {self.seed!r}")
        for name in ("total_timesteps", "n_envs"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or int(v) != v or v < 1):
                raise ValueError(f"{name} must be a positive integer, got {v!r}")
        for name in ("eval_freq", "eval_episodes", "checkpoint_freq", "keep_checkpoints"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 0:
                raise ValueError(f"{name} must be a non-negative integer, got {v!r}")
        if self.eval_freq > 0 and self.eval_episodes < 1:
            raise ValueError("eval_episodes must be >= 1 when eval_freq > 0")
        if int(self.torch_threads) < 1:
            raise ValueError(f"torch_threads must be >= 1, got {self.torch_threads!r}")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        ensure_registered(self.env_id)

    def conf_path(self) -> Path:
        """The hyperparameter file to read."""
        return Path(self.conf_file) if self.conf_file else DEFAULT_CONF_DIR / f"{self.algo}.yml"

    def to_json(self) -> dict[str, Any]:
        """JSON-ready copy (paths as strings, overrides as given)."""
        out = dataclasses.asdict(self)
        for k, v in out.items():
            if isinstance(v, Path):
                out[k] = str(v)
        out["hyperparams"] = {k: repr(v) if not _jsonable(v) else v
                              for k, v in self.hyperparams.items()}
        return out


def _jsonable(v: Any) -> bool:
    try:
        json.dumps(v)
    except (TypeError, ValueError):
        return False
    return True


def resolve_section(config: TrainConfig) -> ZooSection:
    """The file's section for ``config.env_id`` with the config's overrides applied."""
    section = load_section(config.conf_path(), config.env_id)
    section.env_kwargs.update(config.env_kwargs)
    for key, value in config.hyperparams.items():
        if key in ("n_timesteps", "n_envs", "policy", "normalize", "env_kwargs"):
            raise ValueError(f"override {key!r} with its own option, not as a hyperparameter")
        section.algo_kwargs[key] = parse_value(key, value)
    if config.n_envs is not None:
        section.n_envs = int(config.n_envs)
    if config.total_timesteps is not None:
        section.n_timesteps = int(config.total_timesteps)
    if section.normalize is not None and "gamma" in section.algo_kwargs:
        section.normalize.setdefault("gamma", float(section.algo_kwargs["gamma"]))
    return section


def make_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any],
    monitor_dir: Path | None = None,
    vec_env: str = "dummy",
) -> Any:
    """``make_vec_env`` with a ``DummyVecEnv`` of seeded, monitored envs, or with
    ``vec_env='native'`` the same envs batched (:func:`training.sb3_vec_env.make_sb3_vec_env`).

    Raises ``ValueError`` (from the env) for bad ``env_kwargs``.
    """
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    ensure_registered(env_id)
    if vec_env == "native":
        from .sb3_vec_env import make_sb3_vec_env

        return make_sb3_vec_env(env_id, n_envs, seed, env_kwargs, monitor_dir)
    return make_vec_env(
        env_id,
        n_envs=n_envs,
        seed=seed,
        env_kwargs=dict(env_kwargs),
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
        vec_env_cls=DummyVecEnv,
    )


def _versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    import seff_gym

    commit = ""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            cwd=Path(__file__).resolve().parent,
            timeout=5,
            check=False,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "gymnasium": gymnasium.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "seff_gym": getattr(seff_gym, "__version__", "?"),
        "git_commit": commit,
        "platform": platform.platform(),
    }


def _resolve_resume(path: Path) -> Path:
    p = Path(path)
    if p.is_dir():
        ckpt = latest_checkpoint(p)
        if ckpt is None:
            raise ValueError(f"no checkpoint (<algo>_<steps>_steps.zip) in {p}")
        return ckpt
    if not p.is_file():
        raise ValueError(f"checkpoint not found: {p}")
    return p


def _load_history(path: Path) -> dict[str, np.ndarray] | None:
    if not path.is_file():
        return None
    try:
        with np.load(path) as data:
            return {k: data[k] for k in ("timesteps", "results", "ep_lengths")}
    except (OSError, KeyError, ValueError):
        return None


def train(config: TrainConfig) -> Path:
    """Train one agent; return its run folder (see the module docstring for its files).

    Raises
    ------
    ValueError
        Unknown algo or env id, bad seed, missing hyperparameter file or section,
        unreadable resume checkpoint, or bad env kwargs.
    """
    config.validate()
    section = resolve_section(config)
    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(int(config.torch_threads))
    seed = int(config.seed)
    set_random_seed(seed)
    out = run_dir(config.out_dir, config.env_id, config.algo, seed)
    out.mkdir(parents=True, exist_ok=True)
    from .caps import algo_class  # PPO/SAC, or their CAPS variants (caps_* hyperparameters)

    algo_cls = algo_class(config.algo, section.algo_kwargs)

    venv = make_env(config.env_id, section.n_envs, seed, section.env_kwargs, out / "monitor",
                    vec_env=config.vec_env)
    eval_env = make_env(config.env_id, 1, seed + EVAL_SEED_OFFSET, section.env_kwargs)
    resume_from: Path | None = None
    if config.resume is not None:
        resume_from = _resolve_resume(Path(config.resume))
        vn_path, rb_path = companion_paths(resume_from)
        if section.normalize is not None:
            if not vn_path.is_file():
                raise ValueError(f"resume: normalisation statistics {vn_path} not found")
            stats = load_vecnormalize_stats(vn_path)  # ValueError when unreadable
            stats.set_venv(venv)
            stats.training = True
            stats.norm_reward = bool(section.normalize.get("norm_reward", True))
            venv = stats
        model = load_algo(config.algo, resume_from, env=venv, device=config.device)
        model.set_random_seed(seed + model.num_timesteps)
        if hasattr(model, "load_replay_buffer") and rb_path.is_file():
            model.load_replay_buffer(str(rb_path))
        if config.tensorboard:
            model.tensorboard_log = str(out / "tb")
    else:
        if section.normalize is not None:
            venv = VecNormalize(venv, **section.normalize)
        model = algo_cls(
            section.policy,
            venv,
            seed=seed,
            device=config.device,
            verbose=config.verbose,
            tensorboard_log=str(out / "tb") if config.tensorboard else None,
            **section.algo_kwargs,
        )
    if section.normalize is not None:
        eval_env = VecNormalize(eval_env, training=False, norm_obs=True, norm_reward=False,
                                clip_obs=getattr(model.get_vec_normalize_env(), "clip_obs", 10.0))

    from stable_baselines3.common.callbacks import CallbackList

    from .callbacks import AtomicCheckpointCallback, FixedEpisodeEvalCallback

    callbacks = []
    eval_cb = None
    if config.eval_freq > 0:
        history = None
        if resume_from is not None:  # keep the curve up to the checkpoint, drop what follows
            history = _load_history(out / "evaluations.npz")
            if history is not None:
                keep = history["timesteps"] <= model.num_timesteps
                history = {k: v[keep] for k, v in history.items()}
        eval_cb = FixedEpisodeEvalCallback(
            eval_env,
            out,
            eval_freq=config.eval_freq,
            n_eval_episodes=config.eval_episodes,
            eval_seed=seed + EVAL_SEED_OFFSET,
            history=history,
            verbose=config.verbose,
        )
        callbacks.append(eval_cb)
    ckpt_cb = AtomicCheckpointCallback(
        max(config.checkpoint_freq, 1),
        out / "checkpoints",
        name_prefix=config.algo,
        save_replay_buffer=config.save_replay_buffer,
        keep=config.keep_checkpoints,
        verbose=config.verbose,
    )
    if config.checkpoint_freq > 0:
        callbacks.append(ckpt_cb)

    total = int(section.n_timesteps)
    start_steps = int(model.num_timesteps)
    remaining = max(total - start_steps, 0)
    record: dict[str, Any] = {
        "train_config": config.to_json(),
        "hyperparams_file": str(config.conf_path()),
        "hyperparams": section.raw,
        "resolved": {
            "n_timesteps": total,
            "n_envs": section.n_envs,
            "policy": section.policy,
            "normalize": section.normalize,
            "env_kwargs": section.env_kwargs,
            "algo_kwargs": {k: v if _jsonable(v) else repr(v)
                            for k, v in section.algo_kwargs.items()},
            "eval_seed": seed + EVAL_SEED_OFFSET,
        },
        "versions": _versions(),
        "command": sys.argv,
        "resumed_from": None if resume_from is None else str(resume_from),
        "status": "running",
    }
    atomic_write_text(out / "config.json", json.dumps(record, indent=2, default=repr) + "\n")

    t0 = time.perf_counter()
    status = "finished"
    try:
        if remaining > 0:
            model.learn(
                total_timesteps=remaining,
                callback=CallbackList(callbacks),
                reset_num_timesteps=resume_from is None,
                progress_bar=config.progress_bar,
                tb_log_name=config.algo,
            )
    except KeyboardInterrupt:
        status = "interrupted"
        ckpt_cb.init_callback(model)
        ckpt_cb.save_now()
        print(f"interrupted: checkpoint written; resume with --resume {out}", file=sys.stderr)
    wall = time.perf_counter() - t0
    steps = int(model.num_timesteps) - start_steps
    if status == "finished":
        if eval_cb is not None and (
            not eval_cb.evaluations_timesteps
            or eval_cb.evaluations_timesteps[-1] != model.num_timesteps
        ):
            eval_cb.evaluate_now()  # the curve ends at the final model
        save_model_atomic(model, out / "model.zip")
        vn = model.get_vec_normalize_env()
        if vn is not None:
            save_vecnormalize_atomic(vn, out / "vecnormalize.pkl")
    record.update(
        status=status,
        num_timesteps=int(model.num_timesteps),
        wall_seconds=round(wall, 3),
        steps_per_second=round(steps / wall, 1) if wall > 0 else None,
    )
    atomic_write_text(out / "config.json", json.dumps(record, indent=2, default=repr) + "\n")
    venv.close()
    eval_env.close()
    if status == "interrupted":
        raise KeyboardInterrupt
    if config.ship_to is not None:
        ship_run(out, config.ship_to)
    return out


def _kv(text: str) -> tuple[str, Any]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected key=value, got {text!r}")
    key, value = text.split("=", 1)
    import yaml

    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        parsed = value
    return key.strip(), parsed


def _sigterm_interrupts() -> Any:
    """Make SIGTERM (``kill PID``) behave like Ctrl-C, so that a background run that is
    stopped writes a checkpoint first. Returns the previous handler (None off the main
    thread, where handlers cannot be set)."""

    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    try:
        return signal.signal(signal.SIGTERM, handler)
    except ValueError:
        return None


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of ``seff-gym train``."""
    d = TrainConfig()
    p = argparse.ArgumentParser(
        prog="seff-gym train",
        description="Train PPO or SAC (Stable-Baselines3) on a seff-gym environment.",
    )
    p.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    p.add_argument("--env", dest="env_id", default=d.env_id, help="registered env id")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--timesteps", "-n", dest="total_timesteps", type=int, default=None,
                   help="total env steps (default: n_timesteps of the hyperparameter file)")
    p.add_argument("--conf-file", type=Path, default=None,
                   help="zoo YAML (default: training/hyperparams/<algo>.yml)")
    p.add_argument("--out-dir", type=Path, default=d.out_dir)
    p.add_argument("--n-envs", type=int, default=None)
    p.add_argument("--torch-threads", type=int, default=d.torch_threads)
    p.add_argument("--resume", type=Path, default=None,
                   help="checkpoint zip, or a run folder (its newest checkpoint)")
    p.add_argument("--eval-freq", type=int, default=d.eval_freq)
    p.add_argument("--eval-episodes", type=int, default=d.eval_episodes)
    p.add_argument("--checkpoint-freq", type=int, default=d.checkpoint_freq)
    p.add_argument("--keep-checkpoints", type=int, default=d.keep_checkpoints)
    p.add_argument("--save-replay-buffer", action="store_true")
    p.add_argument("--device", default=d.device)
    p.add_argument("--no-progress-bar", dest="progress_bar", action="store_false")
    p.add_argument("--no-tensorboard", dest="tensorboard", action="store_false")
    p.add_argument("--env-kwargs", nargs="*", type=_kv, default=[], metavar="KEY=VALUE",
                   help="EnvConfig overrides, e.g. torque_limit=0.005")
    p.add_argument("--hyperparams", "-params", nargs="*", type=_kv, default=[],
                   metavar="KEY=VALUE", help="hyperparameter overrides, e.g. learning_rate=1e-4")
    p.add_argument("--ship-to", type=Path, default=None, metavar="AGENTS_DIR",
                   help="copy the finished agent there (e.g. training/agents)")
    p.add_argument("--verbose", type=int, default=d.verbose)
    p.add_argument("--vec-env", choices=VEC_ENVS, default=d.vec_env,
                   help="training envs: native batched env (default) or SB3 DummyVecEnv")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``seff-gym train``; returns 0 (or 130 when interrupted)."""
    args = build_parser().parse_args(argv)
    kwargs = vars(args)
    kwargs["env_kwargs"] = dict(kwargs["env_kwargs"])
    kwargs["hyperparams"] = dict(kwargs["hyperparams"])
    config = TrainConfig(**kwargs)
    previous = _sigterm_interrupts()
    try:
        out = train(config)
    except KeyboardInterrupt:
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    print(f"trained {config.algo.upper()} on {config.env_id} (seed {config.seed}): {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
