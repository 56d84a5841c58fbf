"""Distillation of a model-based expert into the PPO agents' policy network: behaviour
cloning and DAgger.

``python -m training.distill --env seff_gym/SeffTracking-v0 --expert mppi --out runs/dagger``
trains a student with the same network as the shipped PPO agents (SB3 ``PPO`` with the
``policy``/``policy_kwargs`` of ``training/hyperparams/ppo.yml``, observations normalised by
frozen statistics saved as ``vecnormalize.npz``), in two stages:

1. **Behaviour cloning** on the expert's own episodes (DAgger's first round, mixing
   ``beta = 1``), or on a Minari dataset (``--dataset``, :mod:`training.datasets`);
2. **DAgger** (Ross, Gordon and Bagnell, 2011): each round flies the mixture ``beta`` expert
   / ``1 - beta`` student (``beta`` halves every round) on ``--envs`` episodes of the
   agents' training distribution, the expert labels every visited observation, the data
   are aggregated and the student is refitted by maximum likelihood of the expert's
   actions under its Gaussian policy (least squares on the mean, then the residuals'
   spread as its standard deviation), so that ``PPO`` can fine-tune it as it is.
3. **The critic** (``value_epochs``), for that fine-tuning: PPO's advantages come from its
   critic, and a random one turns the first updates into noise that undoes the student.
   The critic (its own network: ``ppo.yml`` has separate ``pi`` and ``vf`` layers) is
   fitted by least squares to the discounted return (``ppo.yml``'s ``gamma``) that followed
   each visited state in its flown episode, states within the horizon ``1 / (1 - gamma)``
   of a time limit left out (their returns are cut short; PPO bootstraps there).

The run folder then holds ``model.zip``, ``vecnormalize.npz`` and ``config.json`` in the
layout of a training run, so ``seff-gym evaluate --model ENV:ppo:SEED:PATH --model-label
dagger`` scores it, and ``seff-gym train --algo ppo --init-from PATH`` fine-tunes it with PPO
(a fresh run that starts from the student's weights and observation statistics).

**Residual distillation** (``--residual-scale S``): the student is a residual agent on the
smooth law (:mod:`training.residual`), flying ``clip(law(obs) + S a, -1, 1)``, and is fitted
to the correction that makes it fly the expert's action,
``clip((expert - law) / S, -1, 1)`` (:func:`training.residual.residual_target`). The
run's ``config.json`` records the law and the scale as a residual training run does, so
``seff-gym evaluate`` puts the student back on its law and ``seff-gym train --init-from
PATH --residual-scale S`` fine-tunes it in the same wrapper.

Each round's record (printed, and in ``config.json``'s ``history``) gives the data size, the
fit's mean squared error and ``saturated``, the share of target components at +-1: for a
residual student, the corrections out of its reach.

The ``imitation`` package's BC and DAgger are not used: its releases pin gymnasium ~0.29
and stable-baselines3 ~2.2, older than this project's gymnasium >= 1.0 and SB3 2.x.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium as gym
import numpy as np

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.envs.registration import ENV_IDS
from seff_gym.io import atomic_write_text, check_output_folder
from training.datasets import SEED_BASE, episode_env_kwargs
from training.residual import (
    DEFAULT_LAW,
    check_residual,
    residual_action,
    residual_in,
    residual_target,
)
from training.serialization import ObsNormalizer
from training.train import DEFAULT_CONF_DIR
from training.zoo_config import load_section

__all__ = [
    "DAGGER_SEED_BASE",
    "DistillConfig",
    "Flown",
    "discounted_returns",
    "distill",
    "fit",
    "critic_mask",
    "fit_critic",
    "fly_round",
    "main",
    "student_model",
]

DAGGER_SEED_BASE: int = SEED_BASE + 500_000_000
"""DAgger's rounds fly episodes seeded from here (apart from the datasets' and the
evaluation's)."""


