"""Cheap scripted teams: formation positioning, nearest player chases, dribble/pass/shoot.

Everything is computed in the team's own frame (it attacks +x: the right team's world is
mirrored, as Google Research Football rotates observations), vectorised over the 11 players.
Three styles ship: ``possession`` (4-3-3, compact, pass-first), ``pressing`` (4-4-2, two
chasers, high line, dribble and shoot early) and ``counter`` (5-3-2 deep block; the benchmark's
opponent style unseen in training). The view/neck behaviour scans like HELIOS:
width from the ball distance (``View_Tactical``) and a neck sweeping across the body's range.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..commands import CATCH, DASH, KICK, TACKLE, TURN, catch_reach, kick_power_for
from ..fastmath import clip
from ..fastmath import wrap_angle as _wrap
from ..kernels import AVAILABLE
from ..params import ServerParams
from ..sensor import half_cone_rad
from .decide_kernel import decide_core, formation_targets
from .fitted import MODE_GROUPS, PLAY_ON, is_style_name, load_style
from .looking import look_all, neck_targets

_NO_BALL_VEL = np.zeros((2, 2))  # targets without a ball velocity: no shot rule (vx 0)

__all__ = ["TeamStyle", "STYLES", "ScriptedTeam", "TeamView", "TeamPair", "resolve_style", "known_style"]

# home positions (own frame, attacking +x) for kick-off and open play before the ball shift
_F433 = np.array([
    [-50.0, 0.0], [-36.0, -20.0], [-38.0, -7.0], [-38.0, 7.0], [-36.0, 20.0],
    [-18.0, -12.0], [-22.0, 0.0], [-18.0, 12.0], [2.0, -22.0], [6.0, 0.0], [2.0, 22.0],
])
_F442 = np.array([
    [-50.0, 0.0], [-30.0, -22.0], [-32.0, -8.0], [-32.0, 8.0], [-30.0, 22.0],
    [-16.0, -24.0], [-18.0, -8.0], [-18.0, 8.0], [-16.0, 24.0], [-3.0, -6.0], [-5.0, 6.0],
])

_F532 = np.array([
    [-50.0, 0.0], [-34.0, -24.0], [-38.0, -10.0], [-39.0, 0.0], [-38.0, 10.0], [-34.0, 24.0],
    [-24.0, -12.0], [-26.0, 0.0], [-24.0, 12.0], [-6.0, -8.0], [-6.0, 8.0],
])


@dataclass(frozen=True)
class TeamStyle:
    """Parameters of a scripted style (metres, degrees, powers in rcssserver units)."""

    name: str
    formation: tuple
    ball_follow_x: float = 0.55  # how far the block shifts with the ball along x
    ball_follow_y: float = 0.35
    chasers: int = 1  # players that go for the ball
    shoot_range: float = 22.0  # [m] shoot when closer to the goal centre
    pass_bias: float = 1.0  # >1 prefers passing, <1 dribbling
    dribble_speed: float = 0.9  # [m/cycle] ball speed when dribbling
    dash_power: float = 100.0
    line_offset: float = 0.0  # [m] defensive line push
    view_narrow_within: float = 15.0  # [m] ball distance below which the view is narrow
    view_wide_beyond: float = 30.0  # [m] ... above which it is wide (normal in between)
    walk_gain: float = 14.0  # dash power per metre to the target (walk near, run far)
    press_from_x: float = -60.0  # [m, own frame] extra chasers only when the ball is beyond this
    # a style fitted from real logs (``teams.fitted``, ``style:PATH``): the formation tables per play-mode
    # group, the kick-off places and the set-play waits; None / empty for the scripted styles
    fitted: object = field(default=None, compare=False, repr=False)
    kickoff: tuple = ()  # (11, 2) kick-off places [m, own frame]; empty: from the formation
    set_play_wait: tuple = ()  # ((kind, cycles), ...) the team's own set plays; empty: the referee's defaults


STYLES = {
    "possession": TeamStyle("possession", tuple(map(tuple, _F433)), 0.6, 0.35, 1, 26.0, 1.2, 0.8),
    "pressing": TeamStyle("pressing", tuple(map(tuple, _F442)), 0.65, 0.45, 2, 28.0, 0.6, 1.1,
                          line_offset=6.0, walk_gain=16.0, press_from_x=0.0),
    # a deep 5-3-2 block that breaks with long passes: the held-out opponent of the benchmark;
    # view thresholds re-calibrated against STATS.md's narrow/normal/wide shares (docs/game_stats.md)
    "counter": TeamStyle("counter", tuple(map(tuple, _F532)), 0.45, 0.30, 1, 25.0, 0.9, 1.0,
                         line_offset=-4.0, walk_gain=15.0, view_narrow_within=16.5, view_wide_beyond=32.0),
}


def resolve_style(name: str) -> TeamStyle:
    """The :class:`TeamStyle` of a scripted style name or of ``style:PATH`` (a fitted style file)."""
    if is_style_name(name):
        f = load_style(name)
        home = f.fitted.targets(PLAY_ON, (0.0, 0.0))
        return replace(STYLES[f.base], name=name, formation=tuple(map(tuple, home)), fitted=f.fitted,
                       set_play_wait=f.set_play_wait, kickoff=f.kickoff, **f.overrides)
    if name not in STYLES:
        raise ValueError(f"unknown team style {name!r}; known: {sorted(STYLES)} or style:PATH (a fitted style)")
    return STYLES[name]


def known_style(name) -> bool:
    """True for a scripted style name or a ``style:PATH`` whose file loads (else the load's ValueError is raised)."""
    if is_style_name(name):
        resolve_style(name)
        return True
    return name in STYLES


@dataclass
class TeamView:
    """What a team decides from (own frame, attacking +x): positions, velocities, bodies."""

    ball_pos: np.ndarray  # (2,)
    ball_vel: np.ndarray  # (2,)
    mates_pos: np.ndarray  # (11, 2)
    mates_vel: np.ndarray
    mates_body: np.ndarray  # (11,) [rad]
    opp_pos: np.ndarray  # (11, 2)


class ScriptedTeam:
    """A scripted team of one :class:`TeamStyle`. ``decide`` fills the team's 11 commands."""

    def __init__(self, style: str | TeamStyle, params: ServerParams) -> None:
        if isinstance(style, str):
            style = resolve_style(style)
        self.style = style
        self.params = params
        self.home = np.asarray(style.formation, dtype=np.float64)
        # the players' type constants (unum 1..11 -> index 0..10); type 0 until set_types
        self.kickable_margin = np.full(11, params.kickable_margin)
        self.kick_power_rate = np.full(11, params.kick_power_rate)
        self.player_size = np.full(11, params.player_size)

    def set_types(self, kickable_margin, kick_power_rate, player_size) -> None:
        """The 11 players' kickable margins [m], kick power rates and sizes [m] (their types)."""
        self.kickable_margin = np.asarray(kickable_margin, dtype=np.float64)
        self.kick_power_rate = np.asarray(kick_power_rate, dtype=np.float64)
        self.player_size = np.asarray(player_size, dtype=np.float64)

    def kickoff_positions(self) -> np.ndarray:
        """(11, 2) kick-off positions, own frame, all in the own half."""
        if self.style.kickoff:
            return np.minimum(np.array(self.style.kickoff, dtype=np.float64), [-1.0, np.inf])
        pos = self.home.copy()
        pos[:, 0] = np.minimum(pos[:, 0] * 0.9, -1.0)
        return pos

    def kick_command(self, i: int, v: TeamView, rng: np.random.Generator) -> tuple[float, float]:
        """(power, direction [rad, relative to body]) of player ``i``'s kick: shoot, pass or dribble."""
        p, s = self.params, self.style
        me = v.mates_pos[i]
        goal = np.array([52.5, 0.0])
        to_goal = goal - me
        dgoal = float(np.hypot(*to_goal))
        opp_d = np.hypot(*(v.opp_pos - me).T)
        pressed = float(opp_d.min()) < 4.0
        if dgoal < s.shoot_range:
            aim = np.array([52.5, rng.choice([-5.5, 5.5])])
            return self._kick_to(i, v, aim, p.ball_speed_max)
        # pass candidates: teammates ahead or open
        best, best_score = None, -np.inf
        for j in range(1, 11):
            if j == i:
                continue
            tgt = v.mates_pos[j]
            rel = tgt - me
            dist = float(np.hypot(*rel))
            if dist < 5.0 or dist > 35.0:
                continue
            # opponents close to the pass line
            t = clip(((v.opp_pos - me) @ rel) / (dist * dist), 0.0, 1.0)
            closest = np.hypot(*(v.opp_pos - (me + t[:, None] * rel)).T).min()
            gain = tgt[0] - me[0]
            score = gain * (0.6 if gain > 0 else 1.5) + min(closest, 8.0) * s.pass_bias - dist * 0.05
            if closest < 2.5:
                score -= 20.0
            if score > best_score:
                best, best_score = j, score
        if best is not None and (pressed or best_score > 4.0 / s.pass_bias):
            tgt = v.mates_pos[best] + v.mates_vel[best] * 5.0
            dist = float(np.hypot(*(tgt - me)))
            speed = min(p.ball_speed_max, 1.2 + 0.065 * dist)
            return self._kick_to(i, v, tgt, speed)
        # dribble towards the goal, away from the nearest opponent
        away = me - v.opp_pos[int(np.argmin(opp_d))]
        direc = to_goal / max(dgoal, 1e-6) + 0.4 * away / max(float(np.hypot(*away)), 1e-6)
        return self._kick_to(i, v, me + direc * 5.0, s.dribble_speed)

    def _kick_to(self, i: int, v: TeamView, target: np.ndarray, speed: float) -> tuple[float, float]:
        rel = target - v.ball_pos
        vel = rel / max(float(np.hypot(*rel)), 1e-6) * speed
        return kick_power_for(self.params, v.mates_pos[i], v.mates_body[i], v.ball_pos, v.ball_vel, vel,
                              kickable_margin=self.kickable_margin[i], kick_power_rate=self.kick_power_rate[i],
                              player_size=self.player_size[i])



class TeamPair:
    """Both scripted teams decided together, vectorised over (2 sides, 11 players).

    Inputs are in each team's own frame (attacking +x); arrays have a leading side axis.
    """

    def __init__(self, teams: tuple[ScriptedTeam, ScriptedTeam]) -> None:
        self.teams = teams
        self.params = teams[0].params
        st = [t.style for t in teams]
        self.home = np.stack([t.home for t in teams])  # (2, 11, 2)
        self.follow_x = np.array([x.ball_follow_x for x in st])[:, None]
        self.follow_y = np.array([x.ball_follow_y for x in st])[:, None]
        self.line_offset = np.array([x.line_offset for x in st])[:, None]
        self.n_chasers = np.array([x.chasers for x in st])[:, None]
        self.press_from_x = np.array([x.press_from_x for x in st])
        self.dash_power = np.array([x.dash_power for x in st])[:, None]
        self.walk_gain = np.array([x.walk_gain for x in st])[:, None]
        self.view_near = np.repeat([x.view_narrow_within for x in st], 11)
        self.view_far = np.repeat([x.view_wide_beyond for x in st], 11)
        self._scan_sign = np.ones(22)
        self._not_goalie = np.arange(11)[None, :] != 0
        # the same per-side parameters, flat, for the compiled kernel
        self._follow_x = self.follow_x[:, 0].copy()
        self._follow_y = self.follow_y[:, 0].copy()
        self._line_offset = self.line_offset[:, 0].copy()
        self._n_chasers = self.n_chasers[:, 0].astype(np.int64)
        self._dash_power = self.dash_power[:, 0].astype(np.float64)
        self._walk_gain = self.walk_gain[:, 0].astype(np.float64)
        self.press_from_x = self.press_from_x.astype(np.float64)
        self._fitted_tables(teams)
        self._catch_reach = catch_reach(teams[0].params)
        self._half_deg = np.rad2deg(half_cone_rad(np.arange(3), teams[0].params))  # half cone per width [deg]
        self.idle_turn_tol = 30.0  # [deg] an idle player turns to the ball when it is further off its body
        p = self.params
        self.kickable_area = np.full((2, 11), p.player_size + p.ball_size + p.kickable_margin)  # [m]
        self.inertia_moment = np.full((2, 11), p.inertia_moment)

    def _fitted_tables(self, teams) -> None:
        """The fitted styles' formation tables as the compiled kernel takes them (zeros for a scripted side)."""
        fitted = [t.style.fitted for t in teams]
        self.use_fitted = np.array([f is not None for f in fitted])
        nx = max([f.nx for f in fitted if f is not None], default=2)
        ny = max([f.ny for f in fitted if f is not None], default=2)
        table = np.zeros((2, len(MODE_GROUPS), 11, nx, ny, 2))
        geom = np.ones((2, 4))
        sizes = np.full((2, 2), 2, dtype=np.int64)
        for s, f in enumerate(fitted):
            if f is not None:
                table[s, :, :, : f.nx, : f.ny] = f.table
                geom[s] = (f.x0, f.dx, f.y0, f.dy)
                sizes[s] = (f.nx, f.ny)
        self._fitted = (self.use_fitted, np.zeros(2, dtype=np.int64), table, geom, sizes)
        self._fitted_py = fitted

    def _fitted_for(self, group) -> tuple:
        """The kernel's fitted tuple with this cycle's play-mode groups (2,) (None: play_on for both)."""
        use, _, table, geom, sizes = self._fitted
        g = np.zeros(2, dtype=np.int64) if group is None else np.ascontiguousarray(group, dtype=np.int64)
        return use, g, table, geom, sizes

    def set_types(self, types) -> None:
        """Use the players' heterogeneous types (a ``core.player_types.TypeArrays``, object order)."""
        p = self.params
        for side, team in enumerate(self.teams):
            rows = slice(1 + 11 * side, 12 + 11 * side)
            team.set_types(types.kickable_margin[rows], types.kick_power_rate[rows], types.player_size[rows])
        self.kickable_area = np.ascontiguousarray(
            (types.player_size[1:] + p.ball_size + types.kickable_margin[1:]).reshape(2, 11), dtype=np.float64)
        self.inertia_moment = np.ascontiguousarray(types.inertia_moment[1:].reshape(2, 11), dtype=np.float64)

    def targets(self, ball: np.ndarray, opp: np.ndarray, ball_vel: np.ndarray | None = None,
                group=None) -> np.ndarray:
        """Formation targets (2, 11, 2) shifted with the ball (own frames).

        ``group`` (2,): each side's play-mode group (``teams.fitted.MODE_GROUPS``; None: play_on),
        which a fitted style's tables depend on (the scripted styles ignore it).

        Compiled (``decide_kernel.formation_targets``, the rule :meth:`decide`'s kernel uses) unless
        the kernels are off; :meth:`targets_numpy` is the reference (the same values).
        """
        if AVAILABLE:
            f64, c = np.float64, np.ascontiguousarray
            bv = _NO_BALL_VEL if ball_vel is None else c(ball_vel, f64)
            return formation_targets(c(ball, f64), bv, c(opp, f64), self.home, self._follow_x, self._follow_y,
                                     self._line_offset, self._fitted_for(group))
        return self.targets_numpy(ball, opp, ball_vel, group)

    def targets_numpy(self, ball: np.ndarray, opp: np.ndarray, ball_vel: np.ndarray | None = None,
                      group=None) -> np.ndarray:
        """:meth:`targets` in numpy (without ``ball_vel``: no shot rule for the goalie)."""
        t = self.home.copy()
        bx, by = ball[:, 0:1], ball[:, 1:2]
        t[:, 1:, 0] += self.follow_x * (bx + 10.0) + self.line_offset
        t[:, 1:, 1] = t[:, 1:, 1] * 0.85 + self.follow_y * by
        # defenders stay behind the ball, forwards not beyond the second-last opponent + 1 m
        last_opp = np.partition(opp[:, :, 0], -2, axis=1)[:, -2:-1]
        t[:, 1:5, 0] = np.minimum(t[:, 1:5, 0], bx - 5.0)
        t[:, 1:, 0] = np.minimum(t[:, 1:, 0], np.maximum(last_opp + 1.0, bx + 1.0))
        t[:, :, 0] = clip(t[:, :, 0], -50.0, 50.0)
        t[:, :, 1] = clip(t[:, :, 1], -32.0, 32.0)
        # goalie between ball and goal centre; on a shot, to where the ball crosses its line
        t[:, 0, 0] = -50.5 + clip((bx[:, 0] + 40.0) * 0.05, 0.0, 3.0)
        t[:, 0, 1] = clip(by[:, 0] * 0.25, -6.0, 6.0)
        if ball_vel is not None:
            vx = ball_vel[:, 0]
            shot = (vx < -0.5) & (bx[:, 0] < -20.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                cross_y = by[:, 0] + ball_vel[:, 1] * (t[:, 0, 0] - bx[:, 0]) / vx
            t[:, 0, 1] = np.where(shot & (np.abs(cross_y) < 9.0), cross_y, t[:, 0, 1])
        for s, f in enumerate(self._fitted_py):
            if f is None:
                continue
            g = 0 if group is None else int(group[s])
            t[s] = f.targets(g, ball[s])
            t[s, :, 0] = clip(t[s, :, 0], -52.0, 52.0)
            t[s, :, 1] = clip(t[s, :, 1], -33.5, 33.5)
            if ball_vel is not None and ball_vel[s, 0] < -0.5 and ball[s, 0] < -20.0:
                cross_y = ball[s, 1] + ball_vel[s, 1] * (t[s, 0, 0] - ball[s, 0]) / ball_vel[s, 0]
                if abs(cross_y) < 9.0:
                    t[s, 0, 1] = cross_y
        return t

    def decide(self, ball_pos, ball_vel, mates_pos, mates_vel, mates_body, opp_pos,
               rng: np.random.Generator, *, restart_side: int | None = None, taker=None,
               taker_may_kick: bool = True, group=None):
        """Commands (kind, power, direction), each (2, 11), protocol units.

        ``group`` (2,): each side's play-mode group (fitted styles' tables; None: play_on).

        ``restart_side``: the side taking a set play (None in play_on); ``taker``: its player;
        ``taker_may_kick``: False while the set play's waiting time runs. The vectorised part
        runs in one compiled kernel (``teams.decide_kernel``; :meth:`decide_numpy` is its
        reference, and the path when numba is off); the kicks and catches of the players who
        may kick follow in Python.
        """
        if not AVAILABLE:
            return self.decide_numpy(ball_pos, ball_vel, mates_pos, mates_vel, mates_body, opp_pos, rng,
                                     restart_side=restart_side, taker=taker, taker_may_kick=taker_may_kick,
                                     group=group)
        p, f64, c = self.params, np.float64, np.ascontiguousarray
        kind, power, direction, can = decide_core(
            c(ball_pos, f64), c(ball_vel, f64), c(mates_pos, f64), c(mates_vel, f64), c(mates_body, f64),
            c(opp_pos, f64), self.home, self._follow_x, self._follow_y, self._line_offset, self._fitted_for(group),
            self._n_chasers,
            self.press_from_x, self._dash_power, self._walk_gain, self.kickable_area, self.inertia_moment,
            float(self.idle_turn_tol), -1 if restart_side is None else int(restart_side),
            -1 if taker is None else int(taker), bool(taker_may_kick), self._catch_reach,
            p.player_size + p.ball_size + p.kickable_margin, p.tackle_dist, p.tackle_width, p.foul_exponent)
        if can.any():
            self._kicks(kind, power, direction, can, ball_pos, ball_vel, mates_pos, mates_vel, mates_body, opp_pos,
                        rng, restart_side)
        return kind, power, direction

    def _kicks(self, kind, power, direction, can, ball_pos, ball_vel, mates_pos, mates_vel, mates_body, opp_pos,
               rng, restart_side) -> None:
        """The catch or kick of each player in ``can`` (in place; object order, drawing from ``rng``)."""
        for side, i in zip(*np.nonzero(can)):
            view = TeamView(ball_pos[side], ball_vel[side], mates_pos[side], mates_vel[side],
                            mates_body[side], opp_pos[side])
            if i == 0 and restart_side is None and ball_pos[side, 0] < -36.0 and abs(ball_pos[side, 1]) < 20.0:
                rel = ball_pos[side] - mates_pos[side, i]
                kind[side, i], power[side, i] = CATCH, 0.0
                direction[side, i] = np.rad2deg(_wrap(np.arctan2(rel[1], rel[0]) - mates_body[side, i]))
                continue
            kind[side, i] = KICK
            power[side, i], direction[side, i] = self.teams[side].kick_command(int(i), view, rng)

    def decide_numpy(self, ball_pos, ball_vel, mates_pos, mates_vel, mates_body, opp_pos,
                     rng: np.random.Generator, *, restart_side: int | None = None, taker=None,
                     taker_may_kick: bool = True, group=None):
        """:meth:`decide` in numpy (the reference of the compiled kernel)."""
        p = self.params
        kind = np.full((2, 11), DASH, dtype=np.int8)
        target = self.targets_numpy(ball_pos, opp_pos, ball_vel, group)
        rel_ball = ball_pos[:, None, :] - mates_pos
        dball = np.hypot(rel_ball[..., 0], rel_ball[..., 1])
        future = ball_pos + ball_vel * 3.0
        dfut = np.hypot(future[:, None, 0] - mates_pos[..., 0], future[:, None, 1] - mates_pos[..., 1])
        order = np.argsort(np.where(self._not_goalie, dfut, np.inf), axis=1)
        n_chase = np.where(ball_pos[:, 0] > self.press_from_x, self.n_chasers[:, 0], 1)
        chase = np.zeros((2, 11), dtype=bool)
        chase[0, order[0, : n_chase[0]]] = True
        chase[1, order[1, : n_chase[1]]] = True
        # the goalie comes out for balls in its own box
        box = (dball[:, 0] < 12.0) & (ball_pos[:, 0] < -36.0) & (np.abs(ball_pos[:, 1]) < 20.0)
        chase[box] = False
        chase[box, 0] = True
        if restart_side is not None:
            chase[:] = False
            chase[restart_side, taker] = True
            future = np.where(np.arange(2)[:, None] == restart_side, ball_pos, future)
        target = np.where(chase[..., None], future[:, None, :], target)
        rel_t = target - mates_pos
        dist_t = np.hypot(rel_t[..., 0], rel_t[..., 1])
        power = np.minimum(dist_t * self.walk_gain, self.dash_power)  # walk to spots, run when far
        err = np.rad2deg(_wrap(np.arctan2(rel_t[..., 1], rel_t[..., 0]) - mates_body))
        speed = np.hypot(mates_vel[..., 0], mates_vel[..., 1])
        tol = np.where(dist_t < 3.0, 60.0, 20.0)
        turn = (np.abs(err) > tol) & (dist_t > 0.8)
        kind[turn] = TURN
        power = np.where(turn, clip(err * (1.0 + self.inertia_moment * speed), -180.0, 180.0), power)
        power[(dist_t <= 0.8) & ~turn] = 0.0
        # at its spot a player turns to face the ball (helios-base Body_TurnToBall)
        ball_err = np.rad2deg(_wrap(np.arctan2(rel_ball[..., 1], rel_ball[..., 0]) - mates_body))
        idle = (dist_t <= 0.8) & ~turn & ~chase & (np.abs(ball_err) > self.idle_turn_tol)
        kind[idle] = TURN
        power = np.where(idle, clip(ball_err * (1.0 + self.inertia_moment * speed), -180.0, 180.0), power)
        direction = np.zeros((2, 11))
        can = dball <= self.kickable_area
        if restart_side is None:
            self._tackles(kind, power, direction, can, ball_pos, mates_pos, mates_body, opp_pos, dball)
        # the goalie catches within its catchable area (1.2 m x 1 m in front, ~1.3 m reach)
        in_box = (ball_pos[:, 0] < -36.0) & (np.abs(ball_pos[:, 1]) < 20.0)
        can[:, 0] |= in_box & (dball[:, 0] <= catch_reach(p))
        if restart_side is not None:
            can[1 - restart_side] = False
            can[restart_side] = False
            reach = self.kickable_area[restart_side, taker]
            can[restart_side, taker] = taker_may_kick and dball[restart_side, taker] <= reach
        self._kicks(kind, power, direction, can, ball_pos, ball_vel, mates_pos, mates_vel, mates_body, opp_pos,
                    rng, restart_side)
        return kind, power, direction

    def _tackles(self, kind, power, direction, can, ball_pos, mates_pos, mates_body, opp_pos, dball) -> None:
        """Tackle when an opponent can kick the ball, we cannot, and the tackle would succeed 90 % of the time.

        As helios-base, with the foul flag (``(tackle DIR on)``: ``direction`` 1): against a ball
        holder the failure probability is rcssserver's ``(x / tackle_dist)^e + (|y| / tackle_width)^e``
        with the foul exponent ``e`` = 10 (ball in the body frame, ahead only); the tackle aims at
        the opponent goal (power = the angle relative to the body, protocol >= 12). Goalies never
        tackle.
        """
        p = self.params
        opp_ball = np.hypot(*(opp_pos - ball_pos[:, None, :]).transpose(2, 0, 1))  # (2, 11)
        opp_has = (opp_ball <= p.player_size + p.ball_size + p.kickable_margin).any(axis=1)
        if not opp_has.any():
            return
        rel = ball_pos[:, None, :] - mates_pos
        c, s = np.cos(mates_body), np.sin(mates_body)
        x = rel[..., 0] * c + rel[..., 1] * s
        y = -rel[..., 0] * s + rel[..., 1] * c
        with np.errstate(divide="ignore"):
            fail = np.where(x > 0.0, (x / p.tackle_dist) ** p.foul_exponent
                            + (np.abs(y) / p.tackle_width) ** p.foul_exponent, np.inf)
        go = opp_has[:, None] & ~can & (fail < 0.1) & self._not_goalie & (dball < p.tackle_dist + 0.5)
        if not go.any():
            return
        to_goal = np.arctan2(-mates_pos[..., 1], 52.5 - mates_pos[..., 0])
        kind[go] = TACKLE
        power[go] = np.rad2deg(_wrap(to_goal - mates_body))[go]
        direction[go] = 1.0  # the foul flag

    def view_and_neck(self, ball_dist: np.ndarray, neck_deg: np.ndarray, width: np.ndarray,
                      see_now: np.ndarray, look: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
        """HELIOS-like looking for the 22 players: (view width request, turn_neck moment [deg]).

        Width (``View_Tactical``-like): wide beyond ``view_wide_beyond`` from the ball, normal
        beyond ``view_narrow_within``, else narrow. HELIOS's own thresholds are 40/20 m, but with
        its other behaviours it ends at 29/43/28 % narrow/normal/wide (STATS.md); the style
        defaults 15/30 m are calibrated to reproduce those shares on our games.

        Neck: with ``look`` (the keyword arguments of :func:`.looking.neck_targets` but the half
        widths, from each player's world model) helios-base's ``Neck_TurnToBallOrScan(0)``: scan
        for the most valuable players after a see that showed the ball, else keep the ball in
        the next cone while scanning with the rest of it (``teams.looking``). Without ``look`` the
        neck swings to the other side of the body after each see so that successive cones tile
        the body's +-90 deg range.
        """
        req = np.where(ball_dist > self.view_far, 2, np.where(ball_dist > self.view_near, 1, 0)).astype(np.int8)
        if look is not None:
            p = self.params
            # the width requested now is the next see's
            target = neck_targets(half_width_deg=self._half_deg[req], neck_min=p.minneckang, neck_max=p.maxneckang,
                                  **look)
            return req, clip(target - neck_deg, -180.0, 180.0)
        half = self._half_deg[np.asarray(width, dtype=np.int64)]  # [deg]
        amp = clip(90.0 - half * 0.5, 30.0, 75.0)
        self._scan_sign = np.where(see_now, -self._scan_sign, self._scan_sign)
        target = self._scan_sign * amp
        target = np.where(ball_dist < 10.0, target * 0.5, target)  # keep the ball near when close
        return req, clip(target - neck_deg, -180.0, 180.0)

    def look_compiled(self, ball_dist: np.ndarray, neck_deg: np.ndarray, kind: np.ndarray, power: np.ndarray,
                      pos: np.ndarray, vel: np.ndarray, body_rad: np.ndarray, inertia_moment: np.ndarray,
                      tr_pos: np.ndarray, tr_vel: np.ndarray, tr_pos_count: np.ndarray, tr_seen_count: np.ndarray,
                      dir_count: np.ndarray, count_max: int) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`view_and_neck` with ``look`` in one compiled call (``looking.look_all``; numba needed).

        ``kind``/``power`` (23,) are this cycle's body commands (the turn moment the neck choice
        expects, as ``Match._look_inputs`` derives it); the other arrays as :func:`.looking.neck_targets`
        takes them, C-contiguous as the match holds them. The same (requests, moments) as
        :meth:`view_and_neck` (tested).
        """
        p = self.params
        return look_all(ball_dist, self.view_far, self.view_near, self._half_deg, pos, vel, body_rad, kind, power,
                        TURN, p.minmoment, p.maxmoment, inertia_moment, tr_pos, tr_vel, tr_pos_count, tr_seen_count,
                        dir_count, count_max, p.minneckang, p.maxneckang, neck_deg)
