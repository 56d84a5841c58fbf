"""Model-based baselines of seff-gym: the paper's backstepping controllers (Section 4),
an anti-chattering backstepping law and sampling MPC (MPPI).

``baselines`` imports :mod:`seff_gym`; :mod:`seff_gym` never imports ``baselines``.
:data:`POLICY_REGISTRY` maps a policy name to ``constructor(env) -> policy`` (SB3-style
``predict``), for evaluation scripts.
"""

from collections.abc import Callable
from pathlib import Path
from typing import Any

from seff_gym.compile_cache import key_by_source

# Before any kernel here is defined: the smooth law's kernel calls baselines.basins', and a
# cached caller keeps its callees' code, so the whole folder's source keys their cache.
key_by_source(Path(__file__).resolve().parent)

from baselines.backstepping import BacksteppingSunTracking, BacksteppingTracking
from baselines.laws import SunTrackingGains, TrackingGains
from baselines.mppi import MPPI, MPPIConfig
from baselines.smooth_backstepping import BacksteppingSmooth, SmoothGains


def _paper_law(env: Any) -> Any:
    from baselines.backstepping import env_config_of

    cfg = env_config_of(env)
    return (BacksteppingSunTracking if cfg.sun_pointing else BacksteppingTracking).from_config(cfg)


POLICY_REGISTRY: dict[str, Callable[[Any], Any]] = {
    "backstepping-tracking": BacksteppingTracking.from_env,
    "backstepping-sun": BacksteppingSunTracking.from_env,
    "backstepping-paper": _paper_law,
    "backstepping-smooth": BacksteppingSmooth.from_env,
    "mppi": MPPI.from_env,
}
"""Policy name -> ``constructor(env)`` (the one home of the model-based policies' names);
``backstepping-paper`` is the paper's law of the env's variant (tracking, or tracking + Sun)."""

__all__ = [
    "BacksteppingTracking",
    "BacksteppingSunTracking",
    "TrackingGains",
    "SunTrackingGains",
    "BacksteppingSmooth",
    "SmoothGains",
    "MPPI",
    "MPPIConfig",
    "POLICY_REGISTRY",
]
