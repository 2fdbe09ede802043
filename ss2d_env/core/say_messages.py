"""librcsc's say message formats: a registry header -> format, and a decoder of whole say texts.

Reimplemented from librcsc's ``rcsc/player/say_message_builder.cpp`` (encoding) and
``rcsc/common/say_message_parser.cpp`` (decoding) — LGPL, read and not copied. helios-base and
Cyrus2DBase register the same parsers. A say text (at most ``say_msg_size`` = 10 characters of
:data:`~ss2d_env.core.audio_codec.CHARSET`) is a sequence of **items**, each a header character
followed by a fixed number of characters: ``"PajQs9"`` is a one-player item ``PajQ`` then a
stamina item ``s9``. :func:`decode_say` reads them one after another as librcsc's
``AudioSensor::parseTeammateMessage`` does.

**Frames.** Every position is in the **speaker's team frame**, as librcsc's world model holds it:
for a left-side speaker it is the server's global frame; a right-side speaker's world model is
rotated by 180 degrees, so its global position is ``(-x, -y)``, its velocity ``(-vx, -vy)``, its
angle ``body + 180`` — :func:`to_global` does it. Player numbers are the speaker's: 1..11 its
teammates, 12..22 its opponents (number - 11). Goalie items carry the *opponent* goalie (x near
the speaker's attacking goal, +x in its frame). Units: metres, metres per cycle, degrees.

Decoding is librcsc's, including two asymmetries of its source (kept so the decoded values are
what a real listener believes): ``G`` velocities are encoded with range ``ball_speed_max *
ball_decay`` but decoded with ``ball_speed_max`` (decoded = sent / 0.94, up to 6 % too fast);
``O`` items clip the y index at 99 although only 98 values fit (no effect inside the field).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from . import audio_codec as ac
from .params import RCSSSERVER_SERVER_PARAM as _SP

__all__ = ["SayFormat", "SAY_FORMATS", "SayDecodeError", "decode_say", "encode_say", "to_global",
           "Ball", "Pass", "Intercept", "Goalie", "GoalieAndPlayer", "OffsideLine", "DefenseLine",
           "WaitRequest", "Setplay", "PassRequest", "Stamina", "Recovery", "StaminaCapacity", "Dribble",
           "BallGoalie", "Players", "Self", "Teammate", "Opponent", "BallPlayer", "Free",
           "SAY_MSG_SIZE", "REASONS"]

SAY_MSG_SIZE = int(_SP["say_msg_size"])  # [characters] the longest say a player may send
_VMAX = float(_SP["ball_speed_max"])  # [m/cycle]
_BALL_DECAY = float(_SP["ball_decay"])
_STAMINA_MAX = float(_SP["stamina_max"])
_RECOVER_INIT, _RECOVER_MIN = float(_SP["recover_init"]), float(_SP["recover_min"])
_STAMINA_CAPACITY = float(_SP["stamina_capacity"])
REASONS = ("empty", "too_long", "unknown_header", "truncated", "bad_char", "bad_value")  # why a say fails

Pos = tuple[float, float]


@dataclass(frozen=True)
class Ball:
    """``b``: the ball, position [m] and velocity [m/cycle] (5 characters, see ``encode_pos_vel5``)."""

    pos: Pos
    vel: Pos


@dataclass(frozen=True)
class Pass:
    """``p``: a pass to teammate ``receiver`` (1..11) aimed at ``target`` [m], and the ball after the kick."""

    receiver: int
    target: Pos
    ball_pos: Pos
    ball_vel: Pos


@dataclass(frozen=True)
class Intercept:
    """``i``: player ``unum`` (1..11 teammate, 12..22 opponent) reaches the ball in ``cycle`` (0..73) cycles."""

    unum: int
    cycle: int


@dataclass(frozen=True)
class Goalie:
    """``g``: the opponent goalie at ``pos`` [m] (x in [37, 52.9], |y| < 20, 0.1 m), ``body`` [deg] (1 deg)."""

    pos: Pos
    body: float


@dataclass(frozen=True)
class GoalieAndPlayer:
    """``e``: the opponent goalie (as ``g``) and one player ``unum`` (1..22) at ``player_pos`` (0.555 m step)."""

    goalie_pos: Pos
    goalie_body: float
    unum: int
    player_pos: Pos


@dataclass(frozen=True)
class OffsideLine:
    """``o``: the opponents' offside line x [m] in [10, 52] (step 42/73 m)."""

    x: float


