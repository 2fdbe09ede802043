"""What the scripted teams say and whom they listen to: helios-base's communication planner, reimplemented.

helios-base (``SampleCommunication``, read in its public source, not copied) says, each cycle,
at most one 10-character message per player, written with librcsc's say formats
(``core.say_messages``); this module follows its rules on each speaker's *own* world model (its
tracker slots, ``core.tracker``):

- **Who speaks.** The *current sender* rotates with the cycle over the team (``cycle % 11``; the
  goalie is skipped in play_on while the ball is beyond x = -10 in the team's frame). Another
  player speaks only when it *should say the ball*: it saw the ball and its velocity this cycle,
  no teammate it knows of can kick the ball, the ball's velocity just changed (a kick: speed up
  by 0.1, down below half of the decayed speed, or turned by more than 20 deg) and it is the
  teammate nearest the ball (within 3 m of the nearest it knows of).
- **What.** Every object gets a priority: the cycles since the team last said it (its audio
  memory); players whose number it did not see in the last 2 cycles are left out; the others
  are weighted by ``exp(-d^2 / (2 * 30^2))`` of their distance to the ball (x, y/2) and by
  ``0.3^count``; the ball is left out unless seen this cycle with its velocity (doubled in
  priority if its velocity changed, else halved) and no teammate can kick it. The best objects
  make the message: the ball and one player -> ``B`` (ball + player, 10 characters), else three /
  two / one players -> ``R`` / ``Q`` / ``P``; the ball alone -> ``B`` with the speaker itself.
  Positions are those expected next cycle (``pos + vel``), in the team's frame. A short message
  gets the speaker's stamina (``s``) appended when there is room.
- **Attention** (``attentionto``): the teammate nearest the ball when it is within 20 m of it
  and 45 m of the listener, else the current sender, else off.

Frames: inputs in the global frame (metres, m/cycle, radians); the messages are written in the
speaker's team frame (the right team's positions rotated by 180 deg) as real agents write them.
"""

from __future__ import annotations

import math

import numpy as np

from .. import say_messages as sm
from ..constants import COUNT_MAX

__all__ = ["TeamTalk", "talk_priorities"]

_VARIANCE = 30.0  # [m] helios-base's distance_rate variance
_Y_RATE = 0.5
_NEAREST_MARGIN = 3.0  # [m] "I am the nearest to the ball" margin
_SIDE_CHAR = ("l", "r")


def talk_priorities(cycle: int, last_said: np.ndarray, known: np.ndarray, count: np.ndarray, pos: np.ndarray,
                    ball: np.ndarray, ball_ok: bool, ball_changed: bool) -> np.ndarray:
    """The 23 objects' priorities for one speaker's message (helios-base ``sayBallAndPlayers``).

    Args:
        cycle: now; last_said: (23,) cycle each object was last said by the team.
        known: (23,) the speaker saw the object's number in the last 2 cycles (players) / the ball
            with its velocity this cycle (index 0).
        count: (23,) cycles since each was seen; pos: (23, 2) believed positions [m].
        ball: (2,) believed ball position [m]; ball_ok: the ball may be said (seen now, no
            teammate can kick it); ball_changed: its velocity just changed.
    Returns (23,) scores; -inf = not sayable.
    """
    score = (cycle - last_said).astype(np.float64)
    d = np.hypot(pos[:, 0] - ball[0], (pos[:, 1] - ball[1]) * _Y_RATE)
    score = score * np.exp(-(d * d) / (2.0 * _VARIANCE ** 2)) * np.power(0.3, np.minimum(count, 50))
    score = np.where(known, score, -np.inf)
    if not ball_ok:
        score[0] = -np.inf
    else:
        base = float(cycle - last_said[0])
        score[0] = 1000.0 if ball_changed else base * 0.5
    score[score <= 0.1] = -np.inf  # helios-base drops scores <= 0.1
    return score


