"""Shared-parameter agents of ``DragConstellation-v0``: one policy flies every satellite.

A fleet's satellites are alike up to their place in it, so one network, fed each
satellite's own 8 features (the PettingZoo view's observation,
:mod:`seff_gym.multiagent.constellation_v0`), commands each one: the parameter sharing of
multi-agent PPO (Gupta et al., 2017; Terry et al.'s "Revisiting parameter sharing", 2020).
Trained with SB3's PPO on :class:`FleetAgentsVecEnv`, which lays the native vector env's
``E`` fleets of ``N`` satellites out as ``E N`` rows of one SB3 ``VecEnv`` (SuperSuit's
``pettingzoo_env_to_vec_env_v1`` does the same over the ``ParallelEnv``, one fleet at a
time; the native env steps every fleet in one compiled call).

**Commands**: three levels per satellite (``action_levels=3``: low, mid and high drag, the
commands of Planet's scheme and of the minimum-time bang-bang in
:mod:`baselines.constellation`), ``Discrete(3)`` per row.

**Training reward** (per satellite; the env's own reward is the fleet's, see
:class:`~seff_gym.envs.constellation.env.ConstellationEnv`): ``-1`` per decision until
the fleet's episode ends (the minimum-time objective), plus the potential-based shaping of
Ng, Harada and Russell (1999), ``Phi(s') - Phi(s)`` with ``Phi = -T / T_d``: ``T`` is
the satellite's minimum time to rest in its slot as a double integrator against a mid-drag
fleet (half its span of acceleration, the estimate of
:func:`baselines.constellation.minimum_time_bounds`; ``T_d`` the decision period), and
``Phi = 0`` once the fleet is captured. The reward ``-1 + (T - T') / T_d`` is then zero
along a minimum-time path and negative off it: a dense signal whose one-step greedy policy
is the minimum-time one. (The discounted form ``gamma Phi(s') - Phi(s)``, which leaves
every optimal policy unchanged exactly, adds ``(1 - gamma) T / T_d``, tens per decision
early in an episode (a mean of +13 per decision under random commands).) A collision or a
re-entry costs ``collision_penalty``; a decision in safe mode (battery empty) costs 1. The
agents are scored on the env's own figures (days to capture, separation, charge), not on
this reward (:mod:`training.constellation_scoring`).

``python -m training.fleet_agents --seed 0 --steps 20000000 --out DIR`` trains (resumable:
run it again with the same ``--out`` and it goes on from the newest checkpoint), then writes
``model.zip`` and ``config.json``; :func:`ship` copies a finished run to
``training/agents/DragConstellation-v0/ppo/seed<N>/``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from numpy.typing import NDArray

from seff_gym.dynamics.mean_elements import min_time_double_integrator_array
from seff_gym.envs.constellation.config import OBS_BOUND, OBS_PER_SATELLITE
from seff_gym.envs.constellation.env import ConstellationVectorEnv
from seff_gym.envs.shell import levels_to_actions
from seff_gym.validation import positive
from training.sb3_vec_env import SharedNativeVecEnv

__all__ = [
    "ACTION_LEVELS",
    "COMMANDS",
    "FLEET_ID",
    "FleetAgentsVecEnv",
    "FleetPolicy",
    "FleetTrainConfig",
    "REWARDS",
    "main",
    "train",
]

FLEET_ID: str = "seff_gym/DragConstellation-v0"
"""The id the shared-parameter agents fly."""

ACTION_LEVELS: int = 3
"""Command levels per satellite (low, mid and high drag)."""

REWARDS: tuple[str, ...] = ("shaped", "team")
"""Training rewards of :class:`FleetAgentsVecEnv`: ``shaped`` (the module docstring's) or
``team`` (the env's own fleet reward, the same for every satellite of a fleet)."""


def time_to_go(model: Any, rows: Any) -> NDArray[np.float64]:
    """Each satellite's minimum time [s] to rest in its slot, ``(E, N)``: the double
    integrator ``e'' = u``, ``|u| <= a/2`` with ``a`` its span of phase acceleration on
    its fleet's current day (``ConstellationModel.authority_on``)."""
    half_span = 0.5 * model.authority_on(rows.step)
    return min_time_double_integrator_array(rows.phase_error, rows.drift_error, half_span)


class FleetAgentsVecEnv(SharedNativeVecEnv):
    """SB3 ``VecEnv`` whose rows are the satellites of ``n_fleets`` fleets.

    Row ``f N + k`` is satellite ``k`` of fleet ``f``: its observation is that satellite's
    8 features, its action a level in 0..2. A fleet's rows end together; the adapter then
    resets that fleet in the same call (SB3's convention: the final observations are in
    ``infos[i]['terminal_observation']``) and reports ``info['episode']`` (the row's own
    return and length) and, on every row of an ended fleet, ``info['fleet']``: whether it
    was captured and after how many days.

    Parameters
    ----------
    n_fleets : int
        Fleets stepped together (one native vector env).
    reward : str
        One of :data:`REWARDS`.
    collision_penalty : float
        Cost of a collision or a re-entry (``shaped`` only).
    env_kwargs : dict, optional
        More :class:`~seff_gym.envs.constellation.config.ConstellationConfig` fields
        (``action_levels`` is :data:`ACTION_LEVELS`).
    """

    def __init__(
        self,
        n_fleets: int,
        *,
        reward: str = "shaped",
        collision_penalty: float = 100.0,
        env_kwargs: dict[str, Any] | None = None,
    ) -> None:
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        kwargs = {**(env_kwargs or {}), "action_levels": ACTION_LEVELS}
        self.venv = ConstellationVectorEnv(
            n_fleets, autoreset_mode=AutoresetMode.DISABLED, **kwargs
        )
        self.model = self.venv.model
        self.n_fleets, self.n_agents = int(n_fleets), self.model.n
        self.reward_kind = reward
        self.collision_penalty = float(collision_penalty)
        obs_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (OBS_PER_SATELLITE,), np.float32)
        super().__init__(self.n_fleets * self.n_agents, obs_space, spaces.Discrete(ACTION_LEVELS))
        self._actions: NDArray[np.int64] | None = None
        self._phi = np.zeros((self.n_fleets, self.n_agents))
        self.returns = np.zeros(self.num_envs)
        self.lengths = np.zeros(self.num_envs, np.int64)

    def _rows_obs(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        return obs.reshape(self.num_envs, OBS_PER_SATELLITE)

    def _potential(self) -> NDArray[np.float64]:
        return -time_to_go(self.model, self.venv.rows) / self.model.config.decision_period

    def reset(self) -> NDArray[np.float32]:
        """Reset every fleet (fleet ``f`` seeded ``s + f`` after :meth:`seed` ``(s)``)."""
        seeds = [s for s in self._seeds[:: self.n_agents]]
        seed = None if all(s is None for s in seeds) else seeds
        obs, _ = self.venv.reset(seed=seed)
        self._reset_seeds()
        self._phi = self._potential()
        self.returns[:] = 0.0
        self.lengths[:] = 0
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return self._rows_obs(obs)

    def seed(self, seed: int | None = None) -> list[None]:
        """Fleet ``f`` draws from ``seed + f`` at the next :meth:`reset` (its rows share it)."""
        if seed is None:
            seed = int(np.random.default_rng().integers(0, 2**31 - 1))
        self._seeds = [int(seed) + i // self.n_agents for i in range(self.num_envs)]
        return [None] * self.num_envs

    def step_async(self, actions: NDArray[np.int64]) -> None:
        self._actions = np.asarray(actions).reshape(self.n_fleets, self.n_agents)

    def _reward(self, team, rows) -> NDArray[np.float64]:
        e, n = self.n_fleets, self.n_agents
        if self.reward_kind == "team":
            return np.repeat(team, n).reshape(e, n)
        phi = np.where(rows.captured[:, None], 0.0, self._potential())
        reward = -1.0 + phi - self._phi - rows.safe
        lost = (rows.collision | rows.reentry)[:, None]
        return reward - np.where(lost, self.collision_penalty, 0.0)

    def step_wait(self):
        if self._actions is None:
            raise ValueError("step_wait called before step_async")
        actions, self._actions = self._actions, None
        obs, team, terminated, truncated, info = self.venv.step(actions)
        rows = self.venv.rows
        reward = self._reward(team, rows)
        ended = terminated | truncated
        n = self.n_agents
        dones = np.repeat(ended, n)
        flat = reward.ravel()
        self.returns += flat
        self.lengths += 1
        obs = self._rows_obs(obs)
        infos: list[dict[str, Any]] = [
            {"TimeLimit.truncated": bool(truncated[i // n] and not terminated[i // n])}
            for i in range(self.num_envs)
        ]
        if ended.any():
            days = info["t_days"] - self.model.config.hold_seconds / 86400.0
            for f in np.flatnonzero(ended):
                fleet = {"captured": bool(info["captured"][f]), "days": float(days[f])}
                for i in range(f * n, (f + 1) * n):
                    infos[i]["terminal_observation"] = obs[i].copy()
                    infos[i]["episode"] = {
                        "r": float(self.returns[i]),
                        "l": int(self.lengths[i]),
                        "t": time.time(),
                    }
                    infos[i]["fleet"] = fleet
            self.returns[dones] = 0.0
            self.lengths[dones] = 0
            new_obs, _ = self.venv.reset(options={"reset_mask": ended})
            obs[dones] = self._rows_obs(new_obs)[dones]
        self._phi = self._potential()
        return obs, flat.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()


COMMANDS: tuple[str, ...] = ("mean", "level")
"""How :class:`FleetPolicy` turns the network's three level probabilities into a command."""


class FleetPolicy:
    """A shipped shared-parameter agent as a law of :func:`baselines.constellation.fly`:
    ``policy(obs)`` takes the centralised observation ``(8 N,)`` and returns the commands
    ``(N,)``, one batched forward pass for the whole fleet.

    ``command="mean"`` (the default, how the agents are scored) commands each satellite
    the mean of its level distribution, ``p(high) - p(low)`` in [-1, 1]: deterministic, and,
    since the drag over a decision is linear in the command, the mean effect of the
    stochastic policy PPO trained. ``command="level"`` commands the most probable level
    (-1, 0 or +1). The argmax is brittle here: near the slots the commands of all
    satellites tie up at one level, which moves no satellite relative to the others, and
    the fleet stops short of capture (:mod:`training.constellation_scoring` reports it).
    """

    def __init__(self, model_path: str | Path, command: str = "mean", device: str = "cpu") -> None:
        import torch

        from training.serialization import load_algo

        if command not in COMMANDS:
            raise ValueError(f"command must be one of {COMMANDS}, got {command!r}")
        obs_space = spaces.Box(-OBS_BOUND, OBS_BOUND, (OBS_PER_SATELLITE,), np.float32)
        self.model = load_algo(
            "ppo", model_path, spaces=(obs_space, spaces.Discrete(ACTION_LEVELS)), device=device
        )
        self.command = command
        self._torch = torch

    def probabilities(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """``(N, 3)``: each satellite's probabilities of the low, mid and high levels (the
        policy's own categorical distribution)."""
        policy = self.model.policy
        x, _ = policy.obs_to_tensor(np.asarray(obs, np.float32).reshape(-1, OBS_PER_SATELLITE))
        with self._torch.no_grad():
            return policy.get_distribution(x).distribution.probs.numpy()

    def levels(self, obs: NDArray[np.float32]) -> NDArray[np.int64]:
        """The most probable level of each satellite."""
        return self.probabilities(obs).argmax(axis=1)

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        if self.command == "mean":
            p = self.probabilities(obs)
            return (p[:, 2] - p[:, 0]).astype(np.float32)
        return levels_to_actions(self.levels(obs), ACTION_LEVELS, "levels").astype(np.float32)


@dataclass(frozen=True)
class FleetTrainConfig:
    """One shared-parameter PPO run (see the module docstring)."""

    seed: int = 0
    total_steps: int = 20_000_000
    """Satellite-decisions (rows x steps) to train for."""
    n_fleets: int = 16
    reward: str = "shaped"
    collision_penalty: float = 100.0
    gamma: float = 0.99
    gae_lambda: float = 0.95
    n_steps: int = 64
    batch_size: int = 1024
    n_epochs: int = 5
    learning_rate: float = 3e-4
    ent_coef: float = 0.0
    net_arch: tuple[int, ...] = (64, 64)
    checkpoint_every: int = 2_000_000
    env_kwargs: dict[str, Any] | None = None
    """More ConstellationConfig fields (None: the default scenario, which is scored)."""

    def __post_init__(self) -> None:
        for name in (
            "total_steps",
            "n_fleets",
            "n_steps",
            "batch_size",
            "n_epochs",
            "checkpoint_every",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if self.reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {self.reward!r}")
        if not (0.0 < self.gamma <= 1.0 and 0.0 <= self.gae_lambda <= 1.0):
            raise ValueError("gamma must be in (0, 1] and gae_lambda in [0, 1]")
        positive("learning_rate", self.learning_rate)


def _record(config: FleetTrainConfig, steps: int, history: list[dict[str, Any]]) -> dict:
    """``config.json`` of a run: what :class:`~training.artifacts.ShippedAgent` reads
    (``resolved.env_kwargs``, ``resolved.normalize``) and this run's settings."""
    return {
        "algo": "ppo",
        "env_id": FLEET_ID,
        "seed": config.seed,
        "shared_policy": dataclasses.asdict(config),
        "resolved": {
            "env_kwargs": {**(config.env_kwargs or {}), "action_levels": ACTION_LEVELS},
            "normalize": False,
        },
        "timesteps": steps,
        "history": history,
    }


def train(config: FleetTrainConfig, out: str | Path, *, log: bool = True) -> Path:
    """Train (or go on training) into ``out``; returns ``out / 'model.zip'``.

    A checkpoint ``checkpoints/ppo_<steps>_steps.zip`` (and the history so far in
    ``config.json``) is written every ``checkpoint_every`` decisions, atomically; a run
    killed at any point restarts from the newest one."""
    import torch
    from stable_baselines3 import PPO

    from seff_gym.io import atomic_write_text
    from training.artifacts import latest_checkpoint
    from training.serialization import load_algo, save_model

    torch.set_num_threads(1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    venv = FleetAgentsVecEnv(
        config.n_fleets,
        reward=config.reward,
        collision_penalty=config.collision_penalty,
        env_kwargs=config.env_kwargs,
    )
    venv.seed(config.seed)
    hyper = dict(
        gamma=config.gamma,
        gae_lambda=config.gae_lambda,
        n_steps=config.n_steps,
        batch_size=config.batch_size,
        n_epochs=config.n_epochs,
        learning_rate=config.learning_rate,
        ent_coef=config.ent_coef,
    )
    ckpt = latest_checkpoint(out)
    history: list[dict[str, Any]] = []
    if ckpt is not None:
        model = load_algo(
            "ppo",
            ckpt,
            spaces=(venv.observation_space, venv.action_space),
            env=venv,
            settings={"learning_rate": config.learning_rate, "clip_range": 0.2},
        )
        if (out / "config.json").is_file():
            history = json.loads((out / "config.json").read_text())["history"]
    else:
        model = PPO(
            "MlpPolicy",
            venv,
            seed=config.seed,
            device="cpu",
            policy_kwargs={"net_arch": list(config.net_arch)},
            **hyper,
        )
    t0 = time.perf_counter()
    while model.num_timesteps < config.total_steps:
        chunk = min(config.checkpoint_every, config.total_steps - model.num_timesteps)
        ends: list[dict[str, Any]] = []

        def _collect(local: dict, _g: Any, ends: list = ends) -> bool:
            for info in local["infos"][:: venv.n_agents]:
                if "fleet" in info:
                    ends.append(info["fleet"])
            return True

        model.learn(chunk, callback=_collect, reset_num_timesteps=False, progress_bar=False)
        captured = [e["days"] for e in ends if e["captured"]]
        entry = {
            "timesteps": int(model.num_timesteps),
            "episodes": len(ends),
            "captured": len(captured),
            "mean_days": float(np.mean(captured)) if captured else None,
            "wall_s": round(time.perf_counter() - t0, 1),
        }
        history.append(entry)
        save_model(model, out / "checkpoints" / f"ppo_{model.num_timesteps}_steps.zip")
        atomic_write_text(
            out / "config.json", json.dumps(_record(config, model.num_timesteps, history), indent=1)
        )
        if log:
            print(json.dumps(entry), flush=True)
    save_model(model, out / "model.zip")
    atomic_write_text(
        out / "config.json", json.dumps(_record(config, model.num_timesteps, history), indent=1)
    )
    venv.close()
    return out / "model.zip"


def main(argv: list[str] | None = None) -> int:
    """``python -m training.fleet_agents --seed S --steps N --out DIR``."""
    parser = argparse.ArgumentParser(prog="python -m training.fleet_agents", description=__doc__)
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument("--steps", type=int, default=20_000_000, help="satellite-decisions")
    parser.add_argument("--fleets", type=int, default=16, help="fleets stepped together")
    parser.add_argument("--reward", choices=REWARDS, default="shaped", help="training reward")
    parser.add_argument("--out", required=True, help="run folder (resumed if it holds one)")
    args = parser.parse_args(argv)
    config = FleetTrainConfig(
        seed=args.seed, total_steps=args.steps, n_fleets=args.fleets, reward=args.reward
    )
    print(train(config, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