@dataclass(frozen=True)
class DefenseLine:
    """``d``: our defence line x [m] in [-52, -10] (step 42/73 m)."""

    x: float


@dataclass(frozen=True)
class WaitRequest:
    """``w``: "wait" (the speaker asks the ball holder to keep the ball); header only."""


@dataclass(frozen=True)
class Setplay:
    """``F``: a set play's wait step (1..73 cycles)."""

    wait_step: int


@dataclass(frozen=True)
class PassRequest:
    """``h``: "pass me the ball at ``target``" [m] (3 characters, steps 104/511 and 68/511 m)."""

    target: Pos


@dataclass(frozen=True)
class Stamina:
    """``s``: the speaker's stamina: ``rate`` in [0, 1] (step 1/73) and ``stamina`` = rate * stamina_max."""

    rate: float
    stamina: float


@dataclass(frozen=True)
class Recovery:
    """``r``: the speaker's recovery: ``rate`` in [0, 1] and ``recovery`` = recover_min + rate * (init - min)."""

    rate: float
    recovery: float


@dataclass(frozen=True)
class StaminaCapacity:
    """``c``: the speaker's stamina capacity: ``rate`` in [0, 1] and ``capacity`` = rate * stamina_capacity."""

    rate: float
    capacity: float


@dataclass(frozen=True)
class Dribble:
    """``D``: the speaker dribbles to ``target`` [m] (0.5 m step) in ``count`` (1..10) cycles."""

    target: Pos
    count: int


@dataclass(frozen=True)
class BallGoalie:
    """``G``: the ball (0.1 m) and the opponent goalie (as ``g`` but x in [36.5, 52.4]).

    The velocity has 63 levels and no zero: a still ball is heard as (0.048, 0.048) m/cycle.
    """

    ball_pos: Pos
    ball_vel: Pos
    goalie_pos: Pos
    goalie_body: float


@dataclass(frozen=True)
class Players:
    """``P`` / ``Q`` / ``R``: one, two or three players ``(unum 1..22, (x, y) [m])`` on a 0.63 m grid."""

    players: tuple[tuple[int, Pos], ...]


@dataclass(frozen=True)
class Self:
    """``S``: the speaker itself (``unum`` = the sender): position (0.4 m), body (6 deg), stamina (tenths)."""

    unum: int
    pos: Pos
    body: float
    stamina: float


@dataclass(frozen=True)
class Teammate:
    """``T``: teammate ``unum`` (1..11) at ``pos`` [m] (0.7 m step) with ``body`` [deg] (2 deg step)."""

    unum: int
    pos: Pos
    body: float


@dataclass(frozen=True)
class Opponent:
    """``O``: opponent ``unum`` (1..11, the opponents' own number) as ``T``."""

    unum: int
    pos: Pos
    body: float


@dataclass(frozen=True)
class BallPlayer:
    """``B``: the ball (as ``b``) and player ``unum`` (1..22) at ``player_pos`` (1 m step), ``body`` (2 deg)."""

    ball_pos: Pos
    ball_vel: Pos
    unum: int
    player_pos: Pos
    body: float


@dataclass(frozen=True)
class Free:
    """``1``..``9``: free text of as many characters as the header digit (librcsc's ``FreeMessage``)."""

    text: str


@dataclass(frozen=True)
class SayFormat:
    """One message type: header, name, ``length`` (characters, header included) and its codings.

    ``decode(payload, sender)`` reads the ``length - 1`` characters after the header (``sender``
    is the speaker's uniform number, used by ``S``); ``encode(item)`` writes them.
    """

    header: str
    name: str
    length: int
    decode: Callable[[str, int], object]
    encode: Callable[[object], str]
    type: type


class SayDecodeError(ValueError):
    """A say text not fully decodable: ``reason`` (one of :data:`REASONS`) and the ``items`` read before it."""

    def __init__(self, reason: str, message: str, items: list, position: int) -> None:
        """Keep the reason, the items decoded before the failure and the failing character position."""
        super().__init__(message)
        self.reason, self.items, self.position = reason, items, position


