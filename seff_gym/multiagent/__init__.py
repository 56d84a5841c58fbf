"""PettingZoo views of the multi-satellite environments (the ``[multiagent]`` extra).

``seff_gym.multiagent.constellation_v0.parallel_env(n=12)``: one agent per satellite of
``DragConstellation-v0`` over the same model as the Gymnasium id.
"""

__all__ = ["constellation_v0"]
