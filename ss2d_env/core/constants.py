"""Facts named once and imported everywhere (DESIGN.md section 3). numpy-free, import-cheap.

Object order everywhere: ball, left_1..left_11, right_1..right_11.
"""

from __future__ import annotations

__all__ = ["N_OBJECTS", "N_PLAYERS", "COUNT_MAX", "object_index", "side_of", "player_index", "player_name",
           "own_order"]

N_OBJECTS = 23  # ball + 22 players
N_PLAYERS = 11  # per side
COUNT_MAX = 1000  # pos_count / vel_count / body_count of a never-seen object [cycles]
# the view cone table lives in ss2d_env.core.sensor (VIEW_CONE_DEG, half_cone_rad): it follows visible_angle


def object_index(side: str, unum: int) -> int:
    """Object index (1..22) of player ``unum`` (1..11) of side ``"l"``/``"left"`` or ``"r"``/``"right"``."""
    if side not in ("l", "r", "left", "right"):
        raise ValueError(f"side must be l/left or r/right, got {side!r}")
    if isinstance(unum, bool) or not isinstance(unum, int) or not 1 <= unum <= N_PLAYERS:
        raise ValueError(f"player number must be 1..{N_PLAYERS}, got {unum!r}")
    return unum + (0 if side[0] == "l" else N_PLAYERS)


def side_of(index: int) -> int:
    """0 for the left side (objects 1..11), 1 for the right side (12..22)."""
    if not 1 <= index <= 2 * N_PLAYERS:
        raise ValueError(f"player object index must be 1..22, got {index!r}")
    return (index - 1) // N_PLAYERS


def player_index(name: str) -> int:
    """Object index (1..22) of a player named ``l_9``, ``left_9``, ``r_5``, ``right_5`` or ``9`` (an index)."""
    text = str(name).strip()
    if text.isdigit():
        index = int(text)
        if not 1 <= index <= 2 * N_PLAYERS:
            raise ValueError(f"player index must be 1..22 (0 is the ball), got {text!r}")
        return index
    side, sep, unum = text.partition("_")
    if not sep or side not in ("l", "r", "left", "right") or not unum.isdigit() or not 1 <= int(unum) <= N_PLAYERS:
        raise ValueError(f"player must look like l_9, right_5 or an index 1..22, got {text!r}")
    return object_index(side, int(unum))


def player_name(index: int) -> str:
    """``l_9`` / ``r_5``: the short name (as in the real games' per-player files) of object ``index`` (1..22)."""
    side = side_of(index)
    return f"{'lr'[side]}_{index - N_PLAYERS * side}"


def own_order(observer: int) -> tuple[int, ...]:
    """The 23 object indices in the own order of ``observer`` (1..22): ball, teammates 1..11, opponents 1..11.

    librcsc's (and CYRUS's) convention: every player sees its own team first. For a left player
    it is the object order itself; for a right player ``(0, 12..22, 1..11)``.
    """
    if observer <= N_PLAYERS:
        return tuple(range(N_OBJECTS))
    return (0, *range(1 + N_PLAYERS, N_OBJECTS), *range(1, 1 + N_PLAYERS))
