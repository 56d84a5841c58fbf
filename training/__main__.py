"""``python -m training ...`` is the same as ``seff-gym ...``."""

from training.cli import main

raise SystemExit(main())
