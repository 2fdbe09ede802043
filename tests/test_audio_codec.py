"""librcsc's audio codec: known answers worked out by hand from its formulas, and round trips."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ss2d_env.core import audio_codec as ac


def test_alphabet_is_librcscs_74_characters_in_its_order():
    assert ac.CHAR_SIZE == 74 == len(set(ac.CHARSET))
    assert [ac.char_index(c) for c in "azAZ ()_09"] == [0, 25, 26, 51, 52, 53, 54, 63, 64, 73]
    for bad in ('"', "!", ",", "é", "\t", "ab"):
        with pytest.raises(ValueError, match="alphabet"):
            ac.char_index(bad)


def test_integers_are_base_74_most_significant_first():
    assert ac.encode_int(75, 2) == "bb"  # 75 = 1 * 74 + 1
    assert ac.encode_int(73, 1) == "9"
    assert ac.decode_int("ba") == 74
    assert ac.decode_int("baa") == 74 * 74
    with pytest.raises(ValueError, match="too large"):
        ac.encode_int(74 * 74, 2)
    with pytest.raises(ValueError, match="negative"):
        ac.encode_int(-1, 3)
    with pytest.raises(ValueError, match="alphabet"):
        ac.decode_int('a"')
    with pytest.raises(ValueError, match="nothing"):
        ac.decode_int("")


def test_kickoff_ball_is_the_real_helios_message():
    # x: rint(52.5 * (1023/105)) = rint(511.49999999999994) = 511 in double arithmetic (librcsc
    # multiplies by the ratio); y: rint(34 * (511/68)) = rint(255.5) = 256 (half to even).
    # bits = ((511 << 9) | 256) << 12 = 1_072_693_248 = 35*74^4 + 57*74^3 + 11*74^2 + 68*74 + 52
    # -> "J" "-" "l" "4" " ": what HELIOS_L_5 said at cycle 4 (the ball on the centre spot).
    assert ac.encode_pos_vel5((0.0, 0.0), (0.0, 0.0)) == "J-l4 "
    pos, vel = ac.decode_pos_vel5("J-l4 ")
    assert pos == pytest.approx((511 * 105 / 1023 - 52.5, 256 * 68 / 511 - 34.0))
    assert vel == (0.0, 0.0)


def test_ball_velocity_is_sign_and_five_bits():
    # vx = -1: sign 1, rint(1 * 31/3) = 10 -> 0b101010 = 42; vy = 0.5: rint(5.1667) = 5 -> low 12 bits 42*64 + 5
    text = ac.encode_pos_vel5((0.0, 0.0), (-1.0, 0.5))
    assert ac.decode_int(text) == 1_072_693_248 + 42 * 64 + 5
    assert ac.decode_pos_vel5(text)[1] == pytest.approx((-10 * 3 / 31, 5 * 3 / 31))
    # out of range: clipped to the field corner and to ball_speed_max
    pos, vel = ac.decode_pos_vel5(ac.encode_pos_vel5((60.0, -40.0), (5.0, -7.0)))
    assert pos == pytest.approx((52.5, -34.0)) and vel == pytest.approx((3.0, -3.0))
    with pytest.raises(ValueError, match="5 characters"):
        ac.decode_pos_vel5("J-l4")


def test_pos3_and_unum_pos4_known_answers():
    # (10, 5): x rint(62 * 511/104) = rint(304.63) = 305, y rint(39 * 511/68) = rint(293.07) = 293
    text = ac.encode_pos3((10.0, 5.0))
    assert ac.decode_int(text) == (305 << 9) | 293
    assert ac.decode_pos3(text) == pytest.approx((305 * 104 / 511 - 52.0, 293 * 68 / 511 - 34.0))
    text = ac.encode_unum_pos4(11, (0.0, 0.0))
    assert ac.decode_int(text) == (((511 << 9) | 256) << 4) | 11
    assert ac.decode_unum_pos4(text) == (11, pytest.approx((511 * 105 / 1023 - 52.5, 256 * 68 / 511 - 34.0)))
    with pytest.raises(ValueError, match="1..11"):
        ac.encode_unum_pos4(12, (0.0, 0.0))


def test_percentage_rounds_half_to_even_as_rint():
    assert ac.encode_percentage(0.0) == "a" and ac.encode_percentage(1.0) == "9"
    assert ac.encode_percentage(0.5) == "K"  # 0.5 * 73 = 36.5 -> 36 (round half up would give "L")
    assert ac.decode_percentage("K") == pytest.approx(36 / 73)
    with pytest.raises(ValueError, match=r"outside \[0, 1\]"):
        ac.encode_percentage(1.1)


def test_coordinate_and_speed_characters():
    assert ac.encode_coord2(0.0, 57.5) == "-h"  # rint(57.5 / 0.1) = 575 = 57 + 7 * 74, least significant first
    assert ac.decode_coord2("-h", 57.5) == pytest.approx(0.0)
    assert ac.encode_speed(0.0) == "E"  # (0 + 3) / 0.1 = 30
    assert ac.decode_speed("E") == pytest.approx(0.0)
    assert ac.decode_speed(ac.encode_speed(9.0)) == pytest.approx(3.0)


xs = st.floats(-52.5, 52.5)
ys = st.floats(-34.0, 34.0)
vs = st.floats(-3.0, 3.0)


@settings(max_examples=200, deadline=None)
@given(xs, ys, vs, vs)
def test_pos_vel5_round_trip_within_half_a_step(x, y, vx, vy):
    (dx, dy), (dvx, dvy) = ac.decode_pos_vel5(ac.encode_pos_vel5((x, y), (vx, vy)))
    sx, sy, sv = ac.POS_VEL5_STEP
    assert abs(dx - x) <= sx / 2 + 1e-9 and abs(dy - y) <= sy / 2 + 1e-9
    assert abs(dvx - vx) <= sv / 2 + 1e-9 and abs(dvy - vy) <= sv / 2 + 1e-9


@settings(max_examples=200, deadline=None)
@given(st.floats(-52.0, 52.0), ys, st.integers(1, 11))
def test_pos3_and_unum_pos4_round_trip(x, y, unum):
    px, py = ac.decode_pos3(ac.encode_pos3((x, y)))
    assert abs(px - x) <= ac.POS3_STEP[0] / 2 + 1e-9 and abs(py - y) <= ac.POS3_STEP[1] / 2 + 1e-9
    u, (qx, qy) = ac.decode_unum_pos4(ac.encode_unum_pos4(unum, (x, y)))
    assert u == unum and abs(qx - x) <= ac.POS_VEL5_STEP[0] / 2 + 1e-9 and abs(qy - y) <= ac.POS_VEL5_STEP[1] / 2 + 1e-9


@given(st.integers(0, 74**9 - 1))
def test_integer_round_trip(n):
    assert ac.decode_int(ac.encode_int(n, 9)) == n
