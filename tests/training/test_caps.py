"""CAPS smoothness regularisation: it smooths the policy, and is inert at lambda = 0."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import torch as th  # noqa: E402
from stable_baselines3 import PPO, SAC  # noqa: E402

from training.caps import CapsPPO, CapsSAC, algo_class  # noqa: E402
from training.sb3_vec_env import make_sb3_vec_env  # noqa: E402

th.set_num_threads(1)  # as training does; intra-op threads only contend at this size
KW = {"episode_seconds": 3.0, "reference": "mixed", "initial_state": "random"}
NET = {"net_arch": [32, 32]}


def _ppo(cls, lam, n_envs=2):
    venv = make_sb3_vec_env("seff_gym/SeffTracking-v0", n_envs, seed=0, env_kwargs=KW)
    extra = {} if cls is PPO else {"caps_temporal": lam, "caps_spatial": lam}
    model = cls(
        "MlpPolicy",
        venv,
        n_steps=64,
        batch_size=64,
        n_epochs=10,
        seed=0,
        learning_rate=1e-3,
        policy_kwargs=NET,
        **extra,
    )
    model.learn(128)
    return model


def _measured(model):
    """L_T and L_S of the trained policy on its last batch source, fixed draws."""
    model.caps_temporal, model.caps_spatial = 1.0, 1.0
    th.manual_seed(0)
    model.caps_rng = np.random.default_rng(0)
    return model.caps_loss()[1:]


def test_ppo_caps_smooths_the_policy_and_is_inert_at_zero():
    plain = _ppo(PPO, 0.0)
    zero = _ppo(CapsPPO, 0.0)
    for a, b in zip(plain.policy.parameters(), zero.policy.parameters(), strict=True):
        assert th.equal(a, b)  # lambda = 0: exactly PPO
    strong = _ppo(CapsPPO, 10.0)
    lt0, ls0 = _measured(zero)
    lt, ls = _measured(strong)
    assert lt < 0.2 * lt0 and ls < 0.5 * ls0  # ~0.015 -> ~0.0005 here
    assert strong.logger.name_to_value["train/caps_temporal"] > 0
    assert "zero_grad" not in vars(strong.policy.optimizer)  # the hook is removed


def test_sac_caps_smooths_the_actor():
    def sac(lam):
        venv = make_sb3_vec_env("seff_gym/SeffTracking-v0", 1, seed=0, env_kwargs=KW)
        m = CapsSAC(
            "MlpPolicy",
            venv,
            learning_starts=50,
            batch_size=32,
            seed=0,
            buffer_size=500,
            caps_temporal=lam,
            caps_spatial=lam,
            policy_kwargs=NET,
        )
        m.learn(120)
        return m

    lt0, _ = _measured(sac(0.0))
    lt, _ = _measured(sac(10.0))
    assert lt < 0.6 * lt0  # ~0.016 -> ~0.006 here


def test_algo_class_and_validation(tmp_path):
    assert algo_class("ppo", {"n_steps": 8}) is PPO
    assert algo_class("ppo", {"caps_temporal": 0.1}) is CapsPPO
    assert algo_class("sac", {"caps_spatial": 0.1}) is CapsSAC
    assert algo_class("sac", {}) is SAC
    with pytest.raises(ValueError, match="algo"):
        algo_class("td3", {})
    from sb3_contrib import TQC

    assert algo_class("tqc", {}) is TQC
    with pytest.raises(ValueError, match="PPO and SAC only"):
        algo_class("tqc", {"caps_temporal": 0.1})
    venv = make_sb3_vec_env("seff_gym/SeffTracking-v0", 1, env_kwargs=KW)
    with pytest.raises(ValueError, match="caps_temporal"):
        CapsPPO("MlpPolicy", venv, caps_temporal=-1.0)
    with pytest.raises(ValueError, match="caps_sigma"):
        CapsPPO("MlpPolicy", venv, caps_spatial=0.1, caps_sigma=0.0)
    model = CapsPPO("MlpPolicy", venv, n_steps=8, batch_size=8, caps_temporal=0.5)
    model.save(tmp_path / "m.zip")
    assert isinstance(PPO.load(tmp_path / "m.zip"), PPO)  # a plain PPO file
    assert CapsPPO.load(tmp_path / "m.zip").caps_temporal == 0.5


def test_a_saved_caps_model_loads_through_the_safe_loader(tmp_path):
    """The CAPS generator is not saved: seff-gym's no-unpickling loader reads the file."""
    import json
    import zipfile

    from training.serialization import load_algo

    venv = make_sb3_vec_env("seff_gym/SeffTracking-v0", 1, env_kwargs=KW)
    model = CapsPPO("MlpPolicy", venv, n_steps=8, batch_size=8, caps_temporal=0.5, seed=3)
    model.save(tmp_path / "m.zip")
    data = json.loads(zipfile.ZipFile(tmp_path / "m.zip").read("data"))
    assert "caps_rng" not in data and data["caps_temporal"] == 0.5
    spaces = (venv.observation_space, venv.action_space)
    assert isinstance(load_algo("ppo", tmp_path / "m.zip", spaces=spaces), PPO)
    again = CapsPPO.load(tmp_path / "m.zip")
    assert again.caps_rng.integers(1 << 30) == np.random.default_rng(3).integers(1 << 30)