class DistillConfig:
    """The settings of one distillation run (validated; ``ValueError`` naming the field)."""

    def __init__(
        self,
        env_id: str,
        expert: str = "mppi",
        rounds: int = 6,
        envs: int = 8,
        epochs: int = 30,
        batch_size: int = 64,
        learning_rate: float = 1e-3,
        seed: int = 0,
        net_arch: tuple[int, ...] | None = None,
        value_epochs: int = 0,
        residual_scale: float | None = None,
        residual_law: str = DEFAULT_LAW,
    ) -> None:
        if env_id not in ENV_IDS:
            raise ValueError(f"env must be an attitude id {list(ENV_IDS)}, got {env_id!r}")
        from baselines import POLICY_REGISTRY

        if expert not in POLICY_REGISTRY:
            raise ValueError(f"expert must be one of {list(POLICY_REGISTRY)}, got {expert!r}")
        for name, value, low in (
            ("rounds", rounds, 1),
            ("envs", envs, 1),
            ("epochs", epochs, 1),
            ("batch_size", batch_size, 1),
            ("seed", seed, 0),
            ("value_epochs", value_epochs, 0),
        ):
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
        if net_arch is not None and (
            not net_arch
            or any(isinstance(n, bool) or not isinstance(n, int) or n < 1 for n in net_arch)
        ):
            raise ValueError(f"net_arch must be positive layer widths, got {net_arch!r}")
        if not (isinstance(learning_rate, float) and 0.0 < learning_rate < 1.0):
            raise ValueError(f"learning_rate must be in (0, 1), got {learning_rate!r}")
        self.env_id, self.expert, self.rounds, self.envs = env_id, expert, rounds, envs
        self.epochs, self.batch_size, self.learning_rate, self.seed = (
            epochs,
            batch_size,
            learning_rate,
            seed,
        )
        self.net_arch = None if net_arch is None else tuple(net_arch)
        self.value_epochs = value_epochs
        if residual_scale is not None:
            residual_law, residual_scale = check_residual(residual_law, residual_scale)
        self.residual_scale, self.residual_law = residual_scale, residual_law

    def residual(self) -> tuple[str, float] | None:
        """``(law, scale)`` of a residual student, None for a plain one."""
        return residual_in(vars(self))

    def as_dict(self) -> dict[str, Any]:
        return dict(vars(self))


def student_model(env_id: str, seed: int, net_arch: tuple[int, ...] | None = None) -> Any:
    """An untrained SB3 ``PPO`` with the shipped PPO agents' policy network (``net_arch``:
    other hidden layers for the actor and critic, a control experiment of capacity)."""
    overrides: dict[str, Any] = {}
    if net_arch is not None:
        section = load_section(DEFAULT_CONF_DIR / "ppo.yml", env_id)
        policy_kwargs = dict(section.algo_kwargs.get("policy_kwargs", {}))
        policy_kwargs["net_arch"] = {"pi": list(net_arch), "vf": list(net_arch)}
        overrides["policy_kwargs"] = policy_kwargs
    return _untrained("ppo", env_id, seed, **overrides)


def _untrained(algo: str, env_id: str, seed: int, **overrides: Any) -> Any:
    """An untrained ``algo`` model with its hyperparameter file's settings for ``env_id``
    (``training/hyperparams/<algo>.yml``), ``overrides`` replacing some, on CPU."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.algorithms import sb3_class

    section = load_section(DEFAULT_CONF_DIR / f"{algo}.yml", env_id)
    kwargs = {**section.algo_kwargs, **overrides}
    venv = DummyVecEnv([lambda: gym.make(env_id, **section.env_kwargs)])
    return sb3_class(algo)(section.policy, venv, seed=seed, device="cpu", **kwargs)


def fit(
    model: Any,
    obs: np.ndarray,
    actions: np.ndarray,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    seed: int,
) -> float:
    """Fit ``model``'s Gaussian policy to ``(obs, actions)`` (``obs`` already normalised)
    by maximum likelihood: the mean by least squares (the likelihood's maximiser for any
    fixed variance), then the log standard deviation to the residuals' (clipped to
    [-3, -0.5], so that PPO fine-tuning starts with some exploration). Returns the last
    epoch's mean squared error."""
    import torch

    policy = model.policy
    o = torch.as_tensor(obs, dtype=torch.float32)
    a = torch.as_tensor(np.clip(actions, -1.0, 1.0), dtype=torch.float32)
    policy.set_training_mode(True)
    loss_value = _least_squares(
        policy.parameters(),
        lambda x: policy.get_distribution(x).distribution.mean,
        o,
        a,
        epochs,
        batch_size,
        learning_rate,
        np.random.default_rng(seed),
    )
    policy.set_training_mode(False)
    with torch.no_grad():
        residual = policy.get_distribution(o).distribution.mean - a
        log_std = torch.log(residual.std(dim=0).clamp_min(1e-6)).clamp(-3.0, -0.5)
        policy.log_std.copy_(log_std)
    return loss_value


