"""The SB3 adapter over the native vector env: SB3's vec-env checks and DummyVecEnv equality.

The checks mirror Stable-Baselines3's own ``tests/test_vec_envs.py`` (terminal
observation only on done, the reset observation in its place, custom calls, wrappers
VecNormalize / VecFrameStack / VecCheckNan) on our env, and every trajectory is compared
bit for bit with ``DummyVecEnv`` of ``gym.make`` envs seeded by ``make_vec_env``.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import (  # noqa: E402
    DummyVecEnv,
    VecCheckNan,
    VecFrameStack,
    VecNormalize,
)

from seff_gym.envs import SeffVectorEnv  # noqa: E402
from seff_gym.envs.formation.vector import FormationVectorEnv  # noqa: E402
from training.sb3_vec_env import SeffSb3VecEnv, make_sb3_vec_env  # noqa: E402

TRACK = "seff_gym/SeffTracking-v0"
SUN = "seff_gym/SeffSunTracking-v0"
SHORT = {"reference": "mixed", "initial_state": "random", "episode_seconds": 2.0}
# a weak satellite limit: full torque tumbles it within a few steps (termination)
TUMBLE = {**SHORT, "max_rate": 0.05, "torque_limit": 0.05}


def _pair(env_id, n, seed, kwargs):
    ours = make_sb3_vec_env(env_id, n, seed=seed, env_kwargs=kwargs)
    ref = make_vec_env(env_id, n_envs=n, seed=seed, env_kwargs=kwargs, vec_env_cls=DummyVecEnv)
    return ours, ref


def _same_infos(ia: list[dict], ib: list[dict]) -> None:
    assert len(ia) == len(ib)
    for a, b in zip(ia, ib, strict=True):
        keys_b = set(b) - {"episode"}  # Monitor's, compared below (but its wall time)
        assert set(a) - {"episode"} == keys_b
        for k in keys_b:
            assert np.array_equal(a[k], b[k]), k
        assert ("episode" in a) == ("episode" in b)
        if "episode" in b:
            assert a["episode"]["l"] == b["episode"]["l"]
            assert a["episode"]["r"] == b["episode"]["r"]  # float64 sums, as Monitor


def _run_both(ours, ref, n_steps, rng, scale=1.0):
    assert np.array_equal(ours.reset(), ref.reset())
    _same_infos(ours.unwrapped.reset_infos, ref.unwrapped.reset_infos)
    n = ours.num_envs
    seen_done = seen_term = 0
    for _ in range(n_steps):
        act = (scale * rng.uniform(-1, 1, (n, 3))).astype(np.float32)
        oa, ra, da, ia = ours.step(act)
        ob, rb, db, ib = ref.step(act)
        assert oa.dtype == ob.dtype and ra.dtype == rb.dtype and da.dtype == db.dtype
        assert np.array_equal(oa, ob)
        assert np.array_equal(ra, rb)
        assert np.array_equal(da, db)
        _same_infos(ia, ib)
        _same_infos(ours.unwrapped.reset_infos, ref.unwrapped.reset_infos)
        seen_done += int(da.sum())
        seen_term += sum(not i["TimeLimit.truncated"] for i, d in zip(ia, da, strict=True) if d)
    return seen_done, seen_term


@pytest.mark.parametrize("env_id", [TRACK, SUN])
def test_bit_for_bit_against_dummy_vec_env_truncation(env_id):
    ours, ref = _pair(env_id, 3, 7, SHORT)
    done, term = _run_both(ours, ref, 45, np.random.default_rng(0))
    assert done == 6 and term == 0  # two 20-step episodes each, all truncated


def test_bit_for_bit_against_dummy_vec_env_termination():
    ours, ref = _pair(TRACK, 4, 11, TUMBLE)
    done, term = _run_both(ours, ref, 40, np.random.default_rng(1), scale=1.0)
    assert term > 0  # tumbles happen (terminated, not TimeLimit.truncated)


def test_terminal_observation_convention():
    """SB3's test_vecenv_terminal_obs on our env: terminal obs only when done, and the
    returned observation is the new episode's first (t = 0, its reset obs)."""
    n = 3
    venv = SeffSb3VecEnv(SeffVectorEnv(n, episode_seconds=0.5, reference="mixed"))
    venv.seed(0)
    prev = venv.reset()
    zero = np.zeros((n, 3), np.float32)
    for step in range(1, 12):
        obs, rew, done, infos = venv.step(zero)
        assert obs.shape == (n, 12) and rew.shape == (n,) and done.shape == (n,)
        assert len(infos) == n
        assert done.all() == (step % 5 == 0) and (done.all() or not done.any())
        for i in range(n):
            if done[i]:
                term = infos[i]["terminal_observation"]
                assert term.shape == (12,) and not np.shares_memory(term, obs)
                assert infos[i]["TimeLimit.truncated"] is True
                assert infos[i]["t"] == pytest.approx(0.5)
                assert venv.reset_infos[i]["t"] == 0.0
                assert not np.array_equal(term, obs[i])
            else:
                assert "terminal_observation" not in infos[i]
                assert infos[i]["TimeLimit.truncated"] is False
        prev = obs
    assert prev is not None


