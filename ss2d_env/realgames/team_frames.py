"""Games as arrays, whatever they were recorded as: real logs and simulated episodes alike.

A :class:`GameFrames` holds every frame of one game in the rcssserver global frame (metres,
metres/cycle; +x towards the right team's goal, +y down): the ball ``(N, 4)`` (x, y, vx, vy), the
22 players ``(N, 22, 4)`` (l1..l11, r1..r11), the play mode of each frame (rcssserver's names) and
its stoppage index. :func:`load_games` reads

- a real game folder in the layout of ``shared/data/helios_games/gameN`` (``truth.npz``, else
  ``raw/game.rcg[.gz]``),
- a ``.rcg`` / ``.rcg.gz`` file (real or written by ``ss2d rcg write``),
- a folder of episodes recorded by ``ss2d generate`` (``game_*.npz`` + JSON sidecars),
- a folder holding any of these (one level down, e.g. ``shared/data/helios_games``).

:func:`team_sides` finds the sides a team plays in a game by name (``HELIOS`` matches the
log names ``HELIOS_L`` and ``HELIOS_R``; ``helios-base`` and ``Cyrus2DBase`` work too) or as
``left`` / ``right``. :func:`side_view` mirrors one side into its own frame (it attacks +x, as the
teams decide) and labels each frame with a play-mode group (:data:`MODE_GROUPS`).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.teams.fitted import KICK_OFF, MODE_GROUPS, OPP_SET_PLAY, OWN_SET_PLAY, PLAY_ON, is_style_name, mode_group

__all__ = ["GameFrames", "SideView", "load_games", "team_sides", "side_view", "mode_groups", "MODE_GROUPS",
           "PLAY_ON", "OWN_SET_PLAY", "OPP_SET_PLAY", "KICK_OFF"]

@dataclass
class GameFrames:
    """One game, every frame, global frame: see the module docstring."""

    source: str  # the file it was read from
    teams: tuple  # (left name, right name) as logged
    ball: np.ndarray  # (N, 4) x, y, vx, vy [m, m/cycle]
    players: np.ndarray  # (N, 22, 4) x, y, vx, vy
    play_mode: np.ndarray  # (N,) str, rcssserver's names
    stopped: np.ndarray  # (N,) int, the stoppage index (0 where the cycle advanced; always 0 in simulation)
    simulated: bool = False

    def __len__(self) -> int:
        return len(self.play_mode)


@dataclass
class SideView:
    """One side of a game in its own frame (it attacks +x; the right side is mirrored x, y -> -x, -y)."""

    side: int  # 0 left, 1 right
    team: str
    ball: np.ndarray  # (N, 2)
    ball_vel: np.ndarray  # (N, 2)
    mates: np.ndarray  # (N, 11, 2), unum 1..11 -> 0..10
    mates_vel: np.ndarray  # (N, 11, 2)
    opp: np.ndarray  # (N, 11, 2)
    group: np.ndarray  # (N,) int, index into MODE_GROUPS, from this side's point of view
    play_mode: np.ndarray  # (N,) str


def _norm(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.lower())


def _stem(logged: str) -> str:
    """A logged team name without its side suffix (``HELIOS_L`` -> ``helios``)."""
    return _norm(re.sub(r"_[LRlr]$", "", logged))


def team_sides(game: GameFrames, team: str) -> list[int]:
    """The sides (0 left, 1 right) ``team`` plays in ``game``: ``left``/``l``/``right``/``r`` or a team name.

    A name matches a logged name when one's normalised stem (lower case, letters and digits, the
    ``_L``/``_R`` suffix dropped) starts with the other's: ``helios-base`` matches ``HELIOS_L``.
    Both sides when both match (helios-base against itself); an empty list when none does.
    """
    t = team.strip().lower()
    if t in ("left", "l"):
        return [0]
    if t in ("right", "r"):
        return [1]
    want = _norm(team)
    if not want:
        raise ValueError(f"team must be left, right or a team name, got {team!r}")
    out = []
    for side, logged in enumerate(game.teams):
        have = _stem(str(logged))
        if have and (want.startswith(have) or have.startswith(want)):
            out.append(side)
    return out


def mode_groups(play_mode: np.ndarray, side: int) -> np.ndarray:
    """(N,) play-mode group of each frame for ``side`` (``MODE_GROUPS``: play_on, own / opponent set play, kick-off)."""
    modes, inverse = np.unique(np.asarray(play_mode).astype(str), return_inverse=True)
    code = np.array([mode_group(m, side) for m in modes], dtype=np.int8)
    return code[inverse.reshape(-1)]


def side_view(game: GameFrames, side: int) -> SideView:
    """``game`` seen by ``side`` in its own frame (see :class:`SideView`)."""
    if side not in (0, 1):
        raise ValueError(f"side must be 0 (left) or 1 (right), got {side!r}")
    s = 1.0 if side == 0 else -1.0
    own = slice(0, 11) if side == 0 else slice(11, 22)
    other = slice(11, 22) if side == 0 else slice(0, 11)
    p = game.players
    return SideView(side, str(game.teams[side]), game.ball[:, :2] * s, game.ball[:, 2:4] * s, p[:, own, :2] * s,
                    p[:, own, 2:4] * s, p[:, other, :2] * s, mode_groups(game.play_mode, side), game.play_mode)


# ---------------------------------------------------------------------------------------------- loading

def load_games(path: str | Path) -> list[GameFrames]:
    """Every game under ``path`` (see the module docstring), in a stable order; ValueError when there is none."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such file or folder")
    if path.is_file():
        if path.name.endswith((".rcg", ".rcg.gz")):
            return [_from_rcg(path)]
        if path.suffix == ".npz" and path.name.startswith("game_"):
            return [_from_episode(path)]
        raise ValueError(f"{path}: not a game log (.rcg, .rcg.gz), an episode (game_*.npz) or a folder of them")
    games = _from_folder(path)
    if games is None:
        games = []
        for sub in sorted(p for p in path.iterdir() if p.is_dir()):
            found = _from_folder(sub)
            games += found or []
    if not games:
        raise ValueError(f"{path}: no game found (truth.npz, raw/game.rcg[.gz], game_*.npz episodes or .rcg files)")
    return games


