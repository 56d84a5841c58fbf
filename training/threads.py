"""Torch's CPU thread count, set so that numba cannot move it afterwards.

Numba's ``omp`` threading layer and torch's CPU build share one OpenMP runtime. Numba
starts its thread pool lazily (at its first parallel kernel or thread query) and then sets
the runtime's thread count to all cores, and ``torch.get_num_threads()`` follows that
count: a training process that had asked torch for one thread silently ran on two. On the
2-core machine with two trainings side by side, PPO ran 2-4x slower, its second OpenMP
thread spinning against the other process. :func:`set_torch_threads` starts numba's pool
first, then sets torch's count; :class:`training.sb3_vec_env.SeffSb3VecEnv` restores it
after each of its kernel calls on other numba thread counts.
"""

from __future__ import annotations

__all__ = ["set_torch_threads"]


def set_torch_threads(n: int) -> None:
    """``torch.set_num_threads(n)`` after numba's thread pool has started (see above)."""
    import numba
    import torch

    numba.get_num_threads()  # starts numba's pool (and its OpenMP team) now, not later
    torch.set_num_threads(int(n))
