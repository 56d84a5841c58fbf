"""Batched open-loop rollouts of the compiled model (no Gymnasium), for planners.

:func:`rollout` rolls ``B`` satellites forward ``H`` control periods under given action
sequences, with the environments' own step (the ``step_one`` of the model's tier,
:data:`seff_gym.envs.attitude.kernel.IDEAL` or
:data:`seff_gym.envs.attitude.flight_kernel.FLIGHT`; the row drivers here are compiled per
tier, like the environments'), so a rollout is bit-identical to stepping
:class:`~seff_gym.envs.attitude.env.SeffEnv` with the same actions. It returns the states
and the per-step terms a cost is built from: ``e_e``, ``e_s``, the applied torque and its
change, the reward, and the termination flags. A row that terminates (tumble or non-finite
state) is frozen from then on: its later steps repeat the terminal state with zero reward
and ``done`` set, as an MPC cost expects.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.envs.attitude.kernel import FEATURE_BUFFER, Tier, retarget, step_one
from seff_gym.envs.attitude.layout import OUTPUTS, STATE, make_layout
from seff_gym.envs.attitude.model import PARALLEL_MIN_ROWS, Model

__all__ = ["Rollout", "rollout"]

OUT = OUTPUTS
_JIT = {"cache": True, "fastmath": False, "error_model": "numpy"}


@dataclass(frozen=True)
class Rollout:
    """Result of :func:`rollout` (SI units; ``B`` rows, ``H`` steps).

    Attributes
    ----------
    states : (B, H + 1, STATE.size) states, the initial one first.
    obs : (B, H, obs_dim) float32 observations after each step.
    reward, S_eff, S_d, e_e, e_s : (B, H) per-step values after each step.
    torque : (B, H, 3) applied torque [N m]; torque_change : (B, H) ``|tau_k - tau_{k-1}|_1``
        (``tau_{-1}`` = ``previous_torque``).
    tumbled : (B, H) bool, ``|w| > max_rate`` at that step; non_finite : (B, H) bool.
    done : (B, H) bool, the row has terminated at or before that step.
    """

    states: NDArray[np.float64]
    obs: NDArray[np.float32]
    reward: NDArray[np.float64]
    S_eff: NDArray[np.float64]
    S_d: NDArray[np.float64]
    e_e: NDArray[np.float64]
    e_s: NDArray[np.float64]
    torque: NDArray[np.float64]
    torque_change: NDArray[np.float64]
    tumbled: NDArray[np.bool_]
    non_finite: NDArray[np.bool_]
    done: NDArray[np.bool_]


TERMS = make_layout(
    "RolloutTerms",
    (
        ("reward", 1),
        ("S_eff", 1),
        ("S_d", 1),
        ("e_e", 1),
        ("e_s", 1),
        ("torque", 3),
        ("tumbled", 1),
        ("non_finite", 1),
    ),
)
"""The per-step outputs a rollout keeps (``OUTPUTS``' fields of the same names): ten floats
a step instead of the step's whole output row, so that a rollout writes a fifth as much
memory for them (a planner's rollouts are allocated anew at each call)."""


@nb.njit(inline="always", **_JIT)
def _keep_terms(out, terms):
    """``terms`` (:data:`TERMS`) from one step's output row ``out`` (``OUTPUTS``)."""
    terms[TERMS.reward] = out[OUT.reward]
    terms[TERMS.S_eff] = out[OUT.S_eff]
    terms[TERMS.S_d] = out[OUT.S_d]
    terms[TERMS.e_e] = out[OUT.e_e]
    terms[TERMS.e_s] = out[OUT.e_s]
    for i in range(3):
        terms[TERMS.torque + i] = out[OUT.torque + i]
    terms[TERMS.tumbled] = out[OUT.tumbled]
    terms[TERMS.non_finite] = out[OUT.non_finite]


@nb.njit(**_JIT)
def _rows(lo, hi, states, refs, actions, par, fgeo, igeo, n_fwork, n_iwork, traj, obs, terms, done):
    """Rows ``lo:hi`` of :func:`rollout`, with their own scratch arrays."""
    fwork = np.zeros(n_fwork)
    iwork = np.zeros(n_iwork, np.int64)
    buf = np.zeros(FEATURE_BUFFER)
    state = np.zeros(STATE.size)
    out = np.zeros(OUT.size)
    n_steps = actions.shape[1]
    for b in range(lo, hi):
        state[:] = states[b]
        traj[b, 0] = state
        ended = False
        for k in range(n_steps):
            if not ended:
                out[:] = 0.0  # each step writes a zeroed output row, as a fresh one
                step_one(
                    state,
                    actions[b, k],
                    par,
                    refs[b],
                    fgeo,
                    igeo,
                    fwork,
                    iwork,
                    buf,
                    obs[b, k],
                    out,
                )
                _keep_terms(out, terms[b, k])
                ended = out[OUT.tumbled] > 0.0
            else:
                obs[b, k] = obs[b, k - 1]
                terms[b, k] = terms[b, k - 1]
                terms[b, k, TERMS.reward] = 0.0
                for i in range(3):
                    terms[b, k, TERMS.torque + i] = 0.0
            done[b, k] = ended
            traj[b, k + 1] = state


@nb.njit(cache=True, fastmath=False, error_model="numpy", parallel=True)
def _rows_parallel(
    states, refs, actions, par, fgeo, igeo, n_fwork, n_iwork, traj, obs, terms, done, n_chunks
):
    n = states.shape[0]
    for ch in nb.prange(n_chunks):
        _rows(
            (ch * n) // n_chunks,
            ((ch + 1) * n) // n_chunks,
            states,
            refs,
            actions,
            par,
            fgeo,
            igeo,
            n_fwork,
            n_iwork,
            traj,
            obs,
            terms,
            done,
        )


_COMPILED: dict[str, dict[str, Any]] = {}


def _drivers(tier: Tier) -> dict[str, Any]:
    """The row drivers over ``tier``'s ``step_one``: this module's for the ideal tier,
    copies compiled against the tier's step for another (made once per tier)."""
    if tier.step_one is step_one:
        return {"_rows": _rows, "_rows_parallel": _rows_parallel}
    if tier.name not in _COMPILED:
        drivers = (_rows, _rows_parallel)
        _COMPILED[tier.name] = retarget(tier.name, drivers, {"step_one": tier.step_one})
    return _COMPILED[tier.name]


def rollout(
    model: Model,
    states: ArrayLike,
    refs: ArrayLike,
    actions: ArrayLike,
    previous_torque: ArrayLike | None = None,
) -> Rollout:
    """Roll ``B`` states forward ``H`` control periods under normalised ``actions``.

    Parameters
    ----------
    model : Model
        The compiled model (its parameters: satellite, torque limit, reward, ...).
    states : array_like, shape (B, STATE.size) or (STATE.size,)
        Start states (:meth:`Model.initial_states`, or an environment's state rows).
    refs : array_like, shape (B, R) or (R,)
        Packed references (:func:`seff_gym.envs.attitude.kernel.pack_reference`); one row is
        shared by all.
    actions : array_like, shape (B, H, 3) or (H, 3)
        Normalised actions, finite; components beyond [-1, 1] are clipped as in the env.
    previous_torque : array_like, shape (B, 3) or (3,), optional
        Torque applied before the first step [N m], for ``torque_change`` (default 0).

    Raises
    ------
    ValueError
        For mismatched shapes or non-finite states or actions.
    """
    s = np.ascontiguousarray(np.atleast_2d(np.asarray(states, dtype=np.float64)))
    if s.shape[1] != STATE.size:
        raise ValueError(f"states must have {STATE.size} columns, got shape {s.shape}")
    n_rows = s.shape[0]
    a = np.asarray(actions, dtype=np.float64)
    if a.ndim == 2:
        a = np.broadcast_to(a, (n_rows, *a.shape))
    if a.ndim != 3 or a.shape[0] != n_rows or a.shape[2] != 3:
        raise ValueError(f"actions must have shape ({n_rows}, H, 3), got {np.shape(actions)}")
    a = np.ascontiguousarray(a)
    if not (np.isfinite(a).all() and np.isfinite(s).all()):
        raise ValueError("states and actions must be finite")
    r = np.asarray(refs, dtype=np.float64)
    r = np.ascontiguousarray(np.broadcast_to(np.atleast_2d(r), (n_rows, np.atleast_2d(r).shape[1])))
    prev = (
        np.zeros((n_rows, 3))
        if previous_torque is None
        else np.broadcast_to(np.asarray(previous_torque, dtype=np.float64), (n_rows, 3))
    )
    n_steps = a.shape[1]
    traj = np.zeros((n_rows, n_steps + 1, STATE.size))
    obs = np.zeros((n_rows, n_steps, model.obs_dim), np.float32)
    terms = np.zeros((n_rows, n_steps, TERMS.size))
    done = np.zeros((n_rows, n_steps), bool)
    args = (
        s,
        r,
        a,
        model.params,
        model.fgeo,
        model.igeo,
        model.n_fwork,
        model.n_iwork,
        traj,
        obs,
        terms,
        done,
    )
    drivers = _drivers(model.kernels)
    if n_rows < PARALLEL_MIN_ROWS:
        drivers["_rows"](0, n_rows, *args)
    else:
        drivers["_rows_parallel"](*args, min(n_rows, 4 * nb.get_num_threads()))
    torque = terms[:, :, TERMS.torque : TERMS.torque + 3].copy()
    previous = np.concatenate([prev[:, None, :], torque[:, :-1]], axis=1)
    return Rollout(
        states=traj,
        obs=obs,
        reward=terms[:, :, TERMS.reward].copy(),
        S_eff=terms[:, :, TERMS.S_eff].copy(),
        S_d=terms[:, :, TERMS.S_d].copy(),
        e_e=terms[:, :, TERMS.e_e].copy(),
        e_s=terms[:, :, TERMS.e_s].copy(),
        torque=torque,
        torque_change=np.abs(torque - previous).sum(axis=2),
        tumbled=terms[:, :, TERMS.tumbled] > 0.0,
        non_finite=terms[:, :, TERMS.non_finite] > 0.0,
        done=done,
    )