def fit_critic(
    model: Any,
    obs: np.ndarray,
    returns: np.ndarray,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    seed: int,
) -> float:
    """Fit ``model``'s critic (its value layers only; the actor is untouched) to
    ``returns`` by least squares on ``obs`` (already normalised), its output bias starting
    at their mean (returns of order 100 would take Adam thousands of steps to reach from
    0). Returns the last epoch's mean squared error."""
    import torch

    policy = model.policy
    with torch.no_grad():
        policy.value_net.bias.fill_(float(np.mean(returns)))
    return _least_squares(
        [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()],
        lambda x: policy.predict_values(x).squeeze(-1),
        torch.as_tensor(obs, dtype=torch.float32),
        torch.as_tensor(returns, dtype=torch.float32),
        epochs,
        batch_size,
        learning_rate,
        np.random.default_rng([seed, 1]),
    )


def _least_squares(
    parameters: Any,
    predict: Any,
    inputs: Any,
    targets: Any,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    rng: np.random.Generator,
) -> float:
    """Adam on ``parameters`` for the mean squared error of ``predict(inputs)`` against
    ``targets`` (torch tensors), in shuffled minibatches; returns the last epoch's error."""
    import torch

    optimiser = torch.optim.Adam(parameters, lr=learning_rate)
    loss_value = float("nan")
    for _ in range(epochs):
        order = rng.permutation(len(inputs))
        total = 0.0
        for start in range(0, len(inputs), batch_size):
            idx = torch.as_tensor(order[start : start + batch_size])
            loss = torch.mean((predict(inputs[idx]) - targets[idx]) ** 2)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += loss.item() * len(idx)
        loss_value = total / len(inputs)
    return loss_value


def _normaliser(obs: np.ndarray) -> ObsNormalizer:
    """Frozen statistics of ``obs`` with SB3's defaults (epsilon 1e-8, clip 10): the same
    normalisation the saved ``vecnormalize.npz`` gives the agent at evaluation."""
    return ObsNormalizer(obs.mean(axis=0), obs.var(axis=0), 1e-8, 10.0, True)


class Flown(NamedTuple):
    """What one DAgger round saw: every visited observation with the expert's action for
    it, the discounted return that followed it, and whether that return may train the
    critic (not cut short by a time limit)."""

    observations: np.ndarray
    actions: np.ndarray
    returns: np.ndarray
    value_mask: np.ndarray


def discounted_returns(rewards: np.ndarray, gamma: float) -> np.ndarray:
    """``G_t = r_t + gamma G_{t+1}`` to the end of one episode's ``rewards``."""
    out = np.empty(len(rewards))
    running = 0.0
    for t in range(len(rewards) - 1, -1, -1):
        running = float(rewards[t]) + gamma * running
        out[t] = running
    return out


def critic_mask(length: int, cut_short: bool, gamma: float) -> np.ndarray:
    """Which of an episode's ``length`` states may train the critic: all, but the last
    ``1 / (1 - gamma)`` (the horizon) when a time limit cut the episode short."""
    usable = np.ones(length, bool)
    if cut_short:
        usable[max(length - int(round(1.0 / (1.0 - gamma))), 0) :] = False
    return usable


