"""sense_body (protocol 19), SENSOR_NOTES section 2.8: the player's own body sensor.

``speed`` is ``Q(|v|, 0.01)`` and its direction ``deg(wrap(atan2(v) - body - neck))`` truncated
toward zero (relative to the head); ``head_angle`` is the neck angle truncated toward zero;
counters are cumulative. Arm, tackle, foul and attention-to are reported idle (not modelled).
"""

from __future__ import annotations

import math

import numpy as np

from .sensor import VIEW_WIDTHS, rad2deg

__all__ = ["COMMAND_COUNTERS", "sense_body", "format_sense_body"]

COMMAND_COUNTERS = ("kick", "dash", "turn", "say", "turn_neck", "catch", "move", "change_view",
                    "change_focus")


def _trunc(x: float) -> int:
    return int(math.trunc(x))


def sense_body(vel, body: float, neck: float, view_width: int, stamina: float, *, effort: float = 1.0,
               capacity: float = 130600.0, counters: dict | None = None, focus_dist: float = 0.0,
               focus_dir: float = 0.0, collision: str = "none") -> dict:
    """The values of one sense_body message.

    Args:
        vel: own velocity (vx, vy) [m/cycle], global frame (post-step, post-decay).
        body, neck: own body angle (global) and neck angle (relative) [rad].
        view_width: 0/1/2; stamina: current stamina; counters: cumulative command counts.
        focus_dist [m], focus_dir [rad, relative to the head]: the focus point.
    """
    vx, vy = float(vel[0]), float(vel[1])
    speed = float(np.rint(math.hypot(vx, vy) / 0.01) * 0.01)
    a = math.atan2(vy, vx) - body - neck
    a = (a + math.pi) % (2.0 * math.pi) - math.pi if abs(a) > math.pi else a
    return {
        "view_mode": ("high", VIEW_WIDTHS[int(view_width)]),
        "stamina": (float(stamina), float(effort), float(capacity)),
        "speed": (speed, _trunc(rad2deg(a))),
        "head_angle": _trunc(rad2deg(neck)),
        "counters": {name: int((counters or {}).get(name, 0)) for name in COMMAND_COUNTERS},
        "collision": collision,
        "focus_point": (float(focus_dist), _trunc(rad2deg(focus_dir))),
    }


def format_sense_body(cycle: int, sb: dict) -> str:
    """The message text ``(sense_body T (view_mode ...) ...)`` of :func:`sense_body` values."""
    g = "%g".__mod__
    c = sb["counters"]
    parts = [
        f"(sense_body {cycle}",
        f"(view_mode {sb['view_mode'][0]} {sb['view_mode'][1]})",
        "(stamina {} {} {})".format(*map(g, sb["stamina"])),
        f"(speed {g(sb['speed'][0])} {sb['speed'][1]})",
        f"(head_angle {sb['head_angle']})",
        *[f"({name} {c[name]})" for name in COMMAND_COUNTERS],
        "(arm (movable 0) (expires 0) (target 0 0) (count 0))",
        "(focus (target none) (count 0))",
        "(tackle (expires 0) (count 0))",
        f"(collision {sb['collision']})",
        "(foul (charged 0) (card none))",
        f"(focus_point {g(sb['focus_point'][0])} {sb['focus_point'][1]}))",
    ]
    return " ".join(parts)
