"""librcsc's audio codec: the printable alphabet of say messages and its number codings.

Reimplemented from the formulas of librcsc's ``rcsc/common/audio_codec.cpp`` (LGPL; read, not
copied). A say message is at most ``say_msg_size`` (10) characters of a 74-character alphabet
(:data:`CHARSET`); numbers are written in base 74, most significant digit first. Positions and
velocities are quantised exactly as librcsc quantises them, so decoded values have the precision
a HELIOS / CYRUS listener really gets.

Coordinates are those of the **speaker's team frame**: librcsc's world model of a right-side
player is rotated by 180 degrees (its own goal always at -x), so what a right player says maps to
the server's global frame by ``(x, y) -> (-x, -y)`` (velocities alike). The codec itself does not
know the side; :mod:`ss2d_env.core.say_messages` documents it per message.

Rounding is C's ``rint`` (half to even), which Python's ``round`` reproduces. Every decoder raises
``ValueError`` naming the character outside the alphabet or the wrong length.
"""

from __future__ import annotations

from .params import RCSSSERVER_SERVER_PARAM

__all__ = ["CHARSET", "CHAR_SIZE", "char_index", "encode_int", "decode_int", "encode_percentage",
           "decode_percentage", "encode_pos_vel5", "decode_pos_vel5", "encode_pos3", "decode_pos3",
           "encode_unum_pos4", "decode_unum_pos4", "encode_coord2", "decode_coord2", "encode_speed",
           "decode_speed", "POS_VEL5_STEP", "POS3_STEP"]

CHARSET = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ ().+-*/?<>_0123456789"
CHAR_SIZE = len(CHARSET)  # 74: the base of every number
_INDEX = {ch: i for i, ch in enumerate(CHARSET)}

BALL_SPEED_MAX = float(RCSSSERVER_SERVER_PARAM["ball_speed_max"])  # [m/cycle] the velocity range
POS_VEL5_STEP = (105.0 / 1023.0, 68.0 / 511.0, BALL_SPEED_MAX / 31.0)  # [m, m, m/cycle] x, y, |v| steps
POS3_STEP = (104.0 / 511.0, 68.0 / 511.0)  # [m] x, y steps of the 18-bit position
_X_NORM, _Y_NORM, _SPEED_NORM = 57.5, 39.0, 3.0  # [m, m, m/cycle] ranges of the 2-character coordinates
_COORD_STEP, _SPEED_STEP = 0.1, 0.1  # [m, m/cycle]


