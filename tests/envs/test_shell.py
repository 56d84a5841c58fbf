"""The native env shell: every registered id (``ALL_IDS``) keeps the same conventions.

Each test is parametrised over ``seff_gym.envs.registration.ALL_IDS``, so an id added there
inherits it: keyword errors in Python's wording, clipped and counted actions, numpy infos
with the same keys at reset and step (and in the vector env, with ``'_key'`` masks), seeds
and reset masks, and Gymnasium's three autoreset modes, each bit-identical to
``SyncVectorEnv`` over the single env.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.envs.registration import ALL_IDS, CONSTELLATION_ID, FORMATION_ID
from seff_gym.envs.shell import (
    AUTORESET_MODES,
    ModelEnv,
    ModelVectorEnv,
    check_max_episode_steps,
    check_options,
    seed_list,
)

#: short episodes that end within the runs below (attitude 15 steps, formation and
#: constellation 10)
SHORT = {
    "attitude": {"episode_seconds": 1.5, "initial_state": "random", "reference": "random"},
    "formation": {"control_period": 600.0, "episode_seconds": 6000.0, "task": "mixed"},
    "constellation": {"n_satellites": 3, "episode_seconds": 36000.0},
}
FAMILY = {FORMATION_ID: "formation", CONSTELLATION_ID: "constellation"}


def _short(env_id: str) -> dict:
    return dict(SHORT[FAMILY.get(env_id, "attitude")])


def _classes(env_id: str) -> tuple[str, str]:
    spec = gym.spec(env_id)
    return spec.entry_point.rsplit(":", 1)[1], spec.vector_entry_point.rsplit(":", 1)[1]


def _native(env_id: str, n: int, **kwargs) -> ModelVectorEnv:
    venv = gym.make_vec(
        env_id, n, vectorization_mode="vector_entry_point", **{**_short(env_id), **kwargs}
    )
    assert isinstance(venv, ModelVectorEnv)
    return venv


def _dim(env) -> int:
    space = getattr(env, "single_action_space", env.action_space)
    return space.shape[0]


def _compare_infos(native: dict, sync: dict) -> None:
    """Same keys and masks; equal values where the mask is set, zeros elsewhere (where
    ``SyncVectorEnv`` has zeros, or None in its object arrays of numpy bools)."""
    assert set(native) == set(sync), set(native) ^ set(sync)
    for key in (k for k in sync if not k.startswith("_")):
        mask = sync["_" + key]
        np.testing.assert_array_equal(native["_" + key], mask, err_msg=key)
        if key == "final_obs":
            for x, y in zip(native[key], sync[key], strict=True):
                assert (x is None and y is None) or np.array_equal(x, y)
        elif key == "final_info":
            _compare_infos(native[key], sync[key])
        else:
            value = np.asarray(native[key])
            want = np.asarray(sync[key])
            np.testing.assert_array_equal(value[mask].astype(want.dtype), want[mask], err_msg=key)
            assert not value[~mask].any(), key


# ---------------------------------------------------------------------- construction
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_unknown_keyword_is_a_type_error_in_pythons_wording(env_id):
    single, vector = _classes(env_id)
    with pytest.raises(
        TypeError, match=rf"^{single} got an unexpected keyword argument 'frameskip'"
    ):
        gym.make(env_id, frameskip=4)
    with pytest.raises(
        TypeError, match=rf"^{vector} got an unexpected keyword argument 'frameskip'"
    ):
        gym.make_vec(env_id, 2, vectorization_mode="vector_entry_point", frameskip=4)
    with pytest.raises(
        TypeError, match=rf"^{single} got an unexpected keyword argument 'frameskip'"
    ):
        gym.make_vec(env_id, 2, vectorization_mode="sync", frameskip=4)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_bad_construction_values_name_the_argument(env_id):
    with pytest.raises(ValueError, match="autoreset_mode"):
        _native(env_id, 2, autoreset_mode="Sometimes")
    with pytest.raises(ValueError, match="max_episode_steps"):
        _native(env_id, 2, max_episode_steps=0)
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec(env_id, 0, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="render"):
        _native(env_id, 2, render_mode="rgb_array")
    with pytest.raises(ValueError, match="render_mode"):
        gym.make(env_id, render_mode="ascii")


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_max_episode_steps_caps_the_single_env_too(env_id):
    cls = type(gym.make(env_id).unwrapped)
    env = cls(max_episode_steps=3, **{**gym.spec(env_id).kwargs, **_short(env_id)})
    env.reset(seed=0)
    zero = np.zeros(_dim(env), np.float32)
    assert [env.step(zero)[3] for _ in range(3)] == [False, False, True]


@pytest.mark.parametrize("mode", AUTORESET_MODES)
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_make_vec_takes_every_autoreset_mode_as_a_keyword(env_id, mode):
    for value in (mode, mode.value):
        venv = _native(env_id, 3, autoreset_mode=value)
        assert venv.autoreset_mode == mode == venv.metadata["autoreset_mode"]
        assert isinstance(venv.autoreset_mode, AutoresetMode)


# ---------------------------------------------------------------------- actions
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_actions_outside_the_box_are_clipped_and_counted(env_id):
    a, b = gym.make(env_id, **_short(env_id)), gym.make(env_id, **_short(env_id))
    d = _dim(a)
    a.reset(seed=4)
    b.reset(seed=4)
    big = np.full(d, 3.0, np.float32)
    big[0] = -2.5
    oa, ra, ta, ua, ia = a.step(big)
    ob, rb, tb, ub, ib = b.step(np.clip(big, -1.0, 1.0))
    np.testing.assert_array_equal(oa, ob)
    assert (ra, ta, ua) == (rb, tb, ub)
    assert ia["saturated"] == d and ib["saturated"] == 0
    assert type(ia["saturated"]) is np.int64
    # non-finite: ValueError naming the action, nothing stepped
    for bad in (np.nan, np.inf):
        act = np.zeros(d, np.float32)
        act[-1] = bad
        with pytest.raises(ValueError, match="action"):
            a.step(act)
    np.testing.assert_array_equal(a.step(np.zeros(d))[0], b.step(np.zeros(d))[0])

    va, vb = _native(env_id, 2), _native(env_id, 2)
    va.reset(seed=4)
    vb.reset(seed=4)
    big2 = np.stack([big, np.zeros(d, np.float32)])
    oa, ra, *_, ia = va.step(big2)
    ob, rb, *_, ib = vb.step(np.clip(big2, -1.0, 1.0))
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ra, rb)
    assert ia["saturated"].tolist() == [d, 0] and not ib["saturated"].any()
    big2[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions must be finite \(rows \[1\]"):
        va.step(big2)
    with pytest.raises(ValueError, match="shape"):
        va.step(np.zeros((3, d)))


# ---------------------------------------------------------------------- info
def _check_scalar_info(i0: dict, i1: dict) -> None:
    assert set(i0) == set(i1), set(i0) ^ set(i1)
    for key in i0:
        for info in (i0, i1):
            value = info[key]
            assert isinstance(value, (np.generic, np.ndarray)), (key, type(value))
            assert np.asarray(value).dtype.kind in "fbi", key
        assert np.asarray(i0[key]).dtype == np.asarray(i1[key]).dtype, key
        assert np.shape(i0[key]) == np.shape(i1[key]), key


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_info_is_numpy_with_the_same_keys_at_reset_and_step_single_and_vector(env_id):
    env = gym.make(env_id, **_short(env_id))
    d = _dim(env)
    _, i0 = env.reset(seed=0)
    _, _, _, _, i1 = env.step(np.full(d, 0.5, np.float32))
    _check_scalar_info(i0, i1)
    n = 3
    venv = _native(env_id, n)
    _, v0 = venv.reset(seed=0)
    _, _, _, _, v1 = venv.step(np.full((n, d), 0.5, np.float32))
    for info in (v0, v1):
        keys = {k for k in info if not k.startswith("_")}
        assert keys == set(i0), keys ^ set(i0)
        assert set(info) == keys | {"_" + k for k in keys}
        for key in keys:
            value = info[key]
            assert isinstance(value, np.ndarray), key
            assert value.shape == (n, *np.shape(i0[key])), key
            assert value.dtype == np.asarray(i0[key]).dtype, key
            mask = info["_" + key]
            assert mask.dtype == np.bool_ and mask.shape == (n,) and mask.all(), key


@pytest.mark.parametrize(
    "env_id,kwargs",
    [(i, {}) for i in ALL_IDS]
    + [
        (
            FORMATION_ID,
            {"inner_loop": "attitude", "inner_controller": "baselines:BacksteppingTracking"},
        )
    ],
)
def test_every_info_key_and_observation_entry_is_documented(env_id, kwargs):
    """The env cards print ``model.info_doc`` and ``model.observation_labels()``: every key
    an id emits has a unit and a meaning, and every observation entry a distinct label."""
    env = gym.make(env_id, **_short(env_id), **kwargs)
    model = env.unwrapped.model
    _, info = env.reset(seed=0)
    missing = set(info) - set(model.info_doc)
    assert not missing, f"info keys without a line in info_doc: {sorted(missing)}"
    for key, text in model.info_doc.items():
        assert text.startswith("[") and "] " in text and len(text) > 10, key
    labels = model.observation_labels()
    assert len(labels) == env.observation_space.shape[0]
    assert len(set(labels)) == len(labels) and all(labels)


# ---------------------------------------------------------------------- seeds, masks, options
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_seeds_masks_and_options(env_id):
    n = 3
    venv = _native(env_id, n)
    obs_int, _ = venv.reset(seed=20)
    obs_list, _ = venv.reset(seed=[20, 21, 22])
    np.testing.assert_array_equal(obs_int, obs_list)
    single = gym.make(env_id, **_short(env_id))
    for i in range(n):
        np.testing.assert_array_equal(obs_int[i], single.reset(seed=20 + i)[0])
    for bad in (True, [1, 2], [1, 2, True], -1, "7"):
        with pytest.raises(ValueError, match="seed"):
            venv.reset(seed=bad)
    with pytest.raises(ValueError, match="seed"):
        single.reset(seed=True)
    for bad in (np.array([1, 0, 1]), np.array([True, False]), "all"):
        with pytest.raises(ValueError, match="reset_mask"):
            venv.reset(options={"reset_mask": bad})
    for env in (single, venv):
        with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['bogus'\]; accepted"):
            env.reset(options={"bogus": 1})
        with pytest.raises(ValueError, match="options must be a dict"):
            env.reset(options=[("bogus", 1)])
    # a masked reset leaves the other rows as they were
    venv.reset(seed=1)
    d = _dim(single)
    for _ in range(3):
        obs, *_ = venv.step(np.full((n, d), 0.3, np.float32))
    again, info = venv.reset(options={"reset_mask": np.array([False, True, False])})
    np.testing.assert_array_equal(again[[0, 2]], obs[[0, 2]])
    assert info["t"][1] == 0.0 and info["t"][0] > 0.0


# ---------------------------------------------------------------------- autoreset
@pytest.mark.parametrize("cap", [None, 7], ids=["episode_seconds", "max_episode_steps"])
@pytest.mark.parametrize("mode", AUTORESET_MODES)
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_every_autoreset_mode_matches_sync_vector_env_bit_for_bit(env_id, mode, cap):
    """Episodes end mid-run (sub-env 0 is also reset early, so the rows end at different
    steps); the native env equals ``SyncVectorEnv`` over the single env step for step."""
    n, steps = 3, 36
    kwargs = {} if cap is None else {"max_episode_steps": cap}
    native = _native(env_id, n, autoreset_mode=mode, **kwargs)
    sync = gym.make_vec(
        env_id,
        n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        **_short(env_id),
        **kwargs,
    )
    o1, i1 = native.reset(seed=7)
    o2, i2 = sync.reset(seed=7)
    np.testing.assert_array_equal(o1, o2)
    _compare_infos(i1, i2)
    rng = np.random.default_rng(0)
    d = _dim(native)
    ends = 0
    for k in range(steps):
        if k == 4:  # stagger: sub-env 0 starts over
            mask = np.array([True] + [False] * (n - 1))
            o1, _ = native.reset(options={"reset_mask": mask})
            o2, _ = sync.reset(options={"reset_mask": mask.copy()})
            np.testing.assert_array_equal(o1[mask], o2[mask])
        a = rng.uniform(-1.2, 1.2, (n, d)).astype(np.float32)
        r1 = native.step(a)
        r2 = sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
            assert x.dtype == y.dtype
        _compare_infos(r1[4], r2[4])
        ended = r1[2] | r1[3]
        ends += int(ended.sum())
        if mode == AutoresetMode.DISABLED and ended.any():
            with pytest.raises(ValueError, match="DISABLED"):
                native.step(a)
            o1, _ = native.reset(options={"reset_mask": ended})
            o2, _ = sync.reset(options={"reset_mask": ended.copy()})
            np.testing.assert_array_equal(o1[ended], o2[ended])
        if mode == AutoresetMode.SAME_STEP and ended.any():
            assert r1[4]["_final_obs"].tolist() == ended.tolist()
    assert ends >= 2 * n  # every sub-env ended at least twice


# ---------------------------------------------------------------------- the shell's checks
def test_shell_checks_directly():
    table = {"x": lambda name, v: int(v)}
    assert check_options(table, None) == {} and check_options(table, {"x": "3"}) == {"x": 3}
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['y'\]"):
        check_options(table, {"x": 1, "y": 2})
    assert seed_list(None, 2) == [None, None] and seed_list(np.int64(5), 2) == [5, 6]
    assert seed_list([None, 3], 2) == [None, 3]
    assert check_max_episode_steps(None) is None and check_max_episode_steps(5.0) == 5
    for bad in (0, 2.5, True, float("nan"), "3"):
        with pytest.raises(ValueError, match="max_episode_steps"):
            check_max_episode_steps(bad)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_every_id_is_a_shell(env_id):
    env = gym.make(env_id)
    assert isinstance(env.unwrapped, ModelEnv)
    assert env.unwrapped.model.reset_options is _native(env_id, 1).model.reset_options
