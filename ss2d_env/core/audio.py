"""The match's audio channel: teammates' says delivered by rcssserver 19's hear rules, into the world models.

One cycle of hearing (:meth:`AudioChannel.step`, called after the cycle's sees by
``core.match.Match`` and by the replay of recorded games, ``io.episodes``):

1. **Deliver** the says posted last cycle (``core.hear``'s rules): a listener caches the messages
   of its teammates (the scripted teams' ears are off for opponents, as helios-base's) said
   within ``audio_cut_dist`` (50 m) of it, positions of the say's state; it hears the one of the
   teammate it attends to (``attentionto``) if that one spoke in range, else one picked uniformly
   at random (hear capacity ``hear_max`` = ``hear_inc`` = ``hear_decay`` = 1: one teammate
   message per cycle). A recorded choice can replace the draw (``choices``).
2. **Decode** each delivered message once (``core.say_messages.decode_say``, librcsc's formats)
   into heard objects in the global frame (``core.heard_items``); items about the listener itself
   are ignored, as librcsc ignores them.
3. **Into the world models**: ``Tracker.hear`` (a heard player's position replaces a slot not
   seen for 2 cycles, pos_count 1) and the per-listener heard arrays the Observation carries
   (:attr:`heard_pos`, :attr:`heard_vel`, :attr:`heard_count`, :attr:`heard_from`).
4. **Say**: :class:`~.teams.talk.Talk` decides each team's this cycle's says and attention
   from its players' world models; they are delivered next cycle.

Arrays are indexed by object (0 ball .. 22), listeners by object index too (row 0 unused).

Speed: with numba, steps 1-4 run in two compiled kernels (``core.audio_kernels``: the talk
decodes its own says once, so the next cycle's hearing reads them without the Python decoder;
says set from outside are decoded afresh). ``SS2D_KERNELS=numpy`` runs the numpy/Python
reference below instead; both give the same says, draws, heard arrays and slots
(tests/test_audio_kernels.py, tests/test_hearing_speed_golden.py).
"""

from __future__ import annotations

import numpy as np

from . import audio_kernels as ak
from . import say_messages as sm
from .constants import COUNT_MAX
from .hear import HearRules
from .heard_items import heard_objects
from .teams.talk import Talk, talk_tables, velocity_changed

__all__ = ["AudioChannel", "ball_velocity_changed", "NO_SPEAKER"]

NO_SPEAKER = -1
_N = 23
_LISTENERS = np.arange(1, _N)
_TEAM = np.r_[-1, np.zeros(11, dtype=np.int64), np.ones(11, dtype=np.int64)]
_NO_DRAWS = np.zeros(0)


def ball_velocity_changed(prev_vel, vel, ball_decay: float) -> bool:
    """The helios-base "ball velocity changed" test [m/cycle] (one velocity; ``teams.talk.velocity_changed`` per row).

    Faster by 0.1, slower than half the decayed speed, or turned by more than 20 deg. Compiled
    (``audio_kernels.velocity_changed``, the same rule) unless the kernels are off.
    """
    if ak.ENABLED:
        return bool(ak.velocity_changed(float(prev_vel[0]), float(prev_vel[1]), float(vel[0]), float(vel[1]),
                                        float(ball_decay)))
    rows = np.asarray([prev_vel, vel], dtype=np.float64)
    return bool(velocity_changed(rows[:1], rows[1:], ball_decay)[0])


