"""The referee: kick-offs, goals, out of bounds, goalie catches and halves.

Simplifications (documented): throw-ins, corners and goal kicks are restarts where the ball
is placed at the rcssserver spot and opponents are moved 9.15 m away; offside, fouls and
back-passes are not judged; a restart nobody takes within ``drop_ball_time`` (100 cycles)
becomes a drop ball. Play modes use rcssserver's names.
"""

from __future__ import annotations

import numpy as np

from .params import ServerParams

__all__ = ["Referee", "PLAY_MODES"]

PLAY_MODES = (
    "before_kick_off", "play_on", "kick_off_l", "kick_off_r", "kick_in_l", "kick_in_r",
    "corner_kick_l", "corner_kick_r", "goal_kick_l", "goal_kick_r", "free_kick_l", "free_kick_r",
    "drop_ball", "time_over", "other",  # other: a real log's mode we do not play (offside, back pass, ...)
    "foul_charge_l", "foul_charge_r",  # appended: older episodes' indices keep their meaning
)
AFTER_FOUL_WAIT = 30  # [cycles] rcssserver FoulRef: foul_charge lasts this long, then the free kick
_RESTART_CLEAR = 9.15  # [m] opponents kept away at restarts
_DROP_BALL_TIME = 100  # [cycles]
# cycles a set play lasts at least before the taker may kick (players walk to their spots);
# calibrated so that play_on is ~80 % of a game (real helios-base: 67-71 %, STATS.md)
SET_PLAY_WAIT = {"kick_off": 40, "kick_in": 20, "corner_kick": 35, "goal_kick": 25, "free_kick": 15,
                 "foul_charge": 10**9}  # nobody kicks during foul_charge (a kick there is a fault)


