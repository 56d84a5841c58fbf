"""``python -m seff_gym.bench``: the same as ``seff-gym bench``."""

from seff_gym.bench import main

if __name__ == "__main__":
    raise SystemExit(main())
