"""The environment card of a registered id: one Markdown page, built from the code.

Every fact on a card is read from where the code keeps it, so the card cannot drift:

* the spaces (shape, dtype, every entry's bounds and its feature, from
  ``model.observation_labels()``) from an environment made with the id's defaults;
* the task's paragraphs (``**Action**``, ``**Reward**``, ``**Episode**``, ...) from the
  env class's docstring (:mod:`training.site.docstrings`);
* the ``info`` keys with the dtype and shape that the id emits and the unit and meaning of
  ``model.info_doc``; the reward terms are the ``reward_*`` keys;
* the keyword arguments from the config dataclass: default, the valid range stated in the
  field's metadata (:class:`seff_gym.validation.Range`), the docstring's description;
* the reset options (``model.reset_options``), the autoreset modes
  (:data:`seff_gym.envs.shell.AUTORESET_MODES`), the version history
  (:data:`seff_gym.envs.registration.VERSION_HISTORY`);
* the committed baseline tables for the id (:func:`baseline_tables`), and the animation
  that ``python -m training.site.media`` renders (:mod:`training.site.media`).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from seff_gym.envs.registration import ENTRY_POINTS, ENV_IDS, VERSION_HISTORY
from seff_gym.envs.shell import AUTORESET_MODES
from training.site.docstrings import parameters, sections, summary

__all__ = ["baseline_tables", "card", "entry_class", "short_name", "slug"]


def short_name(env_id: str) -> str:
    """``'SeffTracking-v0'`` of ``'seff_gym/SeffTracking-v0'``."""
    return env_id.split("/", 1)[-1]


def slug(env_id: str) -> str:
    """The page and media file name of an id (``'SeffTracking-v0'``)."""
    return short_name(env_id)


def entry_class(path: str) -> type:
    """The class an entry point ``"module:Name"`` names."""
    module, name = path.split(":")
    return getattr(__import__(module, fromlist=[name]), name)


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _space(space: gym.spaces.Box) -> str:
    low, high = np.unique(space.low), np.unique(space.high)
    if low.size == 1 and high.size == 1:
        return f"`Box({_fmt(low[0])}, {_fmt(high[0])}, {space.shape}, {space.dtype})`"
    return f"`Box(low, high, {space.shape}, {space.dtype})` (bounds per entry below)"


def _md_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _observation_table(env: gym.Env, limit: int = 24) -> list[str]:
    model = env.unwrapped.model
    labels = model.observation_labels()
    space = env.observation_space
    rows = ["| index | feature | low | high |", "|---|---|---|---|"]
    for i, label in enumerate(labels[:limit]):
        rows.append(f"| {i} | `{_md_cell(label)}` | {_fmt(space.low[i])} | {_fmt(space.high[i])} |")
    if len(labels) > limit:
        rows.append(f"| ... | {len(labels) - limit} more entries of the same pattern | | |")
    return rows


def _info_table(env: gym.Env) -> list[str]:
    model = env.unwrapped.model
    _, info = env.reset(seed=0)
    rows = ["| key | dtype | shape | unit | meaning |", "|---|---|---|---|---|"]
    for key, value in info.items():
        arr = np.asarray(value)
        text = model.info_doc[key]
        unit, _, meaning = text[1:].partition("] ")
        rows.append(
            f"| `{key}` | {arr.dtype} | {arr.shape} | {_md_cell(unit)} | {_md_cell(meaning)} |"
        )
    return rows


def _short(value: Any) -> str:
    """A value as a keyword argument reads: numbers to 6 digits, configs by their class."""
    if isinstance(value, float):
        return _fmt(value)
    if isinstance(value, tuple) and all(isinstance(v, (int, float)) for v in value):
        return "(" + ", ".join(_short(v) for v in value) + ")"
    if dataclasses.is_dataclass(value):
        return f"{type(value).__name__}(...)"
    text = repr(value)
    return text if len(text) <= 40 else f"{type(value).__name__}(...)"


def _default(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f"{type(f.default_factory()).__name__}()"
    return dataclasses.MISSING


def _argument_table(config_class: type, id_kwargs: dict[str, Any]) -> list[str]:
    docs = parameters(config_class)
    rows = ["| argument | default | valid | description |", "|---|---|---|---|"]
    for f in dataclasses.fields(config_class):
        if not f.init:
            continue
        default = id_kwargs.get(f.name, _default(f))
        shown = default if isinstance(default, str) and default.endswith("()") else _short(default)
        rng = f.metadata.get("valid")
        kind, desc = docs.get(f.name, ("", ""))
        valid = str(rng) if rng is not None else kind
        rows.append(f"| `{f.name}` | `{_md_cell(shown)}` | {_md_cell(valid)} | {_md_cell(desc)} |")
    return rows


def baseline_tables(env_id: str, results: Path) -> list[str]:
    """The committed Markdown tables of ``env_id``'s results: the sections of
    ``results/results.md`` headed by the id's short name, and for the constellation
    ``results/constellation/constellation_results.md`` and the evaluation of its laws and
    agents, ``results/constellation_eval/results.md``."""
    name = short_name(env_id)
    out: list[str] = []
    sources = [
        results / "results.md",
        results / "constellation" / "constellation_results.md",
        results / "constellation_eval" / "results.md",
    ]
    for source in sources:
        if not source.is_file():
            continue
        lines = source.read_text().splitlines()
        i = 0
        while i < len(lines):
            line = lines[i]
            head = line.lstrip("#").strip()
            if line.startswith("#") and (head == name or head.startswith(name + ":")):
                j = i + 1
                while j < len(lines) and not lines[j].startswith("#"):
                    j += 1
                title = head if head != name else "Scores"
                out += [f"### {title}", "", *lines[i + 1 : j], ""]
                out.append(f"*From `{source.relative_to(results.parent)}`.*")
                out.append("")
                i = j
            else:
                i += 1
    return out


def _media(env_id: str, media: Path) -> list[str]:
    meta_path = media / f"{slug(env_id)}.json"
    if not meta_path.is_file():
        return []
    meta = json.loads(meta_path.read_text())
    return [
        f"![One episode of {short_name(env_id)} under {meta['policy']}]"
        f"(../media/{slug(env_id)}.gif)",
        "",
        f"*One episode (seed {meta['seed']}, {meta['steps']} steps) flown by "
        f"`{meta['policy']}`, {meta['why']}; rendered by the env's own `render()` with "
        f"`{meta['command']}`.*",
        "",
    ]


_PLACED = ("Dynamics", "Observation", "Action", "Reward", "Episode", "info", "Reset options")
"""The docstring paragraphs that have their own place on a card (``info`` is generated)."""


def card(env_id: str, results: Path, media: Path) -> str:
    """The Markdown card of ``env_id`` (``results``: the committed results folder,
    ``media``: the folder of the rendered animations)."""
    entry, vector_entry = ENTRY_POINTS[env_id]
    env_class = entry_class(entry)
    config_class = env_class.config_class
    env = gym.make(env_id)
    try:
        text = sections(env_class)
        model = env.unwrapped.model
        id_kwargs = ENV_IDS.get(env_id, {})
        modes = ", ".join(f"`{m.name}`" for m in AUTORESET_MODES)
        render = env.metadata.get("render_modes", [])
        lines = [
            f"# {short_name(env_id)}",
            "",
            *_media(env_id, media),
            summary(env_class),
            "",
            "| | |",
            "|---|---|",
            f"| Action space | {_space(env.action_space)} |",
            f"| Observation space | {_space(env.observation_space)} |",
            f'| Make | `gym.make("{env_id}")` |',
            f'| Vector env | `gym.make_vec("{env_id}", num_envs=8, '
            f'vectorization_mode="vector_entry_point")` |',
            f"| Autoreset modes | {modes} (`autoreset_mode=` of `make_vec`) |",
            f"| Render modes | {', '.join(f'`{m}`' for m in render) or 'none'} "
            f"at {env.metadata.get('render_fps', 'n/a')} fps |",
            f"| Entry points | `{entry}`, `{vector_entry}` |",
            "| Id's keyword arguments | "
            + (", ".join(f"`{k}={_md_cell(_short(v))}`" for k, v in id_kwargs.items()) or "none")
            + " |",
            "",
        ]
        for head in ("Dynamics",):
            if head in text:
                lines += [f"## {head}", "", text[head], ""]
        lines += ["## Observation space", "", text.get("Observation", ""), ""]
        lines += _observation_table(env) + [""]
        lines += ["## Action space", "", text.get("Action", ""), ""]
        lines += ["## Reward", "", text.get("Reward", ""), ""]
        terms = [k for k in model.info_doc if k.startswith("reward_")]
        if terms:
            lines += [
                "The reward's terms are in `info` before weighting: "
                + ", ".join(f"`{t}`" for t in terms)
                + ".",
                "",
            ]
        lines += ["## Episode: start, termination, truncation", "", text.get("Episode", ""), ""]
        for head, body in text.items():
            if head not in _PLACED:
                lines += [f"## {head}", "", body, ""]
        opts = list(model.reset_options)
        lines += [
            "## Reset options",
            "",
            text.get("Reset options", ""),
            "",
            (
                "`reset(options=...)` accepts "
                + ", ".join(f"`{k}`" for k in opts)
                + "; any other key is a `ValueError` naming it."
                if opts
                else "No reset options: `options` other than None or `{}` are a `ValueError`."
            ),
            "",
            "## Info",
            "",
            "The same keys and dtypes at reset and at every step (numpy scalars and arrays; "
            "the vector env stacks them with a leading `num_envs` and adds the `_key` masks).",
            "",
            *_info_table(env),
            "",
            f"## Arguments (`{config_class.__name__}`)",
            "",
            "Every field is a keyword of `gym.make`; an unknown one is a `TypeError` in "
            "Python's wording, a bad value a `ValueError` naming the field. *Valid* is the "
            "range stated in the field's metadata, which the tests hold the validator to.",
            "",
            *_argument_table(config_class, id_kwargs),
            "",
            "## Baselines",
            "",
        ]
        tables = baseline_tables(env_id, results)
        lines += tables or ["No committed baseline table for this id yet.", ""]
        lines += ["## Version history", ""]
        lines += [f"- {entry}" for entry in VERSION_HISTORY[env_id]]
        return "\n".join(lines) + "\n"
    finally:
        env.close()
