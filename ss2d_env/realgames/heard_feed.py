"""What a real player heard, frame by frame, as world-model input (positions in the global frame).

``heard_feed(path, "l_9")`` reads a recorded ``heard_<side>_<unum>.txt.gz`` file
(:func:`~ss2d_env.realgames.check_hear.read_heard`), decodes every teammate message with
:func:`~ss2d_env.core.say_messages.decode_say` as librcsc's audio sensor does (the items before a
bad one are kept) and turns the items that carry a position into :class:`HeardObject` records of
the frame the message was heard in. The listener's own messages (``self``) and opponents' are
ignored, as librcsc ignores them; so is an item about the listener itself. Object indices are the
project's (0 ball, 1..11 left, 12..22 right); speakers' numbers (1..11 their team, 12..22 the
other) are mapped with the listener's side. Goalie items (``g``, ``e``, ``G``) carry the opponent
goalie, taken as the opponents' number 1 (the goalie of the recorded HELIOS teams).

:class:`HeardInput` turns the records of each frame into the Observation's heard fields
(``heard_pos``, ``heard_vel``, ``heard_count``, ``heard_from``).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ss2d_env.core import say_messages as sm
from ss2d_env.core.constants import COUNT_MAX, object_index

from .check_hear import read_heard
from .game_dir import parse_observer

__all__ = ["HeardObject", "HeardFeed", "HeardInput", "heard_feed", "heard_objects"]


@dataclass(frozen=True)
class HeardObject:
    """One heard object: ``index`` (0..22), ``pos`` [m] and ``vel`` [m/cycle] (or None) global, ``body`` [deg] or None.

    ``sender`` is the speaker's object index (1..22); ``item`` the message type's class name.
    """

    index: int
    pos: tuple[float, float]
    vel: tuple[float, float] | None
    body: float | None
    sender: int
    item: str


@dataclass
class HeardFeed:
    """``frames``: frame -> heard objects in message order; ``counts``: what was read and decoded.

    ``counts`` = ``{"messages": teammate messages on frames >= 0, "decoded": fully decoded,
    "partial": cut by a bad item (its first items kept), "failed": nothing decoded, "reasons":
    {reason: n}, "items": {type: n}, "objects": heard objects, "self_ignored": own messages,
    "decode_rate": decoded / messages}``.
    """

    frames: dict[int, list[HeardObject]]
    counts: dict = field(default_factory=dict)


def _player(u: int, mine: str, other: str) -> int:
    return object_index(mine, u) if u <= 11 else object_index(other, u - 11)


def heard_objects(item, side: str, sender: int) -> list[HeardObject]:
    """The objects one decoded item (in the speaker's team frame) tells of, in the global frame.

    ``side`` is the speaker's (= the listener's) side ``"l"``/``"r"``, ``sender`` its uniform
    number (1..11). Items without a position (stamina, intercept, lines ...) give ``[]``.
    """
    g = sm.to_global(item, side)
    other = "r" if side == "l" else "l"
    who = object_index(side, sender)
    name = type(item).__name__

    def obj(index, pos, vel=None, body=None):
        return HeardObject(index, tuple(map(float, pos)), None if vel is None else tuple(map(float, vel)),
                           None if body is None else float(body), who, name)

    goalie = object_index(other, 1)
    if isinstance(g, sm.Players):
        return [obj(_player(u, side, other), p) for u, p in g.players]
    if isinstance(g, sm.Self):
        return [obj(who, g.pos, body=g.body)]
    if isinstance(g, sm.Teammate):
        return [obj(object_index(side, g.unum), g.pos, body=g.body)]
    if isinstance(g, sm.Opponent):
        return [obj(object_index(other, g.unum), g.pos, body=g.body)]
    if isinstance(g, sm.Goalie):
        return [obj(goalie, g.pos, body=g.body)]
    if isinstance(g, sm.GoalieAndPlayer):
        return [obj(goalie, g.goalie_pos, body=g.goalie_body), obj(_player(g.unum, side, other), g.player_pos)]
    if isinstance(g, sm.Ball):
        return [obj(0, g.pos, g.vel)]
    if isinstance(g, sm.Pass):
        return [obj(0, g.ball_pos, g.ball_vel)]
    if isinstance(g, sm.BallPlayer):
        return [obj(0, g.ball_pos, g.ball_vel), obj(_player(g.unum, side, other), g.player_pos, body=g.body)]
    if isinstance(g, sm.BallGoalie):
        return [obj(0, g.ball_pos, g.ball_vel), obj(goalie, g.goalie_pos, body=g.goalie_body)]
    return []


def heard_feed(path: str | Path, listener: str) -> HeardFeed:
    """Decode the heard file ``path`` of ``listener`` (``"l_9"``) into heard objects per frame.

    Lines on frame -1 (before kick-off, after time over) are not kept. A missing file raises
    ``FileNotFoundError``, a malformed one ``ValueError`` naming the file and line (from
    :func:`read_heard`).
    """
    me = parse_observer(listener)
    side = listener[0]
    frames: dict[int, list[HeardObject]] = {}
    n = Counter()
    reasons, items = Counter(), Counter()
    for h in read_heard(path):
        if h.frame < 0:
            continue
        if h.kind == "self":
            n["self_ignored"] += 1
            continue
        if h.kind != "our":
            continue
        n["messages"] += 1
        try:
            got = sm.decode_say(h.text, sender=h.unum)
            n["decoded"] += 1
        except sm.SayDecodeError as exc:
            got = exc.items
            reasons[exc.reason] += 1
            n["partial" if got else "failed"] += 1
        for it in got:
            items[type(it).__name__] += 1
            for o in heard_objects(it, side, h.unum):
                if o.index != me:
                    frames.setdefault(h.frame, []).append(o)
                    n["objects"] += 1
    counts = {k: int(n[k]) for k in ("messages", "decoded", "partial", "failed", "objects", "self_ignored")}
    counts["reasons"] = dict(sorted(reasons.items()))
    counts["items"] = dict(sorted(items.items()))
    counts["decode_rate"] = counts["decoded"] / counts["messages"] if counts["messages"] else None
    return HeardFeed(frames, counts)


class HeardInput:
    """Per-frame heard arrays for :class:`estimators.base.Observation`, one instance per listener.

    ``step(objects)`` is called once per frame with that frame's :class:`HeardObject` list (empty
    if nothing was heard) and returns ``(heard_pos (23, 2) [m], heard_vel (23, 2) [m/cycle],
    heard_count (23,) [frames since last heard, capped at COUNT_MAX], heard_from (23,) speaker
    index, -1 where nothing was heard this frame)``. NaN where nothing was heard this frame (a
    velocity also where the item had none). The last item about an object in a frame wins.
    """

    def __init__(self) -> None:
        """Start with nothing ever heard (counts at COUNT_MAX)."""
        self.count = np.full(23, COUNT_MAX)

    def step(self, objects: list[HeardObject]):
        """This frame's heard arrays (see the class docstring)."""
        pos = np.full((23, 2), np.nan)
        vel = np.full((23, 2), np.nan)
        sender = np.full(23, -1)
        for o in objects:
            pos[o.index] = o.pos
            vel[o.index] = o.vel if o.vel is not None else (np.nan, np.nan)
            sender[o.index] = o.sender
        self.count = np.minimum(self.count + 1, COUNT_MAX)
        self.count[sender >= 0] = 0
        return pos, vel, self.count.copy(), sender
