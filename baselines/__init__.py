"""Model-based baselines of seff-gym: the paper's backstepping controllers (Section 4).

``baselines`` imports :mod:`seff_gym`; :mod:`seff_gym` never imports ``baselines``.
"""

from .backstepping import BacksteppingSunTracking, BacksteppingTracking
from .laws import SunTrackingGains, TrackingGains

__all__ = [
    "BacksteppingTracking",
    "BacksteppingSunTracking",
    "TrackingGains",
    "SunTrackingGains",
]
