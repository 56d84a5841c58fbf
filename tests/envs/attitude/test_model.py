"""The compiled model: one construction, shared by the single env, the vector env and
the rollout."""

import numpy as np
import pytest

from seff_gym.envs import EnvConfig, SeffEnv, SeffVectorEnv
from seff_gym.envs.attitude.layout import OUTPUTS, STATE
from seff_gym.envs.attitude.model import Model
from seff_gym.paper import PAPER_Q0


def test_both_envs_are_shells_over_the_same_model():
    cfg = EnvConfig(sun_pointing=True)
    env, venv = SeffEnv(cfg), SeffVectorEnv(2, cfg)
    m = Model.from_config(cfg)
    for shell in (env, venv):
        np.testing.assert_array_equal(shell.model.params, m.params)
        assert shell.model.area_range == m.area_range
        np.testing.assert_array_equal(shell.model.obs_low, m.obs_low)


def test_initial_states_normalise_and_zero_the_clock():
    m = Model.from_config()
    s = m.initial_states(np.array([[2.0, 0, 0, 0]]), np.array([[0.1, 0.2, 0.3]]), t=5.0)
    assert s.shape == (1, STATE.size)
    np.testing.assert_array_equal(s[0, STATE.q : STATE.q + 4], [1, 0, 0, 0])
    assert s[0, STATE.t] == 5.0 and s[0, STATE.step] == 0.0


def test_paper_episode_draws_nothing_and_starts_at_q0():
    m = Model.from_config()
    q0, w0, ref, build = m.draw_episode(None, {"initial_state": "paper", "reference": "paper"})
    np.testing.assert_array_equal(q0, PAPER_Q0)
    assert not w0.any() and build().evaluate(0.0)[0] == pytest.approx(600e-4)


def test_info_and_batch_info_decode_the_same_outputs():
    out = np.arange(2 * OUTPUTS.size, dtype=float).reshape(2, OUTPUTS.size)
    batch = Model.batch_info(out)
    for i in range(2):
        single = Model.info(out[i])
        assert set(single) == set(batch)
        for key, value in single.items():
            np.testing.assert_array_equal(value, batch[key][i], err_msg=key)
            assert np.asarray(value).dtype == batch[key].dtype, key


def test_cap_episode_steps_only_shortens():
    m = Model.from_config()
    m.cap_episode_steps(1000)
    assert m.max_episode_steps == 400
    m.cap_episode_steps(10)
    assert m.max_episode_steps == 10


def test_the_model_picks_its_tiers_kernels():
    from seff_gym.dynamics.flight import FlightConfig
    from seff_gym.envs.attitude.tiers import SCAN_FLIGHT as FLIGHT
    from seff_gym.envs.attitude.tiers import SCAN_IDEAL as IDEAL

    # the paper's CubeSat never shows more than grid_min regions: the scan tiers
    assert Model.from_config().kernels is IDEAL
    assert Model.from_config(EnvConfig(flight=FlightConfig())).kernels is FLIGHT
    for name in ("observe", "step_one", "observe_reset", "step_single", "step_rows"):
        assert getattr(FLIGHT, name) is not getattr(IDEAL, name), name
    assert FLIGHT.step_rows_parallel.targetoptions["parallel"]
    # a model pickles its tier by name: the copy steps with the same compiled kernels
    import pickle

    for tier in (IDEAL, FLIGHT):
        assert pickle.loads(pickle.dumps(tier)) is tier
    flight_model = Model.from_config(EnvConfig(flight=FlightConfig()))
    assert pickle.loads(pickle.dumps(flight_model)).kernels is FLIGHT


_NO_FLIGHT_COMPILE = """
import numba, numpy as np, gymnasium as gym
import seff_gym
from seff_gym.envs import SeffVectorEnv
from seff_gym.envs.attitude import flight_kernel, rollout, tiers
from seff_gym.dynamics import disturbances, flight, orbit, sensors, wheels
from seff_gym.engine import area

e = gym.make("seff_gym/SeffTracking-v0"); e.reset(seed=0); e.step(e.action_space.sample())
v = SeffVectorEnv(40); v.reset(seed=0); v.step(np.zeros((40, 3), np.float32))
m = e.unwrapped.model
for n in (1, 40):  # serial and threaded rollouts
    q = np.tile([1.0, 0, 0, 0], (n, 1))
    rollout.rollout(m, m.initial_states(q, np.zeros((n, 3))), e.unwrapped._ref, np.zeros((2, 3)))
flight_only = [v for mod in (flight_kernel, flight, wheels, orbit, disturbances, sensors)
               for v in vars(mod).values()
               if isinstance(v, numba.core.dispatcher.Dispatcher)
               and v.py_func.__module__ == mod.__name__]
drivers = []
for t in (flight_kernel.FLIGHT, tiers.SCAN_FLIGHT):
    drivers += [getattr(t, f) for f in ("observe_reset", "step_single", "step_rows",
                "step_rows_parallel")]
    drivers += list(rollout._drivers(t).values())
# nor the polygon engine's grid path, which the paper's CubeSat never takes
grid = [area.eval_one, area._rows_with_grid]
compiled = [d.py_func.__qualname__ for d in flight_only + drivers + grid if d.signatures]
assert not compiled, compiled
ideal = m.kernels
assert ideal is tiers.SCAN_IDEAL
assert all(d.signatures for d in (ideal.step_single, ideal.step_rows_parallel))  # entry points
print("ok", len(flight_only + drivers))
"""


def test_an_ideal_model_compiles_and_loads_no_flight_kernel():
    """Stepping the ideal tier (single env, threaded vector env, rollout) in a fresh process
    leaves every flight-tier kernel, and the area engine's grid path, without a compiled or
    cache-loaded overload."""
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", _NO_FLIGHT_COMPILE], capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.startswith("ok")