class TeamTalk:
    """The says and attention of one team (side 0 left, 1 right), cycle by cycle."""

    def __init__(self, side: int, params) -> None:
        self.side = side
        self.params = params
        self.last_said = np.full(23, -COUNT_MAX, dtype=np.int64)
        self._kick_area = params.player_size + params.ball_size + params.kickable_margin

    def reset(self) -> None:
        """Forget what was said (a new game)."""
        self.last_said[:] = -COUNT_MAX

    def current_sender(self, cycle: int, play_on: bool, ball_x_own: float) -> int:
        """The object index of this cycle's current sender (helios-base ``updateCurrentSender``)."""
        unums = list(range(1, 12)) if (ball_x_own < -10.0 or not play_on) else list(range(2, 12))
        return 1 + 11 * self.side + unums[cycle % len(unums)] - 1

    def decide(self, cycle: int, play_on: bool, tracker, pos: np.ndarray, vel: np.ndarray, body: np.ndarray,
               ball_changed: bool, stamina: np.ndarray) -> tuple[list[tuple[int, str]], np.ndarray]:
        """This cycle's says ``[(speaker object index, text)]`` and attention targets (11,) (object index or -1).

        ``tracker`` holds the 22 players' slots (row = object index - 1); ``pos``/``vel``/``body``
        the true state (23, ...) for each speaker's own next position and body; ``ball_changed``
        whether the ball's velocity just changed (a kick or a touch); ``stamina`` (23,) the
        players' stamina (a speaker appends its own).
        """
        self._stamina = stamina
        first = 1 + 11 * self.side
        team = np.arange(first, first + 11)
        sign = 1.0 if self.side == 0 else -1.0
        rows = team - 1
        tpos = tracker.pos[rows]  # (11, 23, 2) believed
        tcnt = tracker.counts[1, rows]  # seen_pos_count
        vcnt = tracker.counts[2, rows]
        ball_b = tpos[:, 0]
        ball_seen = (tcnt[:, 0] == 0) & (vcnt[:, 0] <= 1)
        mates = tpos[:, first:first + 11]  # (11 speakers, 11 mates, 2)
        dmates = np.hypot(*(mates - ball_b[:, None, :]).transpose(2, 0, 1))
        mate_fresh = tcnt[:, first:first + 11] < 10
        kickable_mate = ((dmates <= self._kick_area) & (tcnt[:, first:first + 11] <= 1)).any(axis=1)
        ball_ok = ball_seen & ~kickable_mate
        me = np.arange(11)
        dself = dmates[me, me]
        others = np.where(mate_fresh & (me[None, :] != me[:, None]), dmates, np.inf).min(axis=1)
        nearest = dself <= others + _NEAREST_MARGIN
        ball_x_own = float(pos[0, 0]) * sign
        sender = self.current_sender(cycle, play_on, ball_x_own)
        speak = np.zeros(11, dtype=bool)
        speak[sender - first] = True
        speak |= ball_ok & nearest & ball_changed
        says = []
        for k in np.nonzero(speak)[0]:
            text = self._message(cycle, int(team[k]), tracker, pos, vel, body, bool(ball_ok[k]), ball_changed)
            if text:
                says.append((int(team[k]), text))
        attention = self._attention(team, tpos, tcnt, sender)
        return says, attention

    def _message(self, cycle: int, me: int, tracker, pos, vel, body, ball_ok: bool, ball_changed: bool) -> str:
        p = self.params
        row = me - 1
        bpos = tracker.pos[row]
        count = tracker.counts[1, row]
        known = tracker.ident[row] & (count <= 1)
        known[me] = True  # the speaker knows itself
        score = talk_priorities(cycle, self.last_said, known, count, bpos, bpos[0], ball_ok, ball_changed)
        live = np.nonzero(np.isfinite(score))[0]
        order = live[np.argsort(-score[live], kind="stable")].tolist()
        players, with_ball = [], False
        for i in order:
            if i == 0:
                with_ball = True
                if len(players) == 1:
                    break
            else:
                players.append(i)
                if with_ball or len(players) >= 3:
                    break
        side = _SIDE_CHAR[self.side]
        items = []

        def nxt(i):
            if i == me:
                return tuple(map(float, pos[i] + vel[i]))
            v = tracker.vel[row, i] if tracker.counts[2, row, i] <= 2 else np.zeros(2)
            return tuple(map(float, bpos[i] + v))

        def number(i):  # the speaker's numbering: 1..11 its team, 12..22 the other
            return (i - 1) % 11 + 1 + (0 if (i - 1) // 11 == self.side else 11)

        if with_ball:
            bvel = tracker.vel[row, 0] if tracker.counts[2, row, 0] <= 1 else np.zeros(2)
            b_next = tuple(map(float, bpos[0] + bvel))
            b_vel = tuple(map(float, bvel * p.ball_decay))
            who = players[0] if players else me
            bd = math.degrees(float(body[who])) if who == me else math.degrees(float(tracker.body[row, who]))
            items.append(sm.BallPlayer(b_next, b_vel, number(who), nxt(who), _norm(bd)))
            told = [0, who]
        elif players:
            items.append(sm.Players(tuple((number(i), nxt(i)) for i in players)))
            told = players
        else:
            return ""
        items = [sm.to_global(it, side) for it in items]  # global -> the team's frame (an involution)
        text = _encode(items)
        room = sm.SAY_MSG_SIZE - len(text)
        if text and room >= 2:
            st = float(self._stamina[me])
            text = _encode(items + [sm.Stamina(st / p.stamina_max, st)]) or text
        if text:
            self.last_said[told] = cycle
        return text

    def _attention(self, team, tpos, tcnt, sender: int) -> np.ndarray:
        first = int(team[0])
        k = np.arange(11)
        ball = tpos[:, 0]  # (11, 2) each listener's ball
        mates = tpos[:, first:first + 11]  # (11 listeners, 11 mates, 2)
        d_ball = np.hypot(mates[..., 0] - ball[:, None, 0], mates[..., 1] - ball[:, None, 1])
        me = mates[k, k]  # (11, 2)
        d_self = np.hypot(mates[..., 0] - me[:, None, 0], mates[..., 1] - me[:, None, 1])
        ok = (tcnt[:, first:first + 11] < 5) & (k[None, :] != k[:, None]) & (d_ball < 20.0) & (d_self < 45.0)
        target = first + np.argmin(np.where(ok, d_ball, np.inf), axis=1)
        fallback = np.where(team != sender, sender, -1)
        return np.where(ok.any(axis=1), target, fallback).astype(np.int64)


def _norm(deg: float) -> float:
    deg = (deg + 180.0) % 360.0 - 180.0
    return 180.0 if deg == -180.0 else deg


def _encode(items) -> str:
    try:
        return sm.encode_say(items)
    except ValueError:
        return ""
