"""Reading and writing models, normalisation statistics and replay buffers without pickle.

Loading a pickle runs whatever code its author put in it. seff-gym therefore reads no
pickle it did not create in the same process:

* ``VecNormalize`` statistics are a ``.npz`` of plain arrays (:func:`save_vecnormalize`,
  :func:`load_obs_normalizer`, :func:`restore_vecnormalize`), read with
  ``allow_pickle=False``;
* SAC and TQC replay buffers are a ``.npz`` of the buffer arrays (:func:`save_replay_buffer`,
  :func:`load_replay_buffer`);
* an SB3 model zip holds its weights as ``.pth`` files (read by torch with
  ``weights_only=True``) and its settings as JSON, where every object JSON cannot hold
  (spaces, schedules, the policy class, buffers) is a base64 *cloudpickle*.
  :func:`load_algo` never unpickles those: it rebuilds each one from the env, the
  algorithm and the JSON's readable fields (SB3's ``custom_objects``), and refuses a zip
  that holds a pickled object it does not know how to rebuild.

Every write is atomic (:mod:`seff_gym.io`).
"""

from __future__ import annotations

import io
import json
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

from seff_gym.io import atomic_write_bytes
from training.algorithms import sb3_class

__all__ = [
    "ObsNormalizer",
    "normalize_into",
    "save_model",
    "save_vecnormalize",
    "load_obs_normalizer",
    "restore_vecnormalize",
    "save_replay_buffer",
    "load_replay_buffer",
    "saved_observation_shape",
    "load_algo",
]

_VN_FORMAT = "seff-gym-vecnormalize-1"
_RB_FORMAT = "seff-gym-replay-buffer-1"
_RB_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
_ACTIVATION = re.compile(r"^<class 'torch\.nn\.modules\.activation\.(\w+)'>$")


