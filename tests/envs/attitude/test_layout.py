"""Named layouts: generated offsets, one line per field."""

import pytest

from seff_gym.envs.attitude.layout import OBSERVATION, OUTPUTS, PARAMS, STATE, make_layout, widths


def test_offsets_follow_the_widths_in_order():
    for layout in (STATE, PARAMS, OUTPUTS, OBSERVATION):
        w = widths(layout)
        offset = 0
        for name, width in w.items():
            assert getattr(layout, name) == offset, (type(layout).__name__, name)
            offset += width
        assert layout.size == offset


def test_adding_a_field_shifts_only_what_follows():
    a = make_layout("A", (("q", 4), ("w", 3), ("t", 1)))
    b = make_layout("B", (("q", 4), ("w", 3), ("h", 3), ("t", 1)))
    assert (a.q, a.w) == (b.q, b.w) and b.t == a.t + 3 and b.size == a.size + 3


def test_zero_width_is_rejected():
    with pytest.raises(ValueError, match="X.bad"):
        make_layout("X", (("bad", 0),))


def test_the_state_and_observation_layouts_users_rely_on():
    assert (STATE.q, STATE.w, STATE.t, STATE.step) == (0, 4, 7, 8)
    assert STATE.wheel_momentum == 9  # the flight tier's fields follow the ideal ones
    assert (OBSERVATION.q, OBSERVATION.w, OBSERVATION.e_e, OBSERVATION.e_s) == (0, 4, 7, 8)
    assert (OBSERVATION.S_d, OBSERVATION.S_d_dot, OBSERVATION.S_d_ddot) == (9, 10, 11)