def fly_round(
    cfg: DistillConfig,
    model: Any,
    stats: ObsNormalizer | None,
    beta: float,
    round_index: int,
    gamma: float = 0.99,
) -> Flown:
    """One episode per env under the mixture: every visited observation with the expert's
    action for it, and its discounted return under the mixture (:class:`Flown`)."""
    from baselines import POLICY_REGISTRY

    kwargs = episode_env_kwargs(cfg.env_id)
    venv = gym.make_vec(
        cfg.env_id, num_envs=cfg.envs, vectorization_mode="vector_entry_point", **kwargs
    )
    expert = POLICY_REGISTRY[cfg.expert](venv)
    residual = cfg.residual()
    law = None if residual is None else POLICY_REGISTRY[residual[0]](venv)
    rng = np.random.default_rng([cfg.seed, round_index])
    first = DAGGER_SEED_BASE + (cfg.seed * 1000 + round_index) * cfg.envs
    obs, _ = venv.reset(seed=first)
    steps = venv.unwrapped.model.config.max_episode_steps
    start = np.ones(cfg.envs, bool)
    seen_obs, seen_act, seen_rew, seen_alive = [], [], [], []
    alive = np.ones(cfg.envs, bool)
    cut = np.zeros(cfg.envs, bool)  # the episode ended at its time limit
    for _ in range(steps):
        label = np.asarray(expert.predict(obs, episode_start=start)[0], np.float32)
        base = None if law is None else law.predict(obs)[0]
        if stats is None or beta >= 1.0:
            act = label
        else:
            mine, _ = model.predict(stats.normalize_obs(obs), deterministic=True)
            if base is not None:  # the student's correction on its law
                mine = residual_action(base, mine, residual[1])
            act = np.where(rng.random(cfg.envs)[:, None] < beta, label, mine)
        seen_obs.append(obs.copy())
        seen_act.append(label.copy() if base is None else residual_target(base, label, residual[1]))
        seen_alive.append(alive.copy())
        obs, reward, terminated, truncated, _ = venv.step(act)
        seen_rew.append(np.asarray(reward, float))
        start = np.zeros(cfg.envs, bool)
        cut |= alive & truncated & ~terminated
        alive &= ~(terminated | truncated)  # one episode per env: stop at its end
        if not alive.any():
            break
    venv.close()
    # (steps, envs, ...) arrays, read env by env, each its episode in order
    o_t, a_t, r_t, alive_t = (np.stack(x) for x in (seen_obs, seen_act, seen_rew, seen_alive))
    parts: list[list[np.ndarray]] = [[], [], [], []]
    for i in range(cfg.envs):
        mask = alive_t[:, i]
        parts[0].append(o_t[mask, i])
        parts[1].append(a_t[mask, i])
        parts[2].append(discounted_returns(r_t[mask, i], gamma))
        parts[3].append(critic_mask(int(mask.sum()), bool(cut[i]), gamma))
    obs_all, act_all, ret_all, use_all = (np.concatenate(p) for p in parts)
    return Flown(obs_all, act_all.astype(np.float32), ret_all, use_all)


