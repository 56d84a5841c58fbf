"""Training-throughput figures (``seff-gym bench-training``): the SB3 adapter against DummyVecEnv.

Both sides run in the same process, on the same id, seeds and hyperparameters, and give
the same trajectories (``tests/training/test_sb3_vec_env.py``); only the vectorisation differs:

* **SB3 VecEnv step** at ``n_envs`` (64) sub-envs, zero actions: env-steps per second of
  :class:`~training.sb3_vec_env.SeffSb3VecEnv` over the native batched env against
  ``DummyVecEnv`` of ``gym.make`` envs (``make_vec_env``), infos included on both sides.
* **PPO training**: ``PPO.learn`` env-steps per second (rollouts *and* gradient updates)
  with the shipped ``training/hyperparams/ppo.yml`` section, ``n_envs`` sub-envs and
  ``VecNormalize`` as the section asks, and again with a minibatch of ``LARGE_BATCH``;
  target >= 1.5x. The gradient updates cost the same on both sides, so the ratio is
  bounded by the share of the time the rollouts take.
* **PPO rollout collection**: the same runs' time outside ``PPO.train`` (stepping, policy
  forward passes, buffer writes).
* **PPO training ceiling**: the training rate if the rollouts cost nothing (the steps over
  the adapter run's time inside ``PPO.train``), against ``DummyVecEnv``'s training rate:
  the largest ratio any env could give with these hyperparameters.

The PPO figures use the envs exactly as ``seff-gym train`` builds them: the adapter then
skips the env's own info keys, which nothing in training reads (``DummyVecEnv``'s envs
build theirs regardless); the step figure builds them on both sides.

Timings are the best of ``repeat`` rounds, each round timing ours then the reference, so
that a load change on a shared machine hits both; the ratio is ours / reference. Training
uses one torch thread (``TrainConfig.torch_threads``' default).

Registered as the bench part ``training`` (pyproject.toml): ``seff-gym bench --only training``
measures it at 64 envs in a fresh process.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from seff_gym.bench.core import figure_row, print_rows, write_rows

__all__ = ["training_figures", "main"]

ENV_ID = "seff_gym/SeffTracking-v0"
LARGE_BATCH = 4096
"""Minibatch of the second PPO figure: with 64 envs x 512 steps per rollout, ppo.yml's 256
makes 1,280 small gradient steps per rollout, which then dominate both sides."""
KINDS: tuple[str, str] = ("native", "dummy")
"""Ours (the adapter) and the reference (DummyVecEnv), ``TrainConfig.vec_env`` values."""


def _row(
    name: str,
    value: float,
    unit: str,
    ref_name: str,
    ref_value: float,
    target: str,
    min_ratio: float | None = None,
) -> dict[str, Any]:
    """:func:`seff_gym.bench.core.figure_row` with the ratio ours / reference."""
    ratio = value / ref_value
    met = None if min_ratio is None else ratio >= min_ratio
    return figure_row(name, value, unit, ref_name, ref_value, ratio, target, met=met)


def _make(
    kind: str, n_envs: int, seed: int, env_kwargs: dict[str, Any], env_info: bool = False
) -> Any:
    """The training envs as ``seff-gym train`` builds them; ``env_info``: the adapter also
    builds the env's own info keys, as ``DummyVecEnv``'s envs always do."""
    from training.train import make_env

    if kind == "native" and env_info:
        from training.sb3_vec_env import make_sb3_vec_env

        return make_sb3_vec_env(ENV_ID, n_envs, seed, env_kwargs, env_info=True)
    return make_env(ENV_ID, n_envs, seed, env_kwargs, vec_env=kind)


def _interleaved(measure: Callable[[str], tuple[float, ...]], repeat: int) -> dict[str, Any]:
    """Best (smallest) durations per side, the two sides measured alternately.

    One warm-up each, then ``repeat`` rounds of (ours, reference): a load change on the
    shared machine then hits both sides alike instead of one block of repeats.
    """
    for kind in KINDS:
        measure(kind)
    runs: dict[str, list[tuple[float, ...]]] = {kind: [] for kind in KINDS}
    for _ in range(repeat):
        for kind in KINDS:
            runs[kind].append(measure(kind))
    return {kind: np.min(np.array(r), axis=0) for kind, r in runs.items()}


def _step_seconds(n_envs: int, env_kwargs: dict[str, Any], n_steps: int) -> Callable:
    """``measure(kind) -> (seconds for n_steps VecEnv steps,)`` with zero actions."""
    venvs = {kind: _make(kind, n_envs, 0, env_kwargs, env_info=True) for kind in KINDS}
    actions = np.zeros((n_envs, 3), np.float32)
    for v in venvs.values():
        v.reset()

    def measure(kind: str) -> tuple[float]:
        venv = venvs[kind]
        t0 = time.perf_counter()
        for _ in range(n_steps):
            venv.step(actions)
        return (time.perf_counter() - t0,)

    return measure


def _ppo_seconds(n_envs: int, steps: int, overrides: dict[str, Any]) -> Callable:
    """``measure(kind) -> (learn seconds, seconds outside PPO.train)`` for ``steps``."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from training.threads import set_torch_threads
    from training.train import TrainConfig, resolve_section

    set_torch_threads(1)
    config = TrainConfig(algo="ppo", env_id=ENV_ID, n_envs=n_envs, hyperparams=overrides)
    section = resolve_section(config)

    def measure(kind: str) -> tuple[float, float]:
        venv = _make(kind, n_envs, 0, section.env_kwargs)
        if section.normalize is not None:
            venv = VecNormalize(venv, **section.normalize)
        model = PPO(section.policy, venv, seed=0, device="cpu", **section.algo_kwargs)
        spent = [0.0]
        train = model.train

        def timed_train() -> None:
            t = time.perf_counter()
            train()
            spent[0] += time.perf_counter() - t

        model.train = timed_train  # type: ignore[method-assign]
        t0 = time.perf_counter()
        model.learn(steps)
        total = time.perf_counter() - t0
        venv.close()
        return total, total - spent[0]

    return measure


