"""The ``seff-gym`` command: version, help on every option, messages instead of tracebacks."""

from __future__ import annotations

import argparse
import sys

import pytest

from training.cli import main


def test_version(capsys) -> None:
    from seff_gym import __version__

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"seff-gym {__version__}"


@pytest.mark.parametrize("module", ["training.evaluate", "training.train"])
def test_every_option_has_help(module: str) -> None:
    import importlib

    parser = importlib.import_module(module).build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, f"{module}: {action.option_strings} has no help text"


def test_campaign_options_have_help(capsys) -> None:
    from training.campaign import main as campaign

    with pytest.raises(SystemExit):
        campaign(["--help"])
    text = capsys.readouterr().out
    for flag in (
        "--jobs",
        "--ppo-steps",
        "--sac-steps",
        "--seeds",
        "--algos",
        "--out-dir",
        "--agents",
        "--dry-run",
    ):
        assert flag in text


def test_missing_training_extra_is_named(monkeypatch, capsys) -> None:
    """The core install (no torch / SB3): ``seff-gym train`` names the ``[train]`` extra."""
    for name in ("torch", "stable_baselines3"):
        monkeypatch.setitem(sys.modules, name, None)  # import raises ImportError
    rc = main(["train", "--algo", "ppo", "--no-progress-bar"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "pip install 'seff-gym[train]'" in err and "Traceback" not in err


def test_hyperparameter_typo_is_a_message_not_a_traceback(tmp_path, capsys) -> None:
    pytest.importorskip("stable_baselines3")
    rc = main(
        ["train", "--algo", "ppo", "--out-dir", str(tmp_path), "--hyperparams", "learning_rate=abc"]
    )
    assert rc == 2
    assert "learning_rate='abc'" in capsys.readouterr().err
