"""Training callbacks: evaluation on fixed episodes and atomic, resumable checkpoints.

Both trigger on the global step count ``model.num_timesteps`` (not on callback calls), so
their schedule is the same for any number of training envs and survives a resume.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecEnv, sync_envs_normalization

from seff_gym.io import atomic_write_bytes
from training.artifacts import companion_paths
from training.serialization import save_model, save_replay_buffer, save_vecnormalize

__all__ = ["FixedEpisodeEvalCallback", "AtomicCheckpointCallback"]


class FixedEpisodeEvalCallback(EvalCallback):
    """``EvalCallback`` that scores the same episodes every time and writes atomically.

    Before every evaluation the eval env is re-seeded with ``eval_seed``, so each point of
    the learning curve is measured on the same ``n_eval_episodes`` episodes (same
    references, same initial states); the policy is deterministic. ``evaluations.npz``
    (keys ``timesteps``, ``results``, ``ep_lengths`` as in SB3) and the best model with
    its VecNormalize statistics are written atomically into ``log_dir``. ``mean_reward``
    is logged to TensorBoard as ``eval/mean_reward``.

    Parameters
    ----------
    eval_env : VecEnv
        Evaluation env, wrapped like the training env (``VecNormalize(training=False,
        norm_reward=False)`` when the training env is normalised).
    log_dir : Path
        Run folder.
    eval_freq : int
        Evaluate whenever ``num_timesteps`` has advanced by this many env steps.
    n_eval_episodes : int
        Episodes per evaluation.
    eval_seed : int
        Seed of the first evaluation episode.
    history : dict, optional
        Earlier ``evaluations.npz`` contents to continue (on resume).
    """

    def __init__(
        self,
        eval_env: VecEnv,
        log_dir: str | Path,
        eval_freq: int,
        n_eval_episodes: int,
        eval_seed: int,
        history: dict[str, np.ndarray] | None = None,
        verbose: int = 0,
    ) -> None:
        super().__init__(
            eval_env,
            n_eval_episodes=n_eval_episodes,
            eval_freq=eval_freq,
            log_path=None,
            best_model_save_path=None,
            deterministic=True,
            verbose=verbose,
            warn=False,
        )
        self.log_dir = Path(log_dir)
        self.eval_seed = int(eval_seed)
        self._next_eval = 0
        if history is not None and len(history.get("timesteps", [])):
            self.evaluations_timesteps = [int(x) for x in history["timesteps"]]
            self.evaluations_results = [list(map(float, r)) for r in history["results"]]
            self.evaluations_length = [list(map(int, r)) for r in history["ep_lengths"]]
            self.best_mean_reward = float(np.max(np.mean(history["results"], axis=1)))

    def _init_callback(self) -> None:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        last = self.evaluations_timesteps[-1] if self.evaluations_timesteps else 0
        # First multiple of eval_freq after both the last evaluation and the current step
        # count (fresh run: eval_freq; resumed run: the next one due).
        self._next_eval = (max(last, self.model.num_timesteps) // self.eval_freq + 1) * (
            self.eval_freq
        )

    def evaluate_now(self) -> float:
        """Run one evaluation, record it, save the best model; return the mean return."""
        if self.model.get_vec_normalize_env() is not None:
            sync_envs_normalization(self.training_env, self.eval_env)
        self.eval_env.seed(self.eval_seed)
        rewards, lengths = evaluate_policy(
            self.model,
            self.eval_env,
            n_eval_episodes=self.n_eval_episodes,
            deterministic=True,
            return_episode_rewards=True,
            warn=False,
        )
        self.evaluations_timesteps.append(int(self.model.num_timesteps))
        self.evaluations_results.append([float(r) for r in rewards])
        self.evaluations_length.append([int(n) for n in lengths])
        buf = io.BytesIO()
        np.savez(
            buf,
            timesteps=np.asarray(self.evaluations_timesteps, dtype=np.int64),
            results=np.asarray(self.evaluations_results, dtype=np.float64),
            ep_lengths=np.asarray(self.evaluations_length, dtype=np.int64),
        )
        atomic_write_bytes(self.log_dir / "evaluations.npz", buf.getvalue())
        mean = float(np.mean(rewards))
        self.last_mean_reward = mean
        self.logger.record("eval/mean_reward", mean)
        self.logger.record("eval/mean_ep_length", float(np.mean(lengths)))
        if self.verbose:
            print(f"eval at {self.model.num_timesteps} steps: mean return {mean:.2f}")
        if mean > self.best_mean_reward:
            self.best_mean_reward = mean
            path = self.log_dir / "best_model.zip"
            save_model(self.model, path)
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                save_vecnormalize(vn, companion_paths(path)[0])
        return mean

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.model.num_timesteps >= self._next_eval:
            self.evaluate_now()
            self._next_eval = (self.model.num_timesteps // self.eval_freq + 1) * self.eval_freq
        return True


class AtomicCheckpointCallback(BaseCallback):
    """Periodic checkpoints ``<algo>_<steps>_steps.zip`` with their companions, atomically.

    Every ``save_freq`` env steps writes the model, the VecNormalize statistics
    (``..._vecnormalize.npz``) and, for off-policy algorithms when
    ``save_replay_buffer``, the replay buffer (``..._replay_buffer.npz``; only the newest
    is kept, it is large). Only the ``keep`` newest checkpoints are kept (0: all).
    """

    def __init__(
        self,
        save_freq: int,
        save_dir: str | Path,
        name_prefix: str,
        save_replay_buffer: bool = False,
        keep: int = 3,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        self.save_freq = int(save_freq)
        self.save_dir = Path(save_dir)
        self.name_prefix = name_prefix
        self.save_replay_buffer = bool(save_replay_buffer)
        self.keep = int(keep)
        self._next = 0

    def _init_callback(self) -> None:
        self.save_dir.mkdir(parents=True, exist_ok=True)
        self._next = (self.model.num_timesteps // self.save_freq + 1) * self.save_freq

    def checkpoint_path(self, steps: int) -> Path:
        """Path of the checkpoint taken at ``steps``."""
        return self.save_dir / f"{self.name_prefix}_{int(steps)}_steps.zip"

    def save_now(self, replay_buffer: bool | None = None) -> Path:
        """Write a checkpoint at the current step count and prune old ones.

        ``replay_buffer``: also write the replay buffer (None: as ``save_replay_buffer``).
        """
        with_buffer = self.save_replay_buffer if replay_buffer is None else replay_buffer
        path = self.checkpoint_path(self.model.num_timesteps)
        vn_path, rb_path = companion_paths(path)
        vn = self.model.get_vec_normalize_env()
        if vn is not None:
            save_vecnormalize(vn, vn_path)
        if with_buffer and getattr(self.model, "replay_buffer", None) is not None:
            save_replay_buffer(self.model, rb_path)
            for old in self.save_dir.glob(f"{self.name_prefix}_*_replay_buffer.npz"):
                if old != rb_path:
                    old.unlink(missing_ok=True)
        save_model(self.model, path)  # last: a checkpoint zip implies its companions
        if self.verbose:
            print(f"checkpoint: {path}")
        self._prune()
        return path

    def _prune(self) -> None:
        if self.keep <= 0:
            return
        ckpts = sorted(
            self.save_dir.glob(f"{self.name_prefix}_*_steps.zip"),
            key=lambda p: int(p.name.rsplit("_", 2)[-2]),
        )
        for old in ckpts[: -self.keep]:
            for p in (old, *companion_paths(old)):
                p.unlink(missing_ok=True)

    def _on_step(self) -> bool:
        if self.model.num_timesteps >= self._next:
            self.save_now()
            self._next = (self.model.num_timesteps // self.save_freq + 1) * self.save_freq
        return True
