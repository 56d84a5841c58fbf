"""SeffVectorEnv: make_vec modes, equivalence with SeffEnv, autoreset, errors, soak."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv

import seff_gym  # noqa: F401  (registers the ids)
from seff_gym.envs import SeffEnv, SeffVectorEnv
from seff_gym.envs.attitude.config import EnvConfig

IDS = ("seff_gym/SeffTracking-v0", "seff_gym/SeffSunTracking-v0")
INFO_KEYS = (
    "S_eff",
    "S_d",
    "e_e",
    "e_s",
    "sun_projection",
    "torque",
    "mode",
    "saturated",
    "tumbled",
    "t",
)


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_vector_entry_point(env_id):
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(venv, SeffVectorEnv)
    assert venv.config.sun_pointing == (env_id == IDS[1])
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = venv.reset(seed=0)
    assert obs.shape == (3, 12) and obs.dtype == np.float32
    assert venv.observation_space.contains(obs)
    assert np.array_equal(obs[0], obs[1])  # paper case: all sub-envs start alike
    obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
    assert rew.shape == term.shape == trunc.shape == (3,)
    assert term.dtype == trunc.dtype == np.bool_
    for key in INFO_KEYS:
        assert info[key].shape[0] == 3 and info["_" + key].all()
    assert info["torque"].shape == (3, 3)


@pytest.mark.parametrize(("mode", "cls"), [("sync", SyncVectorEnv), ("async", AsyncVectorEnv)])
def test_make_vec_sync_and_async(mode, cls):
    # This process may already run numba's OpenMP pool (parallel kernels of other tests),
    # which fork()ed workers cannot inherit: use spawned workers here; plain fork in a
    # fresh process is checked by test_async_with_fork_in_a_fresh_process.
    kwargs = {"vector_kwargs": {"context": "spawn"}} if mode == "async" else {}
    venv = gym.make_vec(IDS[0], num_envs=2, vectorization_mode=mode, reference="random", **kwargs)
    try:
        assert isinstance(venv, cls)
        obs, _ = venv.reset(seed=1)
        assert obs.shape == (2, 12)
        assert not np.array_equal(obs[0], obs[1])  # seeds 1 and 2
        for _ in range(3):
            obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.all((rew >= 0) & (rew <= 1))
        assert info["S_eff"].shape == (2,)
    finally:
        venv.close()


def test_async_with_fork_in_a_fresh_process():
    """The single env never starts numba's thread pool, so default (fork) workers work."""
    code = (
        "import gymnasium as gym, numpy as np, seff_gym\n"
        "v = gym.make_vec('seff_gym/SeffSunTracking-v0', num_envs=2, vectorization_mode='async')\n"
        "v.reset(seed=0)\n"
        "o = v.step(np.zeros((2, 3), np.float32))[0]\n"
        "v.close()\n"
        "assert o.shape == (2, 12)\n"
        "print('ok')\n"
    )
    root = Path(__file__).resolve().parents[3]
    env = {**os.environ, "PYTHONPATH": str(root) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env, cwd=root
    )
    assert res.returncode == 0 and "ok" in res.stdout, res.stderr[-2000:]


def _single_rollouts(config, seeds, actions):
    """SeffEnvs driven like a NEXT_STEP-autoreset vector env."""
    envs = [SeffEnv(config) for _ in seeds]
    first = [env.reset(seed=s) for env, s in zip(envs, seeds, strict=True)]
    done = [False] * len(envs)
    steps = []
    for a in actions:
        row = []
        for i, env in enumerate(envs):
            if done[i]:
                obs, info = env.reset()
                row.append((obs, 0.0, False, False, info))
                done[i] = False
            else:
                obs, r, term, trunc, info = env.step(a[i])
                row.append((obs, r, term, trunc, info))
                done[i] = term or trunc
        steps.append(row)
    return first, steps


