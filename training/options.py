"""Command-line options shared by the training commands, as argparse parent parsers.

``seff-gym train`` and ``seff-gym tune`` (and ``python -m training.time_to_law``) train
the same way on the same environments, so their common options are defined once here
and pulled in with ``argparse.ArgumentParser(parents=[...])``:

* :func:`env_options`: ``--env``, ``--n-envs``, ``--vec-env``, ``--eval-episodes``;
* :func:`algo_options`: ``--algo``, ``--conf-file``, ``--env-kwargs``, ``--torch-threads``;

and those of the commands that train or score many agents (``seff-gym train`` and
``python -m training.campaign``; ``seff-gym evaluate`` and the campaign):

* :func:`runs_options`: ``--out-dir``, the root of the run folders;
* :func:`agents_options`: ``--agents``, the agents folder.

This module imports neither torch nor Stable-Baselines3, so a parser builds (and
``--help`` prints) without the training extra.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import Any

from training.algorithms import ALGOS

__all__ = [
    "AGENTS_DIR",
    "LONG_AGENTS_DIR",
    "DEFAULT_ENV_ID",
    "RESIDUAL_AGENTS_DIR",
    "VEC_ENVS",
    "parse_key_value",
    "env_options",
    "algo_options",
    "runs_options",
    "agents_options",
]

AGENTS_DIR: Path = Path(__file__).resolve().parent / "agents"
"""The shipped agents' folder (``training/agents``), the default ``--agents``."""

LONG_AGENTS_DIR: Path = Path(__file__).resolve().parent / "long_agents"
"""Shipped agents continued to a longer budget (``training/long_agents``: the same layout;
``seff-gym train --resume`` of an agent of :data:`AGENTS_DIR`, :mod:`training.curves`)."""

RESIDUAL_AGENTS_DIR: Path = Path(__file__).resolve().parent / "residual_agents"
"""The shipped residual agents' folder (``training/residual_agents``: the same layout, each
agent trained as a correction on a law, :mod:`training.residual`)."""

DEFAULT_ENV_ID: str = "seff_gym/SeffTracking-v0"
"""The env the training commands use unless ``--env`` names another."""

VEC_ENVS: tuple[str, ...] = ("native", "dummy")
"""Choices of ``--vec-env`` (``TrainConfig.vec_env``)."""

_EXPONENT_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+")
"""``3e-4``: a number to Python, a string to YAML 1.1 (which wants ``3.0e-4``)."""


def parse_key_value(text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` of the command line, the value read as YAML (``3e-4`` as a number)."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected key=value, got {text!r}")
    key, value = text.split("=", 1)
    import yaml

    if _EXPONENT_NUMBER.fullmatch(value.strip()):
        return key.strip(), float(value)
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        parsed = value
    return key.strip(), parsed


def env_options(eval_episodes: int = 5) -> argparse.ArgumentParser:
    """Parent parser: which env, how many copies, which vector env, episodes per evaluation."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument(
        "--env",
        dest="env_id",
        default=DEFAULT_ENV_ID,
        help=f"registered env id (default {DEFAULT_ENV_ID})",
    )
    p.add_argument(
        "--n-envs",
        type=int,
        default=None,
        help="parallel training envs (default: the hyperparameter file's n_envs)",
    )
    p.add_argument(
        "--vec-env",
        choices=VEC_ENVS,
        default=VEC_ENVS[0],
        help="training envs: the native batched env (default) or SB3's DummyVecEnv",
    )
    p.add_argument(
        "--eval-episodes",
        type=int,
        default=eval_episodes,
        help=f"episodes per evaluation (default {eval_episodes})",
    )
    return p


def algo_options(torch_threads: int = 1) -> argparse.ArgumentParser:
    """Parent parser: the algorithm, its zoo file, env overrides and torch threads."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    p.add_argument(
        "--conf-file",
        type=Path,
        default=None,
        help="zoo YAML (default: training/hyperparams/<algo>.yml)",
    )
    p.add_argument(
        "--env-kwargs",
        nargs="*",
        type=parse_key_value,
        default=[],
        metavar="KEY=VALUE",
        help="EnvConfig overrides, e.g. torque_limit=0.005",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=torch_threads,
        help=f"torch CPU threads (default {torch_threads})",
    )
    return p


def runs_options(default: Path = Path("runs")) -> argparse.ArgumentParser:
    """Parent parser: ``--out-dir``, the root of the run folders."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument(
        "--out-dir",
        type=Path,
        default=default,
        help=f"root of the run folders <env-short>/<algo>/seed<N> (default {default}/)",
    )
    return p


def agents_options() -> argparse.ArgumentParser:
    """Parent parser: ``--agents`` (``dest='agents_dir'``), an agents folder."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument(
        "--agents",
        dest="agents_dir",
        type=Path,
        default=AGENTS_DIR,
        help="agents folder, <env-short>/<algo>/seed<N>/model.zip "
        "(default: the shipped agents, training/agents)",
    )
    return p
