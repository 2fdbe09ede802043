"""How a game moves: the statistics of ``shared/data/helios_games/STATS.md``, from real or simulated frames.

The statistics (:data:`STATISTICS`) are those the scripted teams are calibrated against, computed
as STATS.md says (checked against its table on the real games, ``tests/test_game_stats.py``):

- ``play_on``: share of the frames (shows, stoppage frames included) whose play mode is play_on;
- ``disp_p50/p90/p99``: percentiles of the players' true displacement [m/cycle] between two
  consecutive frames that are both play_on and one cycle apart (the speed before decay);
  ``ball_disp_*`` the same for the ball;
- ``narrow/normal/wide``: share of the player-frames in play_on with that view width in force
  (cone widths :data:`~ss2d_env.core.sensor.VIEW_CONE_DEG`, 60/120/180 deg);
- ``abs_neck``: mean |neck| [deg] (relative to the body) over the player-frames in play_on;
- ``neck_move_p50``: median |neck change| [deg/cycle] over the consecutive play_on pairs above;
- ``width_changes_per100``: view width changes per player per 100 such pairs;
- ``spread_x/y``: mean over the play_on frames of the (population) standard deviation of the
  outfield players' x (y) [m], per team, averaged over the teams counted;
- ``goals``: the final score, both teams together (one side: that side's goals); for several
  games (:class:`StatsAccumulator`) the mean per game.

All players are counted, goalies included, except in the spread (goalie = state flag 0x8). With
``side="l"`` or ``"r"`` the player statistics are those of that team only; play_on and the ball
are the game's. Frames are consumed one at a time: memory grows with the number of play_on
player samples kept for the percentiles, never with whole frames.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from ..core.sensor import VIEW_CONE_DEG
from ..io.rcg import PLAYER_FIELDS

__all__ = ["STATISTICS", "StatsAccumulator", "game_statistics", "format_statistics", "simulated_statistics"]

STATISTICS = ("play_on", "disp_p50", "disp_p90", "disp_p99", "ball_disp_p50", "ball_disp_p90", "ball_disp_p99",
              "narrow", "normal", "wide", "abs_neck", "neck_move_p50", "width_changes_per100", "spread_x",
              "spread_y", "goals")
_SIDES = {None: (0, 1), "l": (0,), "r": (1,)}
_X, _Y, _NECK, _WIDTH, _STATE = (PLAYER_FIELDS.index(k) for k in ("x", "y", "neck", "view_width", "state"))
_GOALIE = 0x8  # rcssserver PlayerState goalie flag


class StatsAccumulator:
    """Streaming accumulator of :data:`STATISTICS` over the frames of one or more games.

    Feed each game's frames in order with :meth:`add`, close each game with :meth:`end_game`
    (it takes the game's goals from its last frame and cuts the consecutive-frame pairs), then
    read :meth:`result`. Frames of different games are never paired.

    Args:
        side: ``None`` (both teams), ``"l"`` or ``"r"`` (that team's players and goals).
    """

    def __init__(self, side: str | None = None) -> None:
        if side not in _SIDES:
            raise ValueError(f"side must be None, 'l' or 'r', got {side!r}")
        self.side = side
        self._teams = _SIDES[side]
        self._rows = np.concatenate([np.arange(11) + 11 * t for t in self._teams])
        self._frames = self._on = self._games = 0
        self._goals = 0.0
        self._width = np.zeros(3)  # narrow, normal, wide player-frames in play_on
        self._player_frames = 0
        self._neck_sum = 0.0
        self._neck_n = 0
        self._spread = np.zeros(2)  # summed std of x, y over (frame, team)
        self._spread_n = 0
        self._changes = self._change_n = 0
        self._disp: list[np.ndarray] = []
        self._ball: list[float] = []
        self._neck_move: list[np.ndarray] = []
        self._prev = None  # (cycle, play_on, players rows, ball) of the previous frame
        self._last = None  # the last frame's score

    def add(self, frame) -> None:
        """Count one frame (an ``RcgFrame``: cycle, play_mode, score, ball, players (22, F))."""
        on = frame.play_mode == "play_on"
        players = np.asarray(frame.players, dtype=float)[self._rows]
        ball = np.asarray(frame.ball, dtype=float)[:2]
        self._frames += 1
        self._last = frame.score
        if on:
            self._on += 1
            self._count_frame(players)
            prev = self._prev
            if prev is not None and prev[1] and frame.cycle == prev[0] + 1:
                self._count_pair(prev[2], players, prev[3], ball)
        self._prev = (frame.cycle, on, players, ball)

    def _count_frame(self, p: np.ndarray) -> None:
        width = p[:, _WIDTH]
        for k, cone in enumerate(VIEW_CONE_DEG):
            self._width[k] += int(np.count_nonzero(np.isclose(width, cone)))
        self._player_frames += int(np.count_nonzero(np.isfinite(width)))
        neck = p[:, _NECK][np.isfinite(p[:, _NECK])]
        self._neck_sum += float(np.abs(neck).sum())
        self._neck_n += len(neck)
        state = np.nan_to_num(p[:, _STATE]).astype(np.int64)
        for t in range(len(self._teams)):
            team = p[11 * t:11 * t + 11]
            out = team[(state[11 * t:11 * t + 11] & _GOALIE) == 0][:, [_X, _Y]]
            out = out[np.isfinite(out).all(axis=1)]
            if len(out) >= 2:
                self._spread += out.std(axis=0)
                self._spread_n += 1

    def _count_pair(self, p0: np.ndarray, p1: np.ndarray, b0: np.ndarray, b1: np.ndarray) -> None:
        disp = np.hypot(p1[:, _X] - p0[:, _X], p1[:, _Y] - p0[:, _Y])
        self._disp.append(disp[np.isfinite(disp)])
        if np.isfinite(b0).all() and np.isfinite(b1).all():
            self._ball.append(math.hypot(*(b1 - b0)))
        dneck = np.abs(p1[:, _NECK] - p0[:, _NECK])
        self._neck_move.append(dneck[np.isfinite(dneck)])
        w0, w1 = p0[:, _WIDTH], p1[:, _WIDTH]
        both = np.isfinite(w0) & np.isfinite(w1)
        self._changes += int(np.count_nonzero(w0[both] != w1[both]))
        self._change_n += int(np.count_nonzero(both))

    def end_game(self) -> None:
        """Close the current game: add its goals (last frame's score) and stop pairing across games."""
        if self._last is not None:
            score = [int(s) for s in self._last]
            self._goals += sum(score) if self.side is None else score[self._teams[0]]
            self._games += 1
        self._prev = self._last = None

    def result(self) -> dict[str, float]:
        """The statistics so far (closing the current game), keyed as :data:`STATISTICS`; NaN where none counted.

        Raises:
            ValueError: no frame was added.
        """
        if self._last is not None:
            self.end_game()
        if self._frames == 0:
            raise ValueError("no frames: the statistics of an empty game are undefined")

        def pct(chunks, q):
            values = np.concatenate([np.asarray(c, float).ravel() for c in chunks]) if chunks else np.zeros(0)
            return float(np.percentile(values, q)) if len(values) else math.nan

        def ratio(a, b):
            return float(a) / b if b else math.nan

        out = {"play_on": self._on / self._frames}
        for q in (50, 90, 99):
            out[f"disp_p{q}"] = pct(self._disp, q)
        for q in (50, 90, 99):
            out[f"ball_disp_p{q}"] = pct([self._ball], q)
        for name, count in zip(("narrow", "normal", "wide"), self._width):
            out[name] = ratio(count, self._player_frames)
        out["abs_neck"] = ratio(self._neck_sum, self._neck_n)
        out["neck_move_p50"] = pct(self._neck_move, 50)
        out["width_changes_per100"] = ratio(100 * self._changes, self._change_n)
        out["spread_x"], out["spread_y"] = (ratio(s, self._spread_n) for s in self._spread)
        out["goals"] = ratio(self._goals, self._games)
        return out


def game_statistics(frames: Iterable, *, side: str | None = None) -> dict[str, float]:
    """The STATS.md statistics of one game's frames (e.g. ``read_rcg(path)[1]``), in one pass.

    Args:
        frames: ``RcgFrame``-like objects of one game, in order (an iterator is consumed once).
        side: ``None`` for both teams, ``"l"`` or ``"r"`` for that team's player statistics and goals.

    Returns:
        ``{statistic: value}`` for every name of :data:`STATISTICS` (units in the module docstring).

    Raises:
        ValueError: ``side`` is not None/'l'/'r', or there are no frames.
    """
    acc = StatsAccumulator(side)
    for frame in frames:
        acc.add(frame)
    return acc.result()


def simulated_statistics(config, seeds: Iterable[int], cycles: int) -> dict[str, dict[str, float]]:
    """Record one simulated game per seed (``record_game``) and compute the statistics of them all.

    The games are pooled (percentiles and shares over all their samples; goals = mean per game).

    Args:
        config: a ``MatchConfig``, a Mapping of its fields, or None (the default match); its
            ``max_cycles`` is replaced by ``cycles``.
        seeds: one game per seed.
        cycles: cycles per game (6000 = a full game).

    Returns:
        ``{"both": stats, "l": stats, "r": stats}``.

    Raises:
        ValueError: ``cycles`` < 1 or no seeds.
    """
    from ..core.match import MatchConfig
    from ..io.episodes import record_game
    from ..io.rcg import episode_frames

    if not isinstance(cycles, int) or cycles < 1:
        raise ValueError(f"cycles must be a positive int, got {cycles!r}")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds: at least one seed is needed")
    cfg = MatchConfig.coerce(config, max_cycles=cycles)
    accs = {"both": StatsAccumulator(None), "l": StatsAccumulator("l"), "r": StatsAccumulator("r")}
    for seed in seeds:
        for frame in episode_frames(record_game(cfg, seed)):
            for acc in accs.values():
                acc.add(frame)
        for acc in accs.values():
            acc.end_game()
    return {k: acc.result() for k, acc in accs.items()}


def _cell(value) -> str:
    if value is None:
        return ""
    v = float(value)
    return "n/a" if math.isnan(v) else f"{v:.3g}"


def format_statistics(rows: Mapping[str, Mapping[str, float]]) -> str:
    """A markdown table as STATS.md's: one row per statistic, one column per game (3 significant digits).

    Args:
        rows: ``{column name: statistics}``, e.g. ``{"game1": game_statistics(...)}``; a statistic
            a column lacks is left blank, NaN prints ``n/a``.

    Returns:
        The table, lines joined with newlines (no trailing newline).
    """
    names = list(rows)
    lines = ["| statistic | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for stat in STATISTICS:
        lines.append(f"| {stat} | " + " | ".join(_cell(rows[n].get(stat)) for n in names) + " |")
    return "\n".join(lines)