def _clip(lo: float, x: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def char_index(ch: str) -> int:
    """The value 0..73 of one alphabet character; ``ValueError`` for any other character.

    >>> char_index("a"), char_index("A"), char_index(" "), char_index("9")
    (0, 26, 52, 73)
    """
    try:
        return _INDEX[ch]
    except KeyError:
        raise ValueError(f"character {ch!r} is not in librcsc's say alphabet") from None


def encode_int(value: int, length: int) -> str:
    """Write the integer ``value`` >= 0 as exactly ``length`` base-74 characters, most significant first.

    ``ValueError`` if it needs more characters (librcsc's ``encodeInt64ToStr``).

    >>> encode_int(0, 2), encode_int(75, 2)
    ('aa', 'bb')
    """
    if value < 0:
        raise ValueError(f"cannot encode a negative integer {value}")
    digits = []
    for _ in range(length):
        value, d = divmod(value, CHAR_SIZE)
        digits.append(CHARSET[d])
    if value:
        raise ValueError(f"integer too large for {length} characters")
    return "".join(reversed(digits))


def decode_int(text: str) -> int:
    """Read base-74 characters (most significant first) into an integer (``decodeStrToInt64``).

    >>> decode_int("bb")
    75
    """
    if not text:
        raise ValueError("nothing to decode")
    value = 0
    for ch in text:
        value = value * CHAR_SIZE + char_index(ch)
    return value


def encode_percentage(rate: float) -> str:
    """A rate in [0, 1] as one character, ``rint(rate * 73)``; ``ValueError`` outside [0, 1]."""
    if not -1e-6 <= rate <= 1.000001:
        raise ValueError(f"rate {rate} outside [0, 1]")
    return CHARSET[min(round(rate * (CHAR_SIZE - 1)), CHAR_SIZE - 1)]


def decode_percentage(ch: str) -> float:
    """One character back to a rate in [0, 1] (index / 73)."""
    return char_index(ch) / (CHAR_SIZE - 1)


def _pos19(x: float, y: float) -> int:
    ix = round((_clip(-52.5, x, 52.5) + 52.5) * (1023.0 / 105.0))
    iy = round((_clip(-34.0, y, 34.0) + 34.0) * (511.0 / 68.0))
    return (ix << 9) | iy


def _unpos19(bits: int) -> tuple[float, float]:
    return ((bits >> 9) & 0x3FF) * (105.0 / 1023.0) - 52.5, (bits & 0x1FF) * (68.0 / 511.0) - 34.0


def _speed6(v: float, vmax: float) -> int:
    return (32 if v < 0.0 else 0) | round(min(abs(v), vmax) * (31.0 / vmax))


def _unspeed6(bits: int, vmax: float) -> float:
    v = (bits & 0x1F) * (vmax / 31.0)
    return -v if bits & 0x20 else v


def encode_pos_vel5(pos: tuple[float, float], vel: tuple[float, float], *,
                    ball_speed_max: float = BALL_SPEED_MAX) -> str:
    """A ball position [m] and velocity [m/cycle] as 5 characters (31 bits).

    x in [-52.5, 52.5] on 10 bits (step 105/1023 m), y in [-34, 34] on 9 bits (step 68/511 m),
    each velocity component as a sign bit and ``rint(min(|v|, vmax) * 31 / vmax)`` on 5 bits
    (step vmax/31 = 0.097 m/cycle); values outside the ranges are clipped.
    """
    bits = (_pos19(*pos) << 12) | (_speed6(vel[0], ball_speed_max) << 6) | _speed6(vel[1], ball_speed_max)
    return encode_int(bits, 5)


def decode_pos_vel5(text: str, *, ball_speed_max: float = BALL_SPEED_MAX
                    ) -> tuple[tuple[float, float], tuple[float, float]]:
    """5 characters back to ``((x, y) [m], (vx, vy) [m/cycle])``, the inverse of :func:`encode_pos_vel5`.

    As librcsc, only the low 31 bits count (a larger value decodes without error).
    """
    if len(text) != 5:
        raise ValueError(f"a position and velocity takes 5 characters, got {len(text)}")
    bits = decode_int(text) & 0x7FFFFFFF
    return _unpos19(bits >> 12), (_unspeed6(bits >> 6, ball_speed_max), _unspeed6(bits, ball_speed_max))


def encode_pos3(pos: tuple[float, float]) -> str:
    """A position [m] as 3 characters (18 bits): x in [-52, 52] and y in [-34, 34], 9 bits each."""
    ix = round((_clip(-52.0, pos[0], 52.0) + 52.0) * (511.0 / 104.0))
    iy = round((_clip(-34.0, pos[1], 34.0) + 34.0) * (511.0 / 68.0))
    return encode_int((ix << 9) | iy, 3)


def decode_pos3(text: str) -> tuple[float, float]:
    """3 characters back to ``(x, y)`` [m] (steps 104/511 and 68/511 m)."""
    if len(text) != 3:
        raise ValueError(f"a position takes 3 characters, got {len(text)}")
    bits = decode_int(text)
    return ((bits >> 9) & 0x1FF) * (104.0 / 511.0) - 52.0, (bits & 0x1FF) * (68.0 / 511.0) - 34.0


def encode_unum_pos4(unum: int, pos: tuple[float, float]) -> str:
    """A uniform number 1..11 and a position [m] (19 bits as in the ball's) as 4 characters."""
    if not 1 <= unum <= 11:
        raise ValueError(f"uniform number {unum} outside 1..11")
    return encode_int((_pos19(*pos) << 4) | unum, 4)


def decode_unum_pos4(text: str) -> tuple[int, tuple[float, float]]:
    """4 characters back to ``(unum, (x, y) [m])``; the number is 0..15 as written (librcsc does not check)."""
    if len(text) != 4:
        raise ValueError(f"a number and position take 4 characters, got {len(text)}")
    bits = decode_int(text)
    return bits & 0xF, _unpos19((bits >> 4) & 0x7FFFF)


def encode_coord2(value: float, norm: float) -> str:
    """A coordinate [m] in [-norm, norm] on a 0.1 m step as 2 characters, **least** significant first.

    librcsc uses ``norm`` 57.5 for x and 39.0 for y (``encodeCoordToStr2``; no message type of
    helios-base uses it, kept for completeness).
    """
    ival = round((_clip(-norm, value, norm) + norm) / _COORD_STEP)
    if ival >= CHAR_SIZE * CHAR_SIZE:
        raise ValueError(f"coordinate range {norm} too large for 2 characters")
    return CHARSET[ival % CHAR_SIZE] + CHARSET[ival // CHAR_SIZE]


def decode_coord2(text: str, norm: float) -> float:
    """2 characters (least significant first) back to a coordinate [m]."""
    if len(text) != 2:
        raise ValueError(f"a coordinate takes 2 characters, got {len(text)}")
    return (char_index(text[0]) + char_index(text[1]) * CHAR_SIZE) * _COORD_STEP - norm


def encode_speed(value: float) -> str:
    """A velocity component [m/cycle] in [-3, 3] on a 0.1 step as one character (``encodeSpeedToChar``)."""
    return CHARSET[round((_clip(-_SPEED_NORM, value, _SPEED_NORM) + _SPEED_NORM) / _SPEED_STEP)]


def decode_speed(ch: str) -> float:
    """One character back to a velocity component [m/cycle]."""
    return char_index(ch) * _SPEED_STEP - _SPEED_NORM
