"""What a decoded say item tells a listener: heard objects in the global frame (librcsc's audio sensor).

A say item is written in the speaker's team frame (its team attacks +x) and numbers players 1..11
for the speaker's team, 12..22 for the other; :func:`heard_objects` turns one item into
:class:`HeardObject` records in the server's global frame with the project's object indices
(0 ball, 1..11 left, 12..22 right). Goalie items (``g``, ``e``, ``G``) carry the opponent goalie,
taken as the opponents' number 1. Shared by the match's audio channel (``core.audio``) and the
replay of recorded real hearing (``realgames.heard_feed``).
"""

from __future__ import annotations

from dataclasses import dataclass

from . import say_messages as sm
from .constants import object_index

__all__ = ["HeardObject", "heard_objects"]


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
