"""The ``seff-gym`` command: one entry point, one sub-command per job.

    seff-gym evaluate     score baselines and shipped agents (the project's main job)
    seff-gym reproduce    re-run the paper's Section 5 and write its figures
    seff-gym train        train PPO, SAC or TQC with Stable-Baselines3
    seff-gym bench        print the speed figures against their references
    seff-gym bench-training  PPO throughput: the SB3 adapter against DummyVecEnv
    seff-gym tune         Optuna hyperparameter study (SQLite or a shared database URL)
    seff-gym demo         S_eff facts of the paper's CubeSat
    seff-gym formation    score the differential-drag formation baselines

Sub-commands import their layer lazily, so ``reproduce``, ``bench`` and ``demo`` work
without the training extra (torch, Stable-Baselines3).
"""

from __future__ import annotations

import sys
from collections.abc import Callable

__all__ = ["main"]

_EXTRAS: dict[str, frozenset[str]] = {
    "train": frozenset({"torch", "stable_baselines3", "tqdm", "rich", "tensorboard"}),
    "tune": frozenset({"optuna", "psycopg2"}),
}
"""Top-level modules of each optional extra (pyproject.toml), by extra."""


def _extra_of(exc: ImportError) -> tuple[str, str] | None:
    """``(module, extra)`` when ``exc`` is a missing module of an extra, else None."""
    missing = str(getattr(exc, "name", None) or exc)
    for extra, modules in _EXTRAS.items():
        if missing.split(".")[0] in modules:
            return missing, extra
    return None


def _demo(argv: list[str]) -> int:
    import argparse

    import numpy as np

    from seff_gym import paper_cubesat
    from seff_gym.dynamics.attitude import rotation_matrix
    from seff_gym.paper import PAPER_Q0, VELOCITY_INERTIAL

    parser = argparse.ArgumentParser(prog="seff-gym demo")
    parser.add_argument("--no-bench", action="store_true", help="skip the benchmark figures")
    args = parser.parse_args(argv)
    sat = paper_cubesat()
    q0 = np.array(PAPER_Q0)
    v0 = rotation_matrix(q0).T @ np.array(VELOCITY_INERTIAL)
    s_all = sat.effective_area(np.random.default_rng(0).normal(size=(200_000, 3)))
    print("The paper's CubeSat: hull 10 x 10 x 15 cm, two 15 x 15 cm panels")
    inertia = tuple(np.round(np.diag(sat.inertia), 5).tolist())
    print(f"  inertia about the CoM [kg m^2]: diag{inertia}")
    print(f"  S_eff along +z (end face)       : {sat.effective_area([0, 0, 1]) * 1e4:8.2f} cm^2")
    print(f"  S_eff along +x (panels face-on) : {sat.effective_area([1, 0, 0]) * 1e4:8.2f} cm^2")
    print(
        f"  S_eff at [0.986, 0.014, 0.166]  : "
        f"{sat.effective_area([0.986, 0.014, 0.166]) * 1e4:8.2f} cm^2 (maximum)"
    )
    print(f"  S_eff at the paper's q0         : {sat.effective_area(v0) * 1e4:8.2f} cm^2")
    g0 = np.array2string(sat.area_jacobian(v0), precision=5)
    print(f"  G at q0 [m^2/rad]               : {g0}")
    print(
        f"  over 200,000 random directions  : min {s_all.min() * 1e4:.2f}, "
        f"max {s_all.max() * 1e4:.2f}, mean {s_all.mean() * 1e4:.2f} cm^2"
    )
    if not args.no_bench:
        from seff_gym.bench import main as bench

        print()
        bench(["--only", "area"])
    return 0


def _lazy(module: str) -> Callable[[list[str]], int]:
    def run(argv: list[str]) -> int:
        import importlib

        return importlib.import_module(module).main(argv)

    return run


COMMANDS: dict[str, tuple[Callable[[list[str]], int], str]] = {
    "evaluate": (_lazy("training.evaluate"), "score baselines and shipped agents (main job)"),
    "reproduce": (_lazy("baselines.reproduce"), "re-run the paper's Section 5"),
    "train": (_lazy("training.train"), "train PPO, SAC or TQC (Stable-Baselines3)"),
    "bench": (_lazy("seff_gym.bench"), "print speed figures against their references"),
    "demo": (_demo, "S_eff facts of the paper's CubeSat"),
    "bench-training": (_lazy("training.bench_training"), "PPO throughput, adapter vs Dummy"),
    "tune": (_lazy("training.tune"), "Optuna hyperparameter study (seeded, resumable)"),
    "formation": (_lazy("baselines.formation.evaluate"), "score the DragFormation-v0 baselines"),
}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: seff-gym [--version] {" + ",".join(COMMANDS) + "} [options]\n")
        for name, (_, text) in COMMANDS.items():
            print(f"  {name:10s} {text}")
        return 0 if argv else 2
    if argv[0] == "--version":
        from seff_gym import __version__

        print(f"seff-gym {__version__}")
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(
            f"seff-gym: unknown command {name!r}; choose from {', '.join(COMMANDS)}",
            file=sys.stderr,
        )
        return 2
    try:
        return int(COMMANDS[name][0](rest) or 0)
    except ValueError as exc:  # bad input: a clear message, not a traceback
        print(f"seff-gym {name}: error: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:  # the install lacks an optional extra
        found = _extra_of(exc)
        if found is None:
            raise
        missing, extra = found
        print(
            f"seff-gym {name}: error: {missing} is not installed; this command needs the "
            f"{extra} extra: pip install 'seff-gym[{extra}]' (in a checkout: "
            f'pip install -e ".[{extra}]")',
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
