"""The fixed evaluation episodes and the recorded rollout of one policy over them.

:func:`episode_specs` fixes the episode set (the paper's case, then seeded random
references and initial attitudes); :func:`make_envs` builds one unwrapped env per
episode; :func:`run_episodes` runs a policy on all of them in lock-step and records each
trajectory from ``info`` as a :class:`Trajectory` (SI units).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["EpisodeSpec", "Trajectory", "episode_specs", "make_envs", "run_episodes"]

_INFO_KEYS: tuple[str, ...] = ("t", "S_eff", "S_d", "e_e", "e_s", "sun_projection", "mode")
"""``info`` entries recorded at every sample (reset included)."""


@dataclass(frozen=True)
class EpisodeSpec:
    """One evaluation episode: reset seed and options, and whether it is the paper's case."""

    index: int
    seed: int
    options: dict[str, Any]
    paper_case: bool


@dataclass
class Trajectory:
    """A recorded episode (SI units), ``n + 1`` samples for ``n`` actions.

    ``torque[k]`` is the torque held on ``[t[k], t[k+1])``; its last row repeats the last
    applied torque (zero-order hold) so that every array has ``n + 1`` rows.
    """

    t: np.ndarray
    S_eff: np.ndarray
    S_d: np.ndarray
    e_e: np.ndarray
    e_s: np.ndarray
    sun_projection: np.ndarray
    torque: np.ndarray
    mode: np.ndarray
    saturated: np.ndarray
    reward: np.ndarray
    tumbled: bool


def episode_specs(episodes: int, seed: int, reference: str = "random") -> list[EpisodeSpec]:
    """The fixed episode set: the paper's case, then ``episodes`` seeded random ones.

    Raises
    ------
    ValueError
        If ``episodes`` or ``seed`` is not a non-negative integer (Gymnasium's seeds).
    """
    if isinstance(episodes, bool) or int(episodes) != episodes or episodes < 0:
        raise ValueError(f"episodes must be a non-negative integer, got {episodes!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    specs = [EpisodeSpec(0, int(seed), {"initial_state": "paper", "reference": "paper"}, True)]
    random_options = {"initial_state": "random", "reference": reference}
    for i in range(1, int(episodes) + 1):
        specs.append(EpisodeSpec(i, int(seed) + i, dict(random_options), False))
    return specs


def make_envs(env_id: str, n: int, env_kwargs: dict[str, Any]) -> list[Any]:
    """``n`` unwrapped envs ``gym.make(env_id, **env_kwargs)`` (one per episode)."""
    import gymnasium as gym

    import seff_gym  # noqa: F401  (registers the ids)

    return [gym.make(env_id, **env_kwargs).unwrapped for _ in range(n)]


class _Recorder:
    """Accumulates one episode's ``info`` samples, torques and rewards."""

    def __init__(self, info: dict[str, Any]) -> None:
        self.samples: dict[str, list[Any]] = {k: [info[k]] for k in _INFO_KEYS}
        self.torque: list[np.ndarray] = []
        self.saturated: list[int] = []
        self.reward: list[float] = []
        self.tumbled = False

    def add(self, reward: float, info: dict[str, Any]) -> None:
        for k in _INFO_KEYS:
            self.samples[k].append(info[k])
        self.torque.append(np.asarray(info["torque"], dtype=np.float64))
        self.saturated.append(int(info["saturated"]))
        self.reward.append(float(reward))
        self.tumbled = bool(info["tumbled"])

    def trajectory(self) -> Trajectory:
        tau = np.array(self.torque).reshape(-1, 3)
        tau = np.vstack([tau, tau[-1:]]) if len(tau) else np.zeros((1, 3))
        s = {k: np.asarray(v, dtype=np.float64) for k, v in self.samples.items()}
        return Trajectory(
            t=s["t"],
            S_eff=s["S_eff"],
            S_d=s["S_d"],
            e_e=s["e_e"],
            e_s=s["e_s"],
            sun_projection=s["sun_projection"],
            torque=tau,
            mode=np.asarray(self.samples["mode"], dtype=np.int64),
            saturated=np.asarray(self.saturated, dtype=np.int64),
            reward=np.asarray(self.reward, dtype=np.float64),
            tumbled=self.tumbled,
        )


def run_episodes(policy: Any, envs: list[Any], specs: list[EpisodeSpec]) -> list[Trajectory]:
    """Run ``policy`` on one env per episode, all in lock-step (one batched predict per step).

    ``policy`` has SB3's ``predict(obs, state, episode_start, deterministic)``. Episodes
    that end early (tumbling) keep their last observation in the batch; their actions are
    ignored.

    Raises
    ------
    ValueError
        If there is not one env per spec.
    """
    if len(envs) != len(specs):
        raise ValueError(f"need one env per episode spec, got {len(envs)} for {len(specs)}")
    if hasattr(policy, "reset"):
        policy.reset()
    n = len(envs)
    obs, recorders = [], []
    for env, spec in zip(envs, specs, strict=True):
        o, info = env.reset(seed=spec.seed, options=dict(spec.options))
        obs.append(o)
        recorders.append(_Recorder(info))
    obs_b = np.stack(obs)
    done = np.zeros(n, dtype=bool)
    episode_start = np.ones(n, dtype=bool)
    state = None
    while not done.all():
        actions, state = policy.predict(
            obs_b, state=state, episode_start=episode_start, deterministic=True
        )
        actions = np.asarray(actions, dtype=np.float32).reshape(n, 3)
        episode_start = np.zeros(n, dtype=bool)
        for i in np.flatnonzero(~done):
            o, r, term, trunc, info = envs[i].step(actions[i])
            obs_b[i] = o
            recorders[i].add(r, info)
            done[i] = bool(term or trunc)
    return [rec.trajectory() for rec in recorders]
