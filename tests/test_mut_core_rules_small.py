"""Known-answer tests for core/constants.py and core/sense_body.py (mutation-driven).

Object order (DESIGN.md 3): ball 0, left_1..left_11 = 1..11, right_1..right_11 = 12..22.
sense_body: SENSOR_NOTES 2.8 (speed Q(|v|, 0.01), direction truncated toward zero, relative to
the head, angles normalised to (-180, 180] as rcssserver's normalize_angle does).
"""

from __future__ import annotations

import math

import pytest

from ss2d_env.core.constants import N_OBJECTS, N_PLAYERS, object_index, player_index, player_name, side_of
from ss2d_env.core.sense_body import COMMAND_COUNTERS, format_sense_body, sense_body


# ---------------------------------------------------------------- constants
@pytest.mark.parametrize("side, unum, want", [
    ("l", 1, 1), ("left", 3, 3), ("l", 11, 11), ("r", 1, 12), ("right", 3, 14), ("r", 11, 22),
])
def test_object_index_known_values(side, unum, want):
    assert N_OBJECTS == 23 and N_PLAYERS == 11
    assert object_index(side, unum) == want


@pytest.mark.parametrize("side", ["L", "Left", "x", "", "LEFT", "RIGHT"])
def test_object_index_rejects_other_sides_with_the_rule(side):
    with pytest.raises(ValueError, match=r"side must be l/left or r/right, got"):
        object_index(side, 1)


@pytest.mark.parametrize("unum", [0, 12, -1, True, 1.0, "3"])
def test_object_index_rejects_bad_numbers_with_the_rule(unum):
    with pytest.raises(ValueError, match=r"player number must be 1\.\.11, got"):
        object_index("l", unum)


@pytest.mark.parametrize("index, side", [(1, 0), (11, 0), (12, 1), (22, 1)])
def test_side_of_known_values(index, side):
    assert side_of(index) == side and isinstance(side_of(index), int)


@pytest.mark.parametrize("index", [0, 23, -1])
def test_side_of_rejects_the_ball_and_beyond(index):
    with pytest.raises(ValueError, match=r"player object index must be 1\.\.22, got"):
        side_of(index)


@pytest.mark.parametrize("name, want", [
    ("1", 1), ("9", 9), ("22", 22), (" 12 ", 12), (5, 5), ("l_1", 1), ("l_9", 9), ("left_11", 11),
    ("r_1", 12), ("r_5", 16), ("right_11", 22), ("right_1", 12),
])
def test_player_index_known_values(name, want):
    assert player_index(name) == want


@pytest.mark.parametrize("name", ["0", "23"])
def test_player_index_rejects_out_of_range_indices(name):
    with pytest.raises(ValueError, match=r"player index must be 1\.\.22 \(0 is the ball\), got"):
        player_index(name)


@pytest.mark.parametrize("name", ["l_0", "l_12", "r_0", "x_3", "R_3", "LEFT_3", "RIGHT_3", "l9", "l_", "l_a"])
def test_player_index_rejects_bad_names(name):
    with pytest.raises(ValueError, match=r"player must look like l_9, right_5 or an index 1\.\.22, got"):
        player_index(name)


@pytest.mark.parametrize("index, name", [(1, "l_1"), (9, "l_9"), (11, "l_11"), (12, "r_1"), (16, "r_5"),
                                         (22, "r_11")])
def test_player_name_known_values_and_round_trip(index, name):
    assert player_name(index) == name and player_index(name) == index


def test_player_name_rejects_the_ball():
    with pytest.raises(ValueError, match=r"player object index must be 1\.\.22, got 0"):
        player_name(0)


# ---------------------------------------------------------------- sense_body
def test_sense_body_defaults_are_idle():
    sb = sense_body((0.0, 0.0), 0.0, 0.0, 1, 8000.0)
    assert sb["stamina"] == (8000.0, 1.0, 130600.0)  # effort 1, capacity 130600 (server defaults)
    assert sb["focus_point"] == (0.0, 0)
    assert sb["collision"] == "none"
    assert sb["counters"] == {name: 0 for name in COMMAND_COUNTERS}
    assert sb["view_mode"] == ("high", "normal")


def test_sense_body_counters_missing_names_are_zero():
    sb = sense_body((0.0, 0.0), 0.0, 0.0, 0, 8000.0, counters={"dash": 3, "turn_neck": 2})
    want = {name: 0 for name in COMMAND_COUNTERS} | {"dash": 3, "turn_neck": 2}
    assert sb["counters"] == want
    assert sb["view_mode"] == ("high", "narrow")


def test_sense_body_speed_straight_behind_is_plus_180():
    # moving -x with body and neck 0: the relative direction is pi, which rcssserver's
    # normalize_angle keeps (range (-180, 180]): 180, not -180
    sb = sense_body((-0.5, 0.0), 0.0, 0.0, 2, 8000.0)
    assert sb["speed"] == (0.5, 180)


def test_sense_body_speed_direction_wraps_past_minus_pi():
    # velocity at +170 deg global, body -100 deg, neck -30 deg: 170 + 130 = 300 -> -60 (relative to the head)
    v = (0.3 * math.cos(math.radians(170.0)), 0.3 * math.sin(math.radians(170.0)))
    sb = sense_body(v, math.radians(-100.0), math.radians(-30.0), 1, 8000.0)
    assert sb["speed"][0] == pytest.approx(0.3)
    assert sb["speed"][1] in (-60, -59)  # truncation of -60 +- 1 ulp toward zero
    assert sb["head_angle"] == -29 or sb["head_angle"] == -30


def test_format_sense_body_known_message():
    sb = {"view_mode": ("high", "wide"), "stamina": (7969.5, 0.9, 1.5e6), "speed": (0.57, -12),
          "head_angle": 45, "counters": {name: i for i, name in enumerate(COMMAND_COUNTERS)},
          "collision": "none", "focus_point": (12.5, 30)}
    want = ("(sense_body 17 (view_mode high wide) (stamina 7969.5 0.9 1.5e+06) (speed 0.57 -12) (head_angle 45)"
            " (kick 0) (dash 1) (turn 2) (say 3) (turn_neck 4) (catch 5) (move 6) (change_view 7) (change_focus 8)"
            " (arm (movable 0) (expires 0) (target 0 0) (count 0)) (focus (target none) (count 0))"
            " (tackle (expires 0) (count 0)) (collision none) (foul (charged 0) (card none))"
            " (focus_point 12.5 30))")
    assert format_sense_body(17, sb) == want
