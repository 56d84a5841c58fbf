"""``seff-gym tune``: an Optuna hyperparameter study of PPO or SAC, on one machine or many.

The study lives in a database named by a URL (``--storage``), so the command is the
same for one worker and for many:

* default: a local SQLite file, ``sqlite:///runs/tune/<algo>-<env>.db`` (nothing to
  start);
* many machines: every worker runs the same command against one PostgreSQL (or MySQL)
  server, e.g. ``--storage postgresql+psycopg2://user:pw@db-host:5432/optuna``, each with
  its own ``--worker`` index (the sampler is seeded ``seed + worker``: two workers with
  the same seed would propose the same first trials).

Each trial trains the algorithm for ``--timesteps`` env steps on ``hyperparams/<algo>.yml``'s
section with the sampled hyperparameters (:func:`sample_hyperparams`) replacing the
file's, and every ``timesteps / n_evaluations`` steps scores the deterministic policy on
the same ``eval_episodes`` episodes (eval env seeded ``seed + EVAL_SEED_OFFSET``, same env
kwargs as training); these intermediate values are reported to Optuna, whose
``MedianPruner`` stops a trial whose curve falls below the median of the earlier trials
at the same step. The trial's value is its last evaluation (mean episode return).
The sampler is ``TPESampler(seed=seed + worker)``; the study is created with
``load_if_exists=True``, so re-running the command resumes it (``--n-trials`` more trials
per worker). Heartbeats mark the running trials of a worker that died as failed.

``--confirm K`` then retrains the K best completed trials ``--repeats`` more times each
with fresh seeds and no pruning (companion study ``<name>-confirm``,
:func:`confirm_best`), and the YAML takes the best *mean* over a trial's seeds: a
trial is one training seed, and the single best of many is mostly the luckiest.

The best trial is written as a zoo-format YAML (``--out``, default
``runs/tune/<algo>-<env>-best.yml``) that ``seff-gym train --conf-file`` (and RL Zoo's
``--conf-file``) reads: the file's section with the best hyperparameters in place and the
full training budget ``n_timesteps`` kept.

CLI::

    seff-gym tune --algo ppo --n-trials 20 --timesteps 100000
    seff-gym tune --algo ppo --storage postgresql+psycopg2://u:pw@host/optuna --worker 3
    seff-gym train --algo ppo --conf-file runs/tune/ppo-SeffTracking-v0-best.yml
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from training.options import DEFAULT_ENV_ID, algo_options, env_options, parse_key_value

__all__ = [
    "TuneConfig",
    "SEARCH_SPACES",
    "sample_hyperparams",
    "default_storage",
    "check_storage",
    "open_study",
    "run_study",
    "confirm_best",
    "confirmed_ranking",
    "CONFIRM_SEED_OFFSET",
    "best_zoo_section",
    "write_best_yaml",
    "build_parser",
    "main",
]

PPO_NETS: dict[str, str] = {
    "small": "dict(pi=[64, 64], vf=[64, 64])",
    "medium": "dict(pi=[128, 128], vf=[128, 128])",
}
SAC_NETS: dict[str, str] = {"small": "[64, 64]", "medium": "[256, 256]"}

SEARCH_SPACES: dict[str, dict[str, tuple[str, Any]]] = {
    "ppo": {
        "learning_rate": ("log", (1e-5, 1e-3)),
        "n_steps": ("cat", (32, 64, 128, 256, 512)),
        "batch_size": ("cat", (64, 128, 256, 512, 1024, 2048, 4096)),
        "n_epochs": ("cat", (5, 10, 20)),
        "gamma": ("cat", (0.95, 0.98, 0.99, 0.995)),
        "gae_lambda": ("cat", (0.9, 0.95, 0.98)),
        "clip_range": ("cat", (0.1, 0.2, 0.3)),
        "ent_coef": ("log", (1e-8, 1e-2)),
        "net": ("cat", tuple(PPO_NETS)),
        "log_std_init": ("float", (-2.0, 0.0)),
    },
    "sac": {
        "learning_rate": ("log", (1e-5, 1e-3)),
        "batch_size": ("cat", (64, 128, 256, 512)),
        "gamma": ("cat", (0.95, 0.98, 0.99, 0.995)),
        "tau": ("cat", (0.005, 0.01, 0.02, 0.05)),
        "train_freq": ("cat", (1, 4, 8)),
        "learning_starts": ("cat", (1000, 5000, 10000)),
        "net": ("cat", tuple(SAC_NETS)),
        "log_std_init": ("float", (-3.0, 0.0)),
    },
}
"""Per algorithm: Optuna parameter name -> (kind, range or choices). ``net`` and
``log_std_init`` become ``policy_kwargs``; SAC's ``train_freq`` also sets
``gradient_steps`` (one per env step). PPO's minibatches reach 4,096: with the native
vector env's 64 envs a rollout holds 2,048-32,768 samples, and small minibatches make
the gradient steps, not the env, the cost of training."""


@dataclass(frozen=True)
class TuneConfig:
    """One worker's share of a study (see the module docstring).

    Attributes
    ----------
    algo : str
        ``'ppo'`` or ``'sac'``.
    env_id : str
        Registered id.
    storage : str or None
        Database URL (SQLAlchemy syntax); None: :func:`default_storage`.
    study_name : str or None
        None: ``'<algo>-<env short name>'``.
    n_trials : int
        Trials this worker runs (0: only write the best trial's YAML).
    timesteps : int
        Env steps per trial.
    n_evaluations : int
        Intermediate evaluations per trial (reported to the pruner).
    eval_episodes : int
        Episodes per evaluation.
    seed : int
        Seed of the sampler (plus ``worker``) and of the trials (plus the trial number).
    worker : int
        This worker's index (>= 0).
    n_envs : int or None
        Training envs; None: the file's ``n_envs``.
    conf_file : Path or None
        Base zoo YAML; None: ``training/hyperparams/<algo>.yml``.
    env_kwargs : dict
        EnvConfig overrides (training and evaluation alike).
    fixed : dict
        Hyperparameters held fixed (zoo value syntax), not sampled.
    n_startup_trials : int
        Trials before the pruner prunes (and TPE models) anything.
    prune_after : float
        Share of a trial's ``timesteps`` before the pruner may stop it (in [0, 1)). Our
        learning curves sit at the untrained return for a while and then take off; the
        best trials of a 64-env PPO study took off after 20-40 % of their steps, so a
        pruner judging the first evaluation cut good trials.
    out : Path or None
        Best-trial YAML; None: ``runs/tune/<study name>-best.yml``.
    vec_env : str
        Training envs, as ``TrainConfig.vec_env``.
    torch_threads : int
        ``torch.set_num_threads``.
    confirm : int
        After the trials, retrain the ``confirm`` best completed trials ``repeats`` more
        times each with fresh seeds (no pruning), in the companion study
        ``'<name>-confirm'``; the best-trial YAML then takes the best *mean* over a
        trial's seeds (0: no confirmation, the single best trial).
    repeats : int
        Extra training seeds per confirmed trial.
    """

    algo: str = "ppo"
    env_id: str = DEFAULT_ENV_ID
    storage: str | None = None
    study_name: str | None = None
    n_trials: int = 10
    timesteps: int = 100_000
    n_evaluations: int = 5
    eval_episodes: int = 5
    seed: int = 0
    worker: int = 0
    n_envs: int | None = None
    conf_file: Path | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    fixed: dict[str, Any] = field(default_factory=dict)
    n_startup_trials: int = 5
    prune_after: float = 0.4
    out: Path | None = None
    vec_env: str = "native"
    torch_threads: int = 1
    confirm: int = 0
    repeats: int = 2

    def __post_init__(self) -> None:
        from training.train import VEC_ENVS, ensure_registered

        if self.algo not in SEARCH_SPACES:
            raise ValueError(
                f"algo must be one of {', '.join(SEARCH_SPACES)} (the algorithms with a "
                f"search space), got {self.algo!r}"
            )
        for name, low in (
            ("n_trials", 0),
            ("timesteps", 1),
            ("n_evaluations", 1),
            ("eval_episodes", 1),
            ("seed", 0),
            ("worker", 0),
            ("n_startup_trials", 0),
            ("torch_threads", 1),
            ("confirm", 0),
            ("repeats", 1),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
        if self.n_envs is not None and (isinstance(self.n_envs, bool) or self.n_envs < 1):
            raise ValueError(f"n_envs must be a positive integer or None, got {self.n_envs!r}")
        if not 0.0 <= float(self.prune_after) < 1.0:
            raise ValueError(f"prune_after must lie in [0, 1), got {self.prune_after!r}")
        if self.n_evaluations > self.timesteps:
            raise ValueError("n_evaluations must not exceed timesteps")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        unknown = set(self.fixed) - set(_SAMPLED_KEYS[self.algo])
        if unknown:
            raise ValueError(
                f"fixed: {sorted(unknown)} are not sampled for {self.algo} "
                f"(sampled: {sorted(_SAMPLED_KEYS[self.algo])})"
            )
        ensure_registered(self.env_id)

    @property
    def name(self) -> str:
        """The study name."""
        return self.study_name or f"{self.algo}-{self.env_id.split('/')[-1]}"

    @property
    def storage_url(self) -> str:
        """The storage URL."""
        return self.storage or default_storage(self.name)

    @property
    def confirm_name(self) -> str:
        """The companion study of the confirmation runs."""
        return f"{self.name}-confirm"

    @property
    def out_path(self) -> Path:
        """Where the best trial's YAML goes."""
        return Path(self.out) if self.out else Path("runs/tune") / f"{self.name}-best.yml"


_SAMPLED_KEYS: dict[str, tuple[str, ...]] = {
    "ppo": (
        "learning_rate",
        "n_steps",
        "batch_size",
        "n_epochs",
        "gamma",
        "gae_lambda",
        "clip_range",
        "ent_coef",
        "policy_kwargs",
    ),
    "sac": (
        "learning_rate",
        "batch_size",
        "gamma",
        "tau",
        "train_freq",
        "gradient_steps",
        "learning_starts",
        "policy_kwargs",
    ),
}


def default_storage(study_name: str) -> str:
    """``sqlite:///runs/tune/<study_name>.db`` (relative to the working directory)."""
    return f"sqlite:///runs/tune/{study_name}.db"


def _suggest(trial: Any, name: str, kind: str, spec: Any) -> Any:
    if kind == "log":
        return trial.suggest_float(name, *spec, log=True)
    if kind == "float":
        return trial.suggest_float(name, *spec)
    return trial.suggest_categorical(name, list(spec))


def sample_hyperparams(trial: Any, algo: str, n_envs: int) -> dict[str, Any]:
    """Zoo-syntax hyperparameters for one trial (``policy_kwargs`` as a ``dict(...)``
    string), from :data:`SEARCH_SPACES`. PPO's ``batch_size`` is capped at one rollout
    (``n_steps * n_envs``)."""
    p = {k: _suggest(trial, k, kind, spec) for k, (kind, spec) in SEARCH_SPACES[algo].items()}
    nets = PPO_NETS if algo == "ppo" else SAC_NETS
    log_std = round(float(p.pop("log_std_init")), 4)
    p["policy_kwargs"] = f"dict(net_arch={nets[p.pop('net')]}, log_std_init={log_std})"
    if algo == "ppo":
        p["batch_size"] = min(int(p["batch_size"]), int(p["n_steps"]) * n_envs)
    else:
        p["gradient_steps"] = int(p["train_freq"])
    return p


def _engine_kwargs(url: str) -> dict[str, Any]:
    """SQLAlchemy engine options for ``url`` (a local SQLite file's folder is created)."""
    if url.startswith("sqlite:///"):
        path = Path(url[len("sqlite:///") :])
        if str(path) not in ("", ":memory:"):
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ValueError(
                    f"--storage {url}: cannot create {path.parent} ({exc.strerror or exc})"
                ) from None
        return {"connect_args": {"timeout": 60}}  # several local workers
    return {"pool_pre_ping": True}


def check_storage(url: str) -> None:
    """Check a study's database URL before any trial: it parses, its dialect and driver
    are installed, and the database answers a catalogue query.

    Raises
    ------
    ValueError
        Naming the URL (password hidden) and what is wrong: the dialect, the missing
        driver module (``postgresql://`` means psycopg 3 to this SQLAlchemy; the
        ``[tune]`` extra installs psycopg2, ``postgresql+psycopg2://``), or the
        database's own first line (connection refused, not a database file, ...).
    """
    from sqlalchemy import create_engine, inspect
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError, NoSuchModuleError, SQLAlchemyError

    shown = _safe_url(url)
    try:
        parsed = make_url(url)
    except ArgumentError:
        raise ValueError(
            f"--storage {shown}: not a database URL (dialect+driver://user:pw@host/db, "
            "or sqlite:///path.db)"
        ) from None
    try:
        dialect = parsed.get_dialect()
    except NoSuchModuleError:
        raise ValueError(
            f"--storage {shown}: unknown database dialect {parsed.drivername!r}"
        ) from None
    try:
        dialect.import_dbapi()
    except ImportError as exc:
        raise ValueError(
            f"--storage {shown}: the {parsed.drivername!r} driver needs the module "
            f"{exc.name or exc}, which is not installed; for PostgreSQL write "
            "postgresql+psycopg2://... (psycopg2 comes with the [tune] extra)"
        ) from None
    engine = create_engine(parsed, **_engine_kwargs(url))
    try:
        with engine.connect() as conn:
            inspect(conn).get_table_names()
    except SQLAlchemyError as exc:
        detail = str(getattr(exc, "orig", None) or exc).strip().splitlines()[0]
        raise ValueError(f"--storage {shown}: cannot use the database ({detail})") from None
    finally:
        engine.dispose()


def _storage(url: str) -> Any:
    import optuna

    engine_kwargs = _engine_kwargs(url)
    with warnings.catch_warnings():  # heartbeats are "experimental" in Optuna 4-5
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.storages.RDBStorage(
            url, engine_kwargs=engine_kwargs, heartbeat_interval=30, grace_period=120
        )


def open_study(config: TuneConfig, attempts: int = 10, confirm: bool = False) -> Any:
    """Create or load (``load_if_exists``) the study with its seeded sampler and pruner
    (``confirm``: the companion study of :func:`confirm_best`, which never prunes).

    Workers that start together on a fresh database race to create its tables (and the
    study); the loser's error (:func:`_lost_creation_race`) is retried after a short random
    wait, by when the tables exist.
    """
    import random
    import time

    import optuna

    sampler = optuna.samplers.TPESampler(
        seed=int(config.seed) + int(config.worker), n_startup_trials=config.n_startup_trials
    )
    pruner = (
        optuna.pruners.NopPruner()
        if confirm
        else optuna.pruners.MedianPruner(
            n_startup_trials=config.n_startup_trials,
            n_warmup_steps=int(config.prune_after * config.timesteps),
        )
    )
    for attempt in range(attempts):
        try:
            return optuna.create_study(
                storage=_storage(config.storage_url),
                study_name=config.confirm_name if confirm else config.name,
                sampler=sampler,
                pruner=pruner,
                direction="maximize",
                load_if_exists=True,
            )
        except Exception as exc:
            if attempt == attempts - 1 or not _lost_creation_race(exc):
                raise
            time.sleep(0.2 + random.random())  # noqa: S311 - jitter, not security
    raise AssertionError("unreachable")  # pragma: no cover


_DUPLICATE_OBJECT_CODES: frozenset[str] = frozenset({"42P07", "42710"})
"""PostgreSQL's SQLSTATEs ``duplicate_table`` and ``duplicate_object``."""


def _lost_creation_race(exc: BaseException) -> bool:
    """Whether ``exc`` is what a worker gets when another one created the study's tables
    or the study first: an ``IntegrityError`` (a unique index: the study's name, or
    PostgreSQL's ``pg_type`` entry of a table), an ``OperationalError`` (SQLite's
    ``database is locked``, or its ``table already exists``), or PostgreSQL's
    ``duplicate_table`` (a ``ProgrammingError``: both workers passed the check for the
    table before either created it)."""
    from sqlalchemy.exc import IntegrityError, OperationalError, ProgrammingError

    if isinstance(exc, (IntegrityError, OperationalError)):
        return True
    code = getattr(getattr(exc, "orig", None), "pgcode", None)
    return isinstance(exc, ProgrammingError) and code in _DUPLICATE_OBJECT_CODES


def prunable(step: int, every: int, timesteps: int) -> bool:
    """Whether the evaluation at ``step`` may prune its trial: not the last one (half an
    evaluation interval must remain; rollouts overshoot the nominal steps), since stopping
    there saves nothing and loses a finished trial's value."""
    return timesteps - step >= every // 2


CONFIRM_SEED_OFFSET: int = 100_000
"""Added to the seeds of confirmation runs, so that none repeats a study trial's seed."""


def _objective(config: TuneConfig, seed_offset: int = 0) -> Any:
    import optuna

    def objective(trial: optuna.Trial) -> float:
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.evaluation import evaluate_policy
        from stable_baselines3.common.utils import set_random_seed
        from stable_baselines3.common.vec_env import VecNormalize, sync_envs_normalization

        from training.caps import algo_class
        from training.train import EVAL_SEED_OFFSET, TrainConfig, make_env, resolve_section

        base = resolve_section(
            TrainConfig(
                algo=config.algo,
                env_id=config.env_id,
                conf_file=config.conf_file,
                n_envs=config.n_envs,
                env_kwargs=dict(config.env_kwargs),
            )
        )
        params = sample_hyperparams(trial, config.algo, base.n_envs)
        params.update(config.fixed)
        trial.set_user_attr("hyperparams", params)
        trial.set_user_attr("worker", int(config.worker))
        section = resolve_section(
            TrainConfig(
                algo=config.algo,
                env_id=config.env_id,
                conf_file=config.conf_file,
                n_envs=config.n_envs,
                env_kwargs=dict(config.env_kwargs),
                hyperparams=params,
            )
        )
        seed = int(config.seed) + seed_offset + trial.number
        trial.set_user_attr("seed", seed)
        from training.threads import set_torch_threads

        set_torch_threads(config.torch_threads)
        set_random_seed(seed)
        venv = make_env(
            config.env_id, section.n_envs, seed, section.env_kwargs, vec_env=config.vec_env
        )
        eval_seed = seed + EVAL_SEED_OFFSET
        eval_env = make_env(config.env_id, 1, eval_seed, section.env_kwargs)
        if section.normalize is not None:
            venv = VecNormalize(venv, **section.normalize)
            eval_env = VecNormalize(
                eval_env, training=False, norm_reward=False, clip_obs=venv.clip_obs
            )
        algo_cls = algo_class(config.algo, section.algo_kwargs)
        model = algo_cls(section.policy, venv, seed=seed, device="cpu", **section.algo_kwargs)
        every = max(config.timesteps // config.n_evaluations, 1)

        class Report(BaseCallback):
            """Evaluate every ``every`` steps on the same episodes; report; maybe prune."""

            def __init__(self) -> None:
                super().__init__()
                self.next_eval = every
                self.value = float("nan")
                self.last_step = -1
                self.pruned = False

            def evaluate(self) -> None:
                sync_envs_normalization(model.get_env(), eval_env)
                eval_env.seed(eval_seed)  # the same episodes every time
                mean, _ = evaluate_policy(
                    model, eval_env, config.eval_episodes, deterministic=True, warn=False
                )
                self.value = float(mean)
                self.last_step = int(model.num_timesteps)
                trial.report(self.value, self.last_step)

            def _on_step(self) -> bool:
                if self.num_timesteps < self.next_eval:
                    return True
                self.next_eval += every
                self.evaluate()
                if prunable(self.num_timesteps, every, config.timesteps) and trial.should_prune():
                    self.pruned = True
                    return False
                return True

        cb = Report()
        try:
            model.learn(config.timesteps, callback=cb)
            if cb.pruned:
                raise optuna.TrialPruned(f"pruned at step {model.num_timesteps}")
            if cb.last_step != model.num_timesteps:
                cb.evaluate()  # the value is the final model's
        finally:
            venv.close()
            eval_env.close()
        if not math.isfinite(cb.value):
            raise ValueError(f"trial {trial.number}: evaluation returned {cb.value}")
        return cb.value

    return objective


def run_study(config: TuneConfig) -> Any:
    """Run this worker's ``n_trials`` trials, confirm the best ones (``config.confirm``),
    write the best trial's YAML, return the study.

    Raises
    ------
    ValueError
        Bad configuration, or no finished trial to write (with ``n_trials = 0`` on an empty
        study).
    """
    check_storage(config.storage_url)
    study = open_study(config)
    if config.n_trials:
        study.optimize(_objective(config), n_trials=config.n_trials, gc_after_trial=True)
    if config.confirm:
        confirm_best(study, config)
    write_best_yaml(study, config)
    return study


def _completed(study: Any) -> list[Any]:
    import optuna

    return [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]


def _best_trial(study: Any) -> Any:
    """The study's best trial; a ``ValueError`` naming the study when none has completed."""
    if not _completed(study):
        raise ValueError(f"study {study.study_name!r} has no completed trial yet")
    return study.best_trial


def confirm_best(study: Any, config: TuneConfig) -> Any:
    """Retrain the ``config.confirm`` best completed trials ``config.repeats`` more times.

    A trial's value is one training seed's, and the best of many noisy trials is mostly
    the luckiest (one study here: the best trial's settings, retrained on four other
    seeds, returned half its value). Each run is a trial of the companion study
    :attr:`TuneConfig.confirm_name`, enqueued with the source trial's parameters (user
    attribute ``source_trial``), seeded ``seed + CONFIRM_SEED_OFFSET + number`` and never
    pruned. Runs already there count, so the call resumes; run it from one worker.
    Returns the companion study.
    """
    import optuna

    confirm = open_study(config, confirm=True)
    active = (
        optuna.trial.TrialState.COMPLETE,
        optuna.trial.TrialState.RUNNING,
        optuna.trial.TrialState.WAITING,
    )
    top = sorted(_completed(study), key=lambda t: -t.value)[: config.confirm]
    for source in top:
        have = sum(
            t.user_attrs.get("source_trial") == source.number and t.state in active
            for t in confirm.trials
        )
        for _ in range(config.repeats - have):
            confirm.enqueue_trial(source.params, user_attrs={"source_trial": source.number})
    objective = _objective(config, seed_offset=CONFIRM_SEED_OFFSET)
    waiting = optuna.trial.TrialState.WAITING
    while any(t.state == waiting for t in confirm.get_trials(deepcopy=False)):
        confirm.optimize(objective, n_trials=1, gc_after_trial=True)
    return confirm


def confirmed_ranking(study: Any, config: TuneConfig) -> list[tuple[Any, list[float]]]:
    """``(source trial, its values over seeds)`` for every confirmed trial, best mean
    first; empty without a companion study. The values are the study trial's and its
    completed confirmation runs'."""
    import optuna

    try:
        confirm = optuna.load_study(
            study_name=config.confirm_name, storage=_storage(config.storage_url)
        )
    except KeyError:  # no companion study
        return []
    by_number = {t.number: t for t in _completed(study)}
    values: dict[int, list[float]] = {}
    for t in _completed(confirm):
        source = t.user_attrs.get("source_trial")
        if source in by_number:
            values.setdefault(source, [by_number[source].value]).append(float(t.value))
    ranked = [(by_number[n], v) for n, v in values.items()]
    return sorted(ranked, key=lambda item: -float(np.mean(item[1])))


def best_zoo_section(study: Any, config: TuneConfig, best: Any = None) -> dict[str, Any]:
    """The base file's section for ``config.env_id`` with the hyperparameters of ``best``
    (default: the study's best trial), in raw zoo syntax, as
    :func:`training.zoo_config.load_section` reads it."""
    import yaml

    from training.train import TrainConfig

    best = _best_trial(study) if best is None else best
    conf = TrainConfig(algo=config.algo, conf_file=config.conf_file).conf_path()
    raw = yaml.safe_load(conf.read_text(encoding="utf-8"))[config.env_id]
    section = dict(raw)
    section.update(best.user_attrs["hyperparams"])
    if config.n_envs is not None:
        section["n_envs"] = int(config.n_envs)
    if config.env_kwargs:
        section["env_kwargs"] = {**(section.get("env_kwargs") or {}), **config.env_kwargs}
    return section


def _safe_url(url: str) -> str:
    try:
        from sqlalchemy.engine import make_url

        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001 - an unparsable URL is shown without its credentials
        return url.split("@")[-1]


def write_best_yaml(study: Any, config: TuneConfig) -> Path:
    """Write :func:`best_zoo_section` to ``config.out_path`` (atomically); return the path."""
    import yaml

    from seff_gym.io import atomic_write_text

    single = _best_trial(study)
    ranking = confirmed_ranking(study, config)
    best, values = ranking[0] if ranking else (single, [single.value])
    section = best_zoo_section(study, config, best)
    value = (
        f"value {best.value:.6g}"
        if len(values) == 1
        else f"mean value {np.mean(values):.6g} over {len(values)} training seeds "
        f"({', '.join(f'{v:.4g}' for v in values)}; confirmed in {config.confirm_name!r})"
    )
    header = (
        f"# Best trial of Optuna study {study.study_name!r} ({_safe_url(config.storage_url)}):\n"
        f"# trial {best.number}, {value} (mean return over "
        f"{config.eval_episodes} eval episodes after {config.timesteps} steps), "
        f"{len(study.trials)} trials in the study.\n"
        f"# Train with: seff-gym train --algo {config.algo} --env {config.env_id} "
        f"--conf-file {config.out_path}\n"
    )
    body = yaml.safe_dump({config.env_id: section}, sort_keys=False, default_flow_style=False)
    path = config.out_path
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, header + body)
    return path


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of ``seff-gym tune``."""
    d = {k: f.default for k, f in TuneConfig.__dataclass_fields__.items()}
    p = argparse.ArgumentParser(
        prog="seff-gym tune",
        description=__doc__.splitlines()[0],
        parents=[algo_options(d["torch_threads"]), env_options(d["eval_episodes"])],
    )
    p.add_argument(
        "--storage", default=None, help="database URL (default sqlite:///runs/tune/<study>.db)"
    )
    p.add_argument(
        "--study-name", default=None, help="study name (default <algo>-<env short name>)"
    )
    p.add_argument(
        "--n-trials",
        type=int,
        default=d["n_trials"],
        help="trials this worker runs (0: only export the best)",
    )
    p.add_argument("--timesteps", type=int, default=d["timesteps"], help="env steps per trial")
    p.add_argument(
        "--n-evaluations",
        type=int,
        default=d["n_evaluations"],
        help=f"evaluations per trial, reported to the pruner (default {d['n_evaluations']})",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=d["seed"],
        help="seed of the sampler (plus --worker) and of the trials (plus the trial number)",
    )
    p.add_argument(
        "--worker", type=int, default=d["worker"], help="this worker's index (sampler seed)"
    )
    p.add_argument(
        "--fix",
        dest="fixed",
        nargs="*",
        type=parse_key_value,
        default=[],
        metavar="KEY=VALUE",
        help="hyperparameters held fixed, e.g. n_epochs=10",
    )
    p.add_argument(
        "--n-startup-trials",
        type=int,
        default=d["n_startup_trials"],
        help="trials before the pruner prunes and TPE models anything "
        f"(default {d['n_startup_trials']})",
    )
    p.add_argument(
        "--prune-after",
        type=float,
        default=d["prune_after"],
        help="share of a trial's steps before the pruner may stop it",
    )
    p.add_argument(
        "--confirm",
        type=int,
        default=d["confirm"],
        metavar="K",
        help="retrain the K best trials --repeats more times each; pick the best mean",
    )
    p.add_argument(
        "--repeats",
        type=int,
        default=d["repeats"],
        help=f"extra training seeds per confirmed trial (default {d['repeats']})",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="best-trial YAML (default runs/tune/<study>-best.yml)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``seff-gym tune``. Optuna (the ``[tune]`` extra) is imported first, so
    that without it the command stops before any work (``seff-gym`` names the extra)."""
    args = vars(build_parser().parse_args(argv))
    import importlib

    importlib.import_module("optuna")
    args["env_kwargs"] = dict(args["env_kwargs"])
    args["fixed"] = dict(args["fixed"])
    config = TuneConfig(**args)
    study = run_study(config)
    best = study.best_trial
    print(
        f"study {study.study_name!r}: {len(study.trials)} trials; best #{best.number} "
        f"value {best.value:.6g}: {best.user_attrs['hyperparams']}"
    )
    print(f"best trial written to {config.out_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