def distill(cfg: DistillConfig, out: Path, dataset: Any = None, log: Any = print) -> dict:
    """Behaviour cloning, then DAgger rounds; writes the run folder ``out`` and returns
    its record (losses, data sizes, wall times)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from training.serialization import save_model, save_vecnormalize

    check_output_folder(out)
    model = student_model(cfg.env_id, cfg.seed, cfg.net_arch)
    gamma = float(model.gamma)  # ppo.yml's, the horizon PPO fine-tunes with
    history: list[dict[str, Any]] = []
    if dataset is not None:
        data = _dataset_flown(dataset, gamma, cfg)
        rounds = [(None, 0.0)] + [(k, 0.5**k) for k in range(1, cfg.rounds)]
    else:
        n_obs = model.observation_space.shape[0]
        data = Flown(np.zeros((0, n_obs), np.float32), np.zeros((0, 3), np.float32),
                     np.zeros(0), np.zeros(0, bool))  # fmt: skip
        rounds = [(k, 0.5**k) for k in range(cfg.rounds)]
    stats = None
    for k, beta in rounds:
        t0 = time.perf_counter()
        if k is not None:
            new = fly_round(cfg, model, stats, beta, k, gamma)
            data = Flown(*(np.concatenate([a, b]) for a, b in zip(data, new, strict=True)))
        obs, act = data.observations, data.actions
        stats = _normaliser(obs)  # frozen for this round's fit
        loss = fit(
            model,
            stats.normalize_obs(obs),
            act,
            cfg.epochs,
            cfg.batch_size,
            cfg.learning_rate,
            cfg.seed,
        )
        record = {
            "round": len(history),
            "beta": beta,
            "samples": int(len(obs)),
            "mse": loss,
            "saturated": float(np.mean(np.abs(act) >= 1.0)),
            "wall_s": time.perf_counter() - t0,
        }
        history.append(record)
        log(json.dumps(record))
    value_mse = None
    if cfg.value_epochs > 0:  # the critic, for PPO fine-tuning (module docstring, 3.)
        keep = data.value_mask
        value_mse = fit_critic(
            model,
            stats.normalize_obs(data.observations[keep]),
            data.returns[keep],
            cfg.value_epochs,
            cfg.batch_size,
            cfg.learning_rate,
            cfg.seed,
        )
        log(json.dumps({"critic_samples": int(keep.sum()), "value_mse": value_mse}))
    vn = VecNormalize(DummyVecEnv([lambda: gym.make(cfg.env_id)]), norm_obs=True, norm_reward=False)
    vn.obs_rms.mean, vn.obs_rms.var, vn.obs_rms.count = stats.mean, stats.var, float(len(obs))
    vn.clip_obs, vn.epsilon = stats.clip_obs, stats.epsilon
    out.mkdir(parents=True, exist_ok=True)
    save_model(model, out / "model.zip")
    save_vecnormalize(vn, out / "vecnormalize.npz")
    run = {
        "kind": "dagger" if cfg.rounds > 1 else "bc",
        "env_id": cfg.env_id,
        "algo": "ppo",
        "seed": cfg.seed,
        "normalize": {"norm_obs": True, "norm_reward": False},
        "distill": cfg.as_dict(),
        "history": history,
        "value_mse": value_mse,
    }
    if cfg.residual() is not None:  # what evaluation and --init-from read (residual_of)
        run["train_config"] = {
            "residual_scale": cfg.residual_scale,
            "residual_law": cfg.residual_law,
        }
    atomic_write_text(out / "config.json", json.dumps(run, indent=1) + "\n")
    return run


def _dataset_flown(dataset: Any, gamma: float, cfg: DistillConfig) -> Flown:
    """A Minari dataset's episodes as :class:`Flown` (its returns under ``gamma``, the
    horizon before a time limit masked as in :func:`fly_round`; for a residual student,
    the corrections on ``cfg``'s law that fly the recorded actions)."""
    residual = cfg.residual()
    law = None
    if residual is not None:
        from baselines import POLICY_REGISTRY

        law = POLICY_REGISTRY[residual[0]](gym.make(cfg.env_id))
    parts: list[list[np.ndarray]] = [[], [], [], []]
    for e in dataset.iterate_episodes():
        cut = bool(e.truncations[-1]) and not bool(e.terminations[-1])
        obs = np.asarray(e.observations[:-1], np.float32)
        act = np.asarray(e.actions, np.float32)
        if law is not None:
            act = residual_target(law.predict(obs)[0], act, residual[1])
        parts[0].append(obs)
        parts[1].append(act)
        parts[2].append(discounted_returns(np.asarray(e.rewards, float), gamma))
        parts[3].append(critic_mask(len(e.actions), cut, gamma))
    return Flown(*(np.concatenate(p) for p in parts))


