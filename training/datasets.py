"""Expert datasets in Minari format: the model-based laws flown on the attitude ids.

``python -m training.datasets --env seff_gym/SeffTracking-v0 --policy mppi --steps 1000000``
(``--all``: every attitude id under both experts, the full set) records episodes of
``policy`` with Minari's own :class:`minari.DataCollector` (observations, actions,
rewards, terminations, truncations and every ``info`` key, whose structure is the same at
reset and at step) into Minari's local store
(``$MINARI_DATASETS_PATH``, default ``~/.minari/datasets``; ``--root`` sets it), under the
id ``seff_gym/<env>/<policy>-v0`` that :func:`minari.load_dataset` then opens.

* **Episodes.** The training distribution of the shipped agents (the ``env_kwargs`` of
  ``training/hyperparams/ppo.yml``: mixed references, random initial attitudes), seeded
  ``SEED_BASE + k``: apart from the agents' training seeds (small integers) and from the
  evaluation's held-out episodes (seeds from ``2**31``).
* **Resumable.** Episodes are recorded in parts of :data:`PART_EPISODES` (one Minari
  dataset each, ``...-part0003-v0``); a rerun keeps every complete part and records the
  rest, so a kill loses at most the part in progress; the parts are then combined
  (:func:`minari.combine_datasets`) into the final id and deleted.
* **Safe.** Minari stores arrays in HDF5 and the spaces as JSON; nothing is pickled.

Recording needs the ``[datasets]`` extra (``minari[create,hdf5]``: the collector uses
JAX's tree utilities); loading needs only ``minari[hdf5]``.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

import gymnasium as gym

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.envs.registration import ENV_IDS
from training.train import DEFAULT_CONF_DIR
from training.zoo_config import load_section

__all__ = [
    "DATASET_POLICIES",
    "PART_EPISODES",
    "SEED_BASE",
    "dataset_id",
    "episode_env_kwargs",
    "episode_seed",
    "main",
    "part_id",
    "record",
    "record_part",
]

DATASET_POLICIES: tuple[str, ...] = ("mppi", "backstepping-smooth")
"""The experts: sampling MPC and the anti-chattering backstepping law."""

PART_EPISODES: int = 50
"""Episodes per part (20,000 steps of a 40 s episode at 0.1 s)."""

SEED_BASE: int = 1_000_000_000
"""Episode ``k`` of a dataset is seeded ``SEED_BASE + k``."""


def _short(env_id: str) -> str:
    return env_id.split("/", 1)[-1].removesuffix("-v0")


def episode_seed(k: int, first_seed: int = SEED_BASE) -> int:
    """The seed of episode ``k`` of a dataset (its Minari episode id ``k``)."""
    return first_seed + k


def dataset_id(env_id: str, policy: str) -> str:
    """The Minari id of ``policy``'s dataset on ``env_id`` (``seff_gym/SeffTracking/mppi-v0``)."""
    return f"seff_gym/{_short(env_id)}/{policy}-v0"


def part_id(env_id: str, policy: str, k: int) -> str:
    """The Minari id of part ``k`` of that dataset."""
    return f"seff_gym/{_short(env_id)}/{policy}-part{k:04d}-v0"


def episode_env_kwargs(env_id: str) -> dict[str, Any]:
    """The episodes' ``gym.make`` keywords: the shipped agents' training distribution."""
    return dict(load_section(DEFAULT_CONF_DIR / "ppo.yml", env_id).env_kwargs)


def _check(env_id: str, policy: str) -> None:
    if env_id not in ENV_IDS:
        raise ValueError(f"env: datasets are for the attitude ids {list(ENV_IDS)}, got {env_id!r}")
    if policy not in DATASET_POLICIES:
        raise ValueError(f"policy must be one of {DATASET_POLICIES}, got {policy!r}")


def _complete(dataset: str, episodes: int) -> bool:
    import minari

    if dataset not in minari.list_local_datasets():
        return False
    try:
        return minari.load_dataset(dataset).total_episodes == episodes
    except Exception:  # a part cut short by a kill while it was written
        return False


