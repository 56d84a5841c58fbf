"""Models, statistics and replay buffers are read without unpickling anything."""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from training.serialization import (  # noqa: E402
    load_algo,
    load_obs_normalizer,
    load_replay_buffer,
    restore_vecnormalize,
    save_replay_buffer,
    save_vecnormalize,
)

ENV_ID = "seff_gym/SeffTracking-v0"
SHORT = {"episode_seconds": 2.0, "reference_rise_time": 0.2}


class _Bomb:
    """Unpickling this writes a marker file: what a malicious pickle would do."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.write_text, (self.marker, "code ran"))


def _venv(n: int = 1):
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    return DummyVecEnv([lambda: gym.make(ENV_ID, **SHORT) for _ in range(n)])


def _spaces():
    v = _venv()
    return v.observation_space, v.action_space


@pytest.fixture(scope="module")
def ppo_zip(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from stable_baselines3 import PPO

    path = tmp_path_factory.mktemp("m") / "model.zip"
    PPO("MlpPolicy", _venv(), n_steps=32, batch_size=32, seed=0, device="cpu").save(path)
    return path


def _with_entry(src: Path, dst: Path, key: str, value: object) -> Path:
    """A copy of an SB3 zip whose JSON entry ``key`` is a cloudpickle of ``value``."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "data":
                d = json.loads(data)
                d[key] = {
                    ":type:": "<class 'x'>",
                    ":serialized:": base64.b64encode(pickle.dumps(value)).decode(),
                }
                data = json.dumps(d).encode()
            zout.writestr(item, data)
    return dst


def test_obs_normalizer_matches_sb3_vecnormalize(tmp_path: Path) -> None:
    from stable_baselines3.common.vec_env import VecNormalize

    vn = VecNormalize(_venv(), clip_obs=3.0)
    rng = np.random.default_rng(0)
    vn.obs_rms.mean = rng.normal(size=12)
    vn.obs_rms.var = rng.uniform(0.1, 4.0, size=12)
    vn.obs_rms.count = 1234.5
    vn.training = False
    save_vecnormalize(vn, tmp_path / "vn.npz")
    ours = load_obs_normalizer(tmp_path / "vn.npz", (12,))
    obs = (rng.normal(size=(64, 12)) * 5).astype(np.float32)
    np.testing.assert_array_equal(ours.normalize_obs(obs), vn.normalize_obs(obs))
    np.testing.assert_array_equal(ours.normalize_obs(obs[3]), vn.normalize_obs(obs[3]))
    obs[5, 2] = np.nan  # NaN stays NaN, as in SB3
    np.testing.assert_array_equal(ours.normalize_obs(obs), vn.normalize_obs(obs))
    with pytest.raises(ValueError, match="width"):
        ours.normalize_obs(obs[:, :9])  # the compiled formula is never read past the end
    back = restore_vecnormalize(tmp_path / "vn.npz", _venv(), norm_reward=False)
    assert back.obs_rms.count == 1234.5 and back.clip_obs == 3.0
    np.testing.assert_array_equal(back.obs_rms.var, vn.obs_rms.var)
    with pytest.raises(ValueError, match="shape"):
        load_obs_normalizer(tmp_path / "vn.npz", (9,))


def test_crafted_pickles_never_run(tmp_path: Path, ppo_zip: Path) -> None:
    marker = tmp_path / "pwned"
    bomb = pickle.dumps(_Bomb(marker))
    # a pickle where the statistics would be: refused as not-an-npz, not unpickled
    (tmp_path / "vecnormalize.npz").write_bytes(bomb)
    with pytest.raises(ValueError, match="cannot read"):
        load_obs_normalizer(tmp_path / "vecnormalize.npz")
    # an .npz holding an object array (np.load would need allow_pickle=True)
    np.savez(
        tmp_path / "obj.npz",
        format=np.array("seff-gym-vecnormalize-1"),
        obs_mean=np.array([_Bomb(marker)], dtype=object),
    )
    with pytest.raises(ValueError, match="cannot read"):
        load_obs_normalizer(tmp_path / "obj.npz")
    # a model zip whose pickled entries carry the payload: rebuilt, never unpickled
    evil = _with_entry(ppo_zip, tmp_path / "evil.zip", "lr_schedule", _Bomb(marker))
    model = load_algo("ppo", evil, spaces=_spaces())
    assert model.num_timesteps == 0
    evil = _with_entry(ppo_zip, tmp_path / "evil2.zip", "observation_space", _Bomb(marker))
    load_algo("ppo", evil, spaces=_spaces())
    # an entry seff-gym does not know: refused
    evil = _with_entry(ppo_zip, tmp_path / "evil3.zip", "surprise", _Bomb(marker))
    with pytest.raises(ValueError, match="surprise"):
        load_algo("ppo", evil, spaces=_spaces())
    assert not marker.exists()
    # the oracle: SB3's own loader does run it (which is why seff-gym does not use it)
    from stable_baselines3 import PPO

    try:
        PPO.load(tmp_path / "evil3.zip")
    except Exception:
        pass
    assert marker.exists()