def _npz_bytes(**arrays: Any) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _read_npz(path: str | Path, what: str, fmt: str) -> dict[str, np.ndarray]:
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as data:
            out = {k: data[k] for k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(f"cannot read {what} {p}: {exc}") from None
    if str(out.get("format", "")) != fmt:
        raise ValueError(f"{p} is not a seff-gym {what} file (format {fmt!r})")
    return out


def save_model(model: Any, path: str | Path) -> Path:
    """``model.save`` into memory, then an atomic write to ``path`` (a ``.zip``)."""
    buf = io.BytesIO()
    model.save(buf)
    return atomic_write_bytes(path, buf.getvalue())


# --- VecNormalize statistics ----------------------------------------------------------------


@njit(cache=True, inline="always")
def normalize_into(o, mean, std, clip_obs, out):
    """SB3's ``VecNormalize`` formula on one observation ``o`` into ``out`` (float32):
    ``clip((o - mean) / std, -clip_obs, clip_obs)`` in float64 as SB3 computes it, ``std =
    sqrt(var + epsilon)``; NaN stays NaN. The one home of the formula: the compiled actor
    (:func:`training.policies.mlp_actions`) inlines it too."""
    for i in range(o.shape[0]):
        z = (np.float64(o[i]) - mean[i]) / std[i]
        out[i] = np.float32(min(max(z, -clip_obs), clip_obs))


@njit(cache=True)
def _normalize_rows(obs, mean, std, clip_obs, out):
    for r in range(obs.shape[0]):
        normalize_into(obs[r], mean, std, clip_obs, out[r])


@dataclass(frozen=True)
class ObsNormalizer:
    """Frozen observation normalisation of a ``VecNormalize``, as plain arrays.

    :meth:`normalize_obs` is SB3's formula (:func:`normalize_into`).
    """

    mean: NDArray[np.float64]
    var: NDArray[np.float64]
    epsilon: float
    clip_obs: float
    norm_obs: bool

    @property
    def std(self) -> NDArray[np.float64]:
        """``sqrt(var + epsilon)`` in float64."""
        return np.sqrt(np.asarray(self.var, np.float64) + self.epsilon)

    def normalize_obs(self, obs: Any) -> NDArray[np.float32]:
        o = np.asarray(obs, dtype=np.float32)
        if not self.norm_obs:
            return o
        mean = np.ascontiguousarray(self.mean, np.float64).reshape(-1)
        if o.ndim == 0 or o.shape[-1] != mean.shape[0]:
            raise ValueError(
                f"observation width {o.shape[-1:]} does not match the statistics' {mean.shape}"
            )
        rows = np.ascontiguousarray(o.reshape(-1, o.shape[-1]))
        out = np.empty(rows.shape, np.float32)
        _normalize_rows(rows, mean, self.std, float(self.clip_obs), out)
        return out.reshape(o.shape)


def save_vecnormalize(vec_normalize: Any, path: str | Path) -> Path:
    """The statistics and settings of a ``VecNormalize`` as a ``.npz``, atomically."""
    vn = vec_normalize
    if not hasattr(vn.obs_rms, "mean"):
        raise ValueError("only Box observations are supported (no dict observation spaces)")
    data = _npz_bytes(
        format=np.array(_VN_FORMAT),
        obs_mean=np.asarray(vn.obs_rms.mean, dtype=np.float64),
        obs_var=np.asarray(vn.obs_rms.var, dtype=np.float64),
        obs_count=np.float64(vn.obs_rms.count),
        ret_mean=np.asarray(vn.ret_rms.mean, dtype=np.float64),
        ret_var=np.asarray(vn.ret_rms.var, dtype=np.float64),
        ret_count=np.float64(vn.ret_rms.count),
        clip_obs=np.float64(vn.clip_obs),
        clip_reward=np.float64(vn.clip_reward),
        gamma=np.float64(vn.gamma),
        epsilon=np.float64(vn.epsilon),
        norm_obs=np.bool_(vn.norm_obs),
        norm_reward=np.bool_(vn.norm_reward),
    )
    return atomic_write_bytes(path, data)


def _vn_arrays(path: str | Path, obs_shape: tuple[int, ...] | None) -> dict[str, np.ndarray]:
    d = _read_npz(path, "normalisation statistics", _VN_FORMAT)
    need = (
        "obs_mean",
        "obs_var",
        "obs_count",
        "ret_mean",
        "ret_var",
        "ret_count",
        "clip_obs",
        "clip_reward",
        "gamma",
        "epsilon",
        "norm_obs",
        "norm_reward",
    )
    missing = [k for k in need if k not in d]
    if missing:
        raise ValueError(f"normalisation statistics {path} lack {missing}")
    if d["obs_mean"].shape != d["obs_var"].shape or d["obs_mean"].dtype.kind != "f":
        raise ValueError(f"normalisation statistics {path}: bad obs_mean/obs_var arrays")
    if obs_shape is not None and tuple(d["obs_mean"].shape) != tuple(obs_shape):
        raise ValueError(
            f"normalisation statistics {path} are for observations of shape "
            f"{tuple(d['obs_mean'].shape)}, the env gives {tuple(obs_shape)}"
        )
    if not all(np.all(np.isfinite(d[k])) for k in need if d[k].dtype.kind == "f"):
        raise ValueError(f"normalisation statistics {path} hold non-finite values")
    return d


def load_obs_normalizer(
    path: str | Path, obs_shape: tuple[int, ...] | None = None
) -> ObsNormalizer:
    """The frozen observation normalisation saved by :func:`save_vecnormalize`.

    Raises
    ------
    ValueError
        Unreadable file, not this format, wrong shape, or non-finite values.
    """
    d = _vn_arrays(path, obs_shape)
    return ObsNormalizer(
        mean=d["obs_mean"].astype(np.float64),
        var=d["obs_var"].astype(np.float64),
        epsilon=float(d["epsilon"]),
        clip_obs=float(d["clip_obs"]),
        norm_obs=bool(d["norm_obs"]),
    )


def restore_vecnormalize(path: str | Path, venv: Any, *, norm_reward: bool) -> Any:
    """A training ``VecNormalize`` around ``venv`` with the statistics of ``path``."""
    from stable_baselines3.common.vec_env import VecNormalize

    d = _vn_arrays(path, venv.observation_space.shape)
    vn = VecNormalize(
        venv,
        training=True,
        norm_obs=bool(d["norm_obs"]),
        norm_reward=bool(norm_reward),
        clip_obs=float(d["clip_obs"]),
        clip_reward=float(d["clip_reward"]),
        gamma=float(d["gamma"]),
        epsilon=float(d["epsilon"]),
    )
    vn.obs_rms.mean = d["obs_mean"].astype(np.float64)
    vn.obs_rms.var = d["obs_var"].astype(np.float64)
    vn.obs_rms.count = float(d["obs_count"])
    vn.ret_rms.mean = d["ret_mean"].astype(np.float64)
    vn.ret_rms.var = d["ret_var"].astype(np.float64)
    vn.ret_rms.count = float(d["ret_count"])
    return vn


# --- replay buffers -----------------------------------------------------------------------


def save_replay_buffer(model: Any, path: str | Path) -> Path:
    """The arrays of ``model.replay_buffer`` (and its position) as a ``.npz``, atomically."""
    rb = model.replay_buffer
    arrays = {k: getattr(rb, k) for k in _RB_ARRAYS if getattr(rb, k, None) is not None}
    data = _npz_bytes(
        format=np.array(_RB_FORMAT), pos=np.int64(rb.pos), full=np.bool_(rb.full), **arrays
    )
    return atomic_write_bytes(path, data)


def load_replay_buffer(model: Any, path: str | Path) -> None:
    """Fill ``model.replay_buffer`` from :func:`save_replay_buffer`'s file.

    Raises
    ------
    ValueError
        Unreadable file, or arrays whose shapes or dtypes differ from the model's buffer.
    """
    d = _read_npz(path, "replay buffer", _RB_FORMAT)
    rb = model.replay_buffer
    for key in _RB_ARRAYS:
        ours = getattr(rb, key, None)
        if ours is None:
            continue
        got = d.get(key)
        if got is None or got.shape != ours.shape or got.dtype != ours.dtype:
            shape = None if got is None else (got.shape, str(got.dtype))
            raise ValueError(
                f"replay buffer {path}: {key} is {shape}, the model's buffer is "
                f"{(ours.shape, str(ours.dtype))}"
            )
    pos = int(d["pos"])
    if not 0 <= pos <= rb.buffer_size:
        raise ValueError(f"replay buffer {path}: position {pos} outside 0..{rb.buffer_size}")
    for key in _RB_ARRAYS:
        if getattr(rb, key, None) is not None:
            setattr(rb, key, np.array(d[key]))
    rb.pos = pos
    rb.full = bool(d["full"])


# --- SB3 model zips without cloudpickle ---------------------------------------------------


def _read_zip_data(p: Path) -> dict[str, Any]:
    try:
        with zipfile.ZipFile(p) as z:
            data = json.loads(z.read("data").decode("utf-8"))
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise ValueError(f"cannot read {p}: not an SB3 model zip ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"cannot read {p}: not an SB3 model zip ('data' is not a mapping)")
    return data


def saved_observation_shape(path: str | Path) -> tuple[int, ...] | None:
    """The observation shape an SB3 zip was trained on (from its readable JSON), if given."""
    space = _read_zip_data(Path(path)).get("observation_space")
    shape = space.get("_shape") if isinstance(space, dict) else None
    return tuple(int(x) for x in shape) if isinstance(shape, list) else None


def _is_pickled(item: Any) -> bool:
    return isinstance(item, dict) and ":serialized:" in item


def _policy_kwargs(item: dict[str, Any], p: Path) -> dict[str, Any]:
    """Rebuild pickled ``policy_kwargs`` from its readable fields (net_arch, activations)."""
    import torch.nn as nn

    from training.zoo_config import ACTIVATIONS

    out: dict[str, Any] = {}
    for key, value in item.items():
        if key.startswith(":"):
            continue
        m = _ACTIVATION.match(value) if isinstance(value, str) else None
        if m and m.group(1) in ACTIVATIONS:
            out[key] = getattr(nn, m.group(1))
        elif isinstance(value, str) and value.startswith("<"):
            raise ValueError(f"{p}: policy_kwargs[{key!r}] = {value} cannot be rebuilt safely")
        else:
            out[key] = value
    return out


_RECOMPUTED: frozenset[str] = frozenset(
    {
        "lr_schedule",
        "_last_obs",
        "_last_episode_starts",
        "_last_original_obs",
        "ep_info_buffer",
        "ep_success_buffer",
        "rollout_buffer_class",
        "replay_buffer_class",
        "action_noise",
    }
)
"""Pickled entries SB3 recomputes on load or on the next ``learn``: rebuilt as None."""

_SCHEDULES: dict[str, Any] = {
    "learning_rate": 0.0,
    "clip_range": 0.2,
    "clip_range_vf": None,
    "train_freq": 1,
}
"""Pickled settings and their value when the caller gives none (evaluation ignores them)."""


def _target_entropy(settings: dict[str, Any], action_space: Any) -> float:
    """TQC's ``target_entropy``, which it keeps as a numpy scalar (so SB3 pickles it): the
    run's setting, or for ``'auto'`` (the default) ``-dim(action)``, the value TQC's and
    SAC's ``'auto'`` gives."""
    value = settings.get("target_entropy", "auto")
    return -float(np.prod(action_space.shape)) if value == "auto" else float(value)


def _policy_class(algo: str, item: dict[str, Any], p: Path) -> Any:
    """SB3's ``MlpPolicy`` of ``algo``, if the readable fields name that class."""
    policy_cls = sb3_class(algo).policy_aliases["MlpPolicy"]
    init = re.match(r"<function (\w+)\.__init__", str(item.get("__init__", "")))
    named = init.group(1) if init else None
    if item.get("__module__") != policy_cls.__module__ or named != policy_cls.__name__:
        raise ValueError(f"{p}: policy class is not SB3's {algo.upper()} MlpPolicy")
    return policy_cls


def _checked_space(key: str, item: dict[str, Any], space: Any, p: Path) -> Any:
    """The env's ``space``, if the recorded shape and dtype agree with it."""
    shape = item.get("_shape")
    if shape is not None and tuple(shape) != tuple(space.shape):
        raise ValueError(
            f"{p} was trained on {key.split('_')[0]}s of shape {tuple(shape)}, "
            f"the env's are {tuple(space.shape)}"
        )
    if item.get("dtype") not in (None, str(space.dtype)):
        raise ValueError(f"{p}: {key} dtype {item.get('dtype')} != {space.dtype}")
    return space


def _rebuilt_objects(
    algo: str, data: dict[str, Any], p: Path, spaces: tuple[Any, Any], settings: dict[str, Any]
) -> dict[str, Any]:
    """SB3 ``custom_objects`` that replace every pickled entry of ``data``."""
    out: dict[str, Any] = {}
    unknown = []
    for key, item in data.items():
        if not _is_pickled(item):
            continue
        if key == "policy_class":
            out[key] = _policy_class(algo, item, p)
        elif key in ("observation_space", "action_space"):
            out[key] = _checked_space(key, item, spaces[key == "action_space"], p)
        elif key == "policy_kwargs":
            out[key] = _policy_kwargs(item, p)
        elif key in _SCHEDULES:
            out[key] = settings.get(key, _SCHEDULES[key])
        elif key == "target_entropy":
            out[key] = _target_entropy(settings, spaces[1])
        elif key in _RECOMPUTED:
            out[key] = None
        else:
            unknown.append(key)
    if unknown:
        raise ValueError(
            f"{p} holds pickled objects seff-gym does not rebuild ({', '.join(unknown)}); "
            "it will not unpickle them (see docs/security.md)"
        )
    return out


def load_algo(
    algo: str,
    path: str | Path,
    *,
    spaces: tuple[Any, Any],
    env: Any = None,
    settings: dict[str, Any] | None = None,
    device: str = "cpu",
) -> Any:
    """Load an SB3 zip without unpickling anything (see the module docstring).

    Parameters
    ----------
    algo : str
        One of :data:`training.algorithms.ALGOS`.
    path : path
        The model zip.
    spaces : (observation_space, action_space)
        The env's spaces; they replace the pickled ones (shapes and dtypes must match).
    env : VecEnv, optional
        Env to continue training in.
    settings : dict, optional
        Values for pickled schedules (``learning_rate``, ``clip_range``, ``train_freq``)
        when training continues; evaluation needs none.
    device : str
        Torch device.

    Raises
    ------
    ValueError
        Unknown algo, missing file, not an SB3 zip of ``algo``, spaces that differ from the
        env's, or a pickled object that cannot be rebuilt safely.
    """
    cls = sb3_class(algo)
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"model file not found: {p}")
    try:
        data = _read_zip_data(p)
        custom = _rebuilt_objects(algo, data, p, spaces, dict(settings or {}))
    except ValueError as exc:
        raise ValueError(f"cannot load {algo.upper()} model: {exc}") from None
    if "policy_class" not in custom:
        raise ValueError(f"cannot load {algo.upper()} model {p}: no SB3 policy class")
    try:
        return cls.load(p, env=env, device=device, custom_objects=custom)
    except Exception as exc:  # corrupt weights, wrong algo, incompatible network, ...
        raise ValueError(f"cannot load {algo.upper()} model {p}: {exc}") from exc