@pytest.mark.parametrize(
    "config",
    [
        EnvConfig(),  # the paper's case
        EnvConfig(
            sun_pointing=True, reference="random", initial_state="random", episode_seconds=1.5
        ),
        EnvConfig(
            reference="mixed",
            initial_state="random",
            episode_seconds=1.0,
            max_rate=0.3,
            control_substeps=3,
        ),
    ],
)
def test_vector_env_matches_single_envs_step_for_step(config):
    n, n_steps = 4, 60
    actions = np.random.default_rng(0).uniform(-1.3, 1.3, (n_steps, n, 3))
    first, steps = _single_rollouts(config, [10 + i for i in range(n)], actions)
    venv = SeffVectorEnv(n, config)
    obs, info = venv.reset(seed=10)
    assert np.array_equal(obs, np.stack([f[0] for f in first]))
    resets = 0
    for a, row in zip(actions, steps, strict=True):
        obs, rew, term, trunc, info = venv.step(a)
        for i, (o, r, te, tr, inf) in enumerate(row):
            assert np.array_equal(obs[i], o)
            assert rew[i] == r and term[i] == te and trunc[i] == tr
            for key in INFO_KEYS:
                assert np.array_equal(info[key][i], inf[key]), key
        resets += int(np.sum(term | trunc))
    if config.episode_seconds < 40:
        assert resets >= n  # autoreset exercised


def test_per_env_references_differ_and_autoreset_draws_new_ones():
    venv = SeffVectorEnv(8, reference="random", episode_seconds=0.2)
    venv.reset(seed=0)
    refs = venv.references
    assert len({(r.offset, r.amplitudes) for r in refs}) == 8
    zero = np.zeros((8, 3))
    venv.step(zero)
    _, _, _, trunc, info = venv.step(zero)
    assert trunc.all() and np.allclose(info["t"], 0.2)
    obs, rew, term, trunc, info = venv.step(zero)  # NEXT_STEP autoreset
    assert np.all(rew == 0.0) and not term.any() and not trunc.any()
    assert np.all(info["t"] == 0.0)
    assert all(a != b for a, b in zip(refs, venv.references, strict=True))


def test_partial_reset_with_mask():
    venv = SeffVectorEnv(3, initial_state="random")
    venv.reset(seed=0)
    for _ in range(5):
        venv.step(np.full((3, 3), 0.5))
    before = venv.rows.states.copy()
    obs, info = venv.reset(options={"reset_mask": np.array([False, True, False])})
    assert np.array_equal(venv.rows.states[[0, 2]], before[[0, 2]])
    assert info["t"][1] == 0.0 and info["t"][0] > 0.0


def test_bad_inputs_raise():
    venv = SeffVectorEnv(2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.array([[0, 0, 0], [0, np.nan, 0]]))
    with pytest.raises(ValueError, match="unknown reset option"):
        venv.reset(options={"bogus": 1})
    with pytest.raises(ValueError, match="reference"):
        venv.reset(options={"reference": "zigzag"})
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.array([1, 0])})
    with pytest.raises(ValueError, match="num_envs"):
        SeffVectorEnv(0)
    with pytest.raises(ValueError, match="render"):
        SeffVectorEnv(2, render_mode="rgb_array")
    with pytest.raises(TypeError, match="unexpected keyword argument 'torqe_limit'"):
        SeffVectorEnv(2, torqe_limit=1.0)


def test_max_episode_steps_from_make_vec_caps_the_episode():
    venv = gym.make_vec(
        IDS[0], num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=5
    )
    venv.reset(seed=0)
    for k in range(5):
        _, _, _, trunc, _ = venv.step(np.zeros((2, 3)))
        assert trunc.all() == (k == 4)


def test_soak_parallel_batch():
    """Enough sub-envs for the threaded kernel; random actions, tumbles and autoresets."""
    n = 64
    venv = SeffVectorEnv(n, reference="mixed", initial_state="random", max_rate=0.5)
    obs, _ = venv.reset(seed=123)
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(100):
        obs, rew, term, trunc, info = venv.step(rng.uniform(-1.5, 1.5, (n, 3)))
        assert venv.observation_space.contains(obs)
        assert np.all(np.isfinite(rew)) and np.all((rew >= 0) & (rew <= 1))
        for key in ("S_eff", "S_d", "e_e", "e_s", "sun_projection", "torque", "t"):
            assert np.all(np.isfinite(info[key])), key
        ends += int(np.sum(term | trunc))
    assert ends > 0
