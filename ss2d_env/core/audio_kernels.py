"""Compiled (numba) kernels of the communication path: the talk, the delivery and the hearing.

They compute what the numpy/Python reference computes — :meth:`.teams.talk.Talk.decide` (with
librcsc's say encoding, ``core.say_messages``), :meth:`.audio.AudioChannel.deliver` and the
decoding (``say_messages.decode_say`` + ``heard_items.heard_objects``) and
:meth:`.tracker.Tracker.hear_many` — step for step, in the same order, with the same rounding
(half to even, as Python's ``round``) and the same random draws (drawn by the caller, in
Python). The says, attention, heard arrays and tracker slots are those of the reference
(``tests/test_hearing_speed_golden.py`` replays recorded inputs through both). One caveat, as in
``core.kernels``: the kernels call libm's ``exp``/``hypot``/``atan2`` where numpy may use its SIMD
versions (1 ulp apart on AVX-512 machines); those values only enter comparisons and the order of
the priorities, never a text, so the results differ only if a comparison falls within 1 ulp of
its threshold.

``SS2D_KERNELS=numpy`` (or numba missing) turns them off: ``AVAILABLE`` is then False and the
callers use the reference. Frames and units as the callers': global frame, metres, m/cycle,
radians; the say texts in the speaker's team frame. Players are object indices 1..22, tracker
rows 0..21 (row = object index - 1 for the match's 22 observers).
"""

from __future__ import annotations

import math

import numpy as np

from . import audio_codec as ac
from . import say_messages as sm
from .kernels import AVAILABLE, njit

__all__ = ["AVAILABLE", "ENABLED", "BALL_SPEED_MAX", "CHARS", "CHAR_LUT", "MAX_OBJECTS", "decode_objects",
           "talk_decide", "deliver_hear", "tracker_hear", "velocity_changed"]

ENABLED = AVAILABLE  # the callers use the kernels while True (tests set it False to run the reference)
MAX_OBJECTS = 10  # [objects] per message in the decoded tables (a 10-character say tells of 3 at most)
CHARS = np.frombuffer(ac.CHARSET.encode("ascii"), dtype=np.uint8).copy()  # alphabet index -> ASCII
CHAR_LUT = np.full(256, -1, dtype=np.int64)  # ASCII -> alphabet index, -1 outside it
CHAR_LUT[CHARS] = np.arange(len(CHARS))
BALL_SPEED_MAX = ac.BALL_SPEED_MAX  # [m/cycle] the b/B velocity range
_VMAX = BALL_SPEED_MAX
_STAMINA_MAX = sm._STAMINA_MAX  # the stamina item's scale (say_messages')
_RECOVER_MIN, _RECOVER_INIT = sm._RECOVER_MIN, sm._RECOVER_INIT  # the recovery item's range (say_messages')
_G_VMAX = sm._VMAX * sm._BALL_DECAY  # [m/cycle] G's velocity range as librcsc's builder writes it
_G_VPREC = _G_VMAX * 2.0 / 63.0
_G_DEC_VPREC = BALL_SPEED_MAX * 2.0 / 63.0  # ... and as its parser reads it
_INF = np.inf
_NAN = np.nan
_B, _P, _Q, _R, _S = ord("B"), ord("P"), ord("Q"), ord("R"), ord("s")
_BALL, _W = ord("b"), ord("w")
_G, _E, _BG, _REC = ord("g"), ord("e"), ord("G"), ord("r")
_RAD2DEG = 180.0 / math.pi  # CPython's math.degrees factor


@njit(cache=True, nogil=True, error_model="numpy")
def _clip(lo, x, hi):
    return lo if x < lo else (hi if x > hi else x)


@njit(cache=True, nogil=True, error_model="numpy")
def _minp(a, b):
    """np.minimum: NaN propagates."""
    if a != a or b != b:
        return _NAN
    return a if a <= b else b


@njit(cache=True, nogil=True, error_model="numpy")
def _idx(x, step, top):
    """say_messages._idx (-1 for NaN: the reference's round raises, the say is dropped)."""
    r = np.rint(x / step)
    if r != r:
        return -1
    if r < 0.0:
        return 0
    if r > top:
        return top
    return int(r)


@njit(cache=True, nogil=True, error_model="numpy")
def _pos19(x, y):
    fx = np.rint((_clip(-52.5, x, 52.5) + 52.5) * (1023.0 / 105.0))
    fy = np.rint((_clip(-34.0, y, 34.0) + 34.0) * (511.0 / 68.0))
    if fx != fx or fy != fy:
        return -1
    return (int(fx) << 9) | int(fy)


