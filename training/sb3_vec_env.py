"""Stable-Baselines3 ``VecEnv`` over a native batched env
(:class:`~seff_gym.envs.shell.ModelVectorEnv`: :class:`~seff_gym.envs.SeffVectorEnv`, the
formation env's :class:`~seff_gym.envs.formation.vector.FormationVectorEnv`, any other).

SB3 does not accept a Gymnasium ``VectorEnv``: it has its own ``VecEnv`` interface with
another end-of-episode convention. :class:`SeffSb3VecEnv` translates:

* ``step_wait`` returns ``(obs, rewards, dones, infos)`` with ``dones = terminated |
  truncated``, ``rewards`` float32 (as ``DummyVecEnv``'s buffer) and ``infos`` a list of one
  dict per sub-env with the single env's keys plus ``'TimeLimit.truncated'``
  (``truncated and not terminated``);
* **same-step autoreset**: a sub-env that ended is reset right after the step
  (``reset(options={'reset_mask': dones})`` of the native env, which clears its
  NEXT_STEP autoreset flag), its returned observation is the new episode's first, and the
  final one is in ``infos[i]['terminal_observation']``; the reset's info goes to
  ``reset_infos[i]``;
* seeding as SB3: ``seed(s)`` makes sub-env ``i`` draw from ``s + i`` at the next
  ``reset()``, ``set_options`` passes reset options once.

Sub-env ``i`` is the native env's sub-env ``i``, which draws exactly what a
:class:`~seff_gym.envs.SeffEnv` seeded ``s + i`` draws, so the trajectories are those of a
``DummyVecEnv`` of ``gym.make(env_id)`` envs under ``make_vec_env(..., seed=s)``, bit for
bit (``tests/training/test_sb3_vec_env.py``). The adapter also does what ``make_vec_env``'s
``Monitor`` wrappers do: ``info['episode'] = {'r', 'l', 't'}`` at each episode's end (the
return summed in float64 as ``Monitor`` does) and, with ``monitor_file``, SB3's monitor
CSV; so it replaces ``make_vec_env(...)`` without an extra ``VecEnvWrapper`` layer (which
would break ``sync_envs_normalization`` against an eval env built by ``make_vec_env``).

All sub-envs share one native env, so ``get_attr``/``env_method`` read the shared
object (one value per requested index) and ``set_attr`` applies to all sub-envs only.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import gymnasium as gym
import numba
import numpy as np
from gymnasium.envs.registration import load_env_creator
from gymnasium.vector import AutoresetMode
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from seff_gym.envs.shell import ModelVectorEnv

__all__ = ["SeffSb3VecEnv", "SharedNativeVecEnv", "make_sb3_vec_env"]


class SharedNativeVecEnv(VecEnv):
    """An SB3 ``VecEnv`` whose rows all live in one native env, :attr:`venv`: what SB3 asks
    of the rows' attributes and methods reaches that shared object. Subclasses set
    ``self.venv`` and implement the reset and the steps."""

    venv: Any

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The shared native env's attribute, once per requested index."""
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the shared native env (all sub-envs at once).

        Raises
        ------
        ValueError
            If ``indices`` selects a strict subset (the sub-envs share one object).
        """
        idx = sorted({int(i) % self.num_envs for i in self._get_indices(indices)})
        if idx != list(range(self.num_envs)):
            raise ValueError(
                f"set_attr({attr_name!r}): the sub-envs share one native env, so indices "
                "must select all of them"
            )
        setattr(self.venv, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call the shared native env's method once; its result once per requested index."""
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """No Gymnasium wrapper is involved (the adapter keeps the episode statistics)."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[NDArray[np.uint8] | None]:
        """The native env does not render: one None per sub-env."""
        return [None for _ in range(self.num_envs)]


class SeffSb3VecEnv(SharedNativeVecEnv):
    """SB3 ``VecEnv`` adapter over one native batched env (see the module docstring).

    Parameters
    ----------
    venv : ModelVectorEnv
        The native batched env (not reset yet, or reset: the adapter resets it at
        ``reset()``), in autoreset mode ``NEXT_STEP`` or ``DISABLED`` (the adapter resets
        ended sub-envs itself, with ``reset_mask``).
    env_info : bool
        Put the single env's info keys (``S_eff``, ``e_e``, ``torque``, ...) in every
        step's infos, as ``DummyVecEnv`` over ``SeffEnv`` does (default). False keeps only
        SB3's keys (``'TimeLimit.truncated'``, ``'terminal_observation'``), which is
        cheaper when nothing reads the others.
    monitor_file : str or Path, optional
        Write SB3's monitor CSV (one row per finished episode, all sub-envs) there; a name
        not ending in ``monitor.csv`` gets that suffix (SB3's ``ResultsWriter``).
    append_monitor : bool
        Continue an existing monitor file (a resumed run) instead of starting it afresh.
    num_threads : int, optional
        Numba threads for the batched kernel during this adapter's calls (restored
        after each); None: numba's current setting. From 32 sub-envs the kernel runs in
        parallel, and on a loaded machine its threads wait on each other: 64 envs on a
        2-core machine shared by other jobs stepped at ~15 k env-steps/s with 2 threads
        and ~350 k with 1 (measured here, best of 3).
    """

    def __init__(
        self,
        venv: ModelVectorEnv,
        *,
        env_info: bool = True,
        monitor_file: str | Path | None = None,
        num_threads: int | None = None,
        append_monitor: bool = False,
    ) -> None:
        if not isinstance(venv, ModelVectorEnv):
            raise ValueError(f"venv must be a ModelVectorEnv, got {type(venv).__name__}")
        if venv.autoreset_mode == AutoresetMode.SAME_STEP:
            raise ValueError(
                "venv.autoreset_mode must be NEXT_STEP or DISABLED (the adapter resets "
                "ended sub-envs itself), got SAME_STEP"
            )
        if num_threads is not None:
            limit = numba.config.NUMBA_NUM_THREADS
            if (
                isinstance(num_threads, bool)
                or int(num_threads) != num_threads
                or not (1 <= num_threads <= limit)
            ):
                raise ValueError(
                    f"num_threads must be an integer in [1, {limit}] or None, got {num_threads!r}"
                )
        self.num_threads = None if num_threads is None else int(num_threads)
        self.venv = venv
        self.env_info = bool(env_info)
        self._actions: NDArray[np.float32] | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.t_start = time.time()
        self.episode_returns = np.zeros(self.num_envs)
        self.episode_lengths = np.zeros(self.num_envs, np.int64)
        self.results_writer = None
        if monitor_file is not None:
            from stable_baselines3.common.monitor import ResultsWriter

            self.results_writer = ResultsWriter(
                str(monitor_file),
                header={"t_start": self.t_start, "env_id": "SeffVectorEnv"},
                override_existing=not append_monitor,
            )

    # ------------------------------------------------------------------ helpers
    def _split_info(self, info: dict[str, Any]) -> list[dict[str, Any]]:
        n = self.num_envs
        if not self.env_info:
            return [{} for _ in range(n)]
        # the vector env's info holds the single env's keys (and their '_key' masks), in
        # its order; rows of its fresh arrays are the single env's numpy scalars
        keys = [k for k in info if not k.startswith("_")]
        cols = [list(info[k]) for k in keys]
        return [dict(zip(keys, row, strict=True)) for row in zip(*cols, strict=True)]

    @contextmanager
    def _threads(self) -> Iterator[None]:
        """Run the kernel on :attr:`num_threads` numba threads, then restore both numba's
        and torch's thread counts.

        Numba's ``omp`` threading layer and torch's CPU build share one OpenMP runtime, so
        ``numba.set_num_threads(n)`` also sets torch's intra-op thread count
        (``torch.get_num_threads()`` follows ``omp_get_max_threads()``). Restoring only
        numba's count silently moved a one-thread training process to numba's default
        (all cores); see :mod:`training.threads`.
        """
        torch = sys.modules.get("torch")
        torch_threads = None if torch is None else torch.get_num_threads()  # before numba's
        previous = numba.get_num_threads()  # may start numba's pool: see training.threads
        change = self.num_threads is not None and previous != self.num_threads
        if change:
            numba.set_num_threads(self.num_threads)
        try:
            yield
        finally:
            if change:
                numba.set_num_threads(previous)
            if torch_threads is not None and torch.get_num_threads() != torch_threads:
                torch.set_num_threads(torch_threads)

    # ------------------------------------------------------------------ VecEnv API
    def reset(self) -> NDArray[np.float32]:
        """Reset every sub-env with the pending seeds and options (then forget them)."""
        with self._threads():
            return self._reset()

    def _reset(self) -> NDArray[np.float32]:
        seeds = list(self._seeds)
        options = list(self._options)
        n = self.num_envs
        seed_arg: list[int | None] | None = None if all(s is None for s in seeds) else seeds
        if all(o == options[0] for o in options):
            obs, info = self.venv.reset(seed=seed_arg, options=dict(options[0]) or None)
            infos = self._split_info(info)
        else:  # per-env options: one masked reset per sub-env
            obs = np.empty((n, *self.observation_space.shape), np.float32)
            infos = [{} for _ in range(n)]
            for i in range(n):
                mask = np.zeros(n, bool)
                mask[i] = True
                o, info = self.venv.reset(seed=seed_arg, options={**options[i], "reset_mask": mask})
                obs[i] = o[i]
                infos[i] = self._split_info(info)[i]
        self.reset_infos = infos
        self.episode_returns[:] = 0.0
        self.episode_lengths[:] = 0
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: NDArray[np.float32]) -> None:
        """Store the actions ``(num_envs, 3)`` for :meth:`step_wait`."""
        self._actions = np.asarray(actions)

    def step_wait(
        self,
    ) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_], list[dict[str, Any]]]:
        """Step all sub-envs, reset those that ended in the same call (SB3 convention)."""
        if self._actions is None:
            raise ValueError("step_wait called before step_async")
        actions = self._actions
        self._actions = None
        with self._threads():
            return self._step(actions)

    def _step(
        self, actions: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_], list[dict[str, Any]]]:
        obs, rewards, terminated, truncated, info = self.venv.step(actions)
        dones = terminated | truncated
        infos = self._split_info(info)
        time_limit = (truncated & ~terminated).tolist()
        for i in range(self.num_envs):
            infos[i]["TimeLimit.truncated"] = time_limit[i]
        self.episode_returns += rewards
        self.episode_lengths += 1
        if dones.any():
            ended = np.flatnonzero(dones)
            elapsed = round(time.time() - self.t_start, 6)
            for i in ended:
                infos[i]["terminal_observation"] = obs[i].copy()
                episode = {
                    "r": round(float(self.episode_returns[i]), 6),
                    "l": int(self.episode_lengths[i]),
                    "t": elapsed,
                }
                infos[i]["episode"] = episode
                if self.results_writer is not None:
                    self.results_writer.write_row(episode)
            self.episode_returns[ended] = 0.0
            self.episode_lengths[ended] = 0
            new_obs, reset_info = self.venv.reset(options={"reset_mask": dones})
            obs[ended] = new_obs[ended]
            reset_infos = self._split_info(reset_info)
            for i in ended:
                self.reset_infos[i] = reset_infos[i]
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        """Close the native env and the monitor file."""
        self.venv.close()
        if self.results_writer is not None:
            self.results_writer.close()
            self.results_writer = None


def make_sb3_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
    monitor_dir: str | Path | None = None,
    *,
    env_info: bool = True,
    num_threads: int | None = 1,
    append_monitor: bool = False,
) -> SeffSb3VecEnv:
    """The adapter over a native env built for a registered id, seeded and monitored.

    The equivalent of ``make_vec_env(env_id, n_envs, seed=seed, env_kwargs=env_kwargs,
    monitor_dir=monitor_dir, vec_env_cls=DummyVecEnv)``: the id's own kwargs and
    ``max_episode_steps`` (or ``env_kwargs['max_episode_steps']``), sub-env ``i`` seeded
    ``seed + i`` at the first reset, the kernel on ``num_threads`` numba threads (1, as
    training's one torch thread, robust on a shared machine; None: numba's setting),
    episode statistics in the infos (and one
    ``vec.monitor.csv`` in ``monitor_dir`` when given, read by SB3's ``load_results``).

    Raises
    ------
    ValueError
        Unknown id, an id without the native vector entry point, or bad ``env_kwargs``.
    """
    import seff_gym.envs  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        raise ValueError(f"unknown env id {env_id!r}")
    spec = gym.registry[env_id]
    entry = spec.vector_entry_point
    native_cls = None
    if entry is not None:
        native_cls = load_env_creator(entry) if isinstance(entry, str) else entry
    if not (isinstance(native_cls, type) and issubclass(native_cls, ModelVectorEnv)):
        raise ValueError(f"{env_id!r} has no native (seff-gym) vector entry point")
    kwargs = {**(spec.kwargs or {}), **(env_kwargs or {})}
    max_steps = kwargs.pop("max_episode_steps", spec.max_episode_steps)
    native = native_cls(int(n_envs), max_episode_steps=max_steps, **kwargs)
    filename = None if monitor_dir is None else Path(monitor_dir) / "vec.monitor.csv"
    venv = SeffSb3VecEnv(
        native,
        env_info=env_info,
        monitor_file=filename,
        num_threads=num_threads,
        append_monitor=append_monitor,
    )
    if seed is not None:
        venv.seed(int(seed))
    return venv
