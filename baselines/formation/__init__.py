"""Model-based baselines of ``DragFormation-v0`` and their scoring."""