def _clip(lo: float, x: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _idx(x: float, step: float, top: int) -> int:
    """``bound(0, rint(x / step), top)`` as librcsc's builders write each field."""
    return int(_clip(0.0, round(x / step), top))


def _mixed(value: int, radices: tuple[int, ...]) -> list[int]:
    """Digits of ``value`` in the mixed radix ``radices`` (least significant first); the last keeps the rest."""
    out = []
    for r in radices[:-1]:
        value, d = divmod(value, r)
        out.append(d)
    out.append(value % radices[-1])
    return out


def _unmixed(digits: list[int], radices: tuple[int, ...]) -> int:
    """The inverse of :func:`_mixed` (digits least significant first)."""
    value = 0
    for d, r in zip(reversed(digits), reversed(radices), strict=True):
        value = value * r + d
    return value


# goalie fields (g, e, G): (body + 180, y + 20, x - x0), least significant first
def _goalie_digits(pos: Pos, body: float, x0: float, xmax: float, ymax: float) -> list[int]:
    return [_idx(body + 180.0, 1.0, 359), _idx(_clip(-ymax, pos[1], ymax) + 20.0, 0.1, 399),
            _idx(_clip(x0, pos[0], xmax) - x0, 0.1, 159)]


def _goalie_of(d: list[int], x0: float) -> tuple[Pos, float]:
    return (d[2] * 0.1 + x0, d[1] * 0.1 - 20.0), float(d[0] - 180)


_G3 = (360, 400, 160)
_P3 = (109, 168, 22)  # one player of P/Q/R: y, x, unum


def _player_digits(unum: int, pos: Pos) -> list[int]:
    if not 1 <= unum <= 22:
        raise ValueError(f"player number {unum} outside 1..22")
    return [_idx(_clip(-33.99, pos[1], 33.99) + 34.0, 0.63, 108),
            _idx(_clip(-52.49, pos[0], 52.49) + 52.5, 0.63, 167), unum - 1]


def _player_of(d: list[int]) -> tuple[int, Pos]:
    return d[2] + 1, (d[1] * 0.63 - 52.5, d[0] * 0.63 - 34.0)


def _dec_players(n: int):
    def dec(s: str, sender: int) -> Players:
        d = _mixed(ac.decode_int(s), _P3 * n)
        return Players(tuple(_player_of(d[3 * k:3 * k + 3]) for k in reversed(range(n))))
    return dec


def _enc_players(n: int, length: int):
    def enc(m: Players) -> str:
        if len(m.players) != n:
            raise ValueError(f"this format carries {n} players, got {len(m.players)}")
        digits: list[int] = []
        for unum, pos in reversed(m.players):  # the last player is the least significant
            digits += _player_digits(unum, pos)
        return ac.encode_int(_unmixed(digits, _P3 * n), length)
    return enc


def _dec_intercept(s: str, sender: int) -> Intercept:
    unum = ac.char_index(s[0])
    if not 1 <= unum <= 22:
        raise ValueError(f"intercept player number {unum} outside 1..22")
    return Intercept(unum, ac.char_index(s[1]))


def _enc_intercept(m: Intercept) -> str:
    if not 1 <= m.unum <= 22 or not 0 <= m.cycle < ac.CHAR_SIZE:
        raise ValueError(f"intercept number {m.unum} (1..22) or cycle {m.cycle} (0..73) out of range")
    return ac.CHARSET[m.unum] + ac.CHARSET[m.cycle]


def _dec_goalie(s: str, sender: int) -> Goalie:
    return Goalie(*_goalie_of(_mixed(ac.decode_int(s), _G3), 37.0))


def _enc_goalie(m: Goalie) -> str:
    _goalie_range(m.pos, 37.0, 52.9, 19.9)
    return ac.encode_int(_unmixed(_goalie_digits(m.pos, m.body, 37.0, 52.9, 19.9), _G3), 4)


def _goalie_range(pos: Pos, x0: float, xmax: float, ymax: float) -> None:
    if not (x0 <= pos[0] <= xmax and abs(pos[1]) <= ymax):
        raise ValueError(f"goalie position {pos} outside x in [{x0}, {xmax}], |y| <= {ymax}")


_E = (124, 191, 22) + _G3


def _dec_goalie_player(s: str, sender: int) -> GoalieAndPlayer:
    d = _mixed(ac.decode_int(s), _E)
    gpos, gbody = _goalie_of(d[3:], 37.0)
    return GoalieAndPlayer(gpos, gbody, d[2] + 1, (d[1] * 0.555 - 52.5, d[0] * 0.555 - 34.0))


def _enc_goalie_player(m: GoalieAndPlayer) -> str:
    _goalie_range(m.goalie_pos, 37.0, 52.9, 19.9)
    if not 1 <= m.unum <= 22:
        raise ValueError(f"player number {m.unum} outside 1..22")
    x, y = m.player_pos
    digits = [_idx(_clip(-33.99, y, 33.99) + 34.0, 0.555, 123), _idx(_clip(-52.49, x, 52.49) + 52.5, 0.555, 190),
              m.unum - 1] + _goalie_digits(m.goalie_pos, m.goalie_body, 37.0, 52.9, 19.9)
    return ac.encode_int(_unmixed(digits, _E), 7)


def _enc_line(x: float, lo: float, hi: float, first: float) -> str:
    # offside: rate = (x - 10) / 42 from 10; defence: rate = (x + 52) / 42 from -52 (librcsc's builders)
    return ac.encode_percentage((_clip(lo, x, hi) - first) / 42.0)


def _enc_offside(m: OffsideLine) -> str:
    if m.x < 10.0:
        raise ValueError(f"offside line x {m.x} < 10 is not said")
    return _enc_line(m.x, 10.0, 52.0, 10.0)


def _enc_defense(m: DefenseLine) -> str:
    if m.x > -10.0:
        raise ValueError(f"defence line x {m.x} > -10 is not said")
    return _enc_line(m.x, -52.0, -10.0, -52.0)


def _dec_setplay(s: str, sender: int) -> Setplay:
    step = ac.char_index(s)
    if step <= 0:
        raise ValueError("set play wait step 0")
    return Setplay(step)


def _enc_setplay(m: Setplay) -> str:
    if not 0 <= m.wait_step < ac.CHAR_SIZE:
        raise ValueError(f"set play wait step {m.wait_step} outside 0..73")
    return ac.CHARSET[m.wait_step]


_D = (10, 136, 211)  # count - 1, y / 0.5, x / 0.5


def _dec_dribble(s: str, sender: int) -> Dribble:
    v = ac.decode_int(s)
    count, v = v % 10 + 1, v // 10
    return Dribble(((v // 136) * 0.5 - 52.5, (v % 136) * 0.5 - 34.0), count)


def _enc_dribble(m: Dribble) -> str:
    x, y = m.target
    # y takes 136 values (radix 136): its index stops at 135 (y <= 33.5) instead of carrying into x
    # (a bound as the other builders write their fields; not checked against a real say with y > 33.5)
    ix, iy = _idx(_clip(-52.5, x, 52.5) + 52.5, 0.5, 210), _idx(_clip(-34.0, y, 34.0) + 34.0, 0.5, 135)
    return ac.encode_int((ix * 136 + iy) * 10 + int(_clip(1, m.count, 10)) - 1, 3)


_BG = _G3 + (63, 63, 680, 1050)  # goalie, then vy, vx, y, x of the ball


def _dec_ball_goalie(s: str, sender: int) -> BallGoalie:
    d = _mixed(ac.decode_int(s), _BG)
    prec = _VMAX * 2.0 / 63.0  # librcsc's parser: ball_speed_max (its builder: times ball_decay)
    gpos, gbody = _goalie_of(d[:3], 36.5)
    return BallGoalie((d[6] * 0.1 - 52.5, d[5] * 0.1 - 34.0), (d[4] * prec - _VMAX, d[3] * prec - _VMAX),
                      gpos, gbody)


def _enc_ball_goalie(m: BallGoalie) -> str:
    _goalie_range(m.goalie_pos, 36.5, math.inf, 20.0)
    vmax = _VMAX * _BALL_DECAY
    prec = vmax * 2.0 / 63.0
    (bx, by), (vx, vy) = m.ball_pos, m.ball_vel
    digits = _goalie_digits(m.goalie_pos, m.goalie_body, 36.5, 52.5, 20.0) + [
        _idx(_clip(-vmax, vy, vmax) + vmax, prec, 62), _idx(_clip(-vmax, vx, vmax) + vmax, prec, 62),
        _idx(_clip(-34.0, by, 34.0) + 34.0, 0.1, 679), _idx(_clip(-52.5, bx, 52.5) + 52.5, 0.1, 1049)]
    return ac.encode_int(_unmixed(digits, _BG), 9)


_S = (11, 60, 171, 264)  # stamina tenths, body / 6, y / 0.4, x / 0.4


def _dec_self(s: str, sender: int) -> Self:
    d = _mixed(ac.decode_int(s), _S)
    return Self(sender, (d[3] * 0.4 - 52.5, d[2] * 0.4 - 34.0), d[1] * 6.0 - 180.0, _STAMINA_MAX * d[0] / 10.0)


def _enc_self(m: Self) -> str:
    x, y = m.pos
    digits = [_idx(_clip(0.0, m.stamina / _STAMINA_MAX, 1.0), 0.1, 10), _idx(m.body + 180.0, 6.0, 59),
              _idx(_clip(-34.0, y, 34.0) + 34.0, 0.4, 170), _idx(_clip(-52.5, x, 52.5) + 52.5, 0.4, 263)]
    return ac.encode_int(_unmixed(digits, _S), 4)


_T = (180, 98, 151, 11)  # body / 2, y / 0.7, x / 0.7, unum - 1


def _dec_tm(cls):
    def dec(s: str, sender: int):
        d = _mixed(ac.decode_int(s), _T)
        return cls(d[3] + 1, (d[2] * 0.7 - 52.5, d[1] * 0.7 - 34.0), float(d[0] * 2 - 180))
    return dec


def _enc_tm(ytop: int):
    def enc(m) -> str:
        if not 1 <= m.unum <= 11:
            raise ValueError(f"uniform number {m.unum} outside 1..11")
        x, y = m.pos
        digits = [_idx(_clip(0.0, m.body + 180.0, 358.9), 2.0, 179), _idx(_clip(-33.99, y, 33.99) + 34.0, 0.7, ytop),
                  _idx(_clip(-52.49, x, 52.49) + 52.5, 0.7, 150), m.unum - 1]
        return ac.encode_int(_unmixed(digits, _T), 4)
    return enc


_BP = (180, 69, 106, 22)  # body / 2, y, x (1 m), unum - 1


def _dec_ball_player(s: str, sender: int) -> BallPlayer:
    pos, vel = ac.decode_pos_vel5(s[:5])
    d = _mixed(ac.decode_int(s[5:]), _BP)
    return BallPlayer(pos, vel, d[3] + 1, (d[2] * 1.0 - 52.5, d[1] * 1.0 - 34.0), float(d[0] * 2 - 180))


def _enc_ball_player(m: BallPlayer) -> str:
    if not 1 <= m.unum <= 22:
        raise ValueError(f"player number {m.unum} outside 1..22")
    x, y = m.player_pos
    digits = [_idx(_clip(0.0, m.body + 180.0, 359.0), 2.0, 179), _idx(_clip(-33.99, y, 33.99) + 34.0, 1.0, 68),
              _idx(_clip(-52.49, x, 52.49) + 52.5, 1.0, 105), m.unum - 1]
    return ac.encode_pos_vel5(m.ball_pos, m.ball_vel) + ac.encode_int(_unmixed(digits, _BP), 4)


def _dec_pass(s: str, sender: int) -> Pass:
    receiver, target = ac.decode_unum_pos4(s[:4])
    pos, vel = ac.decode_pos_vel5(s[4:])
    return Pass(receiver, target, pos, vel)


def _rate(ch: str, lo: float = 0.0, scale: float = 1.0) -> tuple[float, float]:
    r = ac.decode_percentage(ch)
    return r, lo + r * scale


def _fmt(header: str, name: str, length: int, cls: type, dec, enc) -> SayFormat:
    return SayFormat(header, name, length, dec, enc, cls)


SAY_FORMATS: dict[str, SayFormat] = {f.header: f for f in [
    _fmt("b", "ball", 6, Ball, lambda s, u: Ball(*ac.decode_pos_vel5(s)),
         lambda m: ac.encode_pos_vel5(m.pos, m.vel)),
    _fmt("p", "pass", 10, Pass, _dec_pass,
         lambda m: ac.encode_unum_pos4(m.receiver, m.target) + ac.encode_pos_vel5(m.ball_pos, m.ball_vel)),
    _fmt("i", "intercept", 3, Intercept, _dec_intercept, _enc_intercept),
    _fmt("g", "goalie", 5, Goalie, _dec_goalie, _enc_goalie),
    _fmt("e", "goalie_and_player", 8, GoalieAndPlayer, _dec_goalie_player, _enc_goalie_player),
    _fmt("o", "offside_line", 2, OffsideLine, lambda s, u: OffsideLine(10.0 + 42.0 * ac.decode_percentage(s)),
         _enc_offside),
    _fmt("d", "defense_line", 2, DefenseLine, lambda s, u: DefenseLine(-52.0 + 42.0 * ac.decode_percentage(s)),
         _enc_defense),
    _fmt("w", "wait_request", 1, WaitRequest, lambda s, u: WaitRequest(), lambda m: ""),
    _fmt("F", "setplay", 2, Setplay, _dec_setplay, _enc_setplay),
    _fmt("h", "pass_request", 4, PassRequest, lambda s, u: PassRequest(ac.decode_pos3(s)),
         lambda m: ac.encode_pos3(m.target)),
    _fmt("s", "stamina", 2, Stamina, lambda s, u: Stamina(*_rate(s, 0.0, _STAMINA_MAX)),
         lambda m: ac.encode_percentage(m.stamina / _STAMINA_MAX)),
    _fmt("r", "recovery", 2, Recovery, lambda s, u: Recovery(*_rate(s, _RECOVER_MIN, _RECOVER_INIT - _RECOVER_MIN)),
         lambda m: ac.encode_percentage((m.recovery - _RECOVER_MIN) / (_RECOVER_INIT - _RECOVER_MIN))),
    _fmt("c", "stamina_capacity", 2, StaminaCapacity,
         lambda s, u: StaminaCapacity(*_rate(s, 0.0, _STAMINA_CAPACITY)),
         lambda m: ac.encode_percentage(m.capacity / _STAMINA_CAPACITY)),
    _fmt("D", "dribble", 4, Dribble, _dec_dribble, _enc_dribble),
    _fmt("G", "ball_goalie", 10, BallGoalie, _dec_ball_goalie, _enc_ball_goalie),
    _fmt("P", "one_player", 4, Players, _dec_players(1), _enc_players(1, 3)),
    _fmt("Q", "two_players", 7, Players, _dec_players(2), _enc_players(2, 6)),
    _fmt("R", "three_players", 10, Players, _dec_players(3), _enc_players(3, 9)),
    _fmt("S", "self", 5, Self, _dec_self, _enc_self),
    _fmt("T", "teammate", 5, Teammate, _dec_tm(Teammate), _enc_tm(97)),
    _fmt("O", "opponent", 5, Opponent, _dec_tm(Opponent), _enc_tm(99)),
    _fmt("B", "ball_player", 10, BallPlayer, _dec_ball_player, _enc_ball_player),
    *(_fmt(str(n), f"free{n}", n + 1, Free, lambda s, u: Free(s), lambda m: m.text) for n in range(1, 10)),
]}
_PLAYERS_HEADER = {1: "P", 2: "Q", 3: "R"}
# each item type's header (Players and Free have several: resolved by their length in _header_of)
_HEADER_OF_TYPE = {f.type: f.header for f in reversed(list(SAY_FORMATS.values()))
                   if f.type not in (Players, Free)}


def _header_of(item) -> str:
    if isinstance(item, Players):
        if len(item.players) not in _PLAYERS_HEADER:
            raise ValueError(f"a players item carries 1..3 players, got {len(item.players)}")
        return _PLAYERS_HEADER[len(item.players)]
    if isinstance(item, Free):
        if not 1 <= len(item.text) <= 9:
            raise ValueError(f"a free item carries 1..9 characters, got {len(item.text)}")
        return str(len(item.text))
    h = _HEADER_OF_TYPE.get(type(item))
    if h is None:
        raise ValueError(f"not a say message item: {item!r}")
    return h


def encode_say(items, *, max_len: int = SAY_MSG_SIZE) -> str:
    """Write items one after another as librcsc's builders do; ``ValueError`` if over ``max_len`` characters.

    >>> encode_say([WaitRequest(), Stamina(1.0, 8000.0)])
    'ws9'
    """
    out = []
    for item in items:
        h = _header_of(item)
        body = SAY_FORMATS[h].encode(item)
        if isinstance(item, Free):
            for ch in body:
                ac.char_index(ch)  # free text must be in the alphabet (the codecs write only its characters)
        out.append(h + body)
    text = "".join(out)
    if len(text) > max_len:
        raise ValueError(f"say message of {len(text)} characters is longer than {max_len}")
    return text


def decode_say(text: str, *, sender: int = 0, max_len: int = SAY_MSG_SIZE) -> list:
    """Decode a whole say text into its items, in order.

    ``sender`` is the speaker's uniform number (it fills :class:`Self`). A text that is empty,
    longer than ``max_len``, has an unknown header, an item cut short, a character outside the
    alphabet or an impossible value raises :class:`SayDecodeError` with its ``reason`` and the
    ``items`` decoded before it (librcsc keeps those and stops).

    >>> decode_say("ws9")
    [WaitRequest(), Stamina(rate=1.0, stamina=8000.0)]
    """
    if not text:
        raise SayDecodeError("empty", "empty say message", [], 0)
    if len(text) > max_len:
        raise SayDecodeError("too_long", f"say message of {len(text)} characters, more than {max_len}", [], max_len)
    items: list = []
    i = 0
    while i < len(text):
        f = SAY_FORMATS.get(text[i])
        if f is None:
            raise SayDecodeError("unknown_header", f"unknown header {text[i]!r} at character {i + 1} of {text!r}",
                                 items, i)
        payload = text[i + 1:i + f.length]
        if len(payload) < f.length - 1:
            raise SayDecodeError("truncated", f"{f.name} item at character {i + 1} of {text!r} needs {f.length} "
                                 f"characters, has {len(payload) + 1}", items, i)
        bad = next((ch for ch in payload if ch not in ac.CHARSET), None)
        if bad is not None:
            raise SayDecodeError("bad_char", f"character {bad!r} outside the alphabet in {f.name} item of {text!r}",
                                 items, i)
        try:
            items.append(f.decode(payload, sender))
        except ValueError as exc:
            raise SayDecodeError("bad_value", f"{f.name} item of {text!r}: {exc}", items, i) from None
        i += f.length
    return items


def _flip(p: Pos) -> Pos:
    return (-p[0], -p[1])


def _turn(a: float) -> float:
    a = a + 180.0
    return a - 360.0 if a > 180.0 else a


_POS_FIELDS = ("pos", "vel", "target", "ball_pos", "ball_vel", "goalie_pos", "player_pos")
_ANGLE_FIELDS = ("body", "goalie_body")


def to_global(item, side: str):
    """An item in the server's global frame: unchanged for ``side`` "l", rotated by 180 deg for "r".

    Positions and velocities become ``(-x, -y)``, angles ``+180`` (normalised to (-180, 180]),
    line x values ``-x``. Player numbers stay the speaker's (1..11 its team, 12..22 the other).
    """
    if side not in ("l", "r"):
        raise ValueError(f"side must be 'l' or 'r', got {side!r}")
    if side == "l":
        return item
    if isinstance(item, Players):
        return Players(tuple((u, _flip(p)) for u, p in item.players))
    if isinstance(item, OffsideLine | DefenseLine):
        return dataclasses.replace(item, x=-item.x)
    names = {f.name for f in dataclasses.fields(item)}
    changes = {n: _flip(getattr(item, n)) for n in _POS_FIELDS if n in names}
    changes.update({n: _turn(getattr(item, n)) for n in _ANGLE_FIELDS if n in names})
    return dataclasses.replace(item, **changes)