class Referee:
    """Judges the field after each physics step; holds play mode, score and time."""

    def __init__(self, params: ServerParams) -> None:
        self.params = params
        self.play_mode = "before_kick_off"
        self.score = [0, 0]
        self.cycle = 0
        self.mode_cycles = 0
        self.restart_side: int | None = None  # 0 left, 1 right: who takes the set play
        self.last_touch: int = 0  # side of the last kicker
        self.goal_events: list[tuple[int, int]] = []  # (cycle, side that scored)
        self.fouls = [0, 0]  # fouls called against each side
        self.yellow_cards = [0, 0]  # per side (a second yellow is not sent off: not modelled)
        self.goalie_free_kick = False  # the current free kick follows a goalie's catch (the goalie takes it)
        # per side, the team's own waits by set-play kind (a fitted style's); missing kinds: SET_PLAY_WAIT
        self.set_play_waits: tuple = ({}, {})

    @property
    def half(self) -> int:
        """1 or 2 (normal time)."""
        return 1 if self.cycle <= self.params.half_cycles else 2

    def may_take(self) -> bool:
        """True once the current set play has waited long enough for the taker to kick."""
        kind = self.play_mode.rsplit("_", 1)[0]
        own = self.set_play_waits[self.restart_side] if self.restart_side is not None else {}
        wait = SET_PLAY_WAIT.get(kind, 0) if kind == "foul_charge" else own.get(kind, SET_PLAY_WAIT.get(kind, 0))
        return self.mode_cycles >= wait

    def set_play(self) -> bool:
        """True during a restart where only ``restart_side`` may kick."""
        return self.play_mode not in ("play_on", "time_over", "drop_ball")

    def judge(self, pos: np.ndarray, vel: np.ndarray) -> str | None:
        """Check goals and out of bounds; return an event name or None. May move objects."""
        p = self.params
        hx, hy = p.pitch_length / 2.0, p.pitch_width / 2.0
        bx, by = pos[0]
        if self.set_play():
            self.mode_cycles += 1
            if self.play_mode.startswith("foul_charge"):
                if self.mode_cycles > AFTER_FOUL_WAIT:  # FoulRef::analyse: the fouled side's free kick
                    fouled = self.restart_side
                    self.restart("free_kick_" + "lr"[fouled], fouled)
                return None
            if self.mode_cycles > _DROP_BALL_TIME:
                self.play_mode = "play_on"
                self.restart_side = None
            return None
        if abs(bx) > hx + p.ball_size:
            side_of_goal = 1 if bx > 0 else 0  # the goal of that side's team
            if abs(by) < p.goal_width / 2.0:
                scorer = 1 - side_of_goal
                self.score[scorer] += 1
                self.goal_events.append((self.cycle, scorer))
                self.restart("kick_off_" + "lr"[side_of_goal], side_of_goal)
                return "goal_" + "lr"[scorer]
            if self.last_touch == side_of_goal:  # the defenders touched last: corner
                kicker = 1 - side_of_goal
                self.restart("corner_kick_" + "lr"[kicker], kicker)
                pos[0] = (np.sign(bx) * (hx - 1.0), np.sign(by) * (hy - 1.0))
            else:
                self.restart("goal_kick_" + "lr"[side_of_goal], side_of_goal)
                pos[0] = (np.sign(bx) * (hx - 5.5), np.sign(by) * 9.16)
            vel[0] = 0.0
            return self.play_mode
        if abs(by) > hy + p.ball_size:
            kicker = 1 - self.last_touch
            self.restart("kick_in_" + "lr"[kicker], kicker)
            pos[0] = (np.clip(bx, -hx, hx), np.sign(by) * hy)
            vel[0] = 0.0
            return self.play_mode
        return None

    def foul_charge(self, side: int, pos: np.ndarray, vel: np.ndarray, where) -> None:
        """A foul by ``side`` (rcssserver ``FoulRef::callFoul``).

        ``foul_charge_<side>`` for 30 cycles, then the other side's free kick; the ball is placed
        where the tackler stood (within the pitch).
        """
        p = self.params
        self.fouls[side] += 1
        self.restart("foul_charge_" + "lr"[side], 1 - side)
        hx, hy = p.pitch_length / 2.0, p.pitch_width / 2.0
        pos[0] = (float(np.clip(where[0], -hx, hx)), float(np.clip(where[1], -hy, hy)))
        vel[0] = 0.0

    def goalie_catch(self, side: int, pos: np.ndarray, vel: np.ndarray, goalie: int, body: float | None = None,
                     reach: float | None = None) -> None:
        """A caught ball becomes a free kick of the goalie's side, the ball held in front of the goalie.

        With the goalie's ``body`` [rad] and ``reach`` [m] (its size + the ball's) the ball is put
        where rcssserver keeps a caught ball (``pos + polar(reach, body)``); without them 0.7 m
        ahead towards the opponent goal.
        """
        self.restart("free_kick_" + "lr"[side], side)
        self.goalie_free_kick = True
        if body is not None and reach is not None:
            pos[0] = pos[goalie] + (reach * np.cos(body), reach * np.sin(body))
        else:
            ahead = 1.0 if side == 0 else -1.0
            pos[0] = pos[goalie] + (ahead * 0.7, 0.0)
        vel[0] = 0.0

    def clear_opponents(self, pos: np.ndarray) -> None:
        """Move players of the non-kicking side at least 9.15 m from the ball (restarts)."""
        if self.restart_side is None or self.play_mode.startswith("kick_off"):
            return
        opp = slice(12, 23) if self.restart_side == 0 else slice(1, 12)
        rel = pos[opp] - pos[0]
        d = np.hypot(rel[:, 0], rel[:, 1])
        near = d < _RESTART_CLEAR
        if near.any():
            safe = np.where(d[near] > 1e-6, d[near], 1.0)
            direction = np.where(d[near, None] > 1e-6, rel[near] / safe[:, None], np.array([[1.0, 0.0]]))
            block = pos[opp]
            block[near] = pos[0] + direction * _RESTART_CLEAR
            block[:, 0] = np.clip(block[:, 0], -54.0, 54.0)
            block[:, 1] = np.clip(block[:, 1], -37.0, 37.0)
            pos[opp] = block

    def kicked(self, side: int) -> None:
        """A player of ``side`` kicked: set plays end, last touch recorded."""
        self.last_touch = side
        if self.set_play() and side == self.restart_side:
            self.play_mode = "play_on"
            self.restart_side = None

    def restart(self, mode: str, side: int) -> None:
        """Enter restart play mode ``mode`` (e.g. ``kick_off_l``) awarded to ``side`` (0 left, 1 right)."""
        self.play_mode = mode
        self.restart_side = side
        self.mode_cycles = 0
        self.goalie_free_kick = False
