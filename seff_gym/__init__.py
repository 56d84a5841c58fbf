"""seff-gym: a Gymnasium benchmark for tracking the effective surface area of satellites."""

from seff_gym.compile_cache import use_source_keyed_cache as _use_source_keyed_cache

_use_source_keyed_cache()  # before any compiled module is imported

from seff_gym.engine.geometry import Box, Plate, Satellite, paper_cubesat  # noqa: E402

__all__ = ["Box", "Plate", "Satellite", "paper_cubesat"]
__version__ = "0.1.0"

# importing the package registers seff_gym/SeffTracking-v0 and seff_gym/SeffSunTracking-v0
from seff_gym.envs import register_envs as _register_envs  # noqa: E402

_register_envs()