@njit(cache=True, nogil=True, error_model="numpy")
def _speed6(v, vmax):
    a = abs(v)
    m = vmax if vmax < a else a  # Python's min(a, vmax)
    f = np.rint(m * (31.0 / vmax))
    if f != f:
        return -1
    return (32 if v < 0.0 else 0) | int(f)


@njit(cache=True, nogil=True, error_model="numpy")
def _encode_int(value, length, buf, row, start, chars):
    """audio_codec.encode_int into buf[row, start:start + length]; False if it does not fit."""
    for k in range(length - 1, -1, -1):
        buf[row, start + k] = chars[value % 74]
        value //= 74
    return value == 0


@njit(cache=True, nogil=True, error_model="numpy")
def _decode_int(buf, start, length, lut):
    v = 0
    for k in range(start, start + length):
        v = v * 74 + lut[buf[k]]
    return v


@njit(cache=True, nogil=True, error_model="numpy")
def _player_index(u, right):
    """heard_items._player: the speaker's number 1..22 -> object index (left speaker: itself)."""
    if not right:
        return u
    return u + 11 if u <= 11 else u - 11


@njit(cache=True, nogil=True, error_model="numpy")
def _put(k, index, x, y, vx, vy, right, oi, op, ov, m):
    if k >= oi.shape[1]:
        return k
    oi[m, k] = index  # say_messages.to_global: (x, y) -> (-x, -y) for the right; no velocity: NaN
    op[m, k, 0] = -x if right else x
    op[m, k, 1] = -y if right else y
    ov[m, k, 0] = _NAN if vx != vx else (-vx if right else vx)
    ov[m, k, 1] = _NAN if vy != vy else (-vy if right else vy)
    return k + 1


