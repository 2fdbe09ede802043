"""rcssserver 19's say/hear rules (protocol >= 8) as small pure functions over arrays.

The server's order, step by step (``docs/hear.md``):

1. A ``(say "MSG")`` longer than ``say_msg_size`` characters is dropped (no one hears it, not even
   the speaker). Otherwise it is offered at once, when the command arrives, to every listener:
   the speaker caches it as its own message; another player caches it if its ear is on for the
   speaker's side and the two are at most ``audio_cut_dist`` apart **in the state the command
   arrived in** (the state of the rcg frame stamped like the say: positions before the step).
2. The step runs (movement, collisions, referee); each player's hear capacities (one for
   teammates, one for opponents) grow by ``hear_inc`` up to ``hear_max``.
3. After the new state's show and sense_body, each listener empties its cache: its own messages
   as ``(hear T self "MSG")``; then the others one by one — first the messages of the player it
   attends to (``attentionto``), if any is cached, then uniform random picks among the rest. A
   picked message is delivered ``(hear T DIR our UNUM "MSG")`` if the capacity for the speaker's
   team is still >= ``hear_decay`` (which is then subtracted), else it is dropped. ``DIR`` is the
   speaker's direction relative to the listener's **body** (not the face), in degrees truncated
   toward zero, **in the new state** (the frame the message is heard in).

So a say of step ``(T, S)`` is heard in the next step: ``(T, S + 1)`` during a stoppage, else
``(T + 1, 0)``. With v19's defaults (hear_max = hear_inc = hear_decay = 1) a listener hears one
message of a teammate per step. Global frame and units as everywhere (metres, degrees, +y down).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["HearRules", "Delivery", "say_accepted", "in_hearing_range", "hear_candidates", "hear_direction",
           "update_capacity", "full_slots", "deliver", "draw"]


@dataclass(frozen=True, kw_only=True)
class HearRules:
    """The audio parameters of rcssserver (its names; v19 defaults).

    ServerParams does not carry them yet: build with :meth:`from_mapping` from a game log's
    ``server_param`` (or any Mapping); other keys are ignored.
    """

    audio_cut_dist: float = 50.0  # [m] a listener farther from the speaker does not hear it
    hear_max: int = 1  # [capacity units] per team (teammates, opponents), per listener
    hear_inc: int = 1  # [capacity units / step]
    hear_decay: int = 1  # [capacity units / full message]
    say_msg_size: int = 10  # [characters] a longer say is dropped

    def __post_init__(self):
        if not (math.isfinite(self.audio_cut_dist) and self.audio_cut_dist >= 0):
            raise ValueError(f"audio_cut_dist must be a finite number >= 0 [m], got {self.audio_cut_dist!r}")
        for name in ("hear_max", "hear_inc", "hear_decay", "say_msg_size"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {v!r}")

    @classmethod
    def from_mapping(cls, values: Mapping) -> HearRules:
        """The rules from a Mapping of server parameters (e.g. ``RcgHeader.server_param``).

        Integer fields accept integral floats (a game log writes ``hear_max 1`` read as 1.0).
        """
        kw = {}
        for f in fields(cls):
            if f.name not in values:
                continue
            v = values[f.name]
            if f.type in ("int", int):
                if not isinstance(v, (int, float)) or isinstance(v, bool) or float(v) != int(v):
                    raise ValueError(f"{f.name} must be an integer, got {v!r}")
                v = int(v)
            else:
                v = float(v)
            kw[f.name] = v
        return cls(**kw)


def say_accepted(message: str, rules: HearRules = HearRules()) -> bool:
    """Whether the server takes ``(say "message")``: at most ``say_msg_size`` characters."""
    return len(message) <= rules.say_msg_size


def in_hearing_range(speaker_xy, listener_xy, rules: HearRules = HearRules()) -> np.ndarray:
    """Bool per speaker: squared distance [m^2] <= ``audio_cut_dist`` ** 2 (both in the say's state).

    Args:
        speaker_xy: (n, 2) speaker positions [m], global frame.
        listener_xy: (2,) listener position [m], global frame.
    """
    d = np.asarray(speaker_xy, float).reshape(-1, 2) - np.asarray(listener_xy, float).reshape(1, 2)
    return (d * d).sum(axis=1) <= rules.audio_cut_dist ** 2


def hear_candidates(speaker_xy, speaker_team, speaker_id, listener_xy, listener_team: int, listener_id: int,
                    ear=(True, True), rules: HearRules = HearRules()) -> np.ndarray:
    """Bool per say: does the listener cache it as another player's message?

    Args:
        speaker_xy: (n, 2) speaker positions [m] in the state the says arrived in.
        speaker_team: (n,) team of each speaker (0 left, 1 right); speaker_id: (n,) any player id.
        listener_xy: (2,) the listener's position [m] in that state.
        listener_team, listener_id: the listener (its own says are self messages, not candidates).
        ear: (teammates, opponents) — is the listener's ear on (complete) for that side.
    """
    team = np.asarray(speaker_team).reshape(-1)
    ident = np.asarray(speaker_id).reshape(-1)
    mate = team == listener_team
    ear_ok = np.where(mate, bool(ear[0]), bool(ear[1]))
    not_self = ~(mate & (ident == listener_id))
    return not_self & ear_ok & in_hearing_range(speaker_xy, listener_xy, rules)


def hear_direction(listener_xy, listener_body: float, speaker_xy) -> np.ndarray:
    """The DIR of ``(hear T DIR our N ...)``: integer degrees, speaker relative to the listener's body.

    ``trunc(deg(normalize(atan2(dy, dx) - body)))`` as rcssserver (``Rad2IDeg``: toward zero), with
    positions and body in the state the message is heard in.

    Args:
        listener_xy: (2,) [m]; listener_body: absolute body angle [deg]; speaker_xy: (n, 2) [m].
    """
    s = np.asarray(speaker_xy, float).reshape(-1, 2)
    dx, dy = s[:, 0] - float(listener_xy[0]), s[:, 1] - float(listener_xy[1])
    th = np.where((dx == 0) & (dy == 0), 0.0, np.arctan2(dy, dx))
    a = th - math.radians(float(listener_body))
    a = np.where(a > math.pi, a - 2 * math.pi, np.where(a < -math.pi, a + 2 * math.pi, a))
    return np.trunc(a * (180.0 / math.pi)).astype(int)


def update_capacity(capacity: int, rules: HearRules = HearRules()) -> int:
    """The capacity after a step's growth: ``min(capacity + hear_inc, hear_max)``."""
    return min(int(capacity) + rules.hear_inc, rules.hear_max)


def full_slots(capacity: int, rules: HearRules = HearRules()) -> tuple[int, int]:
    """(full messages the capacity lets through, capacity left after them), for one team's messages.

    A message passes while capacity >= ``hear_decay``; ``hear_decay = 0`` lets every message pass
    (returned as a huge number of slots).
    """
    if rules.hear_decay == 0:
        return 1 << 30, int(capacity)
    n = max(int(capacity), 0) // rules.hear_decay if capacity >= rules.hear_decay else 0
    return n, int(capacity) - n * rules.hear_decay


@dataclass(frozen=True)
class Delivery:
    """Which of one team's cached messages a listener gets: ``sure`` always, ``n_draw`` drawn from ``pool``.

    Indices are into the cached messages passed to :func:`deliver`. ``0 < n_draw < len(pool)``
    (or ``pool`` empty and ``n_draw`` 0): the server picks ``n_draw`` at random, uniformly and
    without replacement.
    """

    sure: tuple[int, ...]
    pool: tuple[int, ...]
    n_draw: int

    @property
    def determined(self) -> bool:
        """True when the rules leave no choice (nothing is drawn at random)."""
        return self.n_draw == 0

    def candidates(self) -> tuple[int, ...]:
        """Every message that may be delivered."""
        return self.sure + self.pool


def deliver(speakers, focus: int | None, slots: int) -> Delivery:
    """The messages of one team that a listener gets from its cache (the Focused/Unfocused choice).

    Args:
        speakers: (n,) the speaker id of each cached message of that team (in-range, ear on).
        focus: the speaker id the listener attends to (``attentionto``), or None (attention off).
        slots: full messages the capacity allows (:func:`full_slots`).

    The attended speaker's messages come first (drawn among themselves if it said more than
    the slots allow); the slots left are drawn uniformly from the other messages.
    """
    spk = np.asarray(speakers).reshape(-1)
    idx = np.arange(len(spk))
    first = idx[spk == focus] if focus is not None else idx[:0]
    rest = idx[spk != focus] if focus is not None else idx
    slots = max(int(slots), 0)
    if len(first) >= slots:
        return _draw_from((), first, slots)
    return _draw_from(tuple(int(i) for i in first), rest, slots - len(first))


def _draw_from(sure: tuple[int, ...], pool: np.ndarray, n: int) -> Delivery:
    if n >= len(pool):
        return Delivery(sure + tuple(int(i) for i in pool), (), 0)
    return Delivery(sure, tuple(int(i) for i in pool) if n else (), n)


def draw(delivery: Delivery, rng: np.random.Generator) -> tuple[int, ...]:
    """The delivered message indices: ``sure`` then ``n_draw`` uniform picks from ``pool``."""
    if not delivery.n_draw:
        return delivery.sure
    picks = rng.choice(len(delivery.pool), size=delivery.n_draw, replace=False)
    return delivery.sure + tuple(delivery.pool[int(i)] for i in picks)
