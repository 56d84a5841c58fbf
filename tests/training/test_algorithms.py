"""The algorithm table: every name has a class, a hyperparameter file and a clear error."""

from __future__ import annotations

import sys

import pytest

pytest.importorskip("stable_baselines3")

from training.algorithms import ALGOS, sb3_class  # noqa: E402
from training.train import DEFAULT_CONF_DIR  # noqa: E402


def test_every_algorithm_has_a_class_and_a_hyperparameter_file() -> None:
    from sb3_contrib import TQC
    from stable_baselines3 import PPO, SAC

    assert ALGOS == ("ppo", "sac", "tqc")
    assert [sb3_class(a) for a in ALGOS] == [PPO, SAC, TQC]
    for algo in ALGOS:
        assert (DEFAULT_CONF_DIR / f"{algo}.yml").is_file()


def test_an_unknown_algorithm_is_named() -> None:
    with pytest.raises(ValueError, match="unknown algo 'td3'; choose from ppo, sac, tqc"):
        sb3_class("td3")


def test_tqc_without_sb3_contrib_names_the_package(monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)  # import fails
    with pytest.raises(ValueError, match="needs sb3-contrib"):
        sb3_class("tqc")
    assert sb3_class("sac").__name__ == "SAC"  # the others do not need it