class AudioChannel:
    """Says of one cycle, delivered and decoded the next (see the module docstring)."""

    def __init__(self, params, rng: np.random.Generator, rules: HearRules | None = None) -> None:
        self.params = params
        self.rules = rules if rules is not None else HearRules()
        self.rng = rng
        self.talk = Talk(params)
        self.pending: list[tuple[int, str]] = []
        self.pending_pos = np.zeros((_N, 2))
        self.attention = np.full(_N, NO_SPEAKER, dtype=np.int64)
        self.heard_pos = np.full((_N, _N, 2), np.nan)  # (listener, object, 2) heard this cycle
        self.heard_vel = np.full((_N, _N, 2), np.nan)
        self.heard_count = np.full((_N, _N), COUNT_MAX, dtype=np.int64)
        self.heard_from = np.full((_N, _N), NO_SPEAKER, dtype=np.int64)
        self.heard_speaker = np.full(_N, NO_SPEAKER, dtype=np.int64)  # whom each listener heard this cycle
        self.said = 0  # messages said so far
        self.delivered = 0  # teammate messages delivered so far
        self._said = None  # (the pending says as the talk made them, their decoded tables)
        self._spare = talk_tables()  # the arrays the next says are decoded into (two sets in turn)
        self._all_heard = None  # the tracker whose 22 players' rows the compiled path checked
        self._own = None  # (pending_pos, attention) as step set them

    def deliver(self, choices: np.ndarray | None = None) -> np.ndarray:
        """Which speaker each listener hears this cycle (23,), by the rules (or the recorded ``choices``).

        Among its teammates' messages said within range: the attended speaker's if it spoke,
        else one drawn uniformly (one ``rng.random()`` per listener that has to choose, in object
        order), else none.
        """
        heard = np.full(_N, NO_SPEAKER, dtype=np.int64)
        if not self.pending:
            return heard
        spk = np.array([s for s, _ in self.pending], dtype=np.int64)
        listeners = _LISTENERS
        d = self.pending_pos[listeners][:, None, :] - self.pending_pos[spk][None, :, :]
        near = ((d * d).sum(axis=2) <= self.rules.audio_cut_dist ** 2)
        near &= (_TEAM[listeners][:, None] == _TEAM[spk][None, :]) & (listeners[:, None] != spk[None, :])
        n = near.sum(axis=1)
        got = n > 0
        if not got.any():
            return heard
        if choices is not None:
            heard[listeners[got]] = choices[listeners[got]]
            return heard
        focused = (near & (spk[None, :] == self.attention[listeners][:, None])).any(axis=1)
        pick = np.zeros(len(listeners), dtype=np.int64)  # the index among the in-range speakers
        draw = (n > 1) & ~focused
        if draw.any():
            pick[draw] = np.minimum((self.rng.random(int(draw.sum())) * n[draw]).astype(np.int64), n[draw] - 1)
        rank = np.cumsum(near, axis=1) - 1  # rank of each in-range speaker in its row
        col = np.argmax(near & (rank == pick[:, None]), axis=1)
        who = np.where(focused, self.attention[listeners], spk[col])
        heard[listeners[got]] = who[got]
        return heard

    def step(self, tracker, cycle: int, play_on: bool, pos, vel, body, stamina, ball_changed: bool,
             choices: np.ndarray | None = None, wait: np.ndarray | None = None,
             recovery: np.ndarray | None = None) -> None:
        """One cycle of hearing then saying (module docstring), after the cycle's sees reached ``tracker``.

        ``tracker`` holds the 22 players' slots; ``pos``/``vel``/``body``/``stamina`` the true
        state (23, ...) now [m, m/cycle, rad]; ``ball_changed`` whether the ball's velocity just
        changed (``ball_velocity_changed``); ``choices`` (23,) recorded speakers to replay;
        ``wait`` (23,) bool the players that say helios-base's wait request first this cycle
        (``teams.talk.wait_requests``; None: nobody); ``recovery`` (23,) the players' recovery
        (``Match.energy.recovery``), which the current sender says outside play_on when it is
        below ``recover_init - 0.002`` (None: not given, nobody says it).
        Compiled (``core.audio_kernels``) unless the kernels are off; the same results either way.
        """
        if choices is not None:
            choices = np.asarray(choices, dtype=np.int64)
        if not ak.ENABLED or not self._compiled_step(tracker, choices):
            self._hear_reference(tracker, choices)
        if ak.ENABLED and hasattr(tracker, "state"):
            says, att, tables = self.talk.decide_tables(cycle, play_on, tracker, pos, vel, body, ball_changed,
                                                        stamina, out=self._spare, wait=wait, recovery=recovery)
            self._spare = self._said[1] if self._said is not None else talk_tables()
            self._said = (list(says), tables)
        else:
            says, att = self.talk.decide(cycle, play_on, tracker, pos, vel, body, ball_changed, stamina, wait,
                                         recovery)
        self.pending = says
        self.pending_pos = np.array(pos, dtype=np.float64, copy=True)
        self.attention = att
        if self._own is not None:  # what the kernels may read unchecked (set by _arrays_ok)
            self._own = (self.pending_pos, att) + self._own[2:]
        self.said += len(says)

    def _compiled_step(self, tracker, choices) -> bool:
        """The hearing part of :meth:`step` by ``audio_kernels.deliver_hear``; False: use the reference."""
        if tracker is not self._all_heard:
            lut = getattr(tracker, "_row_lut", None)
            if lut is None or len(lut) != _N or (lut[1:] < 0).any():
                return False
            self._all_heard = tracker
        if choices is not None and (choices.shape != (_N,) or choices.min() < NO_SPEAKER or choices.max() >= _N):
            return False
        own = self._own
        if (own is None or own[0] is not self.pending_pos or own[1] is not self.attention
                or own[2] is not self.heard_speaker or own[3] is not self.heard_pos or own[4] is not self.heard_vel
                or own[5] is not self.heard_count or own[6] is not self.heard_from) and not self._arrays_ok():
            return False
        st = tracker.state
        if st.pos.shape != (22, _N, 2) or st.counts.shape != (4, 22, _N):
            return False
        tables = self._tables()
        if tables is None:
            return False
        spk, m, oi, op, ov, count = tables[:6]
        heard = np.empty(_N, dtype=np.int64)
        use = choices is not None
        args = [spk, m, self.pending_pos, self.attention, float(self.rules.audio_cut_dist) ** 2,
                choices if use else heard, use, _NO_DRAWS, False, oi, op, ov, count, self.heard_speaker, heard,
                self.heard_pos, self.heard_vel, self.heard_count, self.heard_from, COUNT_MAX,
                tracker._row_lut, st.pos, st.vel, st.counts, st.dist_error]
        got = ak.deliver_hear(*args)
        if got < 0:  # the uniform picks: one rng.random(k) call, as the reference
            args[7], args[8] = np.asarray(self.rng.random(-got), dtype=np.float64), True
            got = ak.deliver_hear(*args)
        self.heard_speaker = heard
        self._own = self._own[:2] + (heard,) + self._own[3:]
        self.delivered += got
        return True

    def _arrays_ok(self) -> bool:
        """The arrays the kernels read and write unchecked, set from outside: coerced, or False (use the reference)."""
        pp, att = np.asarray(self.pending_pos), np.asarray(self.attention)
        if pp.shape != (_N, 2) or att.shape != (_N,) or np.asarray(self.heard_speaker).shape != (_N,):
            return False
        for name, shape, dtype in (("heard_pos", (_N, _N, 2), np.float64), ("heard_vel", (_N, _N, 2), np.float64),
                                   ("heard_count", (_N, _N), np.int64), ("heard_from", (_N, _N), np.int64)):
            a = getattr(self, name)
            if not (isinstance(a, np.ndarray) and a.shape == shape and a.dtype == dtype and a.flags.c_contiguous):
                return False  # written in place: only the reference may handle another array
        self.pending_pos = np.ascontiguousarray(pp, dtype=np.float64)
        self.attention = np.ascontiguousarray(att, dtype=np.int64)
        self.heard_speaker = np.ascontiguousarray(self.heard_speaker, dtype=np.int64)
        self._own = (self.pending_pos, self.attention, self.heard_speaker, self.heard_pos, self.heard_vel,
                     self.heard_count, self.heard_from)
        return True

    def _tables(self):
        """The pending says decoded (``Talk.decide_tables``' layout), or None if one cannot be tabled."""
        if self._said is not None and self._said[0] == self.pending:
            return self._said[1]
        self._said = None  # the says were changed from outside: decoded afresh below
        m = len(self.pending)
        if m > 22:
            return None
        spk, _, oi, op, ov, count, buf, lengths = tables = talk_tables()
        spk[:m] = [s for s, _ in self.pending]
        if m and (spk[:m].min() < 1 or spk[:m].max() >= _N):
            return None
        texts = [text for _, text in self.pending]
        for k, text in enumerate(texts):
            if text.isascii():
                raw = text[:sm.SAY_MSG_SIZE].encode("ascii")
                buf[k, :len(raw)] = np.frombuffer(raw, dtype=np.uint8)
                lengths[k] = len(text)
        ak.decode_objects(buf[:m], lengths[:m], spk[:m] > 11, ak.CHAR_LUT, ak.BALL_SPEED_MAX, oi, op, ov, count)
        for k, text in enumerate(texts):
            if count[k] >= 0 and text.isascii():
                continue
            objs = self._objects(int(spk[k]), text)  # items the kernel does not read: librcsc's decoder in Python
            if len(objs) > ak.MAX_OBJECTS:
                return None
            for o, ob in enumerate(objs):
                oi[k, o] = ob.index
                op[k, o] = ob.pos
                ov[k, o] = ob.vel if ob.vel is not None else (np.nan, np.nan)
            count[k] = len(objs)
        return (spk, m) + tables[2:]

    def _hear_reference(self, tracker, choices) -> None:
        heard = self.deliver(choices)
        last = self.heard_speaker >= 0  # only last cycle's listeners have heard rows to clear
        if last.any():
            self.heard_pos[last] = np.nan
            self.heard_vel[last] = np.nan
            self.heard_from[last] = NO_SPEAKER
        self.heard_speaker = heard
        np.minimum(self.heard_count + 1, COUNT_MAX, out=self.heard_count)
        got = heard >= 0
        if got.any():
            texts = dict(self.pending)
            for s in np.unique(heard[got]):
                lis = np.nonzero(heard == s)[0]
                objs = self._objects(int(s), texts.get(int(s), ""))
                if not objs:
                    continue
                idx = np.array([o.index for o in objs])
                opos = np.array([o.pos for o in objs], dtype=np.float64)
                ovel = np.array([o.vel if o.vel is not None else (np.nan, np.nan) for o in objs], dtype=np.float64)
                li, oi = np.repeat(lis, len(idx)), np.tile(np.arange(len(idx)), len(lis))
                keep = idx[oi] != li  # an item about the listener itself is ignored
                li, oi = li[keep], oi[keep]
                self.heard_pos[li, idx[oi]] = opos[oi]
                self.heard_vel[li, idx[oi]] = ovel[oi]
                self.heard_from[li, idx[oi]] = s
                self.heard_count[li, idx[oi]] = 0
            self.delivered += int(got.sum())
            lis = np.nonzero(got)[0]
            tracker.hear_many(lis, self.heard_pos[lis], self.heard_vel[lis])

    @staticmethod
    def _objects(speaker: int, text: str) -> list:
        side, unum = ("l", speaker) if speaker <= 11 else ("r", speaker - 11)
        try:
            items = sm.decode_say(text, sender=unum)
        except sm.SayDecodeError as exc:  # librcsc keeps the items before a bad one
            items = exc.items
        out = []
        for it in items:
            out.extend(heard_objects(it, side, unum))
        return out
