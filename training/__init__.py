"""Training and evaluation of learned agents on seff-gym (Stable-Baselines3)."""

from pathlib import Path

from seff_gym.compile_cache import key_by_source

# the kernels here (the compiled actor, the residual action) cached by this folder's source
key_by_source(Path(__file__).resolve().parent)
