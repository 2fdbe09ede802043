"""One SS2D match: commands -> physics -> referee -> senses, one 100 ms cycle per ``step``.

No gymnasium/pettingzoo here: the envs drive this core. All randomness flows from one
``np.random.Generator``. Frames: global rcssserver frame (metres, radians internally).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .audio import AudioChannel, ball_velocity_changed
from .command_kernels import body_commands, count_commands
from .commands import (
    CATCH,
    DASH,
    KICK,
    NONE,
    TACKLE,
    TURN,
    catch_probability,
    dash_effect,
    kick_accel,
    kickable,
    tackle_accel,
    tackle_fail_probability,
    turn_amount,
)
from .constants import COUNT_MAX
from .fastmath import clip
from .fastmath import wrap_angle as _wrap
from .field import BALL, N_OBJECTS, Field
from .kernels import AVAILABLE as KERNELS
from .localization import localize_batch
from .params import ServerParams, coerce_config, register_config_type
from .player_types import TYPE_ASSIGNMENTS, PlayerParams, TypeArrays, assign_player_types, generate_player_types
from .referee import Referee
from .see_message import SeeBatch, see_full
from .sense_body import COMMAND_COUNTERS, sense_body
from .sensor import advance_see_counter, deg2rad, half_cone_rad
from .stamina import recover_all, update_stamina
from .teams.decide_kernel import side_frames
from .teams.fitted import mode_group
from .teams.looking import DirCounts
from .teams.randomise import randomise_style
from .teams.scripted import ScriptedTeam, TeamPair, known_style, resolve_style
from .teams.talk import wait_behaviour, wait_requests
from .tracker import Tracker

__all__ = ["MatchConfig", "Match", "DecisionHook", "object_names", "SENSOR_MODES", "sense_and_track"]

SENSOR_MODES = ("quantize", "gaussian")
STYLE_STREAM = 0x57E1  # the style randomisation's stream: default_rng([sensor_seed, STYLE_STREAM])


def object_names() -> list[str]:
    """The 23 object names in order: ball, left_1..left_11, right_1..right_11."""
    return ["ball"] + [f"left_{i}" for i in range(1, 12)] + [f"right_{i}" for i in range(1, 12)]


@register_config_type
@dataclass(frozen=True, kw_only=True)
class MatchConfig:
    """Match settings. Accepts nested Mappings (spec JSON round trips)."""

    params: ServerParams = field(default_factory=ServerParams)
    left_team: str = "possession"  # scripted style of the left team, or style:PATH (a style fitted by ss2d style fit)
    right_team: str = "pressing"  # scripted style of the right team, or style:PATH
    team_names: tuple = ("TeamA", "TeamB")
    sensor_mode: str = "quantize"  # "quantize" (default focus or focus point) or "gaussian"
    landmarks: bool = False  # also sense flags/goals/lines (for self-localisation studies)
    self_localization: bool = False  # observers localise from flags (needs landmarks) instead of exact pose
    max_cycles: int | None = None  # stop early (None: params.game_cycles = 6000)
    player_types: str = "helios"  # who gets which heterogeneous type: "helios", "random" or "default" (all 0)
    communication: bool = True  # teammates say and hear (helios-base's messages, rcssserver 19's hear rules)
    # style randomisation for training data (teams.randomise): per game and side, the field players'
    # roles shuffled across unums 2..11, and one N(0, sigma^2) offset [m] per field player and axis
    permute_roles: bool = False
    formation_jitter: float = 0.0  # [m] sigma of the per-player formation offset (0: none)

    def __post_init__(self) -> None:
        if isinstance(self.params, dict):
            object.__setattr__(self, "params", ServerParams.from_mapping(self.params))
        for name in ("left_team", "right_team"):
            try:
                known = known_style(getattr(self, name))
            except ValueError as exc:
                raise ValueError(f"MatchConfig.{name}: {exc}") from None
            if not known:
                raise ValueError(f"MatchConfig.{name}: unknown style {getattr(self, name)!r}; known "
                                 "possession, pressing, counter or style:PATH")
        if self.sensor_mode not in SENSOR_MODES:
            raise ValueError(f"MatchConfig.sensor_mode must be one of {SENSOR_MODES}, got {self.sensor_mode!r}")
        if len(self.team_names) != 2 or not all(isinstance(t, str) and t for t in self.team_names):
            raise ValueError("MatchConfig.team_names must be two non-empty strings")
        if self.self_localization and not self.landmarks:
            raise ValueError("MatchConfig.self_localization needs landmarks=True (flags to localise from)")
        if self.player_types not in TYPE_ASSIGNMENTS:
            raise ValueError(f"MatchConfig.player_types must be one of {TYPE_ASSIGNMENTS}, got {self.player_types!r}")
        if not isinstance(self.permute_roles, bool):
            raise ValueError(f"MatchConfig.permute_roles must be true or false, got {self.permute_roles!r}")
        j = self.formation_jitter
        if isinstance(j, bool) or not isinstance(j, (int, float)) or not np.isfinite(j) or j < 0:
            raise ValueError(f"MatchConfig.formation_jitter must be a finite number >= 0 [m], got {j!r}")
        object.__setattr__(self, "formation_jitter", float(j))
        if self.max_cycles is not None and (not isinstance(self.max_cycles, int) or self.max_cycles < 1):
            raise ValueError(f"MatchConfig.max_cycles must be a positive int or None, got {self.max_cycles!r}")

    @classmethod
    def coerce(cls, config=None, **overrides) -> MatchConfig:
        """From a MatchConfig, a Mapping or None, plus keyword overrides."""
        return coerce_config(cls, config, **overrides)


class DecisionHook:
    """How some players decide, plugged into :class:`Match` (``decision_hook=``).

    Without a hook every scripted player decides on the true state. A hook (for example
    ``ss2d_env.envs.belief_team.BeliefPlay``: players decide on their own world model) is told
    of each new game (:meth:`reset`) and of each cycle's senses (:meth:`after_sense`), may give
    the ball distances the scripted looking uses (:meth:`ball_distance`) and may overwrite the
    team commands (:meth:`decide`). The core knows nothing of estimators: the hook brings them.
    """

    def reset(self, match: Match) -> None:
        """A new game starts (the field is at kick-off, before the first senses)."""

    def after_sense(self, match: Match) -> None:
        """This cycle's sees have reached the trackers."""

    def ball_distance(self, match: Match) -> np.ndarray | None:
        """(22,) ball distances [m] the scripted looking of players 1..22 follows (None: the true ones)."""
        return None

    def decide(self, match: Match, decide_fn, sign: np.ndarray, body: np.ndarray, kind: np.ndarray,
               power: np.ndarray, direction: np.ndarray) -> None:
        """Overwrite commands ``kind``/``power``/``direction`` (2, 11) in place (default: keep them).

        ``decide_fn(ball, ball_vel, mates, mates_vel, body, opp)`` is the scripted team logic on
        side-frame inputs with a leading side axis (2, ...); ``sign`` (2, 1, 1) mirrors the
        global frame into each side's frame; ``body`` (2, 11) [rad] is in the side frames.
        """


