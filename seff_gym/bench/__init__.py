"""seff_gym/bench."""
