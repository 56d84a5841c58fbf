"""Training and evaluation of learned agents on seff-gym (Stable-Baselines3)."""
