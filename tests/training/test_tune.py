"""``seff-gym tune``: search space, best-trial YAML, and two workers sharing one study,
on a SQLite file and on a real PostgreSQL server started by the test (never a mock)."""

from __future__ import annotations

import glob
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

from training.tune import (  # noqa: E402
    SEARCH_SPACES,
    TuneConfig,
    open_study,
    run_study,
    sample_hyperparams,
)
from training.zoo_config import load_section, parse_value  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENV = "seff_gym/SeffTracking-v0"
# smoke-sized trials: 2 envs, 96 steps, 1-s episodes (10 actions), one eval episode
SMOKE = [
    "--algo",
    "ppo",
    "--timesteps",
    "96",
    "--n-evaluations",
    "2",
    "--eval-episodes",
    "1",
    "--n-envs",
    "2",
    "--n-startup-trials",
    "1",
    "--fix",
    "n_steps=16",
    "batch_size=32",
    "n_epochs=1",
    "--env-kwargs",
    "episode_seconds=1.0",
    "reference_rise_time=0.2",
]
SMOKE_KW = dict(
    algo="ppo",
    timesteps=96,
    n_evaluations=2,
    eval_episodes=1,
    n_envs=2,
    n_startup_trials=1,
    fixed={"n_steps": 16, "batch_size": 32, "n_epochs": 1},
    env_kwargs={"episode_seconds": 1.0, "reference_rise_time": 0.2},
)


def test_sampled_hyperparams_are_zoo_values_in_the_space():
    for algo in ("ppo", "sac"):
        study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
        for _ in range(20):
            trial = study.ask()
            p = sample_hyperparams(trial, algo, n_envs=1)
            pk = parse_value("policy_kwargs", p["policy_kwargs"])
            assert set(pk) == {"net_arch", "log_std_init"}
            lo, hi = SEARCH_SPACES[algo]["learning_rate"][1]
            assert lo <= p["learning_rate"] <= hi
            if algo == "ppo":
                assert p["batch_size"] <= p["n_steps"]  # one env: capped at one rollout
            else:
                assert p["gradient_steps"] == p["train_freq"]
            study.tell(trial, 0.0)


def test_config_validation():
    with pytest.raises(ValueError, match="algo"):
        TuneConfig(algo="dqn")
    with pytest.raises(ValueError, match="timesteps"):
        TuneConfig(timesteps=0)
    with pytest.raises(ValueError, match="fixed"):
        TuneConfig(fixed={"vf_coef": 0.5})
    with pytest.raises(ValueError, match="vec_env"):
        TuneConfig(vec_env="subproc")
    with pytest.raises(ValueError, match="unknown env id"):
        TuneConfig(env_id="seff_gym/Nope-v0")
    with pytest.raises(ValueError, match="repeats"):
        TuneConfig(repeats=0)
    with pytest.raises(ValueError, match="prune_after"):
        TuneConfig(prune_after=1.0)
    assert TuneConfig().storage_url == "sqlite:///runs/tune/ppo-SeffTracking-v0.db"


def test_the_pruner_waits_for_prune_after_of_the_steps(tmp_path):
    """A curve below the median is kept before 40 % of its steps and cut after."""
    config = TuneConfig(timesteps=100, n_startup_trials=1, storage=f"sqlite:///{tmp_path / 's.db'}")
    study = open_study(config)
    good = study.ask()
    for step in (20, 60):
        good.report(100.0, step)
    study.tell(good, 100.0)
    low = study.ask()
    low.report(0.0, 20)
    assert not low.should_prune()  # 20 < 0.4 * 100: too early to judge
    low.report(0.0, 60)
    assert low.should_prune()


def test_a_worker_that_loses_the_table_creation_race_retries(tmp_path, monkeypatch):
    """Two workers on a fresh PostgreSQL database can both pass SQLAlchemy's check for the
    ``studies`` table before either creates it; the loser gets ``duplicate_table`` (a
    ``ProgrammingError``, SQLSTATE 42P07) and retries, by when the table exists. Any other
    ``ProgrammingError`` is a real fault and is raised at once."""
    import optuna
    from sqlalchemy.exc import ProgrammingError

    class PgError(Exception):
        def __init__(self, pgcode):
            super().__init__(pgcode)
            self.pgcode = pgcode

    calls = []

    def create_study(code):
        def fake(**kwargs):
            calls.append(kwargs["study_name"])
            if len(calls) == 1:
                raise ProgrammingError("CREATE TABLE studies", {}, PgError(code))
            return "study"

        return fake

    config = TuneConfig(timesteps=100, storage=f"sqlite:///{tmp_path / 's.db'}")
    monkeypatch.setattr("time.sleep", lambda s: None)
    monkeypatch.setattr(optuna, "create_study", create_study("42P07"))
    assert open_study(config) == "study" and len(calls) == 2
    calls.clear()
    monkeypatch.setattr(optuna, "create_study", create_study("42501"))  # permission denied
    with pytest.raises(ProgrammingError):
        open_study(config)
    assert len(calls) == 1