def test_safe_load_predicts_like_sb3_load(ppo_zip: Path) -> None:
    from stable_baselines3 import PPO

    ours = load_algo("ppo", ppo_zip, spaces=_spaces())
    theirs = PPO.load(ppo_zip, device="cpu")
    obs = np.random.default_rng(1).normal(size=(8, 12)).astype(np.float32)
    for o in obs:
        np.testing.assert_array_equal(
            ours.predict(o, deterministic=True)[0], theirs.predict(o, deterministic=True)[0]
        )
    with pytest.raises(ValueError, match="shape"):
        import gymnasium as gym

        small = gym.spaces.Box(-1, 1, (9,), np.float32)
        load_algo("ppo", ppo_zip, spaces=(small, _spaces()[1]))
    with pytest.raises(ValueError, match="not SB3's SAC MlpPolicy"):
        load_algo("sac", ppo_zip, spaces=_spaces())


@pytest.mark.parametrize("target_entropy", ["auto", -1.5])
def test_tqc_loads_safely_and_predicts_like_its_own_loader(
    tmp_path: Path, target_entropy: str | float
) -> None:
    """TQC keeps an ``'auto'`` ``target_entropy`` as a numpy scalar, which SB3 pickles: the
    safe loader rebuilds it (``-dim(action)``); a set one is a plain float. Either way the
    model acts as ``TQC.load`` (which unpickles) makes it act."""
    from sb3_contrib import TQC

    model = TQC(
        "MlpPolicy",
        _venv(),
        learning_starts=10,
        batch_size=8,
        buffer_size=64,
        target_entropy=target_entropy,
        policy_kwargs={"net_arch": [16, 16], "n_quantiles": 5},
        seed=0,
    )
    model.learn(20)
    model.save(tmp_path / "tqc.zip")
    with zipfile.ZipFile(tmp_path / "tqc.zip") as z:
        data = json.loads(z.read("data"))
    if target_entropy == "auto":  # a numpy scalar: why the loader must rebuild it
        assert ":serialized:" in data["target_entropy"]
    ours = load_algo(
        "tqc", tmp_path / "tqc.zip", spaces=_spaces(), settings={"target_entropy": target_entropy}
    )
    theirs = TQC.load(tmp_path / "tqc.zip", device="cpu")
    assert ours.target_entropy == float(theirs.target_entropy) == float(model.target_entropy)
    assert ours.target_entropy == (-3.0 if target_entropy == "auto" else -1.5)
    obs = np.random.default_rng(2).normal(size=(8, 12)).astype(np.float32)
    for o in obs:
        np.testing.assert_array_equal(
            ours.predict(o, deterministic=True)[0], theirs.predict(o, deterministic=True)[0]
        )


def test_replay_buffer_round_trip(tmp_path: Path) -> None:
    from stable_baselines3 import SAC

    def make():
        return SAC(
            "MlpPolicy",
            _venv(),
            buffer_size=64,
            learning_starts=10,
            batch_size=8,
            seed=0,
            device="cpu",
        )

    a = make()
    a.learn(30)
    save_replay_buffer(a, tmp_path / "rb.npz")
    b = make()
    load_replay_buffer(b, tmp_path / "rb.npz")
    assert b.replay_buffer.pos == a.replay_buffer.pos == 30
    np.testing.assert_array_equal(b.replay_buffer.observations, a.replay_buffer.observations)
    np.testing.assert_array_equal(b.replay_buffer.rewards, a.replay_buffer.rewards)
    c = SAC("MlpPolicy", _venv(), buffer_size=32, device="cpu")
    with pytest.raises(ValueError, match="observations"):
        load_replay_buffer(c, tmp_path / "rb.npz")