def decision_cost_figures(quick: bool = False) -> list[dict[str, Any]]:
    """The bench part ``distilled``: seconds per decision of a student (the PPO agents'
    network with its normalisation, one observation), as the compiled actor
    (:class:`~training.policies.CompiledMlpPolicy`) and through SB3's ``predict`` (torch, one
    thread), and of residual agents (:class:`~training.residual.ResidualPolicy`: the
    compiled smooth law plus the compiled PPO or SAC actor's bounded correction), against
    MPPI's on the same observation, same run; target: at least 100x cheaper. The weights do
    not change the cost, so untrained networks of the same shapes stand in for trained ones."""
    import tempfile

    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from baselines.mppi import MPPI
    from seff_gym.bench.core import best_time, figure_row
    from training.policies import AgentPolicy, CompiledMlpPolicy, make_backstepping
    from training.residual import DEFAULT_LAW, DEFAULT_SCALE, ResidualPolicy
    from training.serialization import save_model, save_vecnormalize

    torch.set_num_threads(1)
    rows = []
    for env_id in ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTracking-v0"):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=0)
        vn = VecNormalize(DummyVecEnv([lambda e=env_id: gym.make(e)]), norm_reward=False)
        agents = {}
        with tempfile.TemporaryDirectory() as tmp:
            # SAC's with a one-transition replay buffer: only its actor is timed
            sac = _untrained("sac", env_id, 0, buffer_size=1)
            for algo, model in (("ppo", student_model(env_id, seed=0)), ("sac", sac)):
                save_model(model, Path(tmp) / f"{algo}.zip")
                save_vecnormalize(vn, Path(tmp) / f"{algo}_vecnormalize.npz")
                agents[algo] = AgentPolicy(
                    algo,
                    Path(tmp) / f"{algo}.zip",
                    Path(tmp) / f"{algo}_vecnormalize.npz",
                    spaces=(env.observation_space, env.action_space),
                )
        mppi = MPPI.from_env(env)
        n = 50 if quick else 500
        t_mppi = best_time(lambda m=mppi, o=obs: m.predict(o), max(5, n // 50))
        law = make_backstepping(DEFAULT_LAW, env)
        actor = CompiledMlpPolicy(agents["ppo"])
        residual = ResidualPolicy(actor, law, DEFAULT_SCALE)
        residual_sac = ResidualPolicy(CompiledMlpPolicy(agents["sac"]), law, DEFAULT_SCALE)
        for label, net, policy in (
            ("distilled policy, compiled actor", "PPO", actor),
            ("distilled policy, SB3 predict", "PPO", agents["ppo"]),
            (f"residual agent ({DEFAULT_LAW} + compiled actor)", "PPO", residual),
            (f"residual agent ({DEFAULT_LAW} + compiled actor)", "SAC", residual_sac),
        ):
            t = best_time(lambda p=policy, o=obs: p.predict(o), n)
            ratio = t_mppi / t
            rows.append(
                figure_row(
                    f"{label}, {env_id.split('/')[1]} ({net} network, 1 obs)",
                    t * 1e6,
                    "us/decision",
                    "MPPI predict",
                    t_mppi * 1e6,
                    ratio,
                    ">= 100x cheaper",
                    ratio >= 100.0,
                )
            )
    return rows


def main(argv: list[str] | None = None) -> int:
    """Distil an expert (see the module docstring)."""
    parser = argparse.ArgumentParser(prog="python -m training.distill")
    parser.add_argument("--env", required=True, choices=list(ENV_IDS), help="attitude id")
    parser.add_argument("--expert", default="mppi", help="a baselines.POLICY_REGISTRY name")
    parser.add_argument("--rounds", type=int, default=6, help="BC + DAgger rounds (1: BC)")
    parser.add_argument("--envs", type=int, default=8, help="episodes per round")
    parser.add_argument("--epochs", type=int, default=30, help="fitting epochs per round")
    parser.add_argument(
        "--value-epochs",
        type=int,
        default=0,
        help="epochs fitting the critic to the flown returns, for PPO fine-tuning (0: none)",
    )
    parser.add_argument(
        "--batch-size",
        type=int,
        default=64,
        help="minibatch of the fits (a larger one for a dataset of 1 M steps)",
    )
    parser.add_argument("--seed", type=int, default=0, help="student and mixing seed")
    parser.add_argument("--dataset", default=None, help="a Minari dataset id to start from")
    parser.add_argument(
        "--net-arch", default=None, help="hidden widths, e.g. 256,256 (default: the PPO agents')"
    )
    parser.add_argument(
        "--residual-scale",
        type=float,
        default=None,
        help="distil into a residual agent on --residual-law with this bound (training.residual)",
    )
    parser.add_argument(
        "--residual-law", default=DEFAULT_LAW, help=f"the residual's law (default {DEFAULT_LAW})"
    )
    parser.add_argument("--out", required=True, help="run folder")
    args = parser.parse_args(argv)
    try:
        widths = None
        if args.net_arch is not None:
            try:
                widths = tuple(int(w) for w in args.net_arch.split(","))
            except ValueError:
                parser.error(f"--net-arch must be comma-separated widths, got {args.net_arch!r}")
        cfg = DistillConfig(
            args.env,
            args.expert,
            args.rounds,
            args.envs,
            args.epochs,
            batch_size=args.batch_size,
            seed=args.seed,
            net_arch=widths,
            value_epochs=args.value_epochs,
            residual_scale=args.residual_scale,
            residual_law=args.residual_law,
        )
    except ValueError as exc:
        parser.error(str(exc))
    dataset = None
    if args.dataset is not None:
        import minari

        dataset = minari.load_dataset(args.dataset)
    distill(cfg, Path(args.out), dataset)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