@njit(cache=True, nogil=True, error_model="numpy")
def _put_goalie(k, index, v, x0, right, oi, op, ov, m):
    """The goalie fields (body + 180, y + 20, x - x0) of the integer ``v`` (body least significant) into the row."""
    v //= 360  # the body is not tabled
    gy = v % 400
    gx = (v // 400) % 160
    return _put(k, index, gx * 0.1 + x0, gy * 0.1 - 20.0, _NAN, _NAN, right, oi, op, ov, m)


@njit(cache=True, nogil=True, error_model="numpy")
def _decode_objects(buf, n, right, lut, vmax, oi, op, ov, m):
    """decode_say + heard_objects of the text buf[:n] into row m of the tables (index, global pos, vel).

    Reads the items P, Q, R, B, b, G, e, g, w, r and s (what the scripted teams say); returns the number of
    objects, or -1 when the text holds another item (the caller decodes it in Python). As
    decode_say, an empty or too long text gives nothing and a cut or bad item ends the text.
    """
    if n == 0 or n > 10:
        return 0
    k = 0
    i = 0
    while i < n:
        h = buf[i]
        if h == _P or h == _Q or h == _R:
            npl = 1 if h == _P else (2 if h == _Q else 3)
            length = 1 + 3 * npl
        elif h == _B:
            length = 10
        elif h == _BALL:
            length = 6
        elif h == _S or h == _REC:
            length = 2
        elif h == _W:
            length = 1
        elif h == _BG:
            length = 10
        elif h == _E:
            length = 8
        elif h == _G:
            length = 5
        else:
            return -1
        if i + length > n:
            return k  # truncated: the items before it are kept
        for c in range(i + 1, i + length):
            if lut[buf[c]] < 0:
                return k  # a character outside the alphabet
        goalie = _player_index(12, right)  # the opponents' unum 1
        if h == _G:
            v = _decode_int(buf, i + 1, 4, lut)
            k = _put_goalie(k, goalie, v, 37.0, right, oi, op, ov, m)
        elif h == _E:
            v = _decode_int(buf, i + 1, 7, lut)
            py = v % 124
            v //= 124
            px = v % 191
            v //= 191
            u = v % 22 + 1
            k = _put_goalie(k, goalie, v // 22, 37.0, right, oi, op, ov, m)
            k = _put(k, _player_index(u, right), px * 0.555 - 52.5, py * 0.555 - 34.0, _NAN, _NAN, right, oi, op, ov,
                     m)
        elif h == _BG:
            v = _decode_int(buf, i + 1, 9, lut)
            g = v % (360 * 400 * 160)
            v //= 360 * 400 * 160
            vy = v % 63
            v //= 63
            vx = v % 63
            v //= 63
            by = v % 680
            bx = (v // 680) % 1050
            k = _put(k, 0, bx * 0.1 - 52.5, by * 0.1 - 34.0, vx * _G_DEC_VPREC - vmax, vy * _G_DEC_VPREC - vmax,
                     right, oi, op, ov, m)
            k = _put_goalie(k, goalie, g, 36.5, right, oi, op, ov, m)
        elif h == _B or h == _BALL:
            bits = _decode_int(buf, i + 1, 5, lut) & 0x7FFFFFFF
            p = bits >> 12
            bx = ((p >> 9) & 0x3FF) * (105.0 / 1023.0) - 52.5
            by = (p & 0x1FF) * (68.0 / 511.0) - 34.0
            sx, sy = bits >> 6, bits
            vx = (sx & 0x1F) * (vmax / 31.0)
            vy = (sy & 0x1F) * (vmax / 31.0)
            vx = -vx if sx & 0x20 else vx
            vy = -vy if sy & 0x20 else vy
            k = _put(k, 0, bx, by, vx, vy, right, oi, op, ov, m)
            if h == _BALL:
                i += length
                continue
            v = _decode_int(buf, i + 6, 4, lut)
            v //= 180  # the body
            dy = v % 69
            v //= 69
            dx = v % 106
            v //= 106
            u = v % 22 + 1
            k = _put(k, _player_index(u, right), dx * 1.0 - 52.5, dy * 1.0 - 34.0, _NAN, _NAN, right, oi, op, ov, m)
        elif h == _P or h == _Q or h == _R:
            v = _decode_int(buf, i + 1, 3 * npl, lut)
            for q in range(npl - 1, -1, -1):  # the most significant player first: unum - 1, x, y
                w = v
                for _ in range(q):
                    w //= 109 * 168 * 22
                dy = w % 109
                dx = (w // 109) % 168
                du = (w // (109 * 168)) % 22
                k = _put(k, _player_index(du + 1, right), dx * 0.63 - 52.5, dy * 0.63 - 34.0, _NAN, _NAN,
                         right, oi, op, ov, m)
        i += length
    return k


@njit(cache=True, nogil=True, error_model="numpy")
def decode_objects(buf, lengths, right, lut, vmax, oi, op, ov, count):
    """:func:`_decode_objects` for each row of ``buf`` (M, 10) uint8: ``count`` (M,) objects or -1."""
    for m in range(buf.shape[0]):
        count[m] = _decode_objects(buf[m], lengths[m], right[m], lut, vmax, oi, op, ov, m)


@njit(cache=True, nogil=True, error_model="numpy")
def velocity_changed(px, py, cx, cy, decay):
    """teams.talk.velocity_changed of one pair of velocities [m/cycle]: (px, py) before, (cx, cy) now."""
    ps = math.hypot(px, py)
    cs = math.hypot(cx, cy)
    turn = (math.atan2(cy, cx) - math.atan2(py, px)) * _RAD2DEG
    turn = abs((turn + 180.0) % 360.0 - 180.0)
    return (cs > ps + 0.1) or ((ps > 0.5) and (cs < ps * decay * 0.5)) or ((ps > 0.5) and (cs > 0.0) and (turn > 20.0))


@njit(cache=True, nogil=True, error_model="numpy")
def _norm_deg(deg):
    deg = (deg + 180.0) % 360.0 - 180.0
    return 180.0 if deg == -180.0 else deg


@njit(cache=True, nogil=True, error_model="numpy")
def _message(cycle, r, tpos, tvel, tbody, counts, ident, pos, vel, body, ball_ok, changed, should, stamina,
             wait, say_goalie, zone, rec, ball_decay, last_said, chars, buf, m, score, taken, players):
    """Talk._message of speaker row r into buf[m]: the text's length (0: no say); score/taken/players scratch.

    ``wait``: the text starts with the wait request ``w``; ``rec``: the recovery said next (NaN: none);
    the items after them have 10 - 1 - 2 characters. ``say_goalie`` / ``zone``: the speaker's
    shouldSayOpponentGoalie and its e / g condition (talk_decide).
    """
    o = 0
    if wait:
        buf[m, 0] = _W
        o = 1
    if rec == rec:  # 'r' + encode_percentage((recovery - recover_min) / (init - min))
        rate = (rec - _RECOVER_MIN) / (_RECOVER_INIT - _RECOVER_MIN)
        if -1e-6 <= rate <= 1.000001:
            buf[m, o] = _REC
            buf[m, o + 1] = chars[min(int(np.rint(rate * 73.0)), 73)]
            o += 2
    n = o + _body(cycle, r, tpos, tvel, tbody, counts, ident, pos, vel, body, ball_ok, changed, should, say_goalie,
                  zone, ball_decay, last_said, chars, buf, m, o, score, taken, players)
    if 0 < n <= 8:  # the stamina item fits: 's' + encode_percentage
        rate = stamina / _STAMINA_MAX
        if -1e-6 <= rate <= 1.000001:
            buf[m, n] = _S
            buf[m, n + 1] = chars[min(int(np.rint(rate * 73.0)), 73)]
            n += 2
    return n


@njit(cache=True, nogil=True, error_model="numpy")
def _next_of(r, i, me, tpos, tvel, counts, pos, vel, s):
    """Talk._message's nxt: object i expected next cycle, in the team's frame (s = -1 for the right)."""
    if i == me:
        qx, qy = pos[me, 0] + vel[me, 0], pos[me, 1] + vel[me, 1]
    elif counts[2, r, i] <= 2:
        qx, qy = tpos[r, i, 0] + tvel[r, i, 0], tpos[r, i, 1] + tvel[r, i, 1]
    else:
        qx, qy = tpos[r, i, 0] + 0.0, tpos[r, i, 1] + 0.0
    return qx * s, qy * s


@njit(cache=True, nogil=True, error_model="numpy")
def _angle_of(r, i, me, tbody, body, right):
    """Talk._message's angle: object i's body [deg] in the team's frame."""
    bd = (body[me] if i == me else tbody[r, i]) * _RAD2DEG
    return _norm_deg(bd + (180.0 if right else 0.0))


@njit(cache=True, nogil=True, error_model="numpy")
def _goalie_value(gx, gy, gbody, x0, xmax, ymax):
    """say_messages' goalie digits (body + 180, y + 20, x - x0) as one integer (body least significant); -1: NaN."""
    d0 = _idx(gbody + 180.0, 1.0, 359)
    d1 = _idx(_clip(-ymax, gy, ymax) + 20.0, 0.1, 399)
    d2 = _idx(_clip(x0, gx, xmax) - x0, 0.1, 159)
    if d0 < 0 or d1 < 0 or d2 < 0:
        return -1
    return (d2 * 400 + d1) * 360 + d0


@njit(cache=True, nogil=True, error_model="numpy")
def _body(cycle, r, tpos, tvel, tbody, counts, ident, pos, vel, body, ball_ok, changed, should, say_goalie, zone,
          ball_decay, last_said, chars, buf, m, o, score, taken, players):
    """The ball / goalie / players item of Talk._message into buf[m, o:]: its length (0: none); last_said updated."""
    room = 10 - o
    me = r + 1
    side = r // 11
    right = side == 1
    goalie = 12 if side == 0 else 1  # the opponents' unum 1
    bx, by = tpos[r, 0, 0], tpos[r, 0, 1]
    for i in range(23):  # talk_priorities
        cnt = counts[1, r, i]
        if i == 0:
            if not ball_ok:
                sc = -_INF
            else:
                sc = 1000.0 if (changed or should) else float(cycle - last_said[side, 0]) * 0.5
        elif (ident[r, i] and cnt <= 1) or i == me:  # known (the others' scores are dropped)
            d = math.hypot(tpos[r, i, 0] - bx, (tpos[r, i, 1] - by) * 0.5)
            sc = float(cycle - last_said[side, i]) * math.exp(-(d * d) / 1800.0) * math.pow(0.3, float(min(cnt, 50)))
        else:
            sc = -_INF
        if sc <= 0.1:
            sc = -_INF
        score[i] = sc
    # the best objects in order (ties by index, as the stable sort)
    npl = 0
    with_ball = False
    pair = False
    taken[:] = False
    for _ in range(23):
        best = -1
        for i in range(23):
            if not taken[i] and math.isfinite(score[i]) and (best < 0 or score[i] > score[best]):
                best = i
        if best < 0:
            break
        taken[best] = True
        if best == 0:
            with_ball = True
            if npl == 1:
                pair = True
                break
        else:
            players[npl] = best
            npl += 1
            if with_ball:
                pair = True
                break
            if npl >= 3:
                break
    with_ball = with_ball or (should and ball_ok)
    if with_ball and not pair:
        npl = 0
    s = -1.0 if right else 1.0
    mate = -1  # the first teammate among the players (e's player)
    for q in range(npl):
        if (players[q] - 1) // 11 == side:
            mate = players[q]
            break
    lone_goalie = False  # a one-player message of the goalie itself is g
    if npl == 1 and players[0] == goalie:
        gbx, gby = tpos[r, goalie, 0] * s, tpos[r, goalie, 1] * s
        lone_goalie = (gbx > 37.0 and abs(gby) < 20.0
                       and math.hypot(tpos[r, goalie, 0] - tpos[r, me, 0], tpos[r, goalie, 1] - tpos[r, me, 1]) < 25.0)
    if counts[2, r, 0] <= 1:
        bvx, bvy = tvel[r, 0, 0], tvel[r, 0, 1]
    else:
        bvx, bvy = 0.0, 0.0
    nbx, nby = (bx + bvx) * s, (by + bvy) * s
    vx, vy = bvx * ball_decay * s, bvy * ball_decay * s
    if with_ball and not pair:  # the ball alone: with the speaker if B fits, else b
        if room < 10:  # b: the ball alone (helios-base's BallMessage when B does not fit)
            p19 = _pos19(nbx, nby)
            s6x, s6y = _speed6(vx, _VMAX), _speed6(vy, _VMAX)
            if p19 < 0 or s6x < 0 or s6y < 0:
                return 0
            buf[m, o] = _BALL
            if not _encode_int((p19 << 12) | (s6x << 6) | s6y, 5, buf, m, o + 1, chars):
                return 0
            last_said[side, 0] = cycle
            return 6
        who = me
    elif pair and room >= 10:
        who = players[0]
        if say_goalie:  # G: the ball and the goalie (not bounded: outside its range nothing is said)
            gx, gy = _next_of(r, goalie, me, tpos, tvel, counts, pos, vel, s)
            if not (36.5 <= gx and abs(gy) <= 20.0):
                return 0
            g = _goalie_value(gx, gy, _angle_of(r, goalie, me, tbody, body, right), 36.5, 52.5, 20.0)
            d0 = _idx(_clip(-_G_VMAX, vy, _G_VMAX) + _G_VMAX, _G_VPREC, 62)
            d1 = _idx(_clip(-_G_VMAX, vx, _G_VMAX) + _G_VMAX, _G_VPREC, 62)
            d2 = _idx(_clip(-34.0, nby, 34.0) + 34.0, 0.1, 679)
            d3 = _idx(_clip(-52.5, nbx, 52.5) + 52.5, 0.1, 1049)
            if g < 0 or d0 < 0 or d1 < 0 or d2 < 0 or d3 < 0:
                return 0
            buf[m, 0] = _BG
            if not _encode_int((((d3 * 680 + d2) * 63 + d1) * 63 + d0) * (360 * 400 * 160) + g, 9, buf, m, 1, chars):
                return 0
            last_said[side, 0] = cycle
            last_said[side, goalie] = cycle
            return 10
    elif zone or lone_goalie:  # the ball near their goal and the goalie seen now: e, else g
        gx, gy = _next_of(r, goalie, me, tpos, tvel, counts, pos, vel, s)
        g = _goalie_value(_clip(37.0, gx, 52.9), _clip(-19.9, gy, 19.9), _angle_of(r, goalie, me, tbody, body, right),
                          37.0, 52.9, 19.9)
        if g < 0:
            return 0
        if zone and mate >= 0 and room >= 8:
            qx, qy = _next_of(r, mate, me, tpos, tvel, counts, pos, vel, s)
            dy = _idx(_clip(-33.99, qy, 33.99) + 34.0, 0.555, 123)
            dx = _idx(_clip(-52.49, qx, 52.49) + 52.5, 0.555, 190)
            if dy < 0 or dx < 0:
                return 0
            num = (mate - 1) % 11 + 1  # a teammate: its own number
            buf[m, o] = _E
            if not _encode_int(((g * 22 + (num - 1)) * 191 + dx) * 124 + dy, 7, buf, m, o + 1, chars):
                return 0
            last_said[side, goalie] = cycle
            last_said[side, mate] = cycle
            return 8
        buf[m, o] = _G
        if not _encode_int(g, 4, buf, m, o + 1, chars):
            return 0
        last_said[side, goalie] = cycle
        return 5
    elif npl > 0:
        npl = min(npl, 3 if room >= 10 else (2 if room >= 7 else 1))  # R, Q, P as they fit
        value = 0
        for q in range(npl):  # the first player is the most significant
            i = players[q]
            qx, qy = _next_of(r, i, me, tpos, tvel, counts, pos, vel, s)
            num = (i - 1) % 11 + 1 + (0 if (i - 1) // 11 == side else 11)
            dy = _idx(_clip(-33.99, qy, 33.99) + 34.0, 0.63, 108)
            dx = _idx(_clip(-52.49, qx, 52.49) + 52.5, 0.63, 167)
            if dy < 0 or dx < 0:
                return 0
            value = ((value * 22 + (num - 1)) * 168 + dx) * 109 + dy
        buf[m, o] = _P if npl == 1 else (_Q if npl == 2 else _R)
        if not _encode_int(value, 3 * npl, buf, m, o + 1, chars):
            return 0
        for q in range(npl):
            last_said[side, players[q]] = cycle
        return 1 + 3 * npl
    else:
        return 0
    # B: the ball and player ``who`` (the speaker itself for the ball alone)
    qx, qy = _next_of(r, who, me, tpos, tvel, counts, pos, vel, s)
    bd = _angle_of(r, who, me, tbody, body, right)
    p19 = _pos19(nbx, nby)
    s6x, s6y = _speed6(vx, _VMAX), _speed6(vy, _VMAX)
    d0 = _idx(_clip(0.0, bd + 180.0, 359.0), 2.0, 179)
    d1 = _idx(_clip(-33.99, qy, 33.99) + 34.0, 1.0, 68)
    d2 = _idx(_clip(-52.49, qx, 52.49) + 52.5, 1.0, 105)
    if p19 < 0 or s6x < 0 or s6y < 0 or d0 < 0 or d1 < 0 or d2 < 0:
        return 0
    num = (who - 1) % 11 + 1 + (0 if (who - 1) // 11 == side else 11)
    buf[m, 0] = _B
    if not _encode_int((p19 << 12) | (s6x << 6) | s6y, 5, buf, m, 1, chars):
        return 0
    if not _encode_int((((num - 1) * 106 + d2) * 69 + d1) * 180 + d0, 4, buf, m, 6, chars):
        return 0
    last_said[side, 0] = cycle
    last_said[side, who] = cycle
    return 10


@njit(cache=True, nogil=True, error_model="numpy")
def talk_decide(tpos, tvel, tbody, counts, ident, pos, vel, body, stamina, wait, recovery, rec_thr, cycle, play_on,
                ball_changed, kick_area, ball_decay, last_said, prev_vel, prev_valid, chars, lut,
                spk, buf, lengths, attention, oi, op, ov, ocount):
    """Talk.decide for both teams: the says (spk[:n], buf/lengths), attention (23,); returns n.

    ``wait`` (23,) bool: the players whose say starts with a wait request (they speak in any case).
    ``recovery`` (23,): outside play_on the current sender (or a player with a wait request) whose
    recovery is below ``rec_thr`` says it (NaN: never).

    Updates ``last_said`` (2, 23), ``prev_vel`` (22, 2) and ``prev_valid`` (22,) in place, as the
    reference does, and decodes each say into the tables ``oi``/``op``/``ov``/``ocount``
    (:func:`decode_objects`' layout) for the next cycle's hearing.
    """
    dball = np.empty((22, 11))
    ball_ok = np.empty(22, dtype=np.bool_)
    changed = np.empty(22, dtype=np.bool_)
    should = np.empty(22, dtype=np.bool_)
    say_goalie = np.empty(22, dtype=np.bool_)
    zone = np.empty(22, dtype=np.bool_)
    for r in range(22):
        side = r // 11
        first = 1 + 11 * side
        ofirst = 1 + 11 * (1 - side)
        selfk = r % 11
        bx, by = tpos[r, 0, 0], tpos[r, 0, 1]
        kickable = False
        others = _INF
        for k in range(11):
            j = first + k
            mc = counts[1, r, j]
            if mc >= 10 and k != selfk:
                dball[r, k] = _NAN  # never read: such a teammate neither kicks, nor is a candidate
                continue
            d = math.hypot(tpos[r, j, 0] - bx, tpos[r, j, 1] - by)
            dball[r, k] = d
            if d <= kick_area and mc <= 1:
                kickable = True
            if mc < 10 and k != selfk:
                others = _minp(others, d)
        opp_near = False
        opp_min = _INF
        for k in range(11):
            j = ofirst + k
            if counts[1, r, j] <= 1:
                d = math.hypot(tpos[r, j, 0] - bx, tpos[r, j, 1] - by)
                opp_near = opp_near or d < 2.0
                opp_min = _minp(opp_min, d)
        ball_ok[r] = (counts[1, r, 0] == 0) and (counts[2, r, 0] <= 1) and not kickable
        bvx, bvy = tvel[r, 0, 0], tvel[r, 0, 1]
        ball_fast = math.hypot(bvx, bvy) > 1.0
        fresh = counts[2, r, 0] <= 1
        changed[r] = ball_changed or (fresh and prev_valid[r]
                                      and velocity_changed(prev_vel[r, 0], prev_vel[r, 1], bvx, bvy, ball_decay))
        if fresh:
            prev_vel[r, 0] = bvx
            prev_vel[r, 1] = bvy
        prev_valid[r] = fresh
        dself = dball[r, selfk]
        contested = opp_min <= _minp(dself, others) + 1.0
        should[r] = ball_ok[r] and (((dself <= others + 3.0) and (changed[r] or (opp_near and ball_fast)))
                                    or ((dself < 20.0) and (others > 1.0) and (others < 6.0)
                                        and (contested or changed[r])))
        # Talk._decide_reference's shouldSayOpponentGoalie and the e / g condition, in the team's frame
        g = ofirst  # the opponents' unum 1
        sg = -1.0 if side == 1 else 1.0
        gx, gy = tpos[r, g, 0] * sg, tpos[r, g, 1] * sg
        now = (ident[r, g] and counts[1, r, g] == 0 and counts[3, r, g] == 0 and gx > 37.0 and abs(gy) < 20.0
               and math.hypot(tpos[r, g, 0] - tpos[r, r + 1, 0], tpos[r, g, 1] - tpos[r, r + 1, 1]) < 25.0)
        if not fresh:
            bvx, bvy = 0.0, 0.0
        nx, ny = (bx + bvx) * sg, (by + bvy) * sg
        say_goalie[r] = now and gx < 52.5 and (nx - 52.5) * (nx - 52.5) + ny * ny < 18.0 * 18.0
        zone[r] = now and bx * sg > 34.0 and abs(by * sg) < 20.0
    senders = np.empty(2, dtype=np.int64)
    for s in range(2):  # Talk.current_sender
        if pos[0, 0] * (1.0 - 2.0 * s) < -10.0 or not play_on:
            senders[s] = 11 * s + 1 + cycle % 11
        else:
            senders[s] = 11 * s + 2 + cycle % 10
    n = 0
    score = np.empty(23)
    taken = np.empty(23, dtype=np.bool_)
    players = np.empty(3, dtype=np.int64)
    for r in range(22):
        sender = wait[r + 1] or r + 1 == senders[0] or r + 1 == senders[1]
        if not (should[r] or say_goalie[r] or sender):
            continue
        rec = recovery[r + 1] if (sender and not play_on and recovery[r + 1] < rec_thr) else _NAN
        length = _message(cycle, r, tpos, tvel, tbody, counts, ident, pos, vel, body, ball_ok[r], changed[r],
                          should[r], stamina[r + 1], wait[r + 1], say_goalie[r], zone[r], rec, ball_decay, last_said,
                          chars, buf, n, score, taken, players)
        if length > 0:
            spk[n] = r + 1
            lengths[n] = length
            ocount[n] = _decode_objects(buf[n], length, r >= 11, lut, _VMAX, oi, op, ov, n)
            n += 1
    attention[0] = -1
    for r in range(22):
        side = r // 11
        first = 1 + 11 * side
        selfk = r % 11
        best = 0
        bv = _INF
        for k in range(11):  # np.argmin of where(cand, dball, inf): the first minimum, the first NaN
            v = dball[r, k] if (counts[1, r, first + k] < 5 and k != selfk) else _INF
            if v != v:
                best = k
                break
            if k == 0 or v < bv:
                bv = v
                best = k
        ok = False
        j = first + best
        if counts[1, r, j] < 5 and best != selfk and dball[r, best] < 20.0:
            ok = math.hypot(tpos[r, j, 0] - tpos[r, r + 1, 0], tpos[r, j, 1] - tpos[r, r + 1, 1]) < 45.0
        sender = senders[side]
        attention[r + 1] = j if ok else (sender if r + 1 != sender else -1)
    return n


@njit(cache=True, nogil=True, error_model="numpy")
def _hear_one(row, obs, hp, hv, has_vel, tpos, tvel, counts, dist_error, ok):
    """Tracker.hear_many for one observer: heard hp/hv (23, 2) into tracker row ``row``; ok (23,) replaced."""
    mex, mey = tpos[row, obs, 0], tpos[row, obs, 1]
    for j in range(1, 23):
        ok[j] = False
        if j == obs:
            continue
        hx, hy = hp[j, 0], hp[j, 1]
        if not (math.isfinite(hx) and math.isfinite(hy)):
            continue
        spc = counts[1, row, j]
        if spc >= 2 or (spc > 0 and math.hypot(hx - mex, hy - mey) > 20.0):
            ok[j] = True
    for j in range(1, 23):
        if not ok[j]:
            continue
        tpos[row, j, 0] = hp[j, 0]
        tpos[row, j, 1] = hp[j, 1]
        counts[0, row, j] = 1
        dist_error[row, j] = 0.0
        if has_vel and math.isfinite(hv[j, 0]) and math.isfinite(hv[j, 1]):
            tvel[row, j, 0] = hv[j, 0]
            tvel[row, j, 1] = hv[j, 1]
            counts[2, row, j] = 1


@njit(cache=True, nogil=True, error_model="numpy")
def tracker_hear(rows, obs, hp, hv, has_vel, tpos, tvel, counts, dist_error, ok):
    """Tracker.hear_many: observers ``obs`` (M,) at tracker ``rows``, hp/hv (M, 23, 2); ok (M, 23) out."""
    for m in range(len(obs)):
        ok[m, 0] = False
        _hear_one(rows[m], obs[m], hp[m], hv[m], has_vel, tpos, tvel, counts, dist_error, ok[m])


@njit(cache=True, nogil=True, error_model="numpy")
def deliver_hear(spk, m_n, ppos, attention, cut2, choices, use_choices, draws, have_draws,
                 oi, op, ov, ocount, old_heard, heard, heard_pos, heard_vel, heard_count, heard_from, count_max,
                 row_lut, tpos, tvel, counts, dist_error):
    """AudioChannel.deliver then the hearing part of AudioChannel.step; returns the messages delivered.

    Returns -k, with nothing changed, when k uniform draws are needed and ``have_draws`` is False
    (the caller draws ``rng.random(k)`` and calls again). ``spk[:m_n]`` the pending speakers
    (their decoded says in ``oi``/``op``/``ov``/``ocount``, -1 = decode in Python first),
    ``ppos`` (23, 2) the positions they said them at; ``heard`` (23,) out: whom each listener hears.
    """
    for i in range(23):
        heard[i] = -1
    if m_n > 0:
        near = np.zeros((23, m_n), dtype=np.bool_)
        nn = np.zeros(23, dtype=np.int64)
        any_got = False
        for lis in range(1, 23):
            for m in range(m_n):
                s = spk[m]
                dx = ppos[lis, 0] - ppos[s, 0]
                dy = ppos[lis, 1] - ppos[s, 1]
                if dx * dx + dy * dy <= cut2 and (lis - 1) // 11 == (s - 1) // 11 and lis != s:
                    near[lis, m] = True
                    nn[lis] += 1
            any_got = any_got or nn[lis] > 0
        if any_got:
            if use_choices:
                for lis in range(1, 23):
                    if nn[lis] > 0:
                        heard[lis] = choices[lis]
            else:
                focused = np.zeros(23, dtype=np.bool_)
                k = 0
                for lis in range(1, 23):
                    for m in range(m_n):
                        if near[lis, m] and spk[m] == attention[lis]:
                            focused[lis] = True
                    if nn[lis] > 1 and not focused[lis]:
                        k += 1
                if k > 0 and not have_draws:
                    return -k
                q = 0
                for lis in range(1, 23):
                    if nn[lis] == 0:
                        continue
                    if focused[lis]:
                        heard[lis] = attention[lis]
                        continue
                    pick = 0
                    if nn[lis] > 1:
                        pick = min(int(draws[q] * nn[lis]), nn[lis] - 1)
                        q += 1
                    rank = -1
                    col = 0
                    for m in range(m_n):
                        if near[lis, m]:
                            rank += 1
                            if rank == pick:
                                col = m
                                break
                    heard[lis] = spk[col]
    for i in range(23):  # last cycle's heard rows cleared
        if old_heard[i] >= 0:
            for j in range(23):
                heard_pos[i, j, 0] = _NAN
                heard_pos[i, j, 1] = _NAN
                heard_vel[i, j, 0] = _NAN
                heard_vel[i, j, 1] = _NAN
                heard_from[i, j] = -1
    for i in range(23):
        for j in range(23):
            heard_count[i, j] = min(heard_count[i, j] + 1, count_max)
    msg_of = np.full(23, -1, dtype=np.int64)  # dict(pending): a speaker's last text
    for m in range(m_n):
        msg_of[spk[m]] = m
    delivered = 0
    for lis in range(23):
        s = heard[lis]
        if s < 0:
            continue
        delivered += 1
        m = msg_of[s]
        if m < 0:
            continue
        for o in range(ocount[m]):
            j = oi[m, o]
            if j == lis:
                continue  # an item about the listener itself is ignored
            heard_pos[lis, j, 0] = op[m, o, 0]
            heard_pos[lis, j, 1] = op[m, o, 1]
            heard_vel[lis, j, 0] = ov[m, o, 0]
            heard_vel[lis, j, 1] = ov[m, o, 1]
            heard_from[lis, j] = s
            heard_count[lis, j] = 0
    if delivered > 0:
        ok = np.zeros(23, dtype=np.bool_)
        for lis in range(23):
            if heard[lis] >= 0:
                _hear_one(row_lut[lis], lis, heard_pos[lis], heard_vel[lis], True, tpos, tvel, counts, dist_error, ok)
    return delivered