def test_vec_normalize_and_frame_stack_match_dummy():
    ours, ref = _pair(TRACK, 2, 3, SHORT)
    ours = VecFrameStack(VecNormalize(ours, gamma=0.99), n_stack=2)
    ref = VecFrameStack(VecNormalize(ref, gamma=0.99), n_stack=2)
    _run_both(ours, ref, 25, np.random.default_rng(2))
    vn_a, vn_b = ours.venv, ref.venv
    assert np.array_equal(vn_a.obs_rms.mean, vn_b.obs_rms.mean)
    assert np.array_equal(vn_a.ret_rms.var, vn_b.ret_rms.var)


def test_reset_options_and_seeds_as_sb3():
    ours, ref = _pair(TRACK, 3, 5, SHORT)
    for v in (ours, ref):
        v.set_options({"reference": "paper", "initial_state": "paper"})
    _run_both(ours, ref, 3, np.random.default_rng(3))
    per_env = [{"reference": "paper"}, {}, {"initial_state": "paper"}]
    for v in (ours, ref):
        v.set_options(per_env)
        v.seed(40)
    _run_both(ours, ref, 3, np.random.default_rng(4))
    # options and seeds are used once: a plain reset continues each generator
    _run_both(ours, ref, 2, np.random.default_rng(5))


def test_custom_calls_and_spaces():
    venv = SeffSb3VecEnv(SeffVectorEnv(3))
    assert venv.seed(0) == [0, 1, 2]
    obs = venv.reset()
    for o in obs:
        assert venv.observation_space.contains(o)
    assert venv.get_attr("render_mode") == [None] * 3
    cfgs = venv.get_attr("config", indices=[0, 2])
    assert len(cfgs) == 2 and cfgs[0].torque_limit == 0.005
    venv.set_attr("render_mode", None)
    with pytest.raises(ValueError, match="indices"):
        venv.set_attr("render_mode", None, indices=[0])
    refs = venv.env_method("__getattribute__", "references", indices=1)
    assert len(refs) == 1 and len(refs[0]) == 3
    assert venv.env_is_wrapped(VecNormalize) == [False] * 3
    assert venv.get_images() == [None] * 3
    with pytest.warns(UserWarning, match="render_mode"):
        assert venv.render() is None
    with pytest.raises(ValueError, match="step_async"):
        venv.step_wait()
    with pytest.raises(ValueError, match="ModelVectorEnv"):
        SeffSb3VecEnv(object())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown env id"):
        make_sb3_vec_env("seff_gym/Nope-v0", 2)
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        make_sb3_vec_env(TRACK, 2, env_kwargs={"bogus": 1})


def test_any_model_vector_env_in_next_step_or_disabled_mode():
    """The adapter takes any native shell (here the formation env's) and resets ended
    sub-envs itself: NEXT_STEP and DISABLED give the same trajectory, SAME_STEP is refused."""
    fshort = {"control_period": 600.0, "episode_seconds": 3000.0, "task": "mixed"}
    runs = []
    for mode in ("NextStep", "Disabled"):
        venv = SeffSb3VecEnv(FormationVectorEnv(2, autoreset_mode=mode, **fshort))
        venv.seed(3)
        out = [venv.reset()]
        for k in range(12):
            obs, rew, done, infos = venv.step(np.full((2, 1), np.cos(k), np.float32))
            out += [obs, rew, done.astype(np.float64)]
            if done.any():
                assert "terminal_observation" in infos[0] and infos[0]["saturated"] == 0
        runs.append(np.concatenate([np.ravel(x) for x in out]))
    np.testing.assert_array_equal(runs[0], runs[1])
    with pytest.raises(ValueError, match="autoreset_mode"):
        SeffSb3VecEnv(SeffVectorEnv(2, autoreset_mode="SameStep"))


def test_env_info_off_keeps_sb3_keys_and_trajectory():
    full = SeffSb3VecEnv(SeffVectorEnv(2, **SHORT))
    lean = SeffSb3VecEnv(SeffVectorEnv(2, **SHORT), env_info=False)
    for v in (full, lean):
        v.seed(9)
    assert np.array_equal(full.reset(), lean.reset())
    act = np.full((2, 3), 0.3, np.float32)
    for _ in range(21):
        a, b = full.step(act), lean.step(act)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert set(b[3][0]) == {"TimeLimit.truncated"}
    assert "terminal_observation" in b[3][0] or not b[2][0]