class Match:
    """A running match. Call :meth:`reset` then :meth:`step` once per cycle."""

    def __init__(self, config: MatchConfig | dict | None = None, *, seed: int | None = None,
                 decision_hook: DecisionHook | None = None) -> None:
        self.config = MatchConfig.coerce(config)
        self.params = self.config.params
        self.hook = decision_hook
        self.reset(seed)

    # ------------------------------------------------------------------ lifecycle
    def reset(self, seed: int | None = None, rng: np.random.Generator | None = None) -> None:
        """A fresh field (new pymunk space), kick-off positions, first senses at cycle 0."""
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        # the sensor draws (omissions, gaussian noise) from a stream of their own, seeded from the
        # match stream: a recorded game's sightings can be replayed from its true states alone
        self.sensor_seed = int(self.rng.integers(2**63))
        self.sensor_rng = np.random.default_rng(self.sensor_seed)
        p = self.params
        # the 18 heterogeneous types (rcssserver's generation rule, drawn from a stream of their own)
        # and who plays which (the coach's choice, MatchConfig.player_types)
        type_rng = np.random.default_rng(int(self.rng.integers(2**63)))
        self.player_types = generate_player_types(p, PlayerParams(), seed=type_rng)
        self.type_ids = assign_player_types(self.player_types, self.config.player_types, type_rng)
        self.types = TypeArrays.build(self.player_types, self.type_ids)
        self.field = Field(p, self.types)
        self.energy = recover_all(p, self.types.effort_max)
        self.field.stamina = self.energy.stamina
        self.tackle_left = np.zeros(N_OBJECTS, dtype=np.int64)  # cycles of tackle lockout left
        self.catch_ban = np.zeros(N_OBJECTS, dtype=np.int64)  # cycles before a goalie may try to catch again
        self._half_cone = half_cone_rad(np.arange(3), p)  # [rad] half of the view cone per width index
        self._half_cone_deg = np.rad2deg(self._half_cone)
        # the scalars of the compiled body commands (command_kernels.body_commands)
        self._turn_rules = (float(p.minmoment), float(p.maxmoment), float(p.minneckmoment), float(p.maxneckmoment),
                            float(p.minneckang), float(p.maxneckang))
        self._dash_rules = tuple(float(v) for v in (
            p.min_dash_power, p.max_dash_power, p.min_dash_angle, p.max_dash_angle, p.dash_angle_step,
            p.back_dash_rate, p.side_dash_rate, p.slowness_on_top_for_left_team, p.slowness_on_top_for_right_team,
            p.player_accel_max))
        self._foul = None  # (side, tackler position) of a foul called this cycle
        self.referee = Referee(p)
        styles = [resolve_style(self.config.left_team), resolve_style(self.config.right_team)]
        if self.config.permute_roles or self.config.formation_jitter > 0:
            # a stream of its own, from the sensor seed: a game without randomisation draws nothing
            style_rng = np.random.default_rng([self.sensor_seed, STYLE_STREAM])
            styles = [randomise_style(st, style_rng, permute_roles=self.config.permute_roles,
                                      formation_jitter=self.config.formation_jitter) for st in styles]
        self.teams = (ScriptedTeam(styles[0], p), ScriptedTeam(styles[1], p))
        self.pair = TeamPair(self.teams)
        self.pair.set_types(self.types)
        self.referee.set_play_waits = tuple(dict(t.style.set_play_wait) for t in self.teams)
        self.view_width = np.ones(N_OBJECTS, dtype=np.int64)  # normal (index 0 = ball unused)
        # the see counter runs before kick-off: random initial phase per player (SENSOR_NOTES 2.1)
        self.see_counter = self.rng.integers(0, 2, N_OBJECTS)
        self.focus_dist = np.zeros(N_OBJECTS)
        self.focus_dir = np.zeros(N_OBJECTS)
        self.observers = np.arange(1, N_OBJECTS)
        self.tracker = Tracker(p, self.observers)
        self.dir_counts = DirCounts(22)  # each player's direction sectors (where it looked, librcsc dirCount)
        # hearing: its own random stream (the server's pick among several speakers), drawn whether or not
        # communication is on, so that the game itself does not depend on the switch
        self.audio = AudioChannel(p, np.random.default_rng(int(self.rng.integers(2**63))))
        self.wait_requests: np.ndarray | None = None  # (23,) bool: who said a wait request this cycle (None: nobody)
        self._prev_ball_vel = np.zeros(2)
        self.self_estimate = np.full((N_OBJECTS, 2), np.nan)  # localised own positions (option)
        self.saw = np.zeros(N_OBJECTS, dtype=bool)
        self.last_see_cycle = np.full(N_OBJECTS, -COUNT_MAX, dtype=np.int64)  # cycle of each observer's latest see
        self.last_see: SeeBatch | None = None
        self.caught = False
        self.command_counts = np.zeros((N_OBJECTS, len(COMMAND_COUNTERS)), dtype=np.int64)
        self._kick_off(0)
        if self.hook is not None:
            self.hook.reset(self)
        self._sense()

    @property
    def cycle(self) -> int:
        """Current cycle (0 = the initial kick-off state)."""
        return self.referee.cycle

    @property
    def end_cycle(self) -> int:
        """The cycle at which the match ends."""
        return self.config.max_cycles or self.params.game_cycles

    @property
    def done(self) -> bool:
        """True once the last cycle has been played."""
        return self.cycle >= self.end_cycle

    def _kick_off(self, side: int) -> None:
        f = self.field
        for s, team in enumerate(self.teams):
            own = team.kickoff_positions()
            world = own if s == 0 else -own
            f.pos[1 + 11 * s: 12 + 11 * s] = world
            f.body[1 + 11 * s: 12 + 11 * s] = 0.0 if s == 0 else np.pi
        f.vel[:] = 0.0
        f.pos[BALL] = 0.0
        # the kicking side's nearest forward stands next to the ball
        taker = 1 + 11 * side + 9
        f.pos[taker] = (-0.5, 0.0) if side == 0 else (0.5, 0.0)
        self.referee.restart("kick_off_" + "lr"[side], side)
        self.tracker.forget_players()  # librcsc forgets the players before a kick-off (and after a goal)

    # ------------------------------------------------------------------ one cycle
    def step(self, view: np.ndarray | None = None, neck: np.ndarray | None = None,
             focus: np.ndarray | None = None) -> None:
        """Play one cycle.

        Args:
            view: (23,) requested view width per object index (0/1/2; -1 = scripted choice).
            neck: (23,) turn_neck moment [deg] per object index (NaN = scripted choice).
            focus: (23, 2) change_focus (distance [m], direction [deg] relative to head);
                NaN rows keep the current focus.
        """
        if self.done:
            raise RuntimeError("the match is over; call reset()")
        p, f, ref = self.params, self.field, self.referee
        kind = np.zeros(N_OBJECTS, dtype=np.int8)
        power = np.zeros(N_OBJECTS)
        direction = np.zeros(N_OBJECTS)
        req_view = np.full(N_OBJECTS, -1, dtype=np.int64)
        neck_moment = np.zeros(N_OBJECTS)
        set_play = ref.set_play()
        sign = _SIDE_SIGN
        if KERNELS:
            ball, ball_vel, mates, mates_vel, body, opp = side_frames(f.pos, f.vel, f.body)
        else:
            mates = f.pos[1:].reshape(2, 11, 2) * sign
            mates_vel = f.vel[1:].reshape(2, 11, 2) * sign
            body = f.body[1:].reshape(2, 11).copy()
            body[1] = _wrap(body[1] + np.pi)
            ball = f.pos[BALL][None, :] * sign[:, 0]
            ball_vel = f.vel[BALL][None, :] * sign[:, 0]
            opp = f.pos[1:].reshape(2, 11, 2)[::-1] * sign  # the other team, in each side's frame
        restart, taker = None, None
        if set_play and ref.restart_side is not None:
            restart = ref.restart_side
            taker = _set_play_taker(ref, mates[restart], ball[restart])
        group = self._mode_groups()
        k, pw, di = self.pair.decide(ball, ball_vel, mates, mates_vel, body, opp, self.rng,
                                     restart_side=restart, taker=taker,
                                     taker_may_kick=ref.may_take(), group=group)
        ball_dist = None
        if self.hook is not None:
            def decide(b, bv, m, mv, bd, o):
                return self.pair.decide(b, bv, m, mv, bd, o, self.rng, restart_side=restart, taker=taker,
                                        taker_may_kick=ref.may_take(), group=group)

            self.hook.decide(self, decide, sign, body, k, pw, di)
            ball_dist = self.hook.ball_distance(self)
        kind[1:], power[1:], direction[1:] = k.ravel(), pw.ravel(), di.ravel()
        if ball_dist is None:
            ball_dist = np.hypot(*(f.pos[1:] - f.pos[BALL]).T)
        if KERNELS:
            tr = self.tracker
            rv, nm = self.pair.look_compiled(ball_dist, np.rad2deg(f.neck[1:]), kind, power, f.pos, f.vel, f.body,
                                             self.types.inertia_moment[1:], tr.pos, tr.vel, tr.pos_count,
                                             tr.seen_pos_count, self.dir_counts.count, COUNT_MAX)
        else:
            rv, nm = self.pair.view_and_neck(ball_dist, np.rad2deg(f.neck[1:]), self.view_width[1:], self.saw[1:],
                                             look=self._look_inputs(kind, power))
        req_view[1:], neck_moment[1:] = rv, nm
        if view is not None:
            view = np.asarray(view)
            ext = view >= 0
            req_view[ext] = view[ext]
        if neck is not None:
            neck = np.asarray(neck, dtype=np.float64)
            ext = ~np.isnan(neck)
            neck_moment[ext] = neck[ext]
        if focus is not None:
            focus = np.asarray(focus, dtype=np.float64)
            ext = ~np.isnan(focus[:, 0])
            half = half_cone_rad(np.where(req_view >= 0, req_view, self.view_width), p)
            self.focus_dist[ext] = clip(focus[ext, 0], 0.0, p.max_focus_dist)
            self.focus_dir[ext] = clip(deg2rad(focus[ext, 1]), -half[ext], half[ext])
        # change_view acts at once (the cone of the next see), the counter is not reset
        change = req_view >= 0
        cc = self.command_counts
        if KERNELS:
            count_commands(cc, kind, _BODY_CODES, _BODY_COLS, req_view, self.view_width, _CV, neck_moment, _TN)
        else:
            cc[:, _CV] += change & (req_view != self.view_width)
            for code, col in zip(_BODY_CODES, _BODY_COLS):  # dash, turn, kick, catch
                cc[:, col] += kind == code
            cc[:, _TN] += neck_moment != 0.0
        self.view_width[change] = req_view[change]
        self.view_width[BALL] = 1
        half_now = self._half_cone[self.view_width]
        self.focus_dir = clip(self.focus_dir, -half_now, half_now)
        self._execute(kind, power, direction, neck_moment)
        ref.cycle += 1
        if self.caught:
            self.caught = False
        event = ref.judge(f.pos, f.vel)
        if event is not None and event.startswith("goal_"):
            self._kick_off(0 if event == "goal_r" else 1)
        if ref.cycle == p.half_cycles and p.nr_normal_halfs > 1:
            self._kick_off(1)
            self.energy = recover_all(p, self.types.effort_max)  # Player::recoverAll at each half
            f.stamina = self.energy.stamina
        if ref.set_play():
            ref.clear_opponents(f.pos)
        if self.done:
            ref.play_mode = "time_over"
        self._sense()

    def _look_inputs(self, kind: np.ndarray, power: np.ndarray) -> dict:
        """What each player's neck choice needs, from its own world model (``teams.looking.neck_targets``)."""
        f, p, tr = self.field, self.params, self.tracker
        turn = np.where(kind[1:] == TURN, clip(power[1:], p.minmoment, p.maxmoment), 0.0)
        return {"pos": f.pos, "vel": f.vel, "body_rad": f.body, "turn_moment": turn,
                "inertia_moment": self.types.inertia_moment[1:], "tr_pos": tr.pos, "tr_vel": tr.vel,
                "tr_pos_count": tr.pos_count, "tr_seen_count": tr.seen_pos_count,
                "dir_count": self.dir_counts.count, "count_max": COUNT_MAX}

    def _execute(self, kind, power, direction, neck_moment) -> None:
        """Execute one cycle's commands as rcssserver 19 does, then move the field and update stamina."""
        p, f, rng, t, en = self.params, self.field, self.rng, self.types, self.energy
        # right team commands were decided in its mirrored frame: directions are relative to
        # the body, so they need no change; only the body itself is mirrored back.
        if KERNELS:
            kind, accel, f.neck, en.stamina, dball, actors = self._body_commands_compiled(kind, power, direction,
                                                                                        neck_moment)
        else:
            kind, accel, dball, actors = self._body_commands_numpy(kind, power, direction, neck_moment)
        charged = self._charged = np.zeros(N_OBJECTS, dtype=bool)
        for i in actors:
            side = 0 if i < 12 else 1
            if kind[i] == TACKLE:
                self._tackle(i, side, float(power[i]), accel, kind, foul=bool(direction[i] >= 0.5))
                continue
            if charged[i]:
                continue  # charged by a foul tackle earlier this cycle: its command is refused
            if kind[i] == CATCH:
                self._catch(i, side, float(direction[i]), accel)
                continue
            if not kickable(p, dball[i - 1], kickable_margin=t.kickable_margin[i], player_size=t.player_size[i]):
                continue
            # the server sums the kicks of a cycle and clips the ball's acceleration once (Field.step)
            accel[BALL] += kick_accel(p, f.pos[i], f.body[i], f.pos[BALL], f.vel[BALL], power[i], direction[i], rng,
                                      kickable_margin=t.kickable_margin[i], kick_rand=t.kick_rand[i],
                                      kick_power_rate=t.kick_power_rate[i], player_size=t.player_size[i],
                                      clip_accel=False)
            self.referee.kicked(side)
        self.tackle_left = np.maximum(self.tackle_left - 1, 0)
        self.catch_ban = np.maximum(self.catch_ban - 1, 0)  # Player::updateCapacity
        f.step(accel, rng, play_on=self.referee.play_mode == "play_on")
        if self._foul is not None:  # called after the move (the server calls it at once: same cycle)
            self.referee.foul_charge(self._foul[0], f.pos, f.vel, self._foul[1])
            self._foul = None
        update_stamina(p, en, t.stamina_inc_max, t.effort_min, t.effort_max)
        f.stamina = en.stamina

    def _body_commands_compiled(self, kind, power, direction, neck_moment):
        """:meth:`_body_commands_numpy` in one kernel (``command_kernels.body_commands``; same draws)."""
        p, f, t, en = self.params, self.field, self.types, self.energy
        n_turn = int(np.count_nonzero((kind == TURN) & (self.tackle_left <= 0)))
        noise = self.rng.uniform(-p.player_rand, p.player_rand, n_turn)  # turn_amount's draw
        return body_commands(kind, power, direction, neck_moment, self.tackle_left, f.pos, f.vel, f.body, f.neck,
                             noise, t.inertia_moment, en.effort, t.dash_power_rate, en.stamina, t.extra_stamina,
                             _SIDE, self._turn_rules, self._dash_rules)

    def _body_commands_numpy(self, kind, power, direction, neck_moment):
        """The lockout, turns, dashes and turn_necks (reference path): (kind, pushes, distances to the ball, actors).

        Turns change ``field.body`` in place; the neck and the stamina after the dashes are new arrays.
        The actors are the kickers, catchers and tacklers, in object order.
        """
        p, f, rng, t, en = self.params, self.field, self.rng, self.types, self.energy
        kind = np.where(self.tackle_left > 0, NONE, kind)  # the tackle lockout: no body command
        accel = np.zeros((N_OBJECTS, 2))
        speed = np.hypot(f.vel[:, 0], f.vel[:, 1])
        turn = kind == TURN
        if turn.any():
            f.body[turn] = _wrap(f.body[turn] + turn_amount(p, power[turn], speed[turn], rng,
                                                            inertia_moment=t.inertia_moment[turn]))
        dash = kind == DASH
        if dash.any():
            # computed for everyone, kept for the dashers: cheaper than indexing the subsets
            a, cost = dash_effect(p, f.body, power, direction, en.effort, dash_power_rate=t.dash_power_rate,
                                  stamina=en.stamina, extra_stamina=t.extra_stamina, y=f.pos[:, 1], side=_SIDE)
            accel = np.where(dash[:, None], a, 0.0)
            en.stamina = np.where(dash, np.maximum(0.0, en.stamina - cost), en.stamina)
        neck_deg = np.rad2deg(f.neck) + clip(neck_moment, p.minneckmoment, p.maxneckmoment)
        f.neck = np.deg2rad(clip(neck_deg, p.minneckang, p.maxneckang))
        f.neck[BALL] = 0.0
        dball = np.hypot(*(f.pos[1:] - f.pos[BALL]).T)
        actors = np.nonzero((kind == KICK) | (kind == CATCH) | (kind == TACKLE))[0]
        return kind, accel, dball, actors

    def _catch(self, i: int, side: int, dir_deg: float, accel: np.ndarray) -> None:
        """Goalie ``i``'s catch toward ``dir_deg`` (rcssserver 19 ``Player::goalieCatch``).

        Only a goalie (unum 1), in play_on, not within ``catch_ban_cycle`` cycles of its last catch
        (the ban starts with every try); the chance is :func:`~.commands.catch_probability` (the
        type's stretched area). Caught: the goalie steps to the ball (to ``ball_size +
        player_size`` from it), faces it, stops, and the referee gives its side the free kick with
        the ball in front of it. Missed inside the area: the ball is punched (its velocity mirrored
        along the catch direction).
        """
        p, f = self.params, self.field
        if i not in (1, 12) or self.catch_ban[i] > 0 or self.referee.play_mode != "play_on":
            return
        self.catch_ban[i] = p.catch_ban_cycle
        prob = catch_probability(p, f.pos[i], f.body[i], dir_deg, f.pos[BALL],
                                 self.types.catchable_area_l_stretch[i])
        if prob <= 0.0:
            return  # outside the catchable area: a catch fault, nothing happens
        if self.rng.random() < prob:
            rel = f.pos[BALL] - f.pos[i]
            d = float(np.hypot(*rel))
            if d > 0.0:
                f.pos[i] = f.pos[i] + rel * (d - p.ball_size - self.types.player_size[i]) / d
                f.body[i] = float(np.arctan2(rel[1], rel[0]))
            f.vel[i] = 0.0
            self.referee.goalie_catch(side, f.pos, f.vel, i, body=float(f.body[i]),
                                      reach=float(p.ball_size + self.types.player_size[i]))
            self.caught = True
            return
        ang = f.body[i] + np.deg2rad(float(np.clip(dir_deg, p.min_catch_angle, p.max_catch_angle)))
        u = np.array([np.cos(ang), np.sin(ang)])
        v = f.vel[BALL]
        accel[BALL] += -2.0 * float(v @ u) * u  # the velocity's component along the catch direction reversed

    def _tackle(self, i: int, side: int, angle_deg: float, accel: np.ndarray, kind: np.ndarray, *,
                foul: bool = False) -> None:
        """Player ``i``'s tackle: the lockout, the success draw, the ball's push and the foul check.

        rcssserver ``Player::tackle`` and ``Referee::checkFoul``. With the foul flag (``foul``)
        against an opponent that can kick the ball (an *intentional* foul, as helios-base plays):
        the foul exponent, no lockout after a success, every such opponent is charged
        (``foul_cycles`` without body commands; its command later this cycle is refused) and the
        referee calls the foul with the tackler's type's ``foul_detect_probability`` (a yellow card
        too when the opponent dashed through the line to the ball, see :meth:`_is_foul`). Without
        the flag the tackle is a foul only in that geometry (:meth:`_is_foul`, the same detection
        draw). ``red_card_probability`` is 0 in v19: no red cards.
        """
        p, f, t = self.params, self.field, self.types
        self.tackle_left[i] = p.tackle_cycles  # decremented at the end of each cycle: 9 locked cycles follow
        opp = np.arange(12, 23) if side == 0 else np.arange(1, 12)
        d = np.hypot(*(f.pos[opp] - f.pos[BALL]).T)
        holders = opp[d <= t.player_size[opp] + p.ball_size + t.kickable_margin[opp]]
        intentional = foul and len(holders) > 0
        prob = tackle_fail_probability(p, f.pos[i], f.body[i], f.pos[BALL], foul=intentional)
        if prob >= 1.0 or self.rng.random() >= 1.0 - prob:
            return
        if self.referee.play_mode in _NO_TACKLE_PUSH:  # the server: a success, but no push in these modes
            return
        accel[BALL] += tackle_accel(p, f.pos[i], f.body[i], f.pos[BALL], f.vel[BALL], angle_deg, prob, self.rng,
                                    kick_rand=t.kick_rand[i])
        self.referee.kicked(side)
        if intentional:
            self.tackle_left[i] = 0
            self.tackle_left[holders] = np.maximum(self.tackle_left[holders], p.foul_cycles)
            self._charged[holders] = True
            accel[holders] = 0.0  # a charged holder's dash of this cycle does not act either
        if self.referee.play_mode != "play_on":
            return
        if intentional:
            if self.rng.random() < t.foul_detect_probability[i]:
                self._foul = (side, f.pos[i].copy())
                if self._is_foul(i, side, kind, detect=False):
                    self.referee.yellow_cards[side] += 1
        elif self._is_foul(i, side, kind):
            self._foul = (side, f.pos[i].copy())

    def _is_foul(self, i: int, side: int, kind: np.ndarray, *, detect: bool = True) -> bool:
        """The server's ``Referee::checkFoul`` geometry for tackler ``i`` (the foul is called or a card given).

        An opponent that can kick the ball and dashed this cycle stands between the tackler and
        the ball (not farther than the ball, within the two players' sizes of the line to it), its
        body within 90 deg of that line; ``detect``: then drawn with the tackler's
        ``foul_detect_probability`` (accidental fouls).
        """
        f, t = self.field, self.types
        rel_ball = f.pos[BALL] - f.pos[i]
        ball_dist2 = float(rel_ball @ rel_ball)
        ang = float(np.arctan2(rel_ball[1], rel_ball[0]))
        c, s = np.cos(-ang), np.sin(-ang)
        for j in (range(12, 23) if side == 0 else range(1, 12)):
            d = f.pos[BALL] - f.pos[j]
            if float(d @ d) > (t.player_size[j] + self.params.ball_size + t.kickable_margin[j]) ** 2:
                continue  # cannot kick the ball
            if kind[j] != DASH:
                continue  # did not dash
            rel = f.pos[j] - f.pos[i]
            if float(rel @ rel) > ball_dist2:
                continue  # farther than the ball
            x, y = rel[0] * c - rel[1] * s, rel[0] * s + rel[1] * c
            if x < 0.0 or abs(y) > t.player_size[j] + t.player_size[i]:
                continue  # behind the tackler or off the line to the ball
            if abs(_wrap(f.body[j] - ang)) > np.pi / 2.0:
                continue  # facing away from the ball's side
            if not detect or self.rng.random() < t.foul_detect_probability[i]:
                return True
        return False

    def _sense(self) -> None:
        """Counters, then a see for every observer whose counter reaches its period."""
        f = self.field
        due = advance_see_counter(self.see_counter, self.view_width)
        due[BALL] = False
        self.saw = due
        self.last_see_cycle[due] = self.referee.cycle
        self.last_see, est, ok = sense_and_track(
            self.params, self.sensor_rng, self.tracker, due, f.pos, f.vel, f.body, f.neck, self.view_width,
            self.focus_dist, self.focus_dir, gaussian=self.config.sensor_mode == "gaussian",
            landmarks=self.config.landmarks, self_localization=self.config.self_localization)
        if ok is not None:
            self.self_estimate[ok] = est[ok]
        self.dir_counts.update(np.rad2deg(f.body[1:] + f.neck[1:]), self._half_cone_deg[self.view_width[1:]], due[1:])
        changed = ball_velocity_changed(self._prev_ball_vel, f.vel[BALL], self.params.ball_decay)
        self._prev_ball_vel = f.vel[BALL].copy()
        if self.config.communication:
            # after the sees, as librcsc applies hearing: last cycle's says heard, this cycle's said
            self.wait_requests = self._wait_flags()
            self.audio.step(self.tracker, self.referee.cycle, self.referee.play_mode == "play_on", f.pos, f.vel,
                            f.body, self.energy.stamina, changed, wait=self.wait_requests,
                            recovery=self.energy.recovery)
        if self.hook is not None:
            self.hook.after_sense(self)

    def _mode_groups(self) -> np.ndarray | None:
        """(2,) each side's play-mode group (``teams.fitted.mode_group``) when a fitted style plays, else None."""
        if not self.pair.use_fitted.any():
            return None
        mode = self.referee.play_mode
        return np.array([mode_group(mode, 0), mode_group(mode, 1)], dtype=np.int64)

    def _wait_flags(self) -> np.ndarray | None:
        """helios-base's wait requests (23,) bool of the kicking team in its own set play, else None.

        The scripted team's formation targets (``TeamPair.targets``, its frame) are its players'
        set-play spots; the taker (as :meth:`step` chooses it) and the goalie do not ask to wait
        (``teams.talk.wait_requests``). Computed only in set plays: play_on costs one test.
        """
        ref = self.referee
        side = ref.restart_side
        if side is None or not ref.set_play():
            return None
        f = self.field
        behaviour = wait_behaviour(ref.play_mode, f.pos[BALL] * (1.0 - 2.0 * side))
        if behaviour is None:
            return None
        sign = _SIDE_SIGN
        ball = f.pos[BALL][None, :] * sign[:, 0]
        mates = f.pos[1:].reshape(2, 11, 2) * sign
        target = self.pair.targets(ball, mates[::-1], f.vel[BALL][None, :] * sign[:, 0], self._mode_groups())[side]
        movers = np.ones(11, dtype=bool)
        movers[[0, _set_play_taker(ref, mates[side], ball[side])]] = False
        rows = slice(1 + 11 * side, 12 + 11 * side)
        flags = np.zeros(N_OBJECTS, dtype=bool)
        flags[rows] = wait_requests(behaviour, mates[side], f.vel[rows] * sign[side], self.types.player_decay[rows],
                                    target, ball[side], self.energy.stamina[rows], self.energy.capacity[rows],
                                    self.params.stamina_max, movers)
        return flags

    # ------------------------------------------------------------------ views
    def sense_body(self, index: int) -> dict:
        """The sense_body values of player ``index`` (1..22) at the current cycle."""
        f = self.field
        counters = dict(zip(COMMAND_COUNTERS, self.command_counts[index].tolist()))
        return sense_body(f.vel[index], float(f.body[index]), float(f.neck[index]), int(self.view_width[index]),
                          float(self.energy.stamina[index]), effort=float(self.energy.effort[index]),
                          capacity=float(self.energy.capacity[index]), counters=counters,
                          focus_dist=float(self.focus_dist[index]),
                          focus_dir=float(self.focus_dir[index]),
                          collision="player" if f.collided[index] else "none")

    def true_state(self) -> dict:
        """Copies of the true state (global frame): pos, vel [m, m/cycle], body, neck [rad].

        Also ``view_width``, ``play_mode``, ``score``, ``stamina`` and ``effort`` (23,), and
        ``player_type_ids`` (23,: -1 for the ball) of the heterogeneous types in play.
        """
        f = self.field
        return {"cycle": self.cycle, "pos": f.pos.copy(), "vel": f.vel.copy(), "body": f.body.copy(),
                "neck": f.neck.copy(), "view_width": self.view_width.copy(),
                "play_mode": self.referee.play_mode, "score": tuple(self.referee.score),
                "stamina": self.energy.stamina.copy(), "effort": self.energy.effort.copy(),
                "player_type_ids": self.types.ids.copy()}