def record_part(
    env_id: str, policy: str, k: int, episodes: int = PART_EPISODES, first_seed: int = SEED_BASE
) -> Any:
    """Record part ``k`` (episodes seeded ``first_seed + k * episodes + i``) with
    Minari's collector and store it as :func:`part_id`; returns the dataset."""
    import minari

    from baselines import POLICY_REGISTRY

    _check(env_id, policy)
    collector = minari.DataCollector(
        gym.make(env_id, **episode_env_kwargs(env_id)), record_infos=True
    )
    law = POLICY_REGISTRY[policy](collector)
    for i in range(episodes):
        obs, _ = collector.reset(seed=episode_seed(k * episodes + i, first_seed))
        done = False
        while not done:
            action, _ = law.predict(obs, deterministic=True)
            obs, _, terminated, truncated, _ = collector.step(action)
            done = terminated or truncated
    name = part_id(env_id, policy, k)
    if name in minari.list_local_datasets():
        minari.delete_dataset(name)
    dataset = collector.create_dataset(
        dataset_id=name,
        algorithm_name=policy,
        author="seff-gym",
        code_permalink="training/datasets.py",
        description=(
            f"{policy} on {env_id} ({episode_env_kwargs(env_id)}), episodes seeded from "
            f"{first_seed + k * episodes}"
        ),
    )
    collector.close()
    return dataset


def record(
    env_id: str,
    policy: str,
    steps: int,
    episodes_per_part: int = PART_EPISODES,
    first_seed: int = SEED_BASE,
    log: Any = print,
) -> Any:
    """At least ``steps`` steps of ``policy`` on ``env_id`` as :func:`dataset_id`
    (resumable, see the module docstring); returns the dataset."""
    import minari

    _check(env_id, policy)
    env = gym.make(env_id, **episode_env_kwargs(env_id))
    per_episode = env.unwrapped.model.config.max_episode_steps
    env.close()
    n_parts = max(1, math.ceil(steps / (per_episode * episodes_per_part)))
    final = dataset_id(env_id, policy)
    if _complete(final, n_parts * episodes_per_part):
        log(f"{final}: complete")
        return minari.load_dataset(final)
    parts = []
    for k in range(n_parts):
        name = part_id(env_id, policy, k)
        if not _complete(name, episodes_per_part):
            record_part(env_id, policy, k, episodes_per_part, first_seed)
            log(f"{name}: recorded ({k + 1}/{n_parts})")
        parts.append(name)
    if final in minari.list_local_datasets():
        minari.delete_dataset(final)
    dataset = minari.combine_datasets([minari.load_dataset(p) for p in parts], final)
    for name in parts:
        minari.delete_dataset(name)
    log(f"{final}: {dataset.total_episodes} episodes, {dataset.total_steps} steps")
    return dataset


def main(argv: list[str] | None = None) -> int:
    """Record a dataset (see the module docstring)."""
    parser = argparse.ArgumentParser(prog="python -m training.datasets")
    parser.add_argument("--env", choices=list(ENV_IDS), help="attitude id")
    parser.add_argument("--policy", choices=DATASET_POLICIES, help="the expert")
    parser.add_argument("--all", action="store_true", help="every attitude id x both experts")
    parser.add_argument("--steps", type=int, default=1_000_000, help="at least this many steps")
    parser.add_argument("--episodes-per-part", type=int, default=PART_EPISODES)
    parser.add_argument("--root", default=None, help="Minari's datasets folder")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.episodes_per_part < 1:
        parser.error("--steps and --episodes-per-part must be positive")
    if args.all == (args.env is not None or args.policy is not None):
        parser.error("give either --all or both --env and --policy")
    if not args.all and (args.env is None or args.policy is None):
        parser.error("--env and --policy go together")
    if args.root is not None:
        os.environ["MINARI_DATASETS_PATH"] = str(Path(args.root).resolve())
    jobs = (
        [(e, p) for e in ENV_IDS for p in DATASET_POLICIES]
        if args.all
        else [(args.env, args.policy)]
    )
    for env_id, policy in jobs:
        record(env_id, policy, args.steps, args.episodes_per_part)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
