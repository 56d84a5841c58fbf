"""``seff-gym train``: PPO, SAC or TQC on a seff-gym environment with Stable-Baselines3.

Hyperparameters come from a zoo-format YAML file (:mod:`training.zoo_config`;
``training/hyperparams/<algo>.yml`` by default), the run from a :class:`TrainConfig`.
:func:`train` runs these named steps:

1. :func:`prepare_run`: validate everything (hyperparameter names and types, env kwargs,
   episode length) and check the run folder (a fresh run into a folder that holds one is
   refused without ``overwrite``; ``ship_to`` must not hold that agent without ``force``),
   before anything is written;
2. :func:`resume_source` (``--resume CKPT``, a checkpoint zip or a run folder): the newest
   checkpoint that loads, falling back past corrupt ones; the interrupted run's budget
   is kept unless ``--timesteps`` says otherwise;
3. :func:`build_envs`: ``n_envs`` seeded, monitored training envs (``make_vec_env``,
   ``DummyVecEnv``; monitor logs are appended on resume), ``VecNormalize`` when the section
   asks for it, and a separate eval env;
4. :func:`build_model`: a new model, or the checkpoint with its statistics and replay
   buffer (no pickle is read: :mod:`training.serialization`);
5. :func:`build_callbacks`: :class:`~training.callbacks.FixedEpisodeEvalCallback` (every
   ``eval_freq`` steps the deterministic policy on the same ``eval_episodes`` episodes ->
   ``evaluations.npz``, ``best_model.zip``) and
   :class:`~training.callbacks.AtomicCheckpointCallback` (every ``checkpoint_freq`` steps);
6. ``learn`` (Ctrl-C or SIGTERM: a checkpoint, the replay buffer included, and the exact
   command that resumes);
7. :func:`finish_run`: the final evaluation and save, ``config.json``'s status, shipping;
   a stop requested here waits until the files are written.

Everything lands in ``<out_dir>/<env-short>/<algo>/seed<N>/`` (:mod:`training.artifacts`).

CLI::

    seff-gym train --algo ppo --env seff_gym/SeffTracking-v0 --seed 0
    seff-gym train --algo sac --env seff_gym/SeffSunTracking-v0 --seed 1 \\
        --resume runs/SeffSunTracking-v0/sac/seed1
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import inspect
import json
import math
import platform
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from seff_gym.io import atomic_write_text, check_output_folder
from training.algorithms import ALGOS, sb3_class
from training.artifacts import (
    checkpoints_newest_first,
    clear_run,
    companion_paths,
    holds_run,
    run_dir,
    ship_destination,
    ship_run,
)
from training.options import (
    DEFAULT_ENV_ID,
    VEC_ENVS,
    algo_options,
    env_options,
    parse_key_value,
    runs_options,
)
from training.serialization import (
    load_algo,
    load_obs_normalizer,
    load_replay_buffer,
    restore_vecnormalize,
    save_model,
    save_vecnormalize,
    saved_observation_shape,
)
from training.zoo_config import LinearSchedule, ZooSection, load_section, parse_value

__all__ = [
    "DEFAULT_CONF_DIR",
    "EVAL_SEED_OFFSET",
    "VEC_ENVS",
    "TrainConfig",
    "parse_key_value",
    "ensure_registered",
    "check_env_kwargs",
    "resolve_section",
    "make_env",
    "prepare_run",
    "resume_source",
    "build_envs",
    "build_model",
    "build_callbacks",
    "finish_run",
    "resume_command",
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

_SET_BY_TRAINER = frozenset(
    {"self", "policy", "env", "seed", "device", "verbose", "tensorboard_log", "_init_setup_model"}
)

_HYPERPARAM_RANGES: dict[str, tuple[float, float]] = {
    "n_steps": (1, math.inf),
    "batch_size": (2, math.inf),  # PPO normalises advantages over a minibatch
    "n_epochs": (1, math.inf),
    "buffer_size": (1, math.inf),
    "learning_starts": (0, math.inf),
    "gamma": (0.0, 1.0),
    "gae_lambda": (0.0, 1.0),
    "tau": (0.0, 1.0),
}
"""Where the numeric hyperparameters that SB3 checks late (or with a bare assert) must lie."""


def ensure_registered(env_id: str) -> None:
    """Check that ``env_id`` is one of seff-gym's registered Gymnasium ids.

    Raises
    ------
    ValueError
        If it is not (the message lists the ids).
    """
    import gymnasium as gym

    import seff_gym  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        known = sorted(k for k in gym.registry if k.startswith("seff_gym/"))
        raise ValueError(f"unknown env id {env_id!r}; seff-gym ids: {', '.join(known)}")


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> Any:
    """The config (``EnvConfig``, or ``FormationConfig`` for the formation id) that
    ``gym.make(env_id, **env_kwargs)`` builds, validated up front.

    Raises
    ------
    ValueError
        Unknown or bad field, or an episode longer than EnvConfig allows
        (``seff_gym.envs.attitude.config.MAX_EPISODE_STEPS`` steps).
    """
    from seff_gym.envs import ENV_IDS, EnvConfig
    from seff_gym.envs.formation.env import make_formation_config
    from seff_gym.envs.registration import FORMATION_ID

    ensure_registered(env_id)
    try:
        if env_id == FORMATION_ID:
            return make_formation_config(None, dict(env_kwargs))
        cfg = EnvConfig(**{**ENV_IDS.get(env_id, {}), **env_kwargs})
    except TypeError as exc:
        raise ValueError(f"env_kwargs: {exc}") from None
    return cfg


@dataclass
class TrainConfig:
    """Everything that defines a training run (and goes into ``config.json``).

    Attributes
    ----------
    algo : str
        One of :data:`training.algorithms.ALGOS` (``'ppo'``, ``'sac'``, ``'tqc'``).
    env_id : str
        Registered id, e.g. ``'seff_gym/SeffTracking-v0'``.
    seed : int
        Training seed (envs ``seed .. seed + n_envs - 1``, torch, numpy); >= 0.
    total_timesteps : int or None
        Budget in env steps; None: the file's ``n_timesteps`` (on resume: the resumed
        run's budget).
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
        Also write the replay buffer with every periodic checkpoint (off-policy
        algorithms; the checkpoint written on interrupt always has it).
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
    force : bool
        Let ``ship_to`` replace an agent already shipped there.
    overwrite : bool
        Let a fresh run replace the run already in its folder (its files are removed).
    verbose : int
        SB3 verbosity.
    vec_env : str
        Training envs: ``'native'`` (the batched ``SeffVectorEnv`` through
        :class:`training.sb3_vec_env.SeffSb3VecEnv`, same trajectories, faster) or
        ``'dummy'`` (SB3's ``DummyVecEnv`` of single envs).
    residual_scale : float or None
        Train a residual on ``residual_law`` (:class:`training.residual.ResidualAction`:
        the env action is ``clip(law(obs) + residual_scale * a, -1, 1)``), in (0, 2];
        None: a plain agent. Needs ``vec_env='dummy'`` (the law runs in each env).
    residual_law : str
        The law of a residual (a :data:`baselines.POLICY_REGISTRY` name).
    init_from : Path or None
        Start a fresh run from a trained agent of the same algorithm and network: a model
        zip, or a folder holding ``model.zip`` (a run, a shipped agent, a distilled student
        of :mod:`training.distill`). The policy's weights (actor, critic, log std) and the
        observation statistics (its ``vecnormalize.npz``) are taken from it; the optimiser,
        the step count and the learning curve start afresh. Fine-tunes a student with PPO.
        Not with ``resume``.
    """

    algo: str = "ppo"
    env_id: str = DEFAULT_ENV_ID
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
    force: bool = False
    overwrite: bool = False
    verbose: int = 0
    vec_env: str = "native"
    residual_scale: float | None = None
    residual_law: str = "backstepping-smooth"
    init_from: Path | None = None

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
        if self.residual_scale is not None:
            from training.residual import check_residual

            check_residual(self.residual_law, self.residual_scale)
            if self.vec_env != "dummy":
                raise ValueError(
                    "residual_scale needs vec_env='dummy' (--vec-env dummy): the law runs "
                    "in each env"
                )
        if self.init_from is not None and self.resume is not None:
            raise ValueError("init_from starts a fresh run; it cannot be combined with resume")
        _check_device(self.device)
        ensure_registered(self.env_id)

    def residual(self) -> tuple[str, float] | None:
        """``(law, scale)`` of a residual run, None for a plain one."""
        from training.residual import residual_in

        return residual_in(vars(self))

    def conf_path(self) -> Path:
        """The hyperparameter file to read."""
        return Path(self.conf_file) if self.conf_file else DEFAULT_CONF_DIR / f"{self.algo}.yml"

    def to_json(self) -> dict[str, Any]:
        """JSON-ready copy (paths as strings, overrides as given)."""
        out = dataclasses.asdict(self)
        for k, v in out.items():
            if isinstance(v, Path):
                out[k] = str(v)
        out["hyperparams"] = {
            k: repr(v) if not _jsonable(v) else v for k, v in self.hyperparams.items()
        }
        return out


def _check_device(device: str) -> None:
    """A torch device string torch understands and this machine has (ValueError)."""
    import torch

    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError, ValueError):
        raise ValueError(
            f"device: {device!r} is not a torch device (cpu, cuda, cuda:0, ...)"
        ) from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device: {device!r}, but torch sees no CUDA device here")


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
    _check_hyperparams(config.algo, section.algo_kwargs)
    check_env_kwargs(config.env_id, section.env_kwargs)
    return section


def _check_hyperparams(algo: str, kwargs: dict[str, Any]) -> None:
    """Names and value types against the algorithm's constructor (``ValueError``)."""
    from training.caps import CAPS_KEYS  # checked by the CAPS classes themselves

    params = inspect.signature(sb3_class(algo).__init__).parameters
    for key, value in kwargs.items():
        if key in CAPS_KEYS:
            continue
        if key not in params or key in _SET_BY_TRAINER:
            allowed = sorted(set(params) - _SET_BY_TRAINER)
            raise ValueError(
                f"unknown {algo.upper()} hyperparameter {key!r}; choose from {', '.join(allowed)}"
            )
        default = params[key].default
        if key == "train_freq" or default is None or isinstance(default, str):
            continue  # schedules, "auto", (n, unit), kwargs dicts: SB3 checks them
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, int):
            ok = number and float(value).is_integer()
            if ok:
                kwargs[key] = int(value)
        else:
            ok = (number and bool(np.isfinite(value))) or isinstance(value, LinearSchedule)
        if not ok:
            kind = {bool: "a bool", int: "an integer"}.get(type(default), "a number or lin_<x>")
            raise ValueError(f"hyperparameter {key}={value!r}: expected {kind}")
        low, high = _HYPERPARAM_RANGES.get(key, (-math.inf, math.inf))
        if isinstance(kwargs[key], (int, float)) and not low <= kwargs[key] <= high:
            raise ValueError(f"hyperparameter {key}={value!r}: must be in [{low}, {high}]")


