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
  ``0.3^count``; the ball is left out unless seen this cycle with its velocity (1000 if its
  velocity changed, else half its base) and no teammate can kick it. The best objects make the
  message: the ball and one player -> ``B`` (ball + player, 10 characters), else three / two /
  one players -> ``R`` / ``Q`` / ``P``; the ball alone -> ``B`` with the speaker itself.
  Positions are those expected next cycle (``pos + vel``), in the team's frame. A short message
  gets the speaker's stamina (``s``) appended when there is room.
- **Attention** (``attentionto``): the teammate nearest the ball when it is within 20 m of it
  and 45 m of the listener, else the current sender, else off.
- **Wait requests** (``w``): during its own team's set play a player that is not the kicker and
  is still far from its set-play spot (or tired) says ``w`` first (:func:`wait_requests`, the
  caller's flags); it then speaks even when it is not the sender, and the rest of the message
  has 9 characters: a ball alone is ``b`` (ball, 6 characters), a ball and a player or three
  players do not fit (``B``, ``R`` are 10) and give ``P`` / ``Q``, then ``s`` when there is room.
- **The opponent goalie** (its unum 1, as librcsc knows it once seen with its number): a
  speaker that sees it *now* (position, body and number this cycle) within 25 m of itself and
  inside x in (37, 52.5), |y| < 20 of the team's frame, while the ball is expected within 18 m
  of the opponents' goal, *should say the goalie* (``shouldSayOpponentGoalie``): it speaks, and
  a ball + player message becomes ``G`` (ball + goalie, 10 characters). Otherwise, with the ball
  beyond x = 34 and |y| < 20 and the goalie seen now (25 m, x > 37, |y| < 20), the players'
  message is ``e`` (goalie + the first teammate among the best objects, 8 characters) or ``g``
  (the goalie alone, 5); a one-player message of the goalie itself is ``g`` too. The goalie's
  position is the expected next one, bounded to x in [37, 52.9], |y| <= 19.9 (``G``: not bounded;
  out of its range nothing is said).
- **Recovery** (``r``): outside play_on, the current sender (a player with a wait request is its
  own current sender) whose recovery is below ``recover_init - 0.002`` says ``r`` (2 characters)
  first, after ``w``; 8 (or 7) characters are left: no ``B``/``G``/``R``.

Both teams are decided together, vectorised over the 22 players. Frames: inputs in the global
frame (metres, m/cycle, radians); the messages are written in the speaker's team frame (the right
team's positions and angles rotated by 180 deg) as real agents write them.

:meth:`Talk.decide` runs compiled (``core.audio_kernels.talk_decide``) when numba is there; the
numpy reference (``Talk._decide_reference``, ``talk_priorities``, ``velocity_changed``) gives the
same says and attention and is what ``SS2D_KERNELS=numpy`` runs.
"""

from __future__ import annotations

import math

import numpy as np

from .. import audio_kernels as ak
from .. import say_messages as sm
from ..constants import COUNT_MAX

__all__ = ["Talk", "talk_priorities", "talk_tables", "velocity_changed", "wait_behaviour", "wait_requests"]

_VARIANCE = 30.0  # [m] helios-base's distance_rate variance
_Y_RATE = 0.5
_NEAREST_MARGIN = 3.0  # [m] "I am the nearest to the ball" margin
_ROWS = np.arange(22)
_SIDE = _ROWS // 11  # each player's side
_FIRST = 1 + 11 * _SIDE  # object index of each player's team's unum 1
_MATE_COLS = _FIRST[:, None] + np.arange(11)[None, :]  # (22, 11) the teammates' object indices
_SELF_K = _ROWS % 11  # each player's column among its teammates
_NOT_SELF = np.arange(11)[None, :] != _SELF_K[:, None]
_OPP_COLS = (1 + 11 * (1 - _SIDE))[:, None] + np.arange(11)[None, :]  # (22, 11) the opponents' object indices
_OPP_REACH = 2.0  # [m] an opponent this near the ball reaches it within about a cycle
_PENALTY_LINE_X = 52.5 - 16.5  # [m] rcssserver's penalty area line (pitch half length - penalty_area_length)
_PENALTY_HALF_WIDTH = 40.32 / 2.0  # [m] half of penalty_area_width
_NO_WAIT = np.zeros(23, dtype=bool)
_NO_RECOVERY = np.full(23, np.nan)  # recovery not given: nobody says it
_SIGN = np.where(_SIDE == 0, 1.0, -1.0)  # global -> each player's team frame
_GOALIE = _OPP_COLS[:, 0]  # (22,) the object index of each player's opponent goalie (unum 1)
_GOALIE_MIN_X, _GOALIE_MAX_X, _GOALIE_MAX_Y = 53.0 - 16.0, 52.5, 20.0  # [m] where the goalie is said (team frame)
_GOALIE_DIST = 25.0  # [m] the goalie is said within this distance of the speaker
_GOALIE_BALL_DIST = 18.0  # [m] ... while the ball is expected this near the opponents' goal
_GOALIE_ZONE_X = 34.0  # [m] the ball beyond this x (and |y| < 20) makes players' messages e / g
_RECOVERY_MARGIN = 0.002  # helios-base says its recovery below recover_init - 0.002


def wait_behaviour(play_mode: str, ball_own) -> str | None:
    """The helios-base set-play behaviour the *kicking* team's field players run (``Bhv_SetPlay``), or None.

    ``play_mode`` is rcssserver's name (``kick_in_l``, ``foul_charge_r``, ...; the caller knows
    which side kicks); ``ball_own`` (2,) the ball [m] in the kicking team's frame. kick_in and
    corner_kick -> ``"kick_in"`` (``Bhv_SetPlayKickIn``), goal_kick, free_kick (a goalie's
    catch too) and indirect_free_kick -> themselves; a foul (foul_charge / foul_push) is the
    fouled side's ``"indirect_free_kick"`` when the ball is within 1 m of either penalty area,
    else its ``"free_kick"``. Kick-offs and the other modes: None (no wait request).
    """
    kind = play_mode.rsplit("_", 1)[0]
    if kind in ("kick_in", "corner_kick"):
        return "kick_in"
    if kind in ("goal_kick", "free_kick", "indirect_free_kick"):
        return kind
    if kind in ("foul_charge", "foul_push"):
        x, y = float(ball_own[0]), float(ball_own[1])
        near_box = abs(y) < _PENALTY_HALF_WIDTH + 1.0 and (x < -_PENALTY_LINE_X + 1.0 or x > _PENALTY_LINE_X - 1.0)
        return "indirect_free_kick" if near_box else "free_kick"
    return None


def wait_requests(behaviour: str, pos, vel, decay, target, ball, stamina, capacity, stamina_max: float,
                  movers) -> np.ndarray:
    """Which players of the kicking team say helios-base's wait request ``w`` this cycle: (N,) bool.

    helios-base's ``doMove`` of its set-play behaviours (``wait_behaviour``), for the players
    that move to their set-play spot (``movers``: not the kicker, not the goalie). A player
    says ``w`` when it is far from its ``target`` or tired — ``stamina < 0.7 * stamina_max`` —
    and its stamina capacity is not empty (librcsc: ``0 <= capacity <= 1e-5`` is empty). Far,
    with ``b`` = the ball's distance to the target:

    - ``kick_in`` (kick-ins and corners): the inertia final point ``pos + vel / (1 - decay)``
      (librcsc ``inertia_final_point``) is farther than ``0.2 b + 6`` from the target;
    - ``goal_kick``: ``pos`` is farther than ``0.2 b + 6``;
    - ``free_kick``: farther than ``max(0.2 b, thr) + 6``, ``thr = max(0.07 * ball distance, 1)``;
    - ``indirect_free_kick``: as free_kick with ``thr >= 0.5``, and only for targets beyond x = 36.

    Args:
        behaviour: one of the four names above.
        pos, vel, target: (N, 2) positions [m], velocities [m/cycle], set-play targets [m], all in
            the kicking team's frame (it attacks +x); ball: (2,) [m] in that frame.
        decay: (N,) the players' ``player_decay``; stamina, capacity: (N,) their stamina and
            stamina capacity; stamina_max: the server's; movers: (N,) bool.
    Left out: helios-base's moves away from a near opponent (its kick-in buffer is then 10 m),
    the free kick's offside-line cap and the goal kick's target shift.
    """
    pos, vel, target = (np.asarray(a, dtype=np.float64) for a in (pos, vel, target))
    ball = np.asarray(ball, dtype=np.float64)
    if behaviour not in ("kick_in", "goal_kick", "free_kick", "indirect_free_kick"):
        raise ValueError(f"wait_requests: unknown set-play behaviour {behaviour!r}; known kick_in, goal_kick, "
                         f"free_kick, indirect_free_kick")
    to_target = np.hypot(ball[0] - target[:, 0], ball[1] - target[:, 1]) * 0.2
    if behaviour == "kick_in":
        final = pos + vel / (1.0 - np.asarray(decay, dtype=np.float64))[:, None]
        far = np.hypot(*(final - target).T) > to_target + 6.0
    elif behaviour == "goal_kick":
        far = np.hypot(*(pos - target).T) > to_target + 6.0
    else:
        thr = np.maximum(np.hypot(*(ball - pos).T) * 0.07, 1.0 if behaviour == "free_kick" else 0.5)
        far = np.hypot(*(pos - target).T) > np.maximum(to_target, thr) + 6.0
    want = far | (np.asarray(stamina) < 0.7 * stamina_max)
    if behaviour == "indirect_free_kick":
        want &= target[:, 0] > 36.0
    capacity = np.asarray(capacity)
    return np.asarray(movers, dtype=bool) & want & ~((capacity <= 1e-5) & (capacity >= 0.0))


def talk_priorities(cycle: int, last_said: np.ndarray, known: np.ndarray, count: np.ndarray, pos: np.ndarray,
                    ball: np.ndarray, ball_ok: bool, ball_changed: bool) -> np.ndarray:
    """The 23 objects' priorities for one speaker's message (helios-base ``sayBallAndPlayers``).

    Args:
        cycle: now; last_said: (23,) cycle each object was last said by the team.
        known: (23,) the speaker saw the object's number in the last 2 cycles (players).
        count: (23,) cycles since each was seen; pos: (23, 2) believed positions [m].
        ball: (2,) believed ball position [m]; ball_ok: the ball may be said (seen now with its
            velocity, no teammate can kick it); ball_changed: its velocity just changed.
    Returns (23,) scores; -inf = not sayable (helios-base drops scores <= 0.1).
    """
    score = (cycle - last_said).astype(np.float64)
    d = np.hypot(pos[:, 0] - ball[0], (pos[:, 1] - ball[1]) * _Y_RATE)
    score = score * np.exp(-(d * d) / (2.0 * _VARIANCE ** 2)) * np.power(0.3, np.minimum(count, 50))
    score = np.where(known, score, -np.inf)
    if not ball_ok:
        score[0] = -np.inf
    else:
        score[0] = 1000.0 if ball_changed else float(cycle - last_said[0]) * 0.5
    score[score <= 0.1] = -np.inf
    return score


class Talk:
    """The says and attention of both teams, cycle by cycle (see the module docstring)."""

    def __init__(self, params) -> None:
        self.params = params
        self.last_said = np.full((2, 23), -COUNT_MAX, dtype=np.int64)  # per team, per object
        self._kick_area = params.player_size + params.ball_size + params.kickable_margin
        self._prev_ball_vel = np.zeros((22, 2))  # each player's believed ball velocity last cycle
        self._prev_vel_valid = np.zeros(22, dtype=bool)

    def reset(self) -> None:
        """Forget what was said (a new game)."""
        self.last_said[:] = -COUNT_MAX
        self._prev_vel_valid[:] = False

    @staticmethod
    def current_sender(side: int, cycle: int, play_on: bool, ball_x_own: float) -> int:
        """The object index of a team's current sender this cycle (helios-base ``updateCurrentSender``)."""
        unums = range(1, 12) if (ball_x_own < -10.0 or not play_on) else range(2, 12)
        return 1 + 11 * side + unums[cycle % len(unums)] - 1

    def decide(self, cycle: int, play_on: bool, tracker, pos: np.ndarray, vel: np.ndarray, body: np.ndarray,
               ball_changed: bool, stamina: np.ndarray, wait: np.ndarray | None = None,
               recovery: np.ndarray | None = None) -> tuple[list[tuple[int, str]], np.ndarray]:
        """This cycle's says ``[(speaker object index, text)]`` and attention targets (23,) (object index or -1).

        ``tracker`` holds the 22 players' slots (row = object index - 1); ``pos``/``vel``/``body``
        the true state (23, ...) for each speaker's own next position and body; ``ball_changed``
        whether the ball's velocity just changed; ``stamina`` (23,) the players' stamina;
        ``wait`` (23,) bool the players that say a wait request first (:func:`wait_requests`;
        None: nobody); ``recovery`` (23,) the players' recovery (rcssserver's, in [recover_min,
        recover_init]; None: not given, nobody says ``r``; NaN: that player's is not known).
        Compiled (``core.audio_kernels``) unless the kernels are off; the same says either way.
        """
        wait, recovery = _wait_flags(wait), _recovery(recovery)
        if ak.ENABLED and hasattr(tracker, "state"):  # a core.tracker.Tracker (else any object with its arrays)
            return self.decide_tables(cycle, play_on, tracker, pos, vel, body, ball_changed, stamina, wait=wait,
                                      recovery=recovery)[:2]
        return self._decide_reference(cycle, play_on, tracker, pos, vel, body, ball_changed, stamina, wait,
                                      recovery)

    def decide_tables(self, cycle: int, play_on: bool, tracker, pos: np.ndarray, vel: np.ndarray, body: np.ndarray,
                      ball_changed: bool, stamina: np.ndarray, out: tuple | None = None,
                      wait: np.ndarray | None = None, recovery: np.ndarray | None = None):
        """:meth:`decide` by the compiled kernel, with the says decoded: ``(says, attention, tables)``.

        ``tables`` = (speakers (22,), M the number of says, object indices (22, 10), global
        positions (22, 10, 2) [m], velocities (22, 10, 2) [m/cycle] (NaN: none), object counts
        (22,), texts (22, 10) uint8, lengths (22,)), the first M rows used: what ``decode_say`` +
        ``heard_objects`` of each said text give, for the next cycle's hearing. ``out``: the
        arrays to fill (a previous call's ``tables``), else new ones.
        """
        st = tracker.state
        spk, _, oi, op, ov, count, buf, lengths = out if out is not None else talk_tables()
        attention = np.empty(23, dtype=np.int64)
        f64 = np.float64
        pos, vel = np.ascontiguousarray(pos, f64), np.ascontiguousarray(vel, f64)
        body, stamina = np.ascontiguousarray(body, f64), np.ascontiguousarray(stamina, f64)
        if st.pos.shape != (22, 23, 2) or pos.shape != (23, 2) or vel.shape != (23, 2) or body.shape != (23,) \
                or stamina.shape != (23,):
            raise ValueError(f"the talk needs the 22 players' tracker slots (22, 23, 2) and the true state (23, ...), "
                             f"got {st.pos.shape}, pos {pos.shape}, vel {vel.shape}, body {body.shape}, "
                             f"stamina {stamina.shape}")
        n = ak.talk_decide(st.pos, st.vel, st.body, st.counts, st.ident, pos, vel, body, stamina, _wait_flags(wait),
                           _recovery(recovery), self.params.recover_init - _RECOVERY_MARGIN,
                           int(cycle), bool(play_on), bool(ball_changed),
                           self._kick_area, self.params.ball_decay, self.last_said, self._prev_ball_vel,
                           self._prev_vel_valid, ak.CHARS, ak.CHAR_LUT, spk, buf, lengths, attention, oi, op, ov, count)
        raw = buf.tobytes().decode("latin-1")
        w = buf.shape[1]
        says = [(s, raw[w * k:w * k + ln]) for k, (s, ln) in enumerate(zip(spk[:n].tolist(), lengths[:n].tolist()))]
        return says, attention, (spk, n, oi, op, ov, count, buf, lengths)

    def _decide_reference(self, cycle: int, play_on: bool, tracker, pos: np.ndarray, vel: np.ndarray,
                          body: np.ndarray, ball_changed: bool, stamina: np.ndarray, wait: np.ndarray = _NO_WAIT,
                          recovery: np.ndarray = _NO_RECOVERY) -> tuple[list[tuple[int, str]], np.ndarray]:
        tpos = tracker.pos  # (22, 23, 2) believed
        tcnt = tracker.counts[1]  # seen_pos_count (22, 23)
        ball_b = tpos[:, 0]  # (22, 2)
        ball_seen = (tcnt[:, 0] == 0) & (tracker.counts[2, :, 0] <= 1)
        mates = tpos[_ROWS[:, None], _MATE_COLS]  # (22, 11, 2)
        mcnt = tcnt[_ROWS[:, None], _MATE_COLS]
        dball = np.hypot(mates[..., 0] - ball_b[:, None, 0], mates[..., 1] - ball_b[:, None, 1])  # (22, 11)
        kickable_mate = ((dball <= self._kick_area) & (mcnt <= 1)).any(axis=1)
        ball_ok = ball_seen & ~kickable_mate
        dself = dball[_ROWS, _SELF_K]
        others = np.where((mcnt < 10) & _NOT_SELF, dball, np.inf).min(axis=1)
        # an opponent it knows of near the ball (helios-base: opponent reach <= 1 cycle), the ball fast
        opps = tpos[_ROWS[:, None], _OPP_COLS]
        ocnt = tcnt[_ROWS[:, None], _OPP_COLS]
        dopp = np.hypot(opps[..., 0] - ball_b[:, None, 0], opps[..., 1] - ball_b[:, None, 1])
        opp_near = ((dopp < _OPP_REACH) & (ocnt <= 1)).any(axis=1)
        bvel = tracker.vel[:, 0]
        ball_fast = np.hypot(bvel[:, 0], bvel[:, 1]) > 1.0
        # helios-base's "ball velocity changed" on each player's own belief (wm.ball() vs wm.prevBall()),
        # or the true kick the caller saw
        fresh = tracker.counts[2, :, 0] <= 1
        changed = ball_changed | (fresh & self._prev_vel_valid & velocity_changed(self._prev_ball_vel, bvel,
                                                                              self.params.ball_decay))
        self._prev_ball_vel = np.where(fresh[:, None], bvel, self._prev_ball_vel)
        self._prev_vel_valid = fresh
        # helios-base shouldSayBall: the nearest to the ball after a kick or under pressure, or the
        # supporter of a teammate 1-6 m from the ball while contested
        # helios-base's "opponent reaches the ball no later than us + 1 cycle" (its intercept table),
        # approximated by distances at ~1 m per cycle
        opp_min = np.where(ocnt <= 1, dopp, np.inf).min(axis=1)
        contested = opp_min <= np.minimum(dself, others) + 1.0
        should = ball_ok & (((dself <= others + _NEAREST_MARGIN) & (changed | (opp_near & ball_fast)))
                            | ((dself < 20.0) & (others > 1.0) & (others < 6.0) & (contested | changed)))
        # helios-base shouldSayOpponentGoalie: the goalie seen now (number and body too), near the speaker,
        # in front of its goal, the ball expected near that goal; goalie_now: the e / g condition
        gi = _GOALIE
        gown = tpos[_ROWS, gi] * _SIGN[:, None]  # the team's frame
        gdist = np.hypot(*(tpos[_ROWS, gi] - tpos[_ROWS, _ROWS + 1]).T)
        goalie_now = (tracker.ident[_ROWS, gi] & (tcnt[_ROWS, gi] == 0) & (tracker.counts[3, _ROWS, gi] == 0)
                      & (gown[:, 0] > _GOALIE_MIN_X) & (np.abs(gown[:, 1]) < _GOALIE_MAX_Y) & (gdist < _GOALIE_DIST))
        bnext = (ball_b + np.where(fresh[:, None], bvel, 0.0)) * _SIGN[:, None]
        to_goal = (bnext[:, 0] - 52.5) * (bnext[:, 0] - 52.5) + bnext[:, 1] * bnext[:, 1]
        say_goalie = goalie_now & (gown[:, 0] < _GOALIE_MAX_X) & (to_goal < _GOALIE_BALL_DIST * _GOALIE_BALL_DIST)
        bown = ball_b * _SIGN[:, None]
        zone = goalie_now & (bown[:, 0] > _GOALIE_ZONE_X) & (np.abs(bown[:, 1]) < _GOALIE_MAX_Y)
        speak = should | say_goalie | wait[1:]  # helios-base: a queued wait request makes the player speak
        senders = [self.current_sender(s, cycle, play_on, float(pos[0, 0]) * (1.0 - 2.0 * s)) for s in (0, 1)]
        speak[np.array(senders) - 1] = True
        # helios-base sayRecovery: the current sender (itself when a message is queued) outside play_on
        is_sender = wait[1:].copy()
        is_sender[np.array(senders) - 1] = True
        say_rec = is_sender & (recovery[1:] < self.params.recover_init - _RECOVERY_MARGIN) & (not play_on)
        says = []
        for r in np.nonzero(speak)[0]:
            text = self._message(cycle, int(r) + 1, tracker, pos, vel, body, bool(ball_ok[r]), bool(changed[r]),
                                 float(stamina[r + 1]), should_say_ball=bool(should[r]), wait=bool(wait[r + 1]),
                                 say_goalie=bool(say_goalie[r]), goalie_zone=bool(zone[r]),
                                 recovery=float(recovery[r + 1]) if say_rec[r] else None)
            if text:
                says.append((int(r) + 1, text))
        # attention: the teammate nearest the ball (known for < 5 cycles) if it is within 20 m of
        # the ball and 45 m of the listener, else the team's current sender, else off
        me = mates[_ROWS, _SELF_K]  # (22, 2)
        dme = np.hypot(mates[..., 0] - me[:, None, 0], mates[..., 1] - me[:, None, 1])
        cand = (mcnt < 5) & _NOT_SELF
        k = np.argmin(np.where(cand, dball, np.inf), axis=1)
        ok = cand[_ROWS, k] & (dball[_ROWS, k] < 20.0) & (dme[_ROWS, k] < 45.0)
        sender = np.array(senders)[_SIDE]
        fallback = np.where(_ROWS + 1 != sender, sender, -1)
        attention = np.full(23, -1, dtype=np.int64)
        attention[1:] = np.where(ok, _FIRST + k, fallback)
        return says, attention

    def _message(self, cycle: int, me: int, tracker, pos, vel, body, ball_ok: bool, ball_changed: bool,
                 stamina: float, *, should_say_ball: bool = False, wait: bool = False, say_goalie: bool = False,
                 goalie_zone: bool = False, recovery: float | None = None) -> str:
        p = self.params
        row, side = me - 1, (me - 1) // 11
        last = self.last_said[side]
        bpos = tracker.pos[row]
        count = tracker.counts[1, row]
        known = tracker.ident[row] & (count <= 1)
        known[0] = False
        known[me] = True  # the speaker knows itself
        score = talk_priorities(cycle, last, known, count, bpos, bpos[0], ball_ok, ball_changed or should_say_ball)
        live = np.nonzero(np.isfinite(score))[0]
        players, with_ball, pair = [], False, False
        for i in live[np.argsort(-score[live], kind="stable")].tolist():
            if i == 0:
                with_ball = True
                if len(players) == 1:
                    pair = True
                    break
            else:
                players.append(i)
                if with_ball:
                    pair = True
                    break
                if len(players) >= 3:
                    break
        with_ball |= should_say_ball and ball_ok  # helios-base: a ball sayer says the ball in any case
        if with_ball and not pair:
            players = []  # "ball only": the ball and the speaker itself
        s = 1.0 if side == 0 else -1.0  # global -> the team's frame: (x, y) -> (-x, -y) for the right

        def nxt(i):
            if i == me:
                q = pos[i] + vel[i]
            else:
                q = bpos[i] + (tracker.vel[row, i] if tracker.counts[2, row, i] <= 2 else 0.0)
            return (float(q[0]) * s, float(q[1]) * s)

        def number(i):  # the speaker's numbering: 1..11 its team, 12..22 the other
            return (i - 1) % 11 + 1 + (0 if (i - 1) // 11 == side else 11)

        def angle(i):  # [deg] a body in the team's frame
            bd = math.degrees(float(body[i] if i == me else tracker.body[row, i]))
            return _norm(bd + (0.0 if side == 0 else 180.0))

        def bounded(q):  # helios-base bounds the goalie of g / e to the message's range
            return (min(max(q[0], _GOALIE_MIN_X), 52.9), min(max(q[1], -19.9), 19.9))

        goalie = int(_GOALIE[row])
        head = "w" if wait else ""  # the wait request is queued first, then the recovery
        if recovery is not None:
            head += _encode([sm.Recovery(0.0, recovery)], max_len=2)
        room = sm.SAY_MSG_SIZE - len(head)
        bvel = tracker.vel[row, 0] if tracker.counts[2, row, 0] <= 1 else np.zeros(2)
        b_next = ((float(bpos[0, 0]) + float(bvel[0])) * s, (float(bpos[0, 1]) + float(bvel[1])) * s)
        b_vel = (float(bvel[0]) * p.ball_decay * s, float(bvel[1]) * p.ball_decay * s)
        mate = next((i for i in players if (i - 1) // 11 == side), None)
        gb = bpos[goalie] * s  # the goalie believed, the team's frame: a one-player message of it is g
        lone_goalie = (players == [goalie] and gb[0] > _GOALIE_MIN_X and abs(gb[1]) < _GOALIE_MAX_Y
                       and math.hypot(*(bpos[goalie] - bpos[me])) < _GOALIE_DIST)
        if with_ball and not pair:  # the ball alone: with the speaker if B fits, else b
            if room >= 10:
                items, told = [sm.BallPlayer(b_next, b_vel, number(me), nxt(me), angle(me))], [0, me]
            else:
                items, told = [sm.Ball(b_next, b_vel)], [0]
        elif pair and room >= 10:  # the ball and a player: the goalie instead when it should be said
            if say_goalie:
                items, told = [sm.BallGoalie(b_next, b_vel, nxt(goalie), angle(goalie))], [0, goalie]
            else:
                who = players[0]
                items, told = [sm.BallPlayer(b_next, b_vel, number(who), nxt(who), angle(who))], [0, who]
        elif goalie_zone and mate is not None and room >= 8:  # the ball near their goal, the goalie seen now
            items = [sm.GoalieAndPlayer(bounded(nxt(goalie)), angle(goalie), number(mate), nxt(mate))]
            told = [goalie, mate]
        elif goalie_zone or lone_goalie:
            items, told = [sm.Goalie(bounded(nxt(goalie)), angle(goalie))], [goalie]
        elif players:  # helios-base: R, Q, P as they fit (a ball + player pair that does not fit: P)
            players = players[:3 if room >= 10 else (2 if room >= 7 else 1)]
            items = [sm.Players(tuple((number(i), nxt(i)) for i in players))]
            told = players
        else:
            items, told = [], []
        body_text = _encode(items, max_len=room) if items else ""
        text = head + body_text
        if text and sm.SAY_MSG_SIZE - len(text) >= 2:  # items are written one after another: append it
            text += _encode([sm.Stamina(stamina / p.stamina_max, stamina)], max_len=sm.SAY_MSG_SIZE - len(text))
        if body_text:
            last[told] = cycle
        return text

def talk_tables() -> tuple:
    """Empty arrays for :meth:`Talk.decide_tables`' ``tables`` (M = 0)."""
    return (np.zeros(22, dtype=np.int64), 0, np.zeros((22, ak.MAX_OBJECTS), dtype=np.int64),
            np.full((22, ak.MAX_OBJECTS, 2), np.nan), np.full((22, ak.MAX_OBJECTS, 2), np.nan),
            np.zeros(22, dtype=np.int64), np.zeros((22, sm.SAY_MSG_SIZE), dtype=np.uint8), np.zeros(22, dtype=np.int64))


def velocity_changed(prev: np.ndarray, cur: np.ndarray, decay: float) -> np.ndarray:
    """Per row of (N, 2) velocities [m/cycle]: helios-base's "ball velocity changed" test.

    Faster by 0.1, below half the decayed speed, or (from above 0.5 m/cycle) turned by more than 20 deg.
    """
    ps, cs = np.hypot(prev[:, 0], prev[:, 1]), np.hypot(cur[:, 0], cur[:, 1])
    turn = np.degrees(np.arctan2(cur[:, 1], cur[:, 0]) - np.arctan2(prev[:, 1], prev[:, 0]))
    turn = np.abs((turn + 180.0) % 360.0 - 180.0)
    return (cs > ps + 0.1) | ((ps > 0.5) & (cs < ps * decay * 0.5)) | ((ps > 0.5) & (cs > 0.0) & (turn > 20.0))


def _per_object(value, default: np.ndarray, dtype, what: str) -> np.ndarray:
    """``value`` as a C-contiguous (23,) array of ``dtype`` (None: ``default``); a clear error for another shape."""
    if value is None:
        return default
    arr = np.ascontiguousarray(value, dtype=dtype)
    if arr.shape != (23,):
        raise ValueError(f"{what} must be (23,) values per object index, got shape {arr.shape}")
    return arr


def _wait_flags(wait) -> np.ndarray:
    """The (23,) bool wait-request flags (None: nobody)."""
    return _per_object(wait, _NO_WAIT, np.bool_, "wait")


def _recovery(recovery) -> np.ndarray:
    """The (23,) float recovery per object index (None: not given, all NaN)."""
    return _per_object(recovery, _NO_RECOVERY, np.float64, "recovery")


def _norm(deg: float) -> float:
    deg = (deg + 180.0) % 360.0 - 180.0
    return 180.0 if deg == -180.0 else deg


def _encode(items, max_len: int = sm.SAY_MSG_SIZE) -> str:
    try:
        return sm.encode_say(items, max_len=max_len)
    except ValueError:
        return ""
