"""How long PPO takes, from scratch, to match the paper's law's return (a training log).

``python -m training.time_to_law`` trains PPO (``training/hyperparams/ppo.yml``, the
native batched env through :class:`~training.sb3_vec_env.SeffSb3VecEnv`) and every
``--eval-freq`` steps scores the deterministic policy on two fixed targets, against the
paper's backstepping law (:mod:`baselines.backstepping`, model-based) on the same
episodes:

* **paper case**: the paper's reference from the paper's initial state;
* **eval set**: ``--eval-episodes`` episodes drawn as in training (the section's env
  kwargs), seeded ``seed + EVAL_SEED_OFFSET + k``, as ``seff-gym train``'s evaluations.

Each line of the log gives the wall time, the env steps and both returns; the first time
the policy's return reaches the law's is reported per target, in wall seconds of
training (evaluation time excluded) and including evaluations. Training stops when both
are reached, or at ``--timesteps`` or ``--max-seconds``. Episodes of both targets run
batched in one :class:`~seff_gym.envs.SeffVectorEnv` each.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from training.options import env_options, parse_key_value

__all__ = ["episode_returns", "law_returns", "main"]


def _targets(env_id: str, env_kwargs: dict[str, Any], seed: int, n_eval: int) -> dict[str, Any]:
    """Native vector envs and their reset arguments for the two targets."""
    import gymnasium as gym

    from seff_gym.envs import SeffVectorEnv
    from training.train import EVAL_SEED_OFFSET

    spec = gym.registry[env_id]
    kw = {**(spec.kwargs or {}), **env_kwargs}
    steps = kw.pop("max_episode_steps", spec.max_episode_steps)
    paper = SeffVectorEnv(1, max_episode_steps=steps, **kw)
    evals = SeffVectorEnv(n_eval, max_episode_steps=steps, **kw)
    first = seed + EVAL_SEED_OFFSET
    return {
        "paper case": (
            paper,
            {"seed": [first], "options": {"reference": "paper", "initial_state": "paper"}},
        ),
        "eval set": (evals, {"seed": [first + k for k in range(n_eval)]}),
    }


def episode_returns(venv: Any, reset: dict[str, Any], act: Any) -> NDArray[np.float64]:
    """Return of one episode per sub-env of ``venv`` under ``act(obs) -> actions``.

    Every sub-env runs until its first termination or truncation (NEXT_STEP autoreset:
    the steps after that are not counted).
    """
    obs, _ = venv.reset(**reset)
    total = np.zeros(venv.num_envs)
    alive = np.ones(venv.num_envs, bool)
    while alive.any():
        obs, reward, term, trunc, _ = venv.step(act(obs))
        total += np.where(alive, reward, 0.0)
        alive &= ~(term | trunc)
    return total


def law_returns(env_id: str, venv: Any, reset: dict[str, Any]) -> NDArray[np.float64]:
    """The backstepping law's returns on ``venv``'s episodes (tracking or Sun law)."""
    from baselines.backstepping import BacksteppingSunTracking, BacksteppingTracking

    cls = BacksteppingSunTracking if venv.config.sun_pointing else BacksteppingTracking
    law = cls.from_config(venv.config)
    return episode_returns(venv, reset, lambda o: law.predict(o)[0])


def main(argv: list[str] | None = None) -> int:
    """Entry point (see the module docstring); prints the log, optionally writes JSON."""
    p = argparse.ArgumentParser(
        prog="python -m training.time_to_law",
        description=__doc__.splitlines()[0],
        parents=[env_options(eval_episodes=5)],
    )
    p.add_argument("--seed", type=int, default=0, help="training and evaluation seed")
    p.add_argument("--timesteps", type=int, default=2_000_000, help="PPO budget [env steps]")
    p.add_argument(
        "--max-seconds", type=float, default=600.0, help="wall-clock budget [s] (default 600)"
    )
    p.add_argument("--eval-freq", type=int, default=20_000, help="env steps between evaluations")
    p.add_argument(
        "--hyperparams",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="hyperparameter overrides of ppo.yml, e.g. learning_rate=1e-4",
    )
    p.add_argument("--json", metavar="FILE", help="also write the log as JSON")
    args = p.parse_args(argv)
    if args.eval_freq < 1 or args.eval_episodes < 1 or args.max_seconds <= 0:
        raise ValueError("--eval-freq, --eval-episodes and --max-seconds must be positive")

    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    from training.train import TrainConfig, make_env, resolve_section

    hp = dict(parse_key_value(t) for t in args.hyperparams)
    config = TrainConfig(
        algo="ppo", env_id=args.env_id, seed=args.seed, n_envs=args.n_envs, hyperparams=hp
    )
    config.validate()
    section = resolve_section(config)
    targets = _targets(args.env_id, section.env_kwargs, args.seed, args.eval_episodes)
    law = {name: float(law_returns(args.env_id, v, r).mean()) for name, (v, r) in targets.items()}
    print(
        f"paper's law: paper case {law['paper case']:.2f}, eval set {law['eval set']:.2f} "
        f"(mean of {args.eval_episodes})"
    )

    from training.threads import set_torch_threads

    set_torch_threads(1)
    set_random_seed(args.seed)
    venv = make_env(
        args.env_id, section.n_envs, args.seed, section.env_kwargs, vec_env=args.vec_env
    )
    if section.normalize is not None:
        venv = VecNormalize(venv, **section.normalize)
    model = PPO(section.policy, venv, seed=args.seed, device="cpu", **section.algo_kwargs)
    log: list[dict[str, Any]] = []
    reached: dict[str, dict[str, float]] = {}

    class Log(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next_eval = 0
            self.t0 = time.perf_counter()
            self.eval_seconds = 0.0

        def _on_step(self) -> bool:
            wall = time.perf_counter() - self.t0
            if self.num_timesteps >= self.next_eval:
                self.next_eval += args.eval_freq
                t = time.perf_counter()
                vn = model.get_vec_normalize_env()

                def act(obs: NDArray[np.float32]) -> NDArray[np.float32]:
                    o = vn.normalize_obs(obs) if vn is not None else obs
                    return model.predict(o, deterministic=True)[0]

                row = {
                    "steps": int(self.num_timesteps),
                    "wall_s": round(wall, 2),
                    "train_s": round(wall - self.eval_seconds, 2),
                }
                for name, (v, r) in targets.items():
                    row[name] = float(episode_returns(v, r, act).mean())
                    if name not in reached and row[name] >= law[name]:
                        reached[name] = {k: row[k] for k in ("steps", "wall_s", "train_s")}
                self.eval_seconds += time.perf_counter() - t
                log.append(row)
                print(
                    f"{row['wall_s']:8.1f} s  {row['steps']:9d} steps  paper case "
                    f"{row['paper case']:7.2f}  eval set {row['eval set']:7.2f}",
                    flush=True,
                )
                if len(reached) == len(targets):
                    return False
            return wall < args.max_seconds

    model.learn(args.timesteps, callback=Log())
    venv.close()
    for name in targets:
        if name in reached:
            r = reached[name]
            print(
                f"{name}: the law's return {law[name]:.2f} reached after {r['steps']} steps, "
                f"{r['train_s']:.1f} s of training ({r['wall_s']:.1f} s with evaluations)"
            )
        else:
            best = max((row[name] for row in log), default=float("nan"))
            print(
                f"{name}: the law's return {law[name]:.2f} NOT reached in "
                f"{model.num_timesteps} steps (best {best:.2f})"
            )
    if args.json:
        from seff_gym.io import atomic_write_text

        atomic_write_text(
            args.json,
            json.dumps({"law": law, "reached": reached, "log": log, "args": vars(args)}, indent=1),
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
