"""Hyperparameter files in the RL Baselines3 Zoo format, read without ``eval``.

A zoo file maps environment ids to a section of hyperparameters::

    seff_gym/SeffTracking-v0:
      n_timesteps: !!float 1e6
      policy: 'MlpPolicy'
      n_envs: 8
      normalize: "dict(norm_obs=True, norm_reward=False)"
      env_kwargs:
        reference: mixed
      policy_kwargs: "dict(net_arch=[64, 64], activation_fn=nn.Tanh)"
      learning_rate: lin_3e-4
      ...

The zoo itself ``eval``-uates the string values; :func:`safe_eval` accepts the same
literal subset (numbers, strings, booleans, ``None``, lists, tuples, dicts, ``dict(...)``
calls and the activation classes ``nn.ReLU``, ``nn.Tanh``, ...) by walking the syntax
tree, so a hyperparameter file cannot run code. :func:`load_section` returns one
environment's section split into what the trainer needs (:class:`ZooSection`).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "LinearSchedule",
    "ZooSection",
    "safe_eval",
    "parse_value",
    "load_section",
    "ACTIVATIONS",
]

_UNSUPPORTED_KEYS: tuple[str, ...] = (
    "env_wrapper",
    "vec_env_wrapper",
    "frame_stack",
    "callback",
    "noise_type",
    "noise_std",
    "replay_buffer_class",
    "monitor_kwargs",
)

ACTIVATIONS: tuple[str, ...] = (
    "ReLU",
    "Tanh",
    "ELU",
    "LeakyReLU",
    "GELU",
    "SiLU",
    "Sigmoid",
    "Softplus",
)
"""The ``torch.nn`` activation classes a hyperparameter file may name (``nn.Tanh``, ...)."""


class LinearSchedule:
    """Linear decay ``progress_remaining * initial`` (the zoo's ``lin_<value>``).

    A named class rather than a closure so that saved models unpickle without this
    package's private state.
    """

    def __init__(self, initial: float) -> None:
        self.initial = float(initial)

    def __call__(self, progress_remaining: float) -> float:
        return float(progress_remaining) * self.initial

    def __repr__(self) -> str:
        return f"lin_{self.initial!r}"


def _torch_nn(name: str) -> Any:
    if name not in ACTIVATIONS:
        raise ValueError(f"nn.{name} is not an allowed activation; choose from {ACTIVATIONS}")
    import torch.nn as nn

    return getattr(nn, name)


def _eval_node(node: ast.AST) -> Any:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        val = _eval_node(node.operand)
        if not isinstance(val, (int, float)) or isinstance(val, bool):
            raise ValueError("unary +/- only applies to numbers")
        return -val if isinstance(node.op, ast.USub) else val
    if isinstance(node, ast.List):
        return [_eval_node(e) for e in node.elts]
    if isinstance(node, ast.Tuple):
        return tuple(_eval_node(e) for e in node.elts)
    if isinstance(node, ast.Dict):
        if any(k is None for k in node.keys):
            raise ValueError("dict unpacking (**) is not allowed")
        return {_eval_node(k): _eval_node(v) for k, v in zip(node.keys, node.values, strict=True)}
    if isinstance(node, ast.Name) and node.id in ("True", "False", "None"):
        return {"True": True, "False": False, "None": None}[node.id]
    if (
        isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id == "nn"
    ):
        return _torch_nn(node.attr)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        name = node.func.id
        if name == "dict":
            if node.args:
                raise ValueError("dict(...) takes keyword arguments only")
            out = {}
            for kw in node.keywords:
                if kw.arg is None:
                    raise ValueError("dict(**...) is not allowed")
                out[kw.arg] = _eval_node(kw.value)
            return out
        if name in ("list", "tuple") and len(node.args) == 1 and not node.keywords:
            inner = _eval_node(node.args[0])
            return list(inner) if name == "list" else tuple(inner)
    raise ValueError(f"unsupported expression {ast.unparse(node)!r}")


def safe_eval(text: str) -> Any:
    """Evaluate a zoo string value such as ``"dict(net_arch=[64, 64])"`` without ``eval``.

    Raises
    ------
    ValueError
        If the text is not a literal, a ``dict(...)`` call or an ``nn.<Activation>``.
    """
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"cannot parse {text!r}: {exc.msg}") from None
    return _eval_node(tree.body)


def parse_value(key: str, value: Any) -> Any:
    """Turn one raw YAML value into a Python object the way the zoo does.

    ``lin_<x>`` strings become :class:`LinearSchedule`; ``*_kwargs`` and ``normalize``
    strings go through :func:`safe_eval`; ``train_freq`` lists become tuples.
    """
    if isinstance(value, str):
        text = value.strip()
        if text.startswith("lin_"):
            try:
                return LinearSchedule(float(text[4:]))
            except ValueError:
                raise ValueError(f"{key}: bad linear schedule {value!r}") from None
        if key.endswith("_kwargs") or key == "normalize":
            return safe_eval(text)
        return value
    if key == "train_freq" and isinstance(value, list):
        return tuple(value)
    return value


@dataclass
class ZooSection:
    """One environment's hyperparameters, split for the trainer.

    Attributes
    ----------
    n_timesteps : int
        Default training budget (env steps).
    policy : str
        Policy name, e.g. ``"MlpPolicy"``.
    n_envs : int
        Number of parallel training environments.
    normalize : dict or None
        ``VecNormalize`` keyword arguments (``None``: no normalisation; ``True`` in the
        file means ``{}``, i.e. SB3's defaults).
    env_kwargs : dict
        Keyword arguments for ``gym.make``.
    algo_kwargs : dict
        Everything else: constructor arguments of the algorithm (``policy_kwargs``
        included, already evaluated).
    raw : dict
        The section as read from YAML (strings unevaluated), for ``config.json``.
    """

    n_timesteps: int
    policy: str
    n_envs: int = 1
    normalize: dict[str, Any] | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)


def load_section(conf_file: str | Path, env_id: str) -> ZooSection:
    """Read ``env_id``'s section of a zoo hyperparameter file.

    Raises
    ------
    ValueError
        Missing or unreadable file, no section for ``env_id``, a key the trainer does not
        support (env wrappers, callbacks, frame stacking, action noise), or a bad value.
    """
    path = Path(conf_file)
    if not path.is_file():
        raise ValueError(f"hyperparameter file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ValueError(f"cannot parse hyperparameter file {path}: {exc}") from None
    if not isinstance(data, dict):
        raise ValueError(f"hyperparameter file {path} must map env ids to sections")
    if env_id not in data:
        raise ValueError(
            f"hyperparameter file {path} has no section for {env_id!r} "
            f"(sections: {', '.join(map(str, data))})"
        )
    raw = data[env_id]
    if not isinstance(raw, dict):
        raise ValueError(f"section {env_id!r} of {path} must be a mapping")
    bad = sorted(set(raw) & set(_UNSUPPORTED_KEYS))
    if bad:
        raise ValueError(f"section {env_id!r} of {path}: unsupported keys {bad}")
    for key in ("n_timesteps", "policy"):
        if key not in raw:
            raise ValueError(f"section {env_id!r} of {path} lacks {key!r}")
    parsed = {key: parse_value(key, val) for key, val in raw.items()}
    try:
        n_timesteps = int(float(parsed.pop("n_timesteps")))
        n_envs = int(parsed.pop("n_envs", 1))
    except (TypeError, ValueError):
        raise ValueError(f"section {env_id!r}: n_timesteps and n_envs must be numbers") from None
    if n_timesteps < 1 or n_envs < 1:
        raise ValueError(f"section {env_id!r}: n_timesteps and n_envs must be >= 1")
    normalize = parsed.pop("normalize", None)
    if normalize is True:
        normalize = {}
    elif normalize is False:
        normalize = None
    if normalize is not None and not isinstance(normalize, dict):
        raise ValueError(f"section {env_id!r}: normalize must be a bool or dict(...)")
    env_kwargs = parsed.pop("env_kwargs", None) or {}
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"section {env_id!r}: env_kwargs must be a mapping")
    policy = parsed.pop("policy")
    if "policy_kwargs" in parsed and not isinstance(parsed["policy_kwargs"], dict):
        raise ValueError(f"section {env_id!r}: policy_kwargs must be dict(...)")
    return ZooSection(
        n_timesteps=n_timesteps,
        policy=str(policy),
        n_envs=n_envs,
        normalize=normalize,
        env_kwargs=dict(env_kwargs),
        algo_kwargs=parsed,
        raw=dict(raw),
    )
