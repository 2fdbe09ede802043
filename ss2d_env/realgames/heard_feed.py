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
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.heard_items import HeardObject, heard_objects

from .check_hear import read_heard
from .game_dir import parse_observer

__all__ = ["HeardObject", "HeardFeed", "HeardInput", "heard_feed", "heard_objects"]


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


def heard_feed(path: str | Path | None, listener: str, *, messages=None) -> HeardFeed:
    """Decode the heard file ``path`` of ``listener`` (``"l_9"``) into heard objects per frame.

    Lines on frame -1 (before kick-off, after time over) are not kept. A missing file raises
    ``FileNotFoundError``, a malformed one ``ValueError`` naming the file and line (from
    :func:`read_heard`). ``messages``: :class:`~ss2d_env.realgames.check_hear.HeardMessage`
    records to decode instead of a file (e.g. ``check_hear.model_heard``: the hearing model).
    """
    me = parse_observer(listener)
    side = listener[0]
    frames: dict[int, list[HeardObject]] = {}
    n = Counter()
    reasons, items = Counter(), Counter()
    for h in (read_heard(path) if messages is None else messages):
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
