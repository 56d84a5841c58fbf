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


class _Parsed(Exception):
    """Raised instead of parsing: carries the parser a command built."""


def _parser_of(command: str, monkeypatch: pytest.MonkeyPatch) -> argparse.ArgumentParser:
    """The argparse parser that ``seff-gym <command>`` builds, caught at ``parse_args``."""
    from training.cli import COMMANDS

    def catch(self: argparse.ArgumentParser, *args: object, **kwargs: object) -> None:
        raise _Parsed(self)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", catch)
    monkeypatch.setattr(argparse.ArgumentParser, "parse_known_args", catch)
    with pytest.raises(_Parsed) as caught:
        COMMANDS[command][0]([])
    return caught.value.args[0]


def _parsers(parser: argparse.ArgumentParser) -> list[argparse.ArgumentParser]:
    """``parser`` and, recursively, its sub-command parsers."""
    out = [parser]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                out += _parsers(sub)
    return out


def _commands() -> list[str]:
    from training.cli import COMMANDS

    return list(COMMANDS)


@pytest.mark.parametrize("command", _commands())
def test_every_option_of_every_command_has_help(command: str, monkeypatch) -> None:
    if command in ("train", "tune", "bench-training"):
        pytest.importorskip("stable_baselines3")
    parser = _parser_of(command, monkeypatch)
    options = 0
    for p in _parsers(parser):
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                continue
            options += 1
            assert action.help, f"seff-gym {command}: {action.option_strings} has no help text"
    assert options > 1  # more than -h: the parser was the command's own


def test_the_walker_sees_a_missing_help_text(monkeypatch) -> None:
    """The check above can fail: an option without help is reported."""
    import training.tune as tune

    build = tune.build_parser

    def without_help() -> argparse.ArgumentParser:
        p = build()
        p.add_argument("--undocumented")
        return p

    monkeypatch.setattr(tune, "build_parser", without_help)
    parser = _parser_of("tune", monkeypatch)
    assert [a.option_strings for a in parser._actions if not a.help] == [["--undocumented"]]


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


def test_missing_tune_extra_is_one_line_naming_it(monkeypatch, capsys, tmp_path) -> None:
    """Without Optuna, ``seff-gym tune`` says which extra to install, exit code 2."""
    pytest.importorskip("stable_baselines3")
    monkeypatch.setitem(sys.modules, "optuna", None)  # import raises ModuleNotFoundError
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    rc = main(["tune", "--algo", "ppo", "--n-trials", "0", "--storage", storage])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "optuna is not installed" in err and "pip install 'seff-gym[tune]'" in err
    assert 'pip install -e ".[tune]"' in err
    assert not (tmp_path / "study.db").exists()  # stopped before any work


def test_hyperparameter_typo_is_a_message_not_a_traceback(tmp_path, capsys) -> None:
    pytest.importorskip("stable_baselines3")
    rc = main(
        ["train", "--algo", "ppo", "--out-dir", str(tmp_path), "--hyperparams", "learning_rate=abc"]
    )
    assert rc == 2
    assert "learning_rate='abc'" in capsys.readouterr().err


# (command line, what the one-line message names); "{file}" is a plain file, "{dir}" a folder
USER_ERRORS = [
    (["evaluate", "--seed", "-5", "--policies", "zero"], "seed must be a non-negative integer"),
    (["evaluate", "--agents", "{dir}/nonexistent", "--policies", "ppo"], "no such folder"),
    (["train", "--algo", "ppo", "--out-dir", "{file}"], "cannot create output folder"),
    (["train", "--algo", "ppo", "--out-dir", "/proc/x"], "cannot create output folder"),
    (["train", "--algo", "ppo", "--hyperparams", "n_steps=0"], "n_steps=0: must be in"),
    (["train", "--algo", "ppo", "--hyperparams", "batch_size=0"], "batch_size=0: must be in"),
    (["train", "--algo", "ppo", "--device", "bogus"], "not a torch device"),
    (["train", "--algo", "ppo", "--ship-to", "{file}"], "exists and is not a folder"),
    (["formation", "--out", "{file}", "--seeds", "1"], "exists and is not a folder"),
    (["tune", "--algo", "ppo", "--storage", "bogus://x"], "unknown database dialect"),
    (["tune", "--algo", "ppo", "--storage", "postgresql+psycopg2://127.0.0.1:1/x"], "cannot use"),
    (["tune", "--algo", "ppo", "--storage", "sqlite:///{file}"], "file is not a database"),
]


@pytest.mark.parametrize(
    ("argv", "message"), USER_ERRORS, ids=[" ".join(a) for a, _ in USER_ERRORS]
)
def test_user_errors_are_one_line_not_a_traceback(argv, message, tmp_path, capsys) -> None:
    if argv[0] in ("train", "tune"):
        pytest.importorskip("stable_baselines3")
    if argv[0] == "tune":
        pytest.importorskip("optuna")
    if "/proc/x" in argv and not __import__("os").path.isdir("/proc"):
        pytest.skip("no /proc here")
    a_file = tmp_path / "afile"
    a_file.write_text("not a folder, not a database\n" * 100)
    argv = [a.format(file=a_file, dir=tmp_path) for a in argv]
    if argv[0] == "train":  # a fresh run folder for each (never the working directory)
        argv += [] if "--out-dir" in argv else ["--out-dir", str(tmp_path / "runs")]
    if argv[0] == "evaluate":
        argv += ["--out", str(tmp_path / "res"), "--episodes", "0", "--no-plots"]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith(f"seff-gym {argv[0]}: error: ") and err.count("\n") == 1, err
    assert message in err and "Traceback" not in err