def sense_and_track(params: ServerParams, sensor_rng: np.random.Generator, tracker: Tracker, due: np.ndarray,
                    pos, vel, body, neck, view_width, focus_dist, focus_dir, *, gaussian: bool = False,
                    landmarks: bool = False, self_localization: bool = False):
    """One cycle of senses: counters tick, the ``due`` observers see, their trackers update.

    Shared by :class:`Match` and the replay of recorded episodes (``ss2d_env.io.episodes``), so
    that a replay with the same sensor stream reproduces the observations bit for bit.
    Returns (SeeBatch or None, localised positions (23, 2) or None, localised mask or None).
    """
    tracker.tick()
    tracker.set_self(pos, vel, body)
    obs = np.nonzero(due)[0]
    if len(obs) == 0:
        return None, None, None
    batch = see_full(params, sensor_rng, observer_index=obs, pos=pos, vel=vel, body=body, neck=neck,
                     view_width=view_width[obs], focus_dist=focus_dist[obs], focus_dir=focus_dir[obs],
                     gaussian=gaussian, with_landmarks=landmarks)
    self_pos, face = pos[obs], body[obs] + neck[obs]
    est_all = ok_all = None
    if self_localization:
        est, est_face, ok = localize_batch(batch)
        self_pos = np.where(ok[:, None], est, self_pos)  # no line/flag in view: keep the true pose
        face = np.where(ok, est_face, face)
        est_all = np.full((N_OBJECTS, 2), np.nan)
        ok_all = np.zeros(N_OBJECTS, dtype=bool)
        est_all[obs], ok_all[obs] = est, ok
    tracker.update(batch, self_pos, vel[obs], face)
    return batch, est_all, ok_all