def _workers(storage: str, study: str, out: Path, n_trials: int = 2) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [
        sys.executable,
        "-m",
        "training.cli",
        "tune",
        *SMOKE,
        "--storage",
        storage,
        "--study-name",
        study,
        "--n-trials",
        str(n_trials),
        "--out",
        str(out),
    ]
    procs = [
        subprocess.Popen(
            [*cmd, "--worker", str(w)],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        for w in (0, 1)
    ]
    for p in procs:
        log, _ = p.communicate(timeout=300)
        assert p.returncode == 0, log[-3000:]


def _check_study(storage: str, name: str, n_expected: int, out: Path) -> None:
    study = optuna.load_study(study_name=name, storage=storage)
    trials = study.trials
    assert len(trials) == n_expected  # the workers' trials add up
    assert sorted(t.number for t in trials) == list(range(n_expected))
    states = {t.state for t in trials}
    assert states <= {optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED}
    assert optuna.trial.TrialState.COMPLETE in states
    params = {tuple(sorted(t.params.items())) for t in trials}
    assert len(params) == n_expected  # no duplicate proposals across workers
    assert {t.user_attrs["worker"] for t in trials} == {0, 1}
    # the best trial as a zoo file that the trainer reads, with the trial's values
    section = load_section(out, ENV)
    best = study.best_trial.user_attrs["hyperparams"]
    assert section.algo_kwargs["learning_rate"] == best["learning_rate"]
    assert section.algo_kwargs["n_steps"] == 16 and section.n_envs == 2
    assert section.env_kwargs["episode_seconds"] == 1.0
    assert (
        section.n_timesteps == load_section(ROOT / "training/hyperparams/ppo.yml", ENV).n_timesteps
    )
    assert "password" not in out.read_text().lower()


def test_two_workers_share_one_sqlite_study_and_resume(tmp_path):
    url = f"sqlite:///{tmp_path / 'study.db'}"
    out = tmp_path / "best.yml"
    _workers(url, "smoke", out)
    _check_study(url, "smoke", 4, out)
    # resumable: the same command adds trials to the same study; the YAML follows the best
    config = TuneConfig(**SMOKE_KW, storage=url, study_name="smoke", n_trials=1, out=out, worker=2)
    study = run_study(config)
    assert len(study.trials) == 5
    assert (
        load_section(out, ENV).algo_kwargs["learning_rate"]
        == (study.best_trial.user_attrs["hyperparams"]["learning_rate"])
    )
    assert open_study(config).study_name == "smoke"


def test_best_yaml_trains(tmp_path):
    from training.train import TrainConfig, train

    url = f"sqlite:///{tmp_path / 's.db'}"
    out = tmp_path / "best.yml"
    run_study(TuneConfig(**SMOKE_KW, storage=url, n_trials=1, out=out))
    run = train(
        TrainConfig(
            algo="ppo",
            conf_file=out,
            total_timesteps=64,
            out_dir=tmp_path,
            eval_freq=0,
            checkpoint_freq=0,
            progress_bar=False,
            tensorboard=False,
        )
    )
    assert (run / "model.zip").is_file()
    with pytest.raises(ValueError, match="no completed trial"):
        run_study(TuneConfig(**SMOKE_KW, storage=url, study_name="empty", n_trials=0, out=out))


def test_confirm_retrains_the_best_trials_on_fresh_seeds_and_resumes(tmp_path):
    from training.tune import CONFIRM_SEED_OFFSET, confirmed_ranking

    url = f"sqlite:///{tmp_path / 's.db'}"
    out = tmp_path / "best.yml"
    kw = {**SMOKE_KW, "n_startup_trials": 5}  # no pruning: three completed trials
    config = TuneConfig(**kw, storage=url, n_trials=3, out=out, confirm=2, repeats=1)
    study = run_study(config)
    done = sorted((t for t in study.trials if t.state.name == "COMPLETE"), key=lambda t: -t.value)
    confirm = optuna.load_study(study_name=config.confirm_name, storage=url)
    runs = [t for t in confirm.trials if t.state.name == "COMPLETE"]
    assert sorted(t.user_attrs["source_trial"] for t in runs) == sorted(t.number for t in done[:2])
    by_number = {t.number: t for t in done}
    for t in runs:  # the source's parameters, a seed no study trial had
        assert t.params == by_number[t.user_attrs["source_trial"]].params
        assert t.user_attrs["seed"] == CONFIRM_SEED_OFFSET + t.number
    ranking = confirmed_ranking(study, config)
    assert [len(v) for _, v in ranking] == [2, 2]
    means = [sum(v) / 2 for _, v in ranking]
    assert means == sorted(means, reverse=True)
    header = out.read_text(encoding="utf-8").splitlines()[1]
    assert f"trial {ranking[0][0].number}, mean value" in header and "2 training seeds" in header
    # again with nothing to add: no new runs
    run_study(TuneConfig(**{**kw, "n_trials": 0}, storage=url, out=out, confirm=2, repeats=1))
    assert len(optuna.load_study(study_name=config.confirm_name, storage=url).trials) == 2


# ---------------------------------------------------------------- a real PostgreSQL server
def _pg_bin() -> Path | None:
    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if found:
        return Path(found[-1]).parent
    initdb = shutil.which("initdb")
    return Path(initdb).parent if initdb else None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture()
def postgres_url() -> Iterator[str]:
    """Start a throw-away PostgreSQL server on a free localhost port; yield its URL.

    PostgreSQL refuses to run as root, so as root the server runs as the ``postgres``
    user (created by Debian's package) or ``nobody``."""
    pytest.importorskip("psycopg2", reason="psycopg2-binary (the [tune] extra) not installed")
    bindir = _pg_bin()
    if bindir is None:
        pytest.skip(
            "PostgreSQL server binaries (initdb, pg_ctl) not found: apt-get install postgresql"
        )
    base = Path(tempfile.mkdtemp(prefix="seff-pg-"))
    data = base / "data"
    prefix: list[str] = []
    if os.geteuid() == 0:
        import pwd

        user = next((u for u in ("postgres", "nobody") if _has_user(u)), None)
        if user is None or shutil.which("runuser") is None:
            pytest.skip("running as root without a postgres/nobody user and runuser")
        pw = pwd.getpwnam(user)
        os.chown(base, pw.pw_uid, pw.pw_gid)
        base.chmod(0o700)
        prefix = ["runuser", "-u", user, "--"]
    port = _free_port()

    def run(*args: str) -> None:
        subprocess.run([*prefix, *args], check=True, capture_output=True, timeout=120)

    run(str(bindir / "initdb"), "-D", str(data), "-A", "trust", "-U", "tuner", "-E", "UTF8")
    opts = f"-p {port} -k {base} -c listen_addresses=127.0.0.1 -c fsync=off"
    run(str(bindir / "pg_ctl"), "-D", str(data), "-o", opts, "-l", str(base / "log"), "-w", "start")
    try:
        yield f"postgresql+psycopg2://tuner@127.0.0.1:{port}/postgres"
    finally:
        run(str(bindir / "pg_ctl"), "-D", str(data), "-m", "immediate", "-w", "stop")
        time.sleep(0.2)
        shutil.rmtree(base, ignore_errors=True)


def _has_user(name: str) -> bool:
    import pwd

    try:
        pwd.getpwnam(name)
    except KeyError:
        return False
    return True


def test_two_workers_share_one_postgresql_study(postgres_url, tmp_path):
    out = tmp_path / "best.yml"
    _workers(postgres_url, "smoke-pg", out)
    _check_study(postgres_url, "smoke-pg", 4, out)


def test_the_last_evaluation_never_prunes():
    from training.tune import prunable

    every, timesteps = 200_000, 1_000_000  # evaluations at 200 k ... 1 M
    assert [prunable(s, every, timesteps) for s in range(every, timesteps + 1, every)] == [
        True,
        True,
        True,
        True,
        False,
    ]
    assert prunable(802_816, every, timesteps)  # a rollout past the nominal 800 k
    assert not prunable(1_001_472, every, timesteps)  # the last one, past the budget


def test_storage_urls_are_checked_before_the_study_with_the_driver_named(tmp_path):
    """Each used to be a SQLAlchemy traceback after the study had started."""
    from training.tune import check_storage

    not_a_db = tmp_path / "notes.db"
    not_a_db.write_text("not a database, just text\n" * 200)
    cases = [
        ("bogus://x", "unknown database dialect 'bogus'"),
        ("not a url", "not a database URL"),
        ("postgresql+psycopg2://u:secret@127.0.0.1:1/x", "cannot use the database"),
        (f"sqlite:///{not_a_db}", r"cannot use the database \(file is not a database\)"),
    ]
    try:
        import psycopg  # noqa: F401
    except ImportError:  # this SQLAlchemy maps postgresql:// to psycopg 3
        cases.append(("postgresql://127.0.0.1:1/x", "needs the module psycopg.*psycopg2"))
    for url, message in cases:
        with pytest.raises(ValueError, match=message) as err:
            check_storage(url)
        assert "secret" not in str(err.value)  # the password is never printed
    check_storage(f"sqlite:///{tmp_path / 'new' / 'study.db'}")  # a fresh file is fine
    cfg = TuneConfig(algo="ppo", storage="bogus://x", n_trials=1, out=tmp_path / "best.yml")
    with pytest.raises(ValueError, match="unknown database dialect"):
        run_study(cfg)
