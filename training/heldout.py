"""The held-out evaluation set of protocol v2: fixed episodes per env id, kept as data.

An episode is a ``reset(seed=..., options=...)`` of the env: the seed fixes every random
draw (reference, initial attitude), the options choose the reference kind and the initial
state (:data:`seff_gym.envs.attitude.episode.RESET_OPTION_KEYS`). ``training/heldout_episodes.json``
holds, for every env id, :data:`N_PER_ENV` episodes:

* ``'paper'``: the paper's case, its sinusoidal reference from its initial state (the
  seed draws nothing there);
* then, cycling: band-limited random references (``'random-NNN'``), smoothed steps
  (``'steps-NNN'``) and the paper's reference from a random attitude
  (``'paper-ref-NNN'``), all from random initial attitudes.

Seeds are ``HELDOUT_SEED_BASE + k`` with ``HELDOUT_SEED_BASE = 2**31``: above every
training seed (``seff-gym train`` seeds its envs below ``2**31``) and its evaluation seeds
(``seed + 1,000,000``, also below), so no held-out episode is ever a training or
evaluation-callback episode. Every env id gets the same seeds, so the tiers are compared
on paired draws. :func:`build_heldout_set` makes the description; the committed file is its
output (``python -m training.heldout --write`` regenerates it, e.g. after new ids are
registered) and ``tests/training/test_heldout.py`` checks that the two agree.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "HELDOUT_FILE",
    "HELDOUT_SEED_BASE",
    "N_PER_ENV",
    "PAPER_EPISODE",
    "Episode",
    "build_heldout_set",
    "load_heldout_set",
    "heldout_episodes",
    "main",
]

HELDOUT_FILE: Path = Path(__file__).resolve().parent / "heldout_episodes.json"
HELDOUT_SEED_BASE: int = 2**31
"""First held-out seed: above all training and evaluation-callback seeds."""
N_PER_ENV: int = 50
PAPER_EPISODE: str = "paper"
"""Name of the paper's case in every env id's list."""

_CYCLE: tuple[tuple[str, dict[str, str]], ...] = (
    ("random", {"reference": "random", "initial_state": "random"}),
    ("steps", {"reference": "steps", "initial_state": "random"}),
    ("random", {"reference": "random", "initial_state": "random"}),
    ("steps", {"reference": "steps", "initial_state": "random"}),
    ("paper-ref", {"reference": "paper", "initial_state": "random"}),
)
"""Kinds of the non-paper episodes, in order (for 49: 20 random, 20 steps, 9 paper-ref)."""


@dataclass(frozen=True)
class Episode:
    """One held-out episode: ``env.reset(seed=episode.seed, options=episode.options)``."""

    name: str
    seed: int
    options: dict[str, Any] = field(default_factory=dict)

    def reset_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of ``reset`` (a fresh options dict each call)."""
        return {"seed": int(self.seed), "options": dict(self.options)}


def _episodes(n_per_env: int, base_seed: int) -> list[dict[str, Any]]:
    out = [
        {
            "name": PAPER_EPISODE,
            "seed": base_seed,
            "options": {"reference": "paper", "initial_state": "paper"},
        }
    ]
    for k in range(1, n_per_env):
        kind, options = _CYCLE[(k - 1) % len(_CYCLE)]
        out.append({"name": f"{kind}-{k:03d}", "seed": base_seed + k, "options": dict(options)})
    return out


def build_heldout_set(
    env_ids: Iterable[str], n_per_env: int = N_PER_ENV, base_seed: int = HELDOUT_SEED_BASE
) -> dict[str, Any]:
    """The JSON-ready description of the held-out set for ``env_ids``.

    Raises
    ------
    ValueError
        ``n_per_env < 1``, a negative ``base_seed`` or no env id.
    """
    ids = sorted(set(env_ids))
    if not ids:
        raise ValueError("env_ids must name at least one env id")
    if isinstance(n_per_env, bool) or int(n_per_env) != n_per_env or n_per_env < 1:
        raise ValueError(f"n_per_env must be a positive integer, got {n_per_env!r}")
    if isinstance(base_seed, bool) or int(base_seed) != base_seed or base_seed < 0:
        raise ValueError(f"base_seed must be a non-negative integer, got {base_seed!r}")
    return {
        "description": "seff-gym evaluation protocol v2: held-out episodes per env id "
        "(env.reset(seed=seed, options=options)); built by training.heldout.build_heldout_set",
        "n_per_env": int(n_per_env),
        "seed_base": int(base_seed),
        "episodes": {env_id: _episodes(int(n_per_env), int(base_seed)) for env_id in ids},
    }


def load_heldout_set(path: str | Path = HELDOUT_FILE) -> dict[str, list[Episode]]:
    """``{env_id: [Episode, ...]}`` from a held-out file (the shipped one by default).

    Raises
    ------
    ValueError
        Missing or malformed file, duplicate names or seeds within an env id, or an env
        id without the paper's case.
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"held-out episode file not found: {p}")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
        raw = data["episodes"]
        out = {
            env_id: [
                Episode(str(e["name"]), int(e["seed"]), dict(e.get("options", {}))) for e in eps
            ]
            for env_id, eps in raw.items()
        }
    except (json.JSONDecodeError, KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"malformed held-out episode file {p}: {exc}") from None
    for env_id, eps in out.items():
        names = [e.name for e in eps]
        if len(set(names)) != len(names) or len({e.seed for e in eps}) != len(eps):
            raise ValueError(f"{p}: duplicate episode names or seeds for {env_id!r}")
        if PAPER_EPISODE not in names:
            raise ValueError(f"{p}: {env_id!r} lacks the paper's case {PAPER_EPISODE!r}")
    return out


def heldout_episodes(env_id: str, path: str | Path = HELDOUT_FILE) -> list[Episode]:
    """The held-out episodes of one env id (ValueError when the file has none for it)."""
    episodes = load_heldout_set(path)
    if env_id not in episodes:
        raise ValueError(
            f"no held-out episodes for {env_id!r} in {path}; ids: {', '.join(sorted(episodes))}"
        )
    return episodes[env_id]


def main(argv: list[str] | None = None) -> int:
    """``python -m training.heldout [--write]``: print (or rewrite) the held-out file."""
    parser = argparse.ArgumentParser(prog="python -m training.heldout")
    parser.add_argument("--write", action="store_true", help=f"rewrite {HELDOUT_FILE.name}")
    parser.add_argument("--n-per-env", type=int, default=N_PER_ENV)
    args = parser.parse_args(argv)
    from seff_gym.envs import ENV_IDS

    text = json.dumps(build_heldout_set(ENV_IDS, args.n_per_env), indent=1) + "\n"
    if args.write:
        from seff_gym.io import atomic_write_text

        atomic_write_text(HELDOUT_FILE, text)
        print(f"wrote {HELDOUT_FILE}")
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
