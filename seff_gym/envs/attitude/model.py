"""The compiled model of an S_eff environment: one object built once from an ``EnvConfig``.

:class:`Model` owns what the single environment, the vector environment and the batched
rollout (:mod:`seff_gym.envs.attitude.rollout`) share: the satellite and its achievable area
range, the
packed geometry and parameters, the state, output and observation layouts
(:mod:`seff_gym.envs.attitude.layout`), the compiled step (:mod:`seff_gym.envs.attitude.kernel`),
the
drawing of an episode's start and the decoding of outputs into ``info``. It knows no
Gymnasium: the environments are thin shells over it, in the manner of gymnax's
``step(state, action, params)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from seff_gym.dynamics.flight import draw_plant
from seff_gym.engine.geometry import Satellite
from seff_gym.envs.attitude import kernel
from seff_gym.envs.attitude.config import EnvConfig, achievable_area_range
from seff_gym.envs.attitude.episode import RESET_OPTIONS, draw_reference, sample_initial_state
from seff_gym.envs.attitude.kernel import Tier
from seff_gym.envs.attitude.layout import MAX_WHEELS, OBSERVATION, OUTPUTS, PARAMS, STATE, widths
from seff_gym.envs.attitude.references import Reference
from seff_gym.envs.attitude.tiers import tier_for

__all__ = ["INFO_DOC", "Episode", "Model", "PARALLEL_MIN_ROWS", "Rows"]

PARALLEL_MIN_ROWS: int = 32
"""Below this many rows a batch steps on the calling thread (waking the thread pool costs
more than it saves)."""

_FLOAT_INFO = ("S_eff", "S_d", "e_e", "e_s", "sun_projection", "t")
_REWARD_INFO = ("reward_track", "reward_sun", "reward_effort")
_INT_INFO = ("mode", "saturated")
_BOOL_INFO = ("tumbled", "non_finite")

INFO_DOC: dict[str, str] = {
    "S_eff": "[m^2] effective surface area (drag area) after the step",
    "S_d": "[m^2] reference S_d(t)",
    "e_e": "[m^2] area error S_d - S_eff",
    "e_s": "[-] Sun-pointing error 1 - k_perp . n_perp, in [0, 2]",
    "sun_projection": "[-] n^b . k^b, the panel normal's projection on the Sun direction",
    "t": "[s] time since the episode's start",
    "torque": "[N m] (3,) body torque applied over the step, after clipping",
    "mode": "[-] face-visibility mode id (seff_gym.engine.area.visibility_mode)",
    "saturated": "[-] action components clipped into [-1, 1] (0-3)",
    "tumbled": "[-] |w| exceeded max_rate (terminates)",
    "non_finite": "[-] the state or an observed feature was not finite (terminates)",
    "reward_track": "[-] tracking term 1 / (1 + (e_e / sigma_e)^2), before weighting",
    "reward_sun": "[-] Sun term 1 - e_s / 2, before weighting",
    "reward_effort": "[-] effort term 1 - |a|^2 / 3, before weighting",
    "wheel_momentum": "[N m s] (n_wheels,) spin-axis wheel momenta (flight tier)",
    "drag_force": "[N] (3,) aerodynamic force in body axes (flight tier)",
    "aero_torque": "[N m] (3,) drag torque about the centre of mass (flight tier)",
    "gravity_torque": "[N m] (3,) gravity-gradient torque (flight tier)",
    "q_true": "[-] (4,) true attitude quaternion, before sensor noise (flight tier)",
    "w_true": "[rad/s] (3,) true body rate, before sensor noise (flight tier)",
    "wheel_clipped": "[-] wheel torque commands clipped at the torque limit (flight tier)",
    "wheel_saturated": "[-] wheels at their momentum capacity (flight tier)",
    "density": "[kg/m^3] atmospheric density at the satellite (flight tier)",
    "eclipse": "[-] the satellite is in the Earth's shadow (flight tier)",
    "srp_force": "[N] (3,) solar radiation pressure force in body axes (flight tier with "
    "solar_pressure)",
    "srp_torque": "[N m] (3,) solar radiation pressure torque about the centre of mass "
    "(flight tier with solar_pressure)",
}
"""Every ``info`` key of the attitude ids: unit and meaning (the env cards print it)."""

OUT = OUTPUTS
_FLOAT_INDEX = tuple((key, getattr(OUT, key)) for key in _FLOAT_INFO)
_REWARD_INDEX = tuple((key, getattr(OUT, key)) for key in _REWARD_INFO)
_INT_INDEX = tuple((key, getattr(OUT, key)) for key in _INT_INFO)
_BOOL_INDEX = tuple((key, getattr(OUT, key)) for key in _BOOL_INFO)


class Model:
    """Packed parameters, layouts and kernels of one configuration.

    Build with :meth:`from_config`. Arrays of states are ``(N, STATE.size)`` float64,
    outputs ``(N, OUTPUTS.size)`` float64, observations ``(N, obs_dim)`` float32, packed
    references ``(N, R)`` float64.
    """

    state_layout = STATE
    info_doc = INFO_DOC
    output_layout = OUTPUTS
    param_layout = PARAMS
    observation_layout = OBSERVATION

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        self.satellite: Satellite = config.satellite_model
        self.area_range: tuple[float, float] = achievable_area_range(self.satellite)
        entry = self.satellite.engine_entry  # the packed geometry and its scratch sizes
        self.fgeo, self.igeo, self.area_tol = entry.fgeo, entry.igeo, entry.tol
        self.n_fwork, self.n_iwork = entry.n_fwork, entry.n_iwork
        self.params = kernel.pack_parameters(
            config, self.satellite.require_inertia(), entry.tol, *self.area_range
        )
        self.obs_low, self.obs_high = kernel.observation_bounds(config, *self.area_range)
        self.obs_dim = config.obs_dim
        # the tier's own compiled entry points: an ideal model never compiles a flight one,
        # a polygon satellite's model never a mesh one
        self.kernels: Tier = tier_for(entry.kind, config.flight is not None)
        self._flight_vectors: dict[str, tuple[int, int]] = {}
        self._flight_scalars: dict[str, tuple[int, type]] = {}
        if config.flight is not None:
            wheels = config.flight.wheels
            self._flight_vectors = {
                "wheel_momentum": (OUT.wheel_momentum, 0 if wheels is None else wheels.n_wheels),
                "drag_force": (OUT.drag_force, 3),
                "aero_torque": (OUT.aero_torque, 3),
                "gravity_torque": (OUT.gravity_torque, 3),
                "q_true": (OUT.q_true, 4),
                "w_true": (OUT.w_true, 3),
            }
            if config.flight.solar_pressure is not None:
                self._flight_vectors["srp_force"] = (OUT.srp_force, 3)
                self._flight_vectors["srp_torque"] = (OUT.srp_torque, 3)
            self._flight_scalars = {
                "wheel_clipped": (OUT.wheel_clipped, np.int64),
                "wheel_saturated": (OUT.wheel_saturated, np.int64),
                "density": (OUT.density, np.float64),
                "eclipse": (OUT.eclipse, np.bool_),
            }

    @classmethod
    def from_config(cls, config: EnvConfig | None = None) -> Model:
        """The model of ``config`` (default ``EnvConfig()``), with the kernels of its tier
        (:func:`seff_gym.envs.attitude.tiers.tier_for`: the ideal or the flight tier on
        the engine its satellite needs)."""
        return cls(EnvConfig() if config is None else config)

    # ------------------------------------------------------------------ sizes and buffers
    @property
    def state_size(self) -> int:
        """Length of one state vector."""
        return STATE.size

    @property
    def max_episode_steps(self) -> int:
        """Control steps per episode (the packed value, possibly capped by a shell)."""
        return int(self.params[PARAMS.max_steps])

    def cap_episode_steps(self, steps: int) -> None:
        """Truncate episodes after at most ``steps`` control steps."""
        self.params[PARAMS.max_steps] = min(self.params[PARAMS.max_steps], int(steps))

    def reference_width(self) -> int:
        """Columns of a packed-reference array wide enough for every reference the config
        draws (explicit references may need more: :meth:`write_reference` widens)."""
        k, m = self.config.reference_components, self.config.reference_steps
        return max(3 + 3 * k, 4 + 2 * m, 6)

    def scratch(self) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.float64]]:
        """Per-thread scratch ``(fwork, iwork, buf)`` for the single-row kernels."""
        return (
            np.zeros(self.n_fwork),
            np.zeros(self.n_iwork, np.int64),
            np.zeros(kernel.FEATURE_BUFFER),
        )

    # ------------------------------------------------------------------ states
    def initial_states(
        self, q: NDArray[np.float64], w: NDArray[np.float64], t: float = 0.0
    ) -> NDArray[np.float64]:
        """States ``(N, STATE.size)`` from quaternions ``(N, 4)`` (normalised here) and
        rates ``(N, 3)``, at time ``t`` with the step counter at 0."""
        q = np.atleast_2d(np.asarray(q, dtype=np.float64))
        w = np.atleast_2d(np.asarray(w, dtype=np.float64))
        states = np.zeros((q.shape[0], STATE.size))
        states[:, STATE.q : STATE.q + 4] = q / np.linalg.norm(q, axis=1, keepdims=True)
        states[:, STATE.w : STATE.w + 3] = w
        states[:, STATE.t] = t
        if self.config.flight is not None:  # the nominal plant
            plant = self.draw_plant(None)
            for row in states:
                self._write_plant(row, plant)
        return states

    def write_start(
        self,
        state: NDArray[np.float64],
        q0: ArrayLike,
        w0: ArrayLike,
        plant: dict[str, Any] | None = None,
    ) -> None:
        """Put one state row at the start of an episode; in the flight tier also the
        episode's ``plant`` (:meth:`draw_plant`; None: the nominal one)."""
        state[STATE.q : STATE.q + 4] = q0
        state[STATE.w : STATE.w + 3] = w0
        state[STATE.t] = 0.0
        state[STATE.step] = 0.0
        if self.config.flight is not None:
            self._write_plant(state, self.draw_plant(None) if plant is None else plant)

    @staticmethod
    def _write_plant(state: NDArray[np.float64], p: dict[str, Any]) -> None:
        """The flight tier's episode fields of one state row (zero wheels and bias walk
        start, the plant of :meth:`draw_plant`)."""
        s = STATE
        state[s.wheel_momentum : s.wheel_momentum + MAX_WHEELS] = 0.0
        state[s.pending_action : s.pending_action + 3] = 0.0
        state[s.aero_torque : s.aero_torque + 3] = 0.0
        state[s.gyro_bias : s.gyro_bias + 3] = p["gyro_bias"]
        state[s.noise_seed] = p["noise_seed"]
        state[s.inertia : s.inertia + 9] = p["inertia"].reshape(9)
        state[s.inertia_inv : s.inertia_inv + 9] = np.linalg.inv(p["inertia"]).reshape(9)
        state[s.center_of_mass : s.center_of_mass + 3] = p["center_of_mass"]
        state[s.drag_coefficient] = p["drag_coefficient"]
        state[s.density] = p["density"]
        state[s.wheel_max_torque] = p["wheel_max_torque"]
        state[s.wheel_max_momentum] = p["wheel_max_momentum"]
        state[s.noise_scale] = p["noise_scale"]

    def draw_plant(self, rng: np.random.Generator | None) -> dict[str, Any] | None:
        """The flight tier's plant of a new episode (drawn after :meth:`draw_episode`
        from the same ``rng``); None in the ideal tier, which draws nothing."""
        if self.config.flight is None:
            return None
        sat = self.satellite
        return draw_plant(self.config.flight, sat.require_inertia(), sat.center_of_mass, rng)

    def draw_episode(
        self, rng: np.random.Generator | None, options: dict[str, Any]
    ) -> tuple[
        NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], Callable[[], Reference]
    ]:
        """``(q0, w0, packed reference, reference builder)`` of a new episode, drawn from
        ``rng`` in a fixed order (reference first, then the initial state) so that every
        shell seeded alike draws the same episodes. ``options`` are validated reset
        options (``initial_state``, ``reference``)."""
        packed_ref, build = draw_reference(
            rng, self.config, self.area_range, options.get("reference")
        )
        q0, w0 = sample_initial_state(rng, self.config, options.get("initial_state"))  # type: ignore[arg-type]
        return q0, w0, packed_ref, build

    # ------------------------------------------------------------------ kernels
    def observe_reset(self, state, ref, scratch, obs, out) -> None:
        """Observe one row at the start of an episode (no reward, torque or flags)."""
        fwork, iwork, buf = scratch
        self.kernels.observe_reset(
            state, self.params, ref, self.fgeo, self.igeo, fwork, iwork, buf, obs, out
        )

    def step_single(self, state, action, ref, scratch, obs, out, hist) -> bool:
        """One control period of one row (False, nothing changed, for a non-finite
        action); ``hist`` records ``[t, S_eff, S_d]``."""
        fwork, iwork, buf = scratch
        return self.kernels.step_single(
            state, action, self.params, ref, self.fgeo, self.igeo, fwork, iwork, buf, obs, out, hist
        )

    def step_rows(
        self,
        states: NDArray[np.float64],
        actions: NDArray[np.float64],
        refs: NDArray[np.float64],
        obs: NDArray[np.float32],
        out: NDArray[np.float64],
        reset_mask: NDArray[np.bool_] | None = None,
        step_others: bool = True,
    ) -> None:
        """Step every row (actions finite, ``(N, 3)``) in place; rows in ``reset_mask``
        are only observed as episode starts. Parallel from :data:`PARALLEL_MIN_ROWS`."""
        n = states.shape[0]
        if reset_mask is None:
            reset_mask = np.zeros(n, bool)
        if n < PARALLEL_MIN_ROWS:
            run, n_chunks = self.kernels.step_rows, 1
        else:
            run, n_chunks = self.kernels.step_rows_parallel, min(n, 4 * numba.get_num_threads())
        run(
            states,
            actions,
            reset_mask,
            step_others,
            self.params,
            refs,
            self.fgeo,
            self.igeo,
            self.n_fwork,
            self.n_iwork,
            obs,
            out,
            n_chunks,
        )

    def observation_labels(self) -> list[str]:
        """The feature of each observation entry, in order (``'q[0]'``, ..., ``'e_e'``,
        ...: the names of layout ``OBSERVATION``)."""
        names: dict[int, str] = {}
        for name, width in widths(OBSERVATION).items():
            start = getattr(OBSERVATION, name)
            for j in range(width):
                names[start + j] = name if width == 1 else f"{name}[{j}]"
        return [names[int(i)] for i in kernel.observation_index(self.config)]

    # ------------------------------------------------------------------ outputs
    def flight_info(self, out: NDArray[np.float64]) -> dict[str, Any]:
        """The flight tier's ``info`` keys from outputs ``(OUTPUTS.size,)`` (numpy scalars
        and arrays) or ``(N, OUTPUTS.size)`` (arrays with a leading N): wheel momenta
        [N m s] and clip/saturation counts, density, eclipse, drag force, drag and
        gravity-gradient torques, and the true state. Empty in the ideal tier."""
        info: dict[str, Any] = {}
        if out.ndim == 1:
            block = out[OUT.wheel_momentum :].copy()  # one copy; the arrays are views of it
            for key, (i, width) in self._flight_vectors.items():
                j = i - OUT.wheel_momentum
                info[key] = block[j : j + width]
            for key, (i, kind) in self._flight_scalars.items():
                info[key] = kind(out[i] > 0.0) if kind is np.bool_ else kind(out[i])
            return info
        for key, (i, width) in self._flight_vectors.items():
            info[key] = out[:, i : i + width].copy()
        for key, (i, kind) in self._flight_scalars.items():
            info[key] = out[:, i] > 0.0 if kind is np.bool_ else out[:, i].astype(kind)
        return info

    @staticmethod
    def info(out: NDArray[np.float64]) -> dict[str, Any]:
        """``info`` of one row of outputs: numpy scalars of stable dtypes (float64,
        int64, bool) and the applied torque as a (3,) array."""
        info: dict[str, Any] = {key: out[k] for key, k in _FLOAT_INDEX}  # np.float64
        info["torque"] = out[OUT.torque : OUT.torque + 3].copy()
        for key, k in _INT_INDEX:
            info[key] = np.int64(out[k])  # whole numbers, exact
        for key, k in _BOOL_INDEX:
            info[key] = out[k] > 0.0  # np.bool_
        for key, k in _REWARD_INDEX:
            info[key] = out[k]
        return info

    @staticmethod
    def batch_info(out: NDArray[np.float64]) -> dict[str, Any]:
        """:meth:`info` for ``(N, OUTPUTS.size)`` outputs: a dict of ``(N,)`` arrays."""
        info: dict[str, Any] = {}
        for key in _FLOAT_INFO:
            info[key] = out[:, getattr(OUT, key)].copy()
        info["torque"] = out[:, OUT.torque : OUT.torque + 3].copy()
        for key in _INT_INFO:
            info[key] = out[:, getattr(OUT, key)].astype(np.int64)
        for key in _BOOL_INFO:
            info[key] = out[:, getattr(OUT, key)] > 0.0
        for key in _REWARD_INFO:
            info[key] = out[:, getattr(OUT, key)].copy()
        return info

    # ------------------------------------------------------------------ the shells' protocol
    # (seff_gym.envs.shell.EnvModel: SeffEnv and SeffVectorEnv are ModelEnv/ModelVectorEnv)
    action_dim: int = 3
    """Length of an action (body torque over ``torque_limit``)."""

    reset_options = RESET_OPTIONS
    """Accepted reset options and their validators."""

    def new_episode(self) -> Episode:
        """One environment's buffers at the paper's start (nothing drawn)."""
        episode = Episode(self)
        drawn = self.draw_episode(None, {"initial_state": "paper", "reference": "paper"})
        self._start(episode, drawn, None)
        return episode

    def start_episode(
        self, episode: Episode, rng: np.random.Generator, options: dict[str, Any]
    ) -> None:
        """Draw an episode (reference, initial state, then the plant) and observe it."""
        drawn = self.draw_episode(rng, options)
        self._start(episode, drawn, self.draw_plant(rng))

    def _start(
        self,
        episode: Episode,
        drawn: tuple[
            NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], Callable[[], Reference]
        ],
        plant: dict[str, Any] | None,
    ) -> None:
        q0, w0, packed_ref, build = drawn
        e = episode
        e.ref, e.build_reference, e.reference = packed_ref, build, None
        e.plant = plant if plant is not None else self.draw_plant(None)
        self.write_start(e.state, q0, w0, e.plant)
        self.observe_reset(e.state, e.ref, e.scratch, e.obs, e.out)
        e.hist[:, 0] = e.out[OUT.t], e.out[OUT.S_eff], e.out[OUT.S_d]

    def step_episode(self, episode: Episode, action: NDArray[Any]) -> bool:
        """One control period of ``(3,)`` ``action`` (False, nothing changed, when it is
        not finite)."""
        e = episode
        a = np.asarray(action, dtype=np.float64)
        return self.step_single(e.state, a, e.ref, e.scratch, e.obs, e.out, e.hist)

    @staticmethod
    def episode_observation(episode: Episode) -> NDArray[np.float32]:
        """A copy of the observation."""
        return episode.obs.copy()

    @staticmethod
    def episode_outcome(episode: Episode) -> tuple[float, bool, bool]:
        """``(reward, terminated, truncated)`` of the last step."""
        out = episode.out
        return float(out[OUT.reward]), bool(out[OUT.tumbled] > 0.0), bool(out[OUT.truncated] > 0.0)

    def episode_info(self, episode: Episode) -> dict[str, Any]:
        """:meth:`info` and :meth:`flight_info` of the last step or start."""
        info = self.info(episode.out)
        if self._flight_vectors:  # the flight tier
            info.update(self.flight_info(episode.out))
        return info

    def new_rows(self, n: int) -> Rows:
        """Buffers of ``n`` sub-environments (zero states until drawn)."""
        return Rows(self, n)

    def draw_row(
        self, rows: Rows, i: int, rng: np.random.Generator, options: dict[str, Any]
    ) -> None:
        """Row ``i``'s next episode, drawn as :meth:`start_episode` draws (not observed)."""
        q0, w0, packed_ref, build = self.draw_episode(rng, options)
        if packed_ref.size > rows.refs.shape[1]:
            grown = np.zeros((rows.refs.shape[0], packed_ref.size))
            grown[:, : rows.refs.shape[1]] = rows.refs
            rows.refs = grown
        rows.refs[i, : packed_ref.size] = packed_ref
        rows.builders[i] = build
        rows.references[i] = None
        self.write_start(rows.states[i], q0, w0, self.draw_plant(rng))

    def run_rows(
        self,
        rows: Rows,
        actions: NDArray[np.float64],
        reset_mask: NDArray[np.bool_],
        step_others: bool,
    ) -> None:
        """:meth:`step_rows` on the rows' buffers."""
        self.step_rows(rows.states, actions, rows.refs, rows.obs, rows.out, reset_mask, step_others)

    @staticmethod
    def rows_observation(rows: Rows) -> NDArray[np.float32]:
        """A copy of the observations."""
        return rows.obs.copy()

    @staticmethod
    def rows_outcome(
        rows: Rows,
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """``(rewards, terminated, truncated)`` of the last run."""
        o = rows.out
        return o[:, OUT.reward].copy(), o[:, OUT.tumbled] > 0.0, o[:, OUT.truncated] > 0.0

    def rows_info(self, rows: Rows) -> dict[str, Any]:
        """:meth:`batch_info` and :meth:`flight_info` of every row."""
        info = self.batch_info(rows.out)
        info.update(self.flight_info(rows.out))
        return info


class Episode:
    """One environment's buffers: state, packed reference, outputs, observation, the
    per-thread scratch, the ``[t, S_eff, S_d]`` history, the reference (built on demand)
    and, in the flight tier, the episode's plant."""

    def __init__(self, model: Model) -> None:
        self.state = np.zeros(STATE.size)
        self.obs = np.zeros(model.obs_dim, np.float32)
        self.out = np.zeros(OUT.size)
        self.scratch = model.scratch()
        self.hist = np.zeros((3, model.config.max_episode_steps + 1))
        self.ref = np.zeros(0)
        self.build_reference: Callable[[], Reference] | None = None
        self.reference: Reference | None = None
        self.plant: dict[str, Any] | None = None


class Rows:
    """Buffers of ``n`` sub-environments: states ``(n, STATE.size)``, packed references
    ``(n, R)`` (widened when a reference needs more), observations, outputs, and each row's
    reference builder and (built on demand) reference."""

    def __init__(self, model: Model, n: int) -> None:
        self.states = np.zeros((n, STATE.size))
        self.refs = np.zeros((n, model.reference_width()))
        self.obs = np.zeros((n, model.obs_dim), np.float32)
        self.out = np.zeros((n, OUT.size))
        self.builders: list[Callable[[], Reference] | None] = [None] * n
        self.references: list[Reference | None] = [None] * n