def training_figures(n_envs: int = 64, quick: bool = False) -> list[dict[str, Any]]:
    """Measure the figures of the module docstring; rows as ``seff_gym.bench.core``'s."""
    from training.train import TrainConfig, resolve_section

    repeat = 2 if quick else 3
    env_kwargs = {"reference": "mixed", "initial_state": "random"}
    n_steps = 100 if quick else 400
    best = _interleaved(_step_seconds(n_envs, env_kwargs, n_steps), repeat)
    rate = {k: n_steps * n_envs / best[k][0] / 1e3 for k in KINDS}
    rows = [
        _row(
            f"SB3 VecEnv step, {n_envs} envs",
            rate["native"],
            "k env-steps/s",
            "DummyVecEnv",
            rate["dummy"],
            "",
        )
    ]
    iterations = 1 if quick else 2
    for label, overrides in (
        ("ppo.yml", {}),
        (f"batch {LARGE_BATCH}", {"batch_size": LARGE_BATCH}),
    ):
        section = resolve_section(TrainConfig(algo="ppo", env_id=ENV_ID, n_envs=n_envs))
        steps = iterations * n_envs * int(section.algo_kwargs["n_steps"])
        best = _interleaved(_ppo_seconds(n_envs, steps, overrides), repeat)
        train = {k: steps / best[k][0] / 1e3 for k in KINDS}
        roll = {k: steps / best[k][1] / 1e3 for k in KINDS}
        rows.append(
            _row(
                f"PPO training ({label}), {n_envs} envs",
                train["native"],
                "k env-steps/s",
                "DummyVecEnv",
                train["dummy"],
                ">= 1.5x",
                min_ratio=1.5,
            )
        )
        rows.append(
            _row(
                f"PPO rollout collection ({label})",
                roll["native"],
                "k env-steps/s",
                "DummyVecEnv",
                roll["dummy"],
                "",
            )
        )
        updates = best["native"][0] - best["native"][1]  # seconds inside PPO.train
        rows.append(
            _row(
                f"PPO training ceiling ({label}): free rollouts",
                steps / max(updates, 1e-9) / 1e3,
                "k env-steps/s",
                "DummyVecEnv",
                train["dummy"],
                "",
            )
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``seff-gym bench-training``."""
    parser = argparse.ArgumentParser(
        prog="seff-gym bench-training", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--n-envs", type=int, default=64, help="envs per vector env (default 64)")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (noisier)")
    parser.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = parser.parse_args(argv)
    if args.n_envs < 1:
        raise ValueError(f"--n-envs must be >= 1, got {args.n_envs}")
    rows = training_figures(args.n_envs, args.quick)
    print_rows(rows)
    if args.json:
        write_rows(args.json, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