def _from_folder(path: Path) -> list[GameFrames] | None:
    if (path / "truth.npz").is_file():
        return [_from_truth(path / "truth.npz")]
    for name in ("raw/game.rcg.gz", "raw/game.rcg"):
        if (path / name).is_file():
            return [_from_rcg(path / name)]
    episodes = sorted(path.glob("game_*.npz"))
    if episodes:
        return [_from_episode(e) for e in episodes]
    logs = sorted(list(path.glob("*.rcg")) + list(path.glob("*.rcg.gz")))
    if logs:
        return [_from_rcg(p) for p in logs]
    return None


def _from_truth(path: Path) -> GameFrames:
    try:
        with np.load(path, allow_pickle=False) as z:
            fields = [str(f) for f in z["player_fields"]]
            ix = [fields.index(k) for k in ("x", "y", "vx", "vy")]
            players = np.asarray(z["players"][:, :, ix], dtype=np.float64)
            ball = np.asarray(z["ball"][:, :4], dtype=np.float64)
            mode = np.asarray(z["playmode"]).astype(str)
            stopped = np.asarray(z["stopped"], dtype=np.int64)
            teams = tuple(str(t) for t in z["teams"])
    except (OSError, KeyError, ValueError, IndexError) as exc:
        raise ValueError(f"{path}: not a readable truth file ({' '.join(str(exc).split())})") from None
    _check(path, ball, players, mode)
    return GameFrames(str(path), teams, ball, players, mode, stopped)


def _from_rcg(path: Path) -> GameFrames:
    from ..io.rcg import PLAYER_FIELDS, read_rcg

    header, frames = read_rcg(path)
    ix = [PLAYER_FIELDS.index(k) for k in ("x", "y", "vx", "vy")]
    ball, players, mode, stopped = [], [], [], []
    for fr in frames:
        ball.append(fr.ball[:4])
        players.append(fr.players[:, ix])
        mode.append(fr.play_mode)
        stopped.append(fr.stopped)
    if not ball:
        raise ValueError(f"{path}: the log has no show frame")
    out = GameFrames(str(path), tuple(header.teams), np.asarray(ball, np.float64), np.asarray(players, np.float64),
                     np.asarray(mode).astype(str), np.asarray(stopped, np.int64))
    _check(path, out.ball, out.players, out.play_mode)
    return out


def _from_episode(path: Path) -> GameFrames:
    from ..core.referee import PLAY_MODES

    meta_path = path.with_suffix(".json")
    try:
        meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {}
        with np.load(path, allow_pickle=False) as z:
            pos = np.asarray(z["pos"], dtype=np.float64)
            vel = np.asarray(z["vel"], dtype=np.float64)
            codes = np.asarray(z["play_mode"], dtype=np.int64)
    except (OSError, KeyError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable episode ({' '.join(str(exc).split())})") from None
    if pos.ndim != 3 or pos.shape[1:] != (23, 2) or vel.shape != pos.shape or codes.shape != pos.shape[:1]:
        raise ValueError(f"{path}: episode arrays have the wrong shapes (pos {pos.shape}, vel {vel.shape})")
    if codes.min(initial=0) < 0 or codes.max(initial=0) >= len(PLAY_MODES):
        raise ValueError(f"{path}: play mode codes outside 0..{len(PLAY_MODES) - 1}")
    names = list(meta.get("team_names") or ("left", "right"))
    styles = list(meta.get("teams") or ())
    if names == ["TeamA", "TeamB"] and len(styles) == 2:  # the default names: a simulated team is its style
        names = [Path(t[len("style:"):]).stem if is_style_name(t) else t for t in styles]
    ball = np.concatenate([pos[:, 0], vel[:, 0]], axis=1)
    players = np.concatenate([pos[:, 1:], vel[:, 1:]], axis=2)
    mode = np.asarray(PLAY_MODES)[codes]
    out = GameFrames(str(path), (str(names[0]), str(names[1])), ball, players, mode, np.zeros(len(mode), np.int64),
                     simulated=True)
    _check(path, out.ball, out.players, out.play_mode)
    return out


def _check(path, ball, players, mode) -> None:
    if ball.ndim != 2 or ball.shape[1] != 4 or players.shape != (len(ball), 22, 4) or len(mode) != len(ball):
        raise ValueError(f"{path}: game arrays have the wrong shapes (ball {ball.shape}, players {players.shape})")
    if len(ball) == 0:
        raise ValueError(f"{path}: the game has no frame")
