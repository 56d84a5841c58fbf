"""seff-gym: a Gymnasium benchmark for tracking the effective surface area of satellites."""

from .geometry import Box, Plate, Satellite, paper_cubesat

__all__ = ["Box", "Plate", "Satellite", "paper_cubesat"]
__version__ = "0.1.0"