def _set_play_taker(ref: Referee, mates: np.ndarray, ball: np.ndarray) -> int:
    """The kicking team's set-play taker (0..10): the goalie after its catch, else the field player nearest the ball.

    ``mates`` (11, 2) and ``ball`` (2,) [m] in the kicking team's frame.
    """
    if ref.play_mode.startswith("free_kick") and ref.goalie_free_kick:
        return 0
    return int(np.argmin(np.hypot(*(mates[1:] - ball).T))) + 1


_KICK, _DASH, _TURN, _TN, _CATCH, _CV = (COMMAND_COUNTERS.index(n) for n in
                                         ("kick", "dash", "turn", "turn_neck", "catch", "change_view"))
_BODY_COLS = np.array([_DASH, _TURN, _KICK, _CATCH])  # command_counts columns counted from the body command
_BODY_CODES = np.array([DASH, TURN, KICK, CATCH], dtype=np.int8)
_SIDE_SIGN = np.array([[[1.0]], [[-1.0]]])  # own frame of each side: the right team is mirrored
_NO_TACKLE_PUSH = frozenset({"before_kick_off", "time_over", "other"})  # of PLAY_MODES (Player::tackle)
_SIDE = np.r_[0, np.zeros(11, dtype=np.int64), np.ones(11, dtype=np.int64)]  # each object's side (ball: 0)