def test_ppo_learns_through_vec_check_nan_and_vec_normalize(tmp_path):
    from stable_baselines3 import PPO

    venv = make_sb3_vec_env(TRACK, 4, seed=0, env_kwargs=SHORT, monitor_dir=tmp_path)
    venv = VecNormalize(VecCheckNan(venv, raise_exception=True), norm_reward=False)
    model = PPO(
        "MlpPolicy",
        venv,
        n_steps=16,
        batch_size=32,
        n_epochs=1,
        seed=0,
        device="cpu",
        policy_kwargs={"net_arch": [8]},
    )
    model.learn(128)
    assert model.num_timesteps == 128
    assert len(model.ep_info_buffer) >= 4  # the adapter's episode statistics reach SB3
    lines = (tmp_path / "vec.monitor.csv").read_text().splitlines()
    assert lines[1] == "r,l,t" and len(lines) >= 2 + 4


def test_train_native_and_dummy_give_the_same_agent(tmp_path):
    """``seff-gym train --vec-env native`` (the default) trains exactly what
    ``--vec-env dummy`` trains: same trajectories, same updates, same evaluations."""
    import torch

    from training.serialization import load_algo
    from training.train import TrainConfig, train

    outs = {}
    for vec in ("native", "dummy"):
        cfg = TrainConfig(
            algo="ppo",
            seed=2,
            total_timesteps=128,
            out_dir=tmp_path / vec,
            n_envs=2,
            eval_freq=64,
            eval_episodes=1,
            checkpoint_freq=0,
            progress_bar=False,
            tensorboard=False,
            vec_env=vec,
            env_kwargs={"episode_seconds": 3.0, "reference_rise_time": 0.5},
            hyperparams={"n_steps": 32, "batch_size": 32, "n_epochs": 1},
        )
        outs[vec] = train(cfg)
    assert TrainConfig().vec_env == "native"
    with (
        np.load(outs["native"] / "evaluations.npz") as a,
        np.load(outs["dummy"] / "evaluations.npz") as b,
    ):
        assert np.array_equal(a["results"], b["results"])
    from seff_gym.envs import SeffEnv

    env = SeffEnv(episode_seconds=3.0, reference_rise_time=0.5)
    spaces = (env.observation_space, env.action_space)
    pa = load_algo("ppo", outs["native"] / "model.zip", spaces=spaces).policy.state_dict()
    pb = load_algo("ppo", outs["dummy"] / "model.zip", spaces=spaces).policy.state_dict()
    assert all(torch.equal(pa[k], pb[k]) for k in pa)
    with pytest.raises(ValueError, match="vec_env"):
        TrainConfig(vec_env="subproc").validate()


def test_num_threads_changes_nothing_but_speed():
    import numba

    before = numba.get_num_threads()
    n = 33  # the native env's parallel path
    a = make_sb3_vec_env(TRACK, n, seed=1, env_kwargs=SHORT, num_threads=1)
    b = make_sb3_vec_env(TRACK, n, seed=1, env_kwargs=SHORT, num_threads=None)
    assert np.array_equal(a.reset(), b.reset())
    rng = np.random.default_rng(6)
    for _ in range(22):
        act = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        ra, rb = a.step(act), b.step(act)
        assert all(np.array_equal(x, y) for x, y in zip(ra[:3], rb[:3], strict=True))
        assert numba.get_num_threads() == before
    for bad in (0, 1.5, True, numba.config.NUMBA_NUM_THREADS + 1):
        with pytest.raises(ValueError, match="num_threads"):
            SeffSb3VecEnv(SeffVectorEnv(2), num_threads=bad)


def test_the_kernel_threads_leave_torchs_thread_count_alone():
    """Numba's 'omp' layer shares the OpenMP runtime with torch: the adapter's one-thread
    kernel calls must not move a one-thread training process to numba's default."""
    torch = pytest.importorskip("torch")
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        for n in (4, 40):  # below and above the parallel kernel's threshold
            venv = make_sb3_vec_env(TRACK, n, seed=0, env_kwargs=SHORT)
            venv.reset()
            venv.step(np.zeros((n, 3), np.float32))
            assert torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(before)


def test_set_torch_threads_survives_numbas_pool_start():
    """In a fresh process numba's pool starts late and resets the shared OpenMP count;
    training.threads.set_torch_threads starts it first (the hazard itself is shown too)."""
    import subprocess
    import sys

    code = (
        "import numba, numpy as np, torch\n"
        "torch.set_num_threads(1); numba.get_num_threads()\n"
        "hazard = torch.get_num_threads()\n"
        "from training.threads import set_torch_threads\n"
        "set_torch_threads(1)\n"
        "from training.sb3_vec_env import make_sb3_vec_env\n"
        "v = make_sb3_vec_env('seff_gym/SeffTracking-v0', 40, seed=0)\n"
        "v.reset(); v.step(np.zeros((40, 3), np.float32))\n"
        "print(hazard, torch.get_num_threads(), numba.config.NUMBA_NUM_THREADS)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    hazard, after, cores = (int(x) for x in out.stdout.split())
    assert after == 1
    if numba.config.THREADING_LAYER in ("omp", "default") and cores > 1 and hazard != 1:
        assert hazard == cores  # torch followed numba's pool: why set_torch_threads exists
