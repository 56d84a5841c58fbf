"""The env cards' animations: one episode per registered id under its best committed
baseline, rendered by the env's own ``render()`` into ``docs/media/<id>.gif``.

``python -m training.site.media [--only ID ...] [--out docs/media]`` writes each GIF and a
JSON note (policy, why it was chosen, episode seed, steps, frames, command) that the card
prints. The best baseline is read from the committed results: on the attitude ids the
model-based policy with the lowest mean RMS e_e in ``results/results.json``; on
``DragFormation-v0`` the one with the highest mean return over both tasks in
``results/formation/formation_results.json``; on ``DragConstellation-v0`` the law with the
fewest days to capture in ``results/constellation/constellation_results.json``.
"""

from __future__ import annotations

import argparse
import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.envs.registration import ALL_IDS, CONSTELLATION_ID, ENV_IDS, FORMATION_ID
from seff_gym.io import atomic_write_bytes, atomic_write_text
from training.site.cards import short_name, slug

__all__ = ["best_baseline", "main", "render_episode"]

ROOT = Path(__file__).resolve().parents[2]
MAX_FRAMES = 40
"""Frames per animation (the episode is sampled evenly)."""

WIDTH = 720
"""Width of the animation [px] (frames are scaled down to it): with :data:`MAX_FRAMES`, a
GIF stays under about 1 MB."""


def _mean(values: list[float]) -> float:
    return float(np.mean(values))


def best_baseline(env_id: str, results: Path) -> tuple[str, str]:
    """``(policy, why)``: the best committed model-based baseline of ``env_id``."""
    if env_id in ENV_IDS:
        from baselines import POLICY_REGISTRY

        rows = json.loads((results / "results.json").read_text())
        scores: dict[str, list[float]] = {}
        for r in rows:
            if r["env"] == env_id and r["policy"] in POLICY_REGISTRY:
                scores.setdefault(r["policy"], []).append(r["rms_e_e_cm2"])
        best = min(scores, key=lambda p: _mean(scores[p]))
        return best, f"the lowest RMS e_e ({_mean(scores[best]):.1f} cm²) in results/results.json"
    if env_id == FORMATION_ID:
        from baselines.formation.evaluate import BASELINES

        data = json.loads((results / "formation" / "formation_results.json").read_text())
        means = {
            name: _mean([task["summary"]["return"]["mean"] for task in tasks.values()])
            for name, tasks in data["results"].items()
            if name in BASELINES
        }
        best = max(means, key=means.get)
        return best, (
            f"the highest mean return ({means[best]:.0f}) of the model-based laws in "
            "results/formation/formation_results.json"
        )
    if env_id == CONSTELLATION_ID:
        data = json.loads((results / "constellation" / "constellation_results.json").read_text())
        days: dict[str, list[float]] = {}
        for r in data["records"]:
            days.setdefault(r["policy"], []).append(r["days"])
        best = min(days, key=lambda p: _mean(days[p]))
        return best, (
            f"the fewest days to capture ({_mean(days[best]):.1f}) in "
            "results/constellation/constellation_results.json"
        )
    raise ValueError(f"no baseline table for {env_id!r}")


def _controller(env_id: str, policy: str, env: gym.Env) -> Callable[[Any], Any]:
    """``obs -> action`` of ``policy`` on ``env``."""
    if env_id in ENV_IDS:
        from baselines import POLICY_REGISTRY

        law = POLICY_REGISTRY[policy](env)
        return lambda obs: law.predict(obs, deterministic=True)[0]
    if env_id == FORMATION_ID:
        from baselines.formation.evaluate import BASELINES

        law = BASELINES[policy].from_env(env)
        return lambda obs: law.predict(obs, deterministic=True)[0]
    import baselines.constellation as laws

    law = getattr(laws, policy)(env)
    return law


def render_episode(env_id: str, policy: str, seed: int = 0) -> tuple[list[np.ndarray], int]:
    """Frames of one episode of ``policy`` (at most :data:`MAX_FRAMES`, evenly sampled,
    the last one included) and the number of steps it lasted."""
    env = gym.make(env_id, render_mode="rgb_array")
    try:
        act = _controller(env_id, policy, env)
        obs, _ = env.reset(seed=seed)
        states: list[np.ndarray] = [env.render()]
        steps, done = 0, False
        horizon = env.unwrapped.model.config.max_episode_steps
        every = max(1, horizon // MAX_FRAMES)
        while not done:
            obs, _, terminated, truncated, _ = env.step(act(obs))
            steps += 1
            done = terminated or truncated
            if steps % every == 0 or done:
                states.append(env.render())
        return states, steps
    finally:
        env.close()


def write_gif(frames: list[np.ndarray], path: Path, fps: int = 10) -> None:
    """``frames`` as a looping GIF, atomically written: scaled to :data:`WIDTH`, one
    128-colour palette (from the last frame, which holds every mark the plot uses) and no
    dithering, so that unchanged pixels stay equal from frame to frame and compress."""
    from PIL import Image

    images = []
    for frame in frames:
        image = Image.fromarray(frame)
        if image.width > WIDTH:
            image = image.resize((WIDTH, round(image.height * WIDTH / image.width)), Image.LANCZOS)
        images.append(image)
    palette = images[-1].quantize(colors=128, dither=Image.Dither.NONE)
    indexed = [image.quantize(palette=palette, dither=Image.Dither.NONE) for image in images]
    buf = io.BytesIO()
    indexed[0].save(
        buf,
        format="GIF",
        save_all=True,
        append_images=indexed[1:],
        duration=1000 // fps,
        loop=0,
        optimize=True,
    )
    atomic_write_bytes(path, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    """Render the animations (see the module docstring)."""
    parser = argparse.ArgumentParser(prog="python -m training.site.media")
    parser.add_argument("--only", nargs="+", default=None, help="ids (default: every id)")
    parser.add_argument("--out", default=str(ROOT / "docs" / "media"), help="output folder")
    parser.add_argument("--seed", type=int, default=0, help="episode seed")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ids = ALL_IDS if args.only is None else [i if "/" in i else f"seff_gym/{i}" for i in args.only]
    for env_id in ids:
        if env_id not in ALL_IDS:
            raise SystemExit(f"error: unknown id {env_id!r} (one of {', '.join(ALL_IDS)})")
        policy, why = best_baseline(env_id, ROOT / "results")
        frames, steps = render_episode(env_id, policy, args.seed)
        write_gif(frames, out / f"{slug(env_id)}.gif")
        note = {
            "id": env_id,
            "policy": policy,
            "why": why,
            "seed": args.seed,
            "steps": steps,
            "frames": len(frames),
            "command": f"python -m training.site.media --only {short_name(env_id)}",
        }
        atomic_write_text(out / f"{slug(env_id)}.json", json.dumps(note, indent=1) + "\n")
        print(f"{short_name(env_id)}: {policy}, {steps} steps, {len(frames)} frames")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