def make_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any],
    monitor_dir: Path | None = None,
    append_monitor: bool = False,
    vec_env: str = "dummy",
    residual: tuple[str, float] | None = None,
) -> Any:
    """``make_vec_env`` with a ``DummyVecEnv`` of seeded, monitored envs, or with
    ``vec_env='native'`` the same envs batched (:func:`training.sb3_vec_env.make_sb3_vec_env`,
    SB3's info keys only).

    ``append_monitor``: continue the monitor logs in ``monitor_dir`` (resume) instead of
    starting them afresh. ``residual`` ``(law, scale)``: each env in
    :class:`training.residual.ResidualAction` (dummy envs only). Raises ``ValueError`` for
    bad ``env_kwargs``.
    """
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    check_env_kwargs(env_id, env_kwargs)
    if vec_env == "native":
        from training.sb3_vec_env import make_sb3_vec_env

        # nothing in training reads the env's own info keys (S_eff, e_e, ...): SB3's
        # ('episode', 'TimeLimit.truncated', 'terminal_observation') are kept, the rest
        # is not built (the trajectories are the same: tests/training/test_sb3_vec_env.py)
        return make_sb3_vec_env(
            env_id,
            n_envs,
            seed,
            env_kwargs,
            monitor_dir,
            env_info=False,
            append_monitor=append_monitor,
        )
    wrapper: dict[str, Any] = {}
    if residual is not None:
        from training.residual import ResidualAction

        law, scale = residual
        wrapper = {"wrapper_class": ResidualAction, "wrapper_kwargs": {"law": law, "scale": scale}}
    return make_vec_env(
        env_id,
        n_envs=n_envs,
        seed=seed,
        env_kwargs=dict(env_kwargs),
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
        monitor_kwargs={"override_existing": not append_monitor},
        vec_env_cls=DummyVecEnv,
        **wrapper,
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


@dataclass
class ResumeSource:
    """The checkpoint a resumed run continues from, and its companions."""

    checkpoint: Path
    vecnormalize: Path
    replay_buffer: Path | None
    budget: int | None
    """``n_timesteps`` of the run that wrote it (from its ``config.json``), if known."""


@dataclass
class InitSource:
    """The trained agent a fresh run starts from (``init_from``), checked to load."""

    model: Path
    vecnormalize: Path | None
    weights: dict[str, Any]
    """Its policy's ``state_dict``, read once when it was checked."""


@dataclass
class Run:
    """The pieces of one training run, as :func:`train` assembles them."""

    config: TrainConfig
    section: ZooSection
    out: Path
    resume: ResumeSource | None = None
    init: InitSource | None = None
    venv: Any = None
    eval_env: Any = None
    model: Any = None
    eval_cb: Any = None
    ckpt_cb: Any = None
    record: dict[str, Any] = field(default_factory=dict)
    restart: bool = False


def _run_folder_of(checkpoint: Path) -> Path:
    return (
        checkpoint.parent.parent if checkpoint.parent.name == "checkpoints" else checkpoint.parent
    )


def _never_checkpointed(path: Path, out: Path) -> bool:
    """Whether ``--resume path`` names the run folder of a run killed before its first
    checkpoint: a run record, no checkpoint and no final model."""
    return (
        path.is_dir()
        and path.resolve() == out.resolve()
        and (out / "config.json").is_file()
        and not checkpoints_newest_first(out)
        and not (out / "model.zip").exists()
    )


def _run_record_of(run_folder: Path) -> dict[str, Any] | None:
    """The run's ``config.json`` as a dict, or None when it is missing or unreadable."""
    try:
        rec = json.loads((run_folder / "config.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) else None


def _finished_record(run_folder: Path) -> dict[str, Any] | None:
    """``config.json`` of a finished run (status 'finished' and its model.zip), else None."""
    rec = _run_record_of(run_folder)
    if rec is not None and rec.get("status") == "finished":
        if (run_folder / "model.zip").is_file():
            return rec
    return None


def _recorded_budget(run_folder: Path) -> int | None:
    try:
        return int(_run_record_of(run_folder)["resolved"]["n_timesteps"])
    except (KeyError, TypeError, ValueError):
        return None


def _probe_spaces(config: TrainConfig, section: ZooSection) -> tuple[Any, Any]:
    import gymnasium as gym

    env = gym.make(config.env_id, **section.env_kwargs)
    spaces = (env.observation_space, env.action_space)
    env.close()
    return spaces


def _check_observation_shape(what: str, model: Path, spaces: tuple[Any, Any]) -> None:
    """ValueError (naming ``what``: ``resume``, ``init_from``) when ``model`` was trained on
    observations of another shape than the env's."""
    shape = saved_observation_shape(model)
    if shape is not None and shape != tuple(spaces[0].shape):
        raise ValueError(
            f"{what}: {model} was trained on observations of shape {shape}, the env with "
            f"these env_kwargs gives {tuple(spaces[0].shape)} (include_reference?)"
        )


def _check_statistics(what: str, section: ZooSection, vn_path: Path, spaces: tuple) -> None:
    """When the run normalises, ``vn_path`` must exist and hold statistics of the env's
    observation shape (ValueError naming ``what``)."""
    if section.normalize is not None:
        if not vn_path.is_file():
            raise ValueError(f"{what}: normalisation statistics {vn_path} not found")
        load_obs_normalizer(vn_path, tuple(spaces[0].shape))


def _check_checkpoint(
    config: TrainConfig, section: ZooSection, ckpt: Path, spaces: tuple[Any, Any]
) -> ResumeSource:
    """Everything a resume from ``ckpt`` reads, read once without an env (ValueError)."""
    _check_observation_shape("resume", ckpt, spaces)
    load_algo(config.algo, ckpt, spaces=spaces, device=config.device)
    vn_path, rb_path = companion_paths(ckpt)
    _check_statistics("resume", section, vn_path, spaces)
    return ResumeSource(
        ckpt,
        vn_path,
        rb_path if rb_path.is_file() else None,
        _recorded_budget(_run_folder_of(ckpt)),
    )


def init_source(config: TrainConfig, section: ZooSection) -> InitSource:
    """The agent of ``config.init_from``: its model (a zip, or a folder's ``model.zip``)
    loads as ``config.algo`` on this env's observations, and its statistics exist when the
    run normalises (ValueError naming ``init_from`` otherwise)."""
    path = Path(config.init_from)
    model = path / "model.zip" if path.is_dir() else path
    if not model.is_file():
        raise ValueError(f"init_from: no model zip at {model}")
    spaces = _probe_spaces(config, section)
    _check_observation_shape("init_from", model, spaces)
    try:
        trained = load_algo(config.algo, model, spaces=spaces, device=config.device)
    except ValueError as exc:
        raise ValueError(f"init_from: {model} does not load as {config.algo}: {exc}") from exc
    _check_same_network(trained, config, section, model)
    _check_same_residual(config, model)
    vn_path = companion_paths(model)[0]
    _check_statistics("init_from", section, vn_path, spaces)
    weights = trained.policy.state_dict()
    return InitSource(model, None if section.normalize is None else vn_path, weights)


def _check_same_residual(config: TrainConfig, model: Path) -> None:
    """ValueError naming ``init_from`` unless the agent at ``model`` was trained (or
    distilled) as this run is: a plain agent for a plain run, a residual on the same law
    with the same bound for a residual run (its ``config.json``; :mod:`training.residual`).
    Its actions mean something else otherwise."""
    from training.residual import residual_of

    theirs = residual_of(_run_record_of(_run_folder_of(model)) or {})
    ours = config.residual()
    if theirs != ours:
        raise ValueError(
            f"init_from: {model} is {_described(theirs)}, this run trains {_described(ours)} "
            "(--residual-scale, --residual-law)"
        )


def _described(residual: tuple[str, float] | None) -> str:
    """A plain agent, or a residual's law and scale, in words."""
    if residual is None:
        return "a plain agent"
    return f"a residual on {residual[0]} with scale {residual[1]:g}"


def resume_source(config: TrainConfig, section: ZooSection) -> ResumeSource:
    """The checkpoint to continue from: ``config.resume`` itself, or a run folder's newest
    checkpoint that loads (corrupt newer ones are reported on stderr and skipped).

    Raises
    ------
    ValueError
        Missing path, no checkpoint, or none that loads.
    """
    path = Path(config.resume)
    spaces = _probe_spaces(config, section)
    if path.is_file():
        return _check_checkpoint(config, section, path, spaces)
    if not path.is_dir():
        raise ValueError(f"checkpoint not found: {path}")
    candidates = checkpoints_newest_first(path)
    if not candidates:
        raise ValueError(f"no checkpoint (<algo>_<steps>_steps.zip) in {path}")
    problems = []
    for ckpt in candidates:
        try:
            return _check_checkpoint(config, section, ckpt, spaces)
        except ValueError as exc:
            problems.append(str(exc))
            print(f"resume: skipping {ckpt.name}: {exc}", file=sys.stderr)
    raise ValueError(f"no checkpoint in {path} loads: " + "; ".join(problems))


def prepare_run(config: TrainConfig) -> Run:
    """Validate the whole run and check its folders; nothing is written yet but the run
    and ``ship_to`` folders, created once everything else is valid.

    A ``--resume`` of a run folder whose run stopped before its first checkpoint starts
    that run again from step 0 (there is nothing to continue from).

    Raises
    ------
    ValueError
        Bad configuration, a fresh run into a folder that holds one without
        ``overwrite``, an agent already shipped to ``ship_to`` without ``force``, a
        checkpoint that cannot be resumed, or a run or ``ship_to`` folder that cannot be
        created and written (a file, a read-only place, a full disk).
    """
    config.validate()
    section = resolve_section(config)
    out = run_dir(config.out_dir, config.env_id, config.algo, int(config.seed))
    run = Run(config, section, out)
    if config.resume is not None and _never_checkpointed(Path(config.resume), out):
        print(
            f"resume: {out} holds a run that stopped before its first checkpoint; "
            "starting it again from step 0",
            file=sys.stderr,
        )
        run.restart = True
        recorded = ((_run_record_of(out) or {}).get("train_config") or {}).get("init_from")
        init = config.init_from if recorded is None else Path(recorded)
        config = dataclasses.replace(config, resume=None, init_from=init)  # from the same start
        run.config = config
    if config.resume is not None:
        run.resume = resume_source(config, section)
        if config.total_timesteps is None and run.resume.budget is not None:
            section.n_timesteps = run.resume.budget
    elif holds_run(out) and not (config.overwrite or run.restart):
        raise ValueError(
            f"{out} already holds a run; resume it with --resume {out}, pick another "
            "--out-dir or --seed, or pass --overwrite to replace it"
        )
    if config.init_from is not None:
        run.init = init_source(config, section)
    if config.ship_to is not None and not config.force:
        dest = ship_destination(out, config.ship_to)
        if (dest / "model.zip").exists():
            raise ValueError(f"{dest} already holds a shipped agent; pass --force to replace it")
    # last, once all else is valid (a refused run creates nothing): a file, /proc or a full
    # disk is refused before training, not after it
    check_output_folder(out)
    if config.ship_to is not None:
        check_output_folder(config.ship_to)
    return run


def build_envs(run: Run) -> None:
    """Training envs (monitored, normalised when asked) and the eval env."""
    from stable_baselines3.common.vec_env import VecNormalize

    cfg, section = run.config, run.section
    seed = int(cfg.seed)
    residual = cfg.residual()
    venv = make_env(
        cfg.env_id,
        section.n_envs,
        seed,
        section.env_kwargs,
        run.out / "monitor",
        append_monitor=run.resume is not None,
        vec_env=cfg.vec_env,
        residual=residual,
    )
    if section.normalize is not None:
        start = run.resume.vecnormalize if run.resume is not None else None
        if run.init is not None:
            start = run.init.vecnormalize
        if start is not None:  # the statistics continue from the checkpoint's or the agent's
            norm_reward = bool(section.normalize.get("norm_reward", True))
            venv = restore_vecnormalize(start, venv, norm_reward=norm_reward)
        else:
            venv = VecNormalize(venv, **section.normalize)
    eval_env = make_env(
        cfg.env_id, 1, seed + EVAL_SEED_OFFSET, section.env_kwargs, residual=residual
    )
    if section.normalize is not None:
        eval_env = VecNormalize(
            eval_env, training=False, norm_obs=True, norm_reward=False, clip_obs=venv.clip_obs
        )
    run.venv, run.eval_env = venv, eval_env


def build_model(run: Run) -> None:
    """A new model, or the resumed checkpoint with its replay buffer."""
    from training.caps import algo_class  # PPO/SAC, or their CAPS variants (caps_* hyperparameters)

    cfg, section = run.config, run.section
    if run.resume is None:
        run.model = algo_class(cfg.algo, section.algo_kwargs)(
            section.policy,
            run.venv,
            seed=int(cfg.seed),
            device=cfg.device,
            verbose=cfg.verbose,
            tensorboard_log=str(run.out / "tb") if cfg.tensorboard else None,
            **section.algo_kwargs,
        )
        if run.init is not None:  # checked by init_source to have this network
            run.model.policy.load_state_dict(run.init.weights)
        return
    spaces = (run.venv.observation_space, run.venv.action_space)
    model = load_algo(
        cfg.algo,
        run.resume.checkpoint,
        spaces=spaces,
        env=run.venv,
        settings=section.algo_kwargs,
        device=cfg.device,
    )
    model.set_random_seed(int(cfg.seed) + model.num_timesteps)
    if run.resume.replay_buffer is not None and hasattr(model, "replay_buffer"):
        load_replay_buffer(model, run.resume.replay_buffer)
    model.tensorboard_log = str(run.out / "tb") if cfg.tensorboard else None
    model.verbose = cfg.verbose
    run.model = model


def _check_same_network(trained: Any, cfg: TrainConfig, section: ZooSection, path: Path) -> None:
    """ValueError naming ``init_from`` unless ``trained``'s policy has the parameters, by
    name and shape, of the policy this run builds (checked on a throwaway one-env model)."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.caps import algo_class

    probe = DummyVecEnv([lambda: gym.make(cfg.env_id, **section.env_kwargs)])
    fresh = algo_class(cfg.algo, section.algo_kwargs)(
        section.policy, probe, device=cfg.device, **section.algo_kwargs
    )
    probe.close()
    shapes = {k: tuple(v.shape) for k, v in fresh.policy.state_dict().items()}
    if shapes != {k: tuple(v.shape) for k, v in trained.policy.state_dict().items()}:
        raise ValueError(
            f"init_from: {path}'s network differs from this run's (policy_kwargs of "
            f"{cfg.conf_path().name} and --hyperparams); give the run the agent's net_arch"
        )


def _load_history(path: Path) -> dict[str, np.ndarray] | None:
    """The learning curve so far (None when the run has none yet).

    Raises
    ------
    ValueError
        The file exists but cannot be read as a curve (object arrays, missing keys,
        corrupt): resuming would silently restart the curve.
    """
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            history = {k: np.asarray(data[k]) for k in ("timesteps", "results", "ep_lengths")}
    except (OSError, KeyError, ValueError) as exc:
        raise ValueError(
            f"resume: cannot read the learning curve {path} ({exc}); move it away to "
            "restart the curve from this checkpoint"
        ) from None
    if (
        any(v.dtype.kind not in "iuf" for v in history.values())
        or len({len(v) for v in history.values()}) != 1
    ):
        raise ValueError(f"resume: {path} is not a learning curve of numbers of equal length")
    return history


def build_callbacks(run: Run) -> list[Any]:
    """The evaluation and checkpoint callbacks (the learning curve continues on resume)."""
    from training.callbacks import AtomicCheckpointCallback, FixedEpisodeEvalCallback

    cfg = run.config
    callbacks = []
    if cfg.eval_freq > 0:
        history = None
        if run.resume is not None:  # keep the curve up to the checkpoint, drop what follows
            history = _load_history(run.out / "evaluations.npz")
            if history is not None:
                keep = history["timesteps"] <= run.model.num_timesteps
                history = {k: v[keep] for k, v in history.items()}
        run.eval_cb = FixedEpisodeEvalCallback(
            run.eval_env,
            run.out,
            eval_freq=cfg.eval_freq,
            n_eval_episodes=cfg.eval_episodes,
            eval_seed=int(cfg.seed) + EVAL_SEED_OFFSET,
            history=history,
            verbose=cfg.verbose,
        )
        callbacks.append(run.eval_cb)
    run.ckpt_cb = AtomicCheckpointCallback(
        max(cfg.checkpoint_freq, 1),
        run.out / "checkpoints",
        name_prefix=cfg.algo,
        save_replay_buffer=cfg.save_replay_buffer,
        keep=cfg.keep_checkpoints,
        verbose=cfg.verbose,
    )
    if cfg.checkpoint_freq > 0:
        callbacks.append(run.ckpt_cb)
    return callbacks


def _run_record(run: Run) -> dict[str, Any]:
    cfg, section = run.config, run.section
    return {
        "train_config": cfg.to_json(),
        "hyperparams_file": str(cfg.conf_path()),
        "hyperparams": section.raw,
        "resolved": {
            "n_timesteps": int(section.n_timesteps),
            "n_envs": section.n_envs,
            "policy": section.policy,
            "normalize": section.normalize,
            "env_kwargs": section.env_kwargs,
            "algo_kwargs": {
                k: v if _jsonable(v) else repr(v) for k, v in section.algo_kwargs.items()
            },
            "eval_seed": int(cfg.seed) + EVAL_SEED_OFFSET,
        },
        "versions": _versions(),
        "command": sys.argv,
        "resumed_from": None if run.resume is None else str(run.resume.checkpoint),
        "status": "running",
    }


def _write_record(run: Run) -> None:
    text = json.dumps(run.record, indent=2, default=repr) + "\n"
    atomic_write_text(run.out / "config.json", text)


@contextlib.contextmanager
def _deferred_stop() -> Iterator[list[int]]:
    """Hold SIGINT and SIGTERM while the block writes files; re-raise afterwards.

    Yields the list of signals received (empty: none). Off the main thread, where handlers
    cannot be set, the block runs unprotected.
    """
    received: list[int] = []

    def hold(signum: int, frame: Any) -> None:
        if not received:
            print("stop requested: finishing the save first", file=sys.stderr)
        received.append(signum)

    previous = {}
    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, hold)
    except ValueError:  # not the main thread
        pass
    try:
        yield received
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def resume_command(config: TrainConfig, out: Path) -> str:
    """The ``seff-gym train`` command that continues the run in ``out``, verbatim."""
    parser = build_parser()
    default = TrainConfig()
    argv = ["seff-gym", "train", "--algo", config.algo]
    for action in parser._actions:
        dest = action.dest
        if (
            dest in ("help", "algo", "resume", "overwrite", "init_from")
            or not action.option_strings
        ):
            continue
        value = getattr(config, dest)
        if value == getattr(default, dest):
            continue
        flag = action.option_strings[0]
        if isinstance(action, argparse._StoreFalseAction | argparse._StoreTrueAction):
            argv.append(flag)
        elif dest in ("env_kwargs", "hyperparams"):
            argv.append(flag)
            argv += [f"{k}={v if isinstance(v, str) else json.dumps(v)}" for k, v in value.items()]
        else:
            argv += [flag, str(value)]
    argv += ["--resume", str(out)]
    return shlex.join(argv)


def _learn(run: Run, callbacks: list[Any]) -> str:
    """``model.learn`` up to the budget; returns ``'finished'`` or ``'interrupted'``."""
    from stable_baselines3.common.callbacks import CallbackList

    remaining = max(int(run.section.n_timesteps) - int(run.model.num_timesteps), 0)
    if remaining == 0:
        return "finished"
    try:
        run.model.learn(
            total_timesteps=remaining,
            callback=CallbackList(callbacks),
            reset_num_timesteps=run.resume is None,
            progress_bar=run.config.progress_bar,
            tb_log_name=run.config.algo,
        )
    except KeyboardInterrupt:
        return "interrupted"
    return "finished"


def finish_run(run: Run, status: str, wall: float, start_steps: int) -> None:
    """Final evaluation and save (finished) or a checkpoint (interrupted), the status in
    ``config.json``, shipping. Runs with SIGINT/SIGTERM held (:func:`_deferred_stop`)."""
    model = run.model
    if status == "finished":
        cb = run.eval_cb
        if cb is not None and getattr(cb, "model", None) is None:
            cb.init_callback(model)  # learn() did not run: the budget was already reached
        if cb is not None and (
            not cb.evaluations_timesteps or cb.evaluations_timesteps[-1] != model.num_timesteps
        ):
            cb.evaluate_now()  # the curve ends at the final model
        save_model(model, run.out / "model.zip")
        vn = model.get_vec_normalize_env()
        if vn is not None:
            save_vecnormalize(vn, run.out / "vecnormalize.npz")
    else:
        run.ckpt_cb.init_callback(model)
        run.ckpt_cb.save_now(replay_buffer=True)
    steps = int(model.num_timesteps) - start_steps
    run.record.update(
        status=status,
        num_timesteps=int(model.num_timesteps),
        wall_seconds=round(wall, 3),
        steps_per_second=round(steps / wall, 1) if wall > 0 else None,
    )
    _write_record(run)
    run.venv.close()
    run.eval_env.close()
    if status == "finished" and run.config.ship_to is not None:
        ship_run(run.out, run.config.ship_to, force=run.config.force)


def train(config: TrainConfig) -> Path:
    """Train one agent; return its run folder (see the module docstring for the steps).

    Raises
    ------
    ValueError
        Bad configuration or run folder (:func:`prepare_run`), bad env kwargs.
    KeyboardInterrupt
        After Ctrl-C or SIGTERM, once the checkpoint (or the finished model) is written.
    """
    run = prepare_run(config)
    config = run.config
    # the printed resume command run again on a finished run (a folder, not a checkpoint
    # chosen by hand to retrain from): nothing to do, and the record stays 'finished'
    again = run.resume is not None and Path(config.resume).is_dir()
    done = _finished_record(run.out) if again else None
    if done is not None and int(done.get("num_timesteps", -1)) >= int(run.section.n_timesteps):
        print(
            f"{run.out} already finished at {done['num_timesteps']} steps (budget "
            f"{run.section.n_timesteps}); nothing to resume. Pass --timesteps to train it "
            "further.",
            file=sys.stderr,
        )
        return run.out
    from stable_baselines3.common.utils import set_random_seed

    from training.threads import set_torch_threads

    set_torch_threads(int(config.torch_threads))
    set_random_seed(int(config.seed))
    run.out.mkdir(parents=True, exist_ok=True)
    if run.resume is None and (config.overwrite or run.restart):
        clear_run(run.out)
    build_envs(run)
    build_model(run)
    callbacks = build_callbacks(run)
    run.record = _run_record(run)
    _write_record(run)
    start_steps = int(run.model.num_timesteps)
    t0 = time.perf_counter()
    status = "failed"
    try:
        status = _learn(run, callbacks)
    finally:
        with _deferred_stop() as stopped:
            if status == "failed":  # an exception: say so in config.json, keep the trace
                run.record.update(status="failed", num_timesteps=int(run.model.num_timesteps))
                _write_record(run)
            else:
                finish_run(run, status, time.perf_counter() - t0, start_steps)
    if status == "interrupted":
        print(
            f"interrupted at {run.model.num_timesteps} steps: checkpoint written; resume "
            f"with\n  {resume_command(config, run.out)}",
            file=sys.stderr,
        )
        raise KeyboardInterrupt
    if stopped:
        print(f"stopped after the run finished; everything is saved in {run.out}", file=sys.stderr)
        raise KeyboardInterrupt
    return run.out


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
        description="Train PPO, SAC or TQC (Stable-Baselines3) on a seff-gym environment.",
        parents=[
            algo_options(d.torch_threads),
            env_options(d.eval_episodes),
            runs_options(d.out_dir),
        ],
    )
    p.add_argument(
        "--seed",
        type=int,
        default=d.seed,
        help="training seed: envs seed..seed+n_envs-1, torch, numpy (default 0)",
    )
    p.add_argument(
        "--timesteps",
        "-n",
        dest="total_timesteps",
        type=int,
        default=None,
        help="total env steps (default: n_timesteps of the hyperparameter file; "
        "on resume: the resumed run's budget)",
    )
    p.add_argument(
        "--resume",
        type=Path,
        default=None,
        help="checkpoint zip, or a run folder (its newest checkpoint that loads)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run already in the run folder (its files are removed)",
    )
    p.add_argument(
        "--eval-freq",
        type=int,
        default=d.eval_freq,
        help=f"env steps between evaluations, 0: none (default {d.eval_freq})",
    )
    p.add_argument(
        "--checkpoint-freq",
        type=int,
        default=d.checkpoint_freq,
        help=f"env steps between checkpoints, 0: none (default {d.checkpoint_freq})",
    )
    p.add_argument(
        "--keep-checkpoints",
        type=int,
        default=d.keep_checkpoints,
        help=f"newest checkpoints kept, 0: all (default {d.keep_checkpoints})",
    )
    p.add_argument(
        "--save-replay-buffer",
        action="store_true",
        help="write the SAC/TQC replay buffer with every checkpoint (always on interrupt)",
    )
    p.add_argument("--device", default=d.device, help="torch device (default cpu)")
    p.add_argument(
        "--no-progress-bar",
        dest="progress_bar",
        action="store_false",
        help="no tqdm/rich progress bar",
    )
    p.add_argument(
        "--no-tensorboard",
        dest="tensorboard",
        action="store_false",
        help="no TensorBoard logs in tb/",
    )
    p.add_argument(
        "--hyperparams",
        "-params",
        nargs="*",
        type=parse_key_value,
        default=[],
        metavar="KEY=VALUE",
        help="hyperparameter overrides, e.g. learning_rate=1e-4",
    )
    p.add_argument(
        "--ship-to",
        type=Path,
        default=None,
        metavar="AGENTS_DIR",
        help="copy the finished agent there (e.g. training/agents)",
    )
    p.add_argument(
        "--force", action="store_true", help="let --ship-to replace an agent already shipped there"
    )
    p.add_argument("--verbose", type=int, default=d.verbose, help="SB3 verbosity (default 0)")
    p.add_argument(
        "--residual-scale",
        type=float,
        default=None,
        metavar="S",
        help="train a residual: the env action is clip(law(obs) + S a, -1, 1) (needs "
        "--vec-env dummy; training.residual)",
    )
    p.add_argument(
        "--residual-law",
        default=d.residual_law,
        help=f"the residual's law (default {d.residual_law})",
    )
    p.add_argument(
        "--init-from",
        type=Path,
        default=None,
        metavar="AGENT",
        help="start from a trained agent's weights and statistics (a model zip or a folder "
        "with model.zip, e.g. a training.distill student): fine-tuning",
    )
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
