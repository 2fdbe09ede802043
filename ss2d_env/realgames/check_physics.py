"""One-step physics replay of a real game: the rcl's commands on the rcg's states (``ss2d rcg check-physics``).

For every ``play_on`` transition (rcg frame at cycle ``t`` -> the frame at ``t + 1``, both
``play_on``), the true state of frame ``t`` and the commands each player sent in cycle ``t``
(rcl lines stamped ``t,0``) are stepped *without noise* by :func:`one_step` and compared with
the real frame ``t + 1``. rcssserver 19 adds one random vector per object per cycle,
``polar(U(0, rand * |v'|), U(-pi, pi))`` (``player_rand`` 0.1, ``ball_rand`` 0.05; ``v'`` the
velocity after acceleration and speed clipping), so a step is *within noise* when its position
error is at most ``rand * |v'| + 3e-4`` m (the log rounds positions to 1e-4 m; ``v'`` is the
model's). A faithful model puts ~100 % of collision-free steps within noise.

:func:`one_step` runs the core's own functions (``core.commands``: ``turn_amount``,
``dash_accel``/``dash_cost``, ``kick_accel``, ``kickable``, ``tackle_fail_probability``,
``tackle_accel``; ``core.field.Field.step`` with its same-step collisions; ``core.stamina``) on
per-player type constants (a ``core.player_types.TypeArrays``) and each player's effort.
``--model faithful`` (the default) takes what the log tells of the state at ``t``: each player's
heterogeneous type (the rcg's ``player_type`` lines and the show's type field), effort,
recovery and capacity (the show's ``(s stamina effort recovery capacity)``), and whether a tackle
succeeded (the state bits at ``t + 1``: the server's success draw is random); the tackle
lockout is tracked from the tackles it executes. ``--model type0`` is a type-blind model (every
player type 0, effort 1); ``use_log_effort`` / ``use_log_types`` substitute the log's values
into it to measure what each explains.

Frames: the server's global frame (metres, metres/cycle); angles in the log and reports are
degrees, radians inside :func:`one_step` as in ``core``.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.commands import (
    CATCH,
    DASH,
    KICK,
    NONE,
    TACKLE,
    TURN,
    Commands,
    dash_accel,
    dash_cost,
    kick_accel,
    kickable,
    tackle_accel,
    tackle_fail_probability,
    turn_amount,
)
from ..core.fastmath import clip
from ..core.fastmath import wrap_angle as _wrap
from ..core.field import BALL, N_OBJECTS, Field
from ..core.params import ServerParams
from ..core.player_types import TypeArrays, player_type_from_mapping
from ..core.stamina import StaminaState, update_stamina
from ..io.rcg import PLAYER_FIELDS, read_rcg
from ..io.rcl import RclCommand, read_rcl
from .game_dir import rcg_path, rcl_path

__all__ = ["check_physics", "format_check_physics", "one_step", "OneStep", "noise_bound", "kick_noise_bound",
           "tackle_noise_bound", "ZeroNoise", "rcl_path", "MODELS", "TACKLE", "MOVE", "ROUNDING", "frame_types"]

MODELS = ("faithful", "type0")
MOVE = 6  # a body command core.commands has no code for (move is not allowed in play_on)
ROUNDING = 3e-4  # [m] the log's rounding of positions (1e-4 at t and at t + 1) and velocities
_BODY_DEG_TOL = 2e-3  # [deg] the log rounds angles to 1e-3 deg
_STAMINA_TOL = 0.01  # the log prints stamina with 6 significant digits (8000 -> 7999.99)
# rcssserver's PlayerState bits (types.h) in the show's state field
_KICK, _KICK_FAULT, _CATCH, _CATCH_FAULT = 0x2, 0x4, 0x10, 0x20
_BALL_COLLIDE, _PLAYER_COLLIDE, _TACKLE, _TACKLE_FAULT, _POST_COLLIDE = 0x400, 0x800, 0x1000, 0x2000, 0x10000
_COLLIDE = _BALL_COLLIDE | _PLAYER_COLLIDE | _POST_COLLIDE
_BODY = {"dash": DASH, "turn": TURN, "kick": KICK, "tackle": TACKLE, "catch": CATCH, "move": MOVE}
_NARGS = {"dash": (1, 2), "turn": (1, 1), "kick": (2, 2), "tackle": (1, 2), "catch": (1, 1), "move": (2, 2),
          "turn_neck": (1, 1)}
# what a player or coach may send in protocol 18/19 besides the body commands and turn_neck
_OTHER = frozenset({"done", "say", "change_view", "change_focus", "attentionto", "pointto", "sense_body",
                    "score", "ear", "eye", "clang", "init", "reconnect", "bye", "synch_see", "gaussian_see",
                    "compression", "change_player_type", "change_player_types", "look", "team_names",
                    "team_graphic", "check_ball", "long_kick"})
_KIND_NAME = {DASH: "dash", TURN: "turn", KICK: "kick", TACKLE: "tackle", CATCH: "catch", MOVE: "move",
              NONE: "none"}
PLAYER_CATEGORIES = ("dash", "turn", "kick", "tackle", "catch", "move", "none", "collision")
BALL_CATEGORIES = ("free", "kicked", "tackled", "caught", "collision")
_F = {name: i for i, name in enumerate(PLAYER_FIELDS)}
_PARKED = np.stack([200.0 + 10.0 * np.arange(N_OBJECTS), np.full(N_OBJECTS, 200.0)], axis=1)


class ZeroNoise:
    """A stand-in for ``np.random.Generator`` whose draws are all 0: the project's functions without noise.

    0 lies inside every range the core draws from (``U(-rand, rand)`` turn noise, ``U(0, r)``
    kick and movement radii, ``U(-pi, pi)`` angles), so each noise term vanishes.
    """

    def random(self, size=None):
        """Zeros of ``size`` (or 0.0)."""
        return 0.0 if size is None else np.zeros(size)

    def uniform(self, low=0.0, high=1.0, size=None):
        """Zeros of ``size`` (or 0.0)."""
        return 0.0 if size is None else np.zeros(size)


def frame_types(player_types: list, players: np.ndarray, params: ServerParams, where: str = "") -> TypeArrays:
    """The players' types of an rcg frame: its ``type`` column looked up in the header's ``player_type`` dicts.

    Absent players (NaN rows) and a log without ``player_type`` lines get type 0 (the server
    params). ``where`` names the frame in the error for a type id the log does not define.
    """
    present = ~np.isnan(players[:, _F["x"]])
    if not player_types:
        return TypeArrays.default(params)
    ids = np.where(present, np.nan_to_num(players[:, _F["type"]]), 0).astype(np.int64)
    if ids.max(initial=0) >= len(player_types) or ids.min(initial=0) < 0:
        raise ValueError(f"{where}: player type {ids.max()} but the log has {len(player_types)} player_type lines")
    types = [player_type_from_mapping(t, params) for t in player_types]
    return TypeArrays.build(types, ids)


@dataclass
class OneStep:
    """A predicted next state of the 23 objects.

    pos (23, 2) [m], vel (23, 2) [m/cycle] after decay, body (23,) [rad], neck (23,) [rad,
    relative to the body], stamina (23,), ``vprime`` (23, 2) [m/cycle] the velocity after
    acceleration and speed clipping (before noise), ``collided`` (23,) the project's contacts.
    """

    pos: np.ndarray
    vel: np.ndarray
    body: np.ndarray
    neck: np.ndarray
    stamina: np.ndarray
    vprime: np.ndarray
    collided: np.ndarray
    energy: StaminaState | None = None  # stamina, effort, recovery, capacity after the update
    tackle_noise: float = 0.0  # [m/cycle^2] the largest tackle noise on the ball this cycle
    foul_tackles: np.ndarray | None = None  # (22,) successful tackles on a ball holder (no tackle lockout)
    charged: np.ndarray | None = None  # (22,) ball holders charged by them (foul_cycles without commands)


def noise_bound(rand, vprime) -> np.ndarray:
    """The server's largest movement noise ``rand * |v'|`` [m] plus the log's rounding ``ROUNDING``.

    >>> round(float(noise_bound(0.1, np.array([[0.3, 0.4]]))[0]), 6)
    0.0503
    """
    vprime = np.asarray(vprime, dtype=np.float64)
    return np.asarray(rand) * np.hypot(vprime[..., 0], vprime[..., 1]) + ROUNDING


def kick_noise_bound(params: ServerParams, kick_rand, player_pos, body, ball_pos, ball_vel, power, *,
                     kickable_margin=None, player_size=None) -> float:
    """Largest kick noise [m/cycle^2] of one kick: ``kick_rand * power / maxpower * (pos_rate + speed_rate)``.

    ``pos_rate = 0.5 + 0.25 * (dir_diff / pi + gap / kickable_margin)`` (``dir_diff`` [rad] the ball's
    angle from the body, ``gap`` [m] the distance between the surfaces), ``speed_rate = 0.5 + 0.5 *
    |ball_vel| / (ball_speed_max * ball_decay)``; the kicker's type's margin and size (default type 0).
    """
    margin = params.kickable_margin if kickable_margin is None else kickable_margin
    size = params.player_size if player_size is None else player_size
    rel = np.asarray(ball_pos, dtype=np.float64) - np.asarray(player_pos, dtype=np.float64)
    gap = max(0.0, float(np.hypot(*rel)) - size - params.ball_size)
    dir_diff = abs(float(_wrap(np.arctan2(rel[1], rel[0]) - body)))
    pos_rate = 0.5 + 0.25 * (dir_diff / np.pi + gap / margin)
    speed_rate = 0.5 + 0.5 * float(np.hypot(*ball_vel)) / (params.ball_speed_max * params.ball_decay)
    power = float(clip(power, params.minpower, params.maxpower))
    return abs(float(kick_rand) * power / params.maxpower * (pos_rate + speed_rate))


def tackle_noise_bound(params: ServerParams, kick_rand, fail_probability, ball_vel) -> float:
    """Largest tackle noise [m/cycle^2]: ``kick_rand * tackle_rand_factor * (pos_rate + speed_rate)``."""
    pos_rate = 0.5 + 0.5 * (1.0 - fail_probability)
    speed_rate = 0.5 + 0.5 * float(np.hypot(*ball_vel)) / (params.ball_speed_max * params.ball_decay)
    return float(kick_rand) * params.tackle_rand_factor * (pos_rate + speed_rate)


def one_step(params: ServerParams, types: TypeArrays, effort, pos, vel, body, neck, energy: StaminaState,
             commands: Commands, *, tackle_ok=None, foul=None, order=None, field: Field | None = None) -> OneStep:
    """One noise-free cycle of the core's physics from a given state.

    Args:
        params: server parameters; the players' type constants come from ``types``.
        types: per-object type constants (:class:`~ss2d_env.core.player_types.TypeArrays`).
        effort: (23,) effort of each player (the ball's entry is ignored).
        pos, vel: (23, 2) positions [m] and velocities [m/cycle] (object order ball, l1..l11, r1..r11).
        body, neck: (23,) body [rad, global] and neck [rad, relative to the body].
        energy: stamina, effort, recovery and capacity at ``t`` (updated copy returned in ``OneStep``).
        commands: the 22 players' commands (``kind`` DASH/TURN/KICK/CATCH/TACKLE or :data:`MOVE`;
            ``power``, ``direction`` [deg]; ``neck`` moment [deg]).
        tackle_ok: (22,) whether each tackle succeeded (the server draws it); None: when the failure
            probability is below 0.5.
        foul: (22,) tackles sent with the foul flag (``(tackle dir on)``); None: none.
        order: (22,) the order in which the server received the body commands (kicks and tackles act
            at once: a ball holder charged by a foul tackle loses a kick that arrives later); None:
            the object order.
        field: a :class:`Field` to reuse (its state is overwritten); a new one if None.

    The order is the server's: turns (the speed before the step), kicks and tackles on the
    ball's state at ``t`` (pushes summed), dashes (effort, stamina + extra_stamina), the neck,
    the move with same-step collisions (``Field.step``), then the stamina update.
    """
    zero = ZeroNoise()
    f = field if field is not None else Field(params, types)
    f.set_types(types)
    pos, vel = np.asarray(pos, dtype=np.float64), np.asarray(vel, dtype=np.float64)
    body = np.array(body, dtype=np.float64)
    en = energy.copy()
    effort = np.asarray(effort, dtype=np.float64)
    kind = np.zeros(N_OBJECTS, dtype=np.int8)
    kind[1:] = commands.kind
    power, direction = np.zeros(N_OBJECTS), np.zeros(N_OBJECTS)
    power[1:], direction[1:] = commands.power, commands.direction
    neck_moment = np.zeros(N_OBJECTS)
    neck_moment[1:] = commands.neck
    speed = np.hypot(vel[:, 0], vel[:, 1])
    accel = np.zeros((N_OBJECTS, 2))
    body_before = body.copy()
    t = types
    tackle_bound = 0.0
    foul_tackles = np.zeros(22, dtype=bool)  # successful tackles against a ball holder: no lockout
    charged = np.zeros(22, dtype=bool)  # the ball holders they charged (foul_cycles without commands)
    idx = np.nonzero(kind)[0]
    if order is not None:
        idx = idx[np.argsort(np.asarray(order)[idx - 1], kind="stable")]
    refused = np.zeros(N_OBJECTS, dtype=bool)
    for i in idx:
        if charged[i - 1]:
            refused[i] = True  # charged by a foul tackle received earlier this cycle: command refused
            continue
        if kind[i] == TURN:
            body[i] = _wrap(body[i] + turn_amount(params, power[i:i + 1], speed[i:i + 1], zero,
                                                  inertia_moment=t.inertia_moment[i])[0])
        elif kind[i] == KICK:
            if kickable(params, float(np.hypot(*(pos[i] - pos[BALL]))), kickable_margin=t.kickable_margin[i],
                        player_size=t.player_size[i]):
                accel[BALL] += kick_accel(params, pos[i], body_before[i], pos[BALL], vel[BALL], power[i], direction[i],
                                          zero, kickable_margin=t.kickable_margin[i], kick_rand=t.kick_rand[i],
                                          kick_power_rate=t.kick_power_rate[i], player_size=t.player_size[i],
                                          clip_accel=False)
        elif kind[i] == TACKLE:
            is_foul = bool(foul[i - 1]) if foul is not None else False
            holders = np.zeros(22, dtype=bool)
            if is_foul:  # the foul exponent only while an opponent can kick the ball
                opp = slice(12, 23) if i < 12 else slice(1, 12)
                d = np.hypot(*(pos[opp] - pos[BALL]).T)
                kick_ok = d <= t.player_size[opp] + params.ball_size + t.kickable_margin[opp]
                holders[opp.start - 1:opp.stop - 1] = kick_ok
                is_foul = bool(kick_ok.any())
            prob = tackle_fail_probability(params, pos[i], body_before[i], pos[BALL], foul=is_foul)
            ok = (prob < 0.5) if tackle_ok is None else bool(tackle_ok[i - 1])
            if ok and prob < 1.0 and is_foul:
                foul_tackles[i - 1] = True
                charged |= holders
            if ok and prob < 1.0:
                accel[BALL] += tackle_accel(params, pos[i], body_before[i], pos[BALL], vel[BALL], power[i], prob, zero,
                                            kick_rand=t.kick_rand[i])
                tackle_bound += tackle_noise_bound(params, t.kick_rand[i], prob, vel[BALL])
    dash = (kind == DASH) & ~refused
    if dash.any():
        side = np.r_[0, np.zeros(11, dtype=np.int64), np.ones(11, dtype=np.int64)]
        a = dash_accel(params, body_before, power, direction, effort, dash_power_rate=t.dash_power_rate,
                       stamina=en.stamina, extra_stamina=t.extra_stamina, y=pos[:, 1], side=side)
        accel[dash] = a[dash]
        _, cost = dash_cost(params, power, en.stamina, t.extra_stamina)
        en.stamina = np.where(dash, np.maximum(0.0, en.stamina - cost), en.stamina)
    neck_deg = np.rad2deg(neck) + clip(neck_moment, params.minneckmoment, params.maxneckmoment)
    neck = np.deg2rad(clip(neck_deg, params.minneckang, params.maxneckang))
    neck[BALL] = 0.0
    an = np.hypot(accel[:, 0], accel[:, 1])
    clipped = accel * np.minimum(1.0, f.accel_max / np.maximum(an, 1e-300))[:, None]
    vprime = np.where((an > 0)[:, None], vel + clipped, vel)
    sp = np.hypot(vprime[:, 0], vprime[:, 1])
    over = (an > 0) & (sp > f.speed_max)
    vprime[over] *= (f.speed_max[over] / sp[over])[:, None]
    f.pos, f.vel, f.body, f.neck = pos.copy(), vel.copy(), body, neck
    f.step(accel, zero)
    update_stamina(params, en, t.stamina_inc_max, t.effort_min, t.effort_max)
    return OneStep(pos=f.pos.copy(), vel=f.vel.copy(), body=body, neck=neck, stamina=en.stamina, vprime=vprime,
                   collided=f.collided.copy(), energy=en, tackle_noise=tackle_bound, foul_tackles=foul_tackles,
                   charged=charged)


def _numbers(cmd: RclCommand) -> list[float]:
    lo, hi = _NARGS[cmd.name]
    toks = cmd.args.split()
    if cmd.name == "tackle" and len(toks) == 2 and toks[1] in ("on", "off", "true", "false"):
        toks = toks[:1]
    if not lo <= len(toks) <= hi:
        raise ValueError(f"({cmd.name} {cmd.args[:30]}) needs {lo}..{hi} numbers")
    try:
        vals = [float(t) for t in toks]
    except ValueError:
        raise ValueError(f"({cmd.name} {cmd.args[:30]}): not a number") from None
    if not all(math.isfinite(v) for v in vals):
        raise ValueError(f"({cmd.name} {cmd.args[:30]}): not finite")
    return vals


class _Commands:
    """The rcl's commands of play cycles (stamp ``t,0``), per cycle and player, with counts of bad input."""

    def __init__(self, path: Path, teams: tuple) -> None:
        self.path = path
        self.by_cycle: dict[int, dict[int, list[RclCommand]]] = defaultdict(lambda: defaultdict(list))
        self.stats: dict = {}
        self.unknown = 0
        self.unknown_examples: list[str] = []
        self.unknown_team = 0
        self.malformed = 0
        self.malformed_examples: list[str] = []
        self.absent = 0
        self.absent_examples: list[str] = []
        self.second_body = 0
        self.last_foul = np.zeros(22, dtype=bool)
        matched = 0
        for item in read_rcl(path, tolerant=True, stats=self.stats):
            if not isinstance(item, RclCommand) or item.unum == 0:
                continue
            if item.name not in _NARGS and item.name not in _OTHER:
                self.unknown += 1
                if len(self.unknown_examples) < 5:
                    self.unknown_examples.append(f"{path}:{item.line}: unknown command ({item.name[:20]} ...)")
                continue
            if item.team not in teams:
                self.unknown_team += 1
                continue
            matched += 1
            if item.stopped == 0 and item.name in _NARGS:
                side = teams.index(item.team)
                self.by_cycle[item.cycle][1 + 11 * side + item.unum - 1].append(item)
        if self.stats.get("commands", 0) and not matched:
            raise ValueError(f"{path}: no player command of the rcg's teams {list(teams)} "
                             f"(the rcl's teams differ: is it the same game?)")

    def for_cycle(self, cycle: int, present: np.ndarray) -> tuple[Commands, np.ndarray]:
        """Commands (22,) acting on the frame of ``cycle``, and a (23,) mask of players with a malformed one."""
        cmds = Commands()
        bad = np.zeros(N_OBJECTS, dtype=bool)
        self.last_foul = np.zeros(22, dtype=bool)  # tackles sent with the foul flag (on / true)
        self.last_order = np.full(22, np.inf)  # rcl line of each player's body command (the server's order)
        for i, items in self.by_cycle.pop(cycle, {}).items():
            if not present[i]:
                self.absent += len(items)
                if len(self.absent_examples) < 5:
                    self.absent_examples.append(f"{self.path}:{items[0].line}: ({items[0].name} ...) for player "
                                                f"{'lr'[(i - 1) // 11]}_{(i - 1) % 11 + 1} not on the field")
                continue
            body_done = neck_done = False
            for c in items:
                try:
                    vals = _numbers(c)
                except ValueError as exc:
                    self.malformed += 1
                    bad[i] = True
                    if len(self.malformed_examples) < 5:
                        self.malformed_examples.append(f"{self.path}:{c.line}: {exc}")
                    continue
                if c.name == "turn_neck":
                    if not neck_done:
                        cmds.neck[i - 1], neck_done = vals[0], True
                    continue
                if body_done:
                    self.second_body += 1  # the server executes one body command per cycle
                    continue
                body_done = True
                cmds.kind[i - 1] = _BODY[c.name]
                self.last_order[i - 1] = c.line
                if c.name == "tackle":
                    self.last_foul[i - 1] = c.args.split()[-1] in ("on", "true")
                cmds.power[i - 1] = vals[0]
                if c.name in ("dash", "kick"):
                    cmds.direction[i - 1] = vals[1] if len(vals) > 1 else 0.0
        return cmds, bad


class _Tally:
    """Errors, bounds and within-noise flags of one category."""

    def __init__(self) -> None:
        self.err: list[float] = []
        self.bound: list[float] = []
        self.worst: list[tuple[float, str]] = []  # (error / bound, where) of the 5 worst steps outside noise

    def add(self, err, bound, where: str | None = None) -> None:
        self.err.extend(np.atleast_1d(err).tolist())
        self.bound.extend(np.atleast_1d(bound).tolist())
        if where is not None and err > bound:
            self.worst.append((float(err / bound), f"{where}: error {float(err):.4f} m, bound {float(bound):.4f} m"))
            if len(self.worst) > 20:
                self.worst = sorted(self.worst, reverse=True)[:5]

    def summary(self) -> dict:
        n = len(self.err)
        if n == 0:
            return {"n": 0}
        e, b = np.array(self.err), np.array(self.bound)
        return {"n": n, "within_noise": float(np.mean(e <= b)), "err_mean": float(e.mean()),
                "err_median": float(np.median(e)), "err_p90": float(np.quantile(e, 0.9)), "err_max": float(e.max()),
                "bound_mean": float(b.mean()), "noise_floor": float(np.mean(np.maximum(b - ROUNDING, 0.0)) / 2.0),
                "ratio_mean": float(np.mean(e / b)), "worst": [w for _, w in sorted(self.worst, reverse=True)[:5]]}


def _energy(players: np.ndarray, params: ServerParams) -> StaminaState:
    """Stamina, effort, recovery and capacity (23,) of a frame's players (absent: full, the ball: full)."""
    def col(name, default):
        out = np.full(N_OBJECTS, float(default))
        v = players[:, _F[name]]
        out[1:] = np.where(np.isfinite(v), v, default)
        return out
    return StaminaState(stamina=col("stamina", params.stamina_max), effort=col("effort", params.effort_init),
                        recovery=col("recovery", params.recover_init),
                        capacity=col("capacity", params.stamina_capacity))


def _state(fr) -> tuple:
    pos = np.zeros((N_OBJECTS, 2))
    vel = np.zeros((N_OBJECTS, 2))
    body, neck, stamina = np.zeros(N_OBJECTS), np.zeros(N_OBJECTS), np.zeros(N_OBJECTS)
    pos[0], vel[0] = fr.ball[:2], fr.ball[2:4]
    pl = fr.players
    pos[1:], vel[1:] = pl[:, 0:2], pl[:, 2:4]
    body[1:], neck[1:] = np.deg2rad(pl[:, _F["body"]]), np.deg2rad(pl[:, _F["neck"]])
    stamina[1:] = pl[:, _F["stamina"]]
    return pos, vel, body, neck, stamina


def check_physics(game_dir, *, model: str = "faithful", use_log_effort: bool = False, use_log_types: bool = False,
                  max_frames: int | None = None) -> dict:
    """One-step replay of a real game folder (``raw/game.rcg[.gz]`` + ``raw/game.rcl[.gz]``): a JSON-able summary.

    Keys: ``player_steps_within_noise``, ``collision_free_player_steps_within_noise``,
    ``ball_steps_within_noise``, ``cycles_all_within_noise`` (shares 0..1); ``players`` and ``ball``
    (per category: n, within_noise, position error mean/median/p90/max [m], bound_mean [m],
    noise_floor = mean ``rand * |v'| / 2`` [m], the mean error of a faithful model, ratio_mean =
    mean error/bound), ``players_vel`` (velocity after decay against ``decay * rand * |v'| + 3e-4``),
    ``players_state`` and ``player_states_within_noise`` (position *and* velocity within their bounds),
    ``body_after_turn`` [deg], ``neck_exact``, ``stamina`` and ``input`` (what the logs held that
    could not serve: bad rcl lines, unknown or malformed commands, commands for absent players).

    Raises:
        FileNotFoundError: a missing folder or log.
        ValueError: an unknown ``model``; ``use_log_types`` on an rcg without ``player_type`` lines;
            an rcl whose teams are not the rcg's.
    """
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}; known {list(MODELS)}")
    if max_frames is not None and max_frames < 2:
        raise ValueError(f"max_frames must be >= 2, got {max_frames}")
    rcg, rcl = rcg_path(game_dir), rcl_path(game_dir)
    header, frames = read_rcg(rcg)
    if use_log_types and not header.player_types:
        raise ValueError(f"{rcg}: no player_type lines: use_log_types (--use-log-types) needs them")
    params = header.params()
    commands = _Commands(rcl, tuple(header.teams))
    faithful = model == "faithful"
    type0 = TypeArrays.default(params)
    field = Field(params)
    rand = np.full(N_OBJECTS, params.player_rand)
    rand[BALL] = params.ball_rand
    players = {c: _Tally() for c in PLAYER_CATEGORIES}
    players_vel = {c: _Tally() for c in PLAYER_CATEGORIES}
    players_state = {c: _Tally() for c in PLAYER_CATEGORIES}  # position and velocity: the larger error/bound
    ball = {c: _Tally() for c in BALL_CATEGORIES}
    turn_body = _Tally()
    neck_ok = neck_n = 0
    stam_err: list[float] = []
    eff_err: list[float] = []
    all_ok = n_trans = n_frames = excluded = locked_cmds = 0
    locked_until = np.full(N_OBJECTS, -1, dtype=np.int64)  # last cycle of each player's tackle lockout
    prev = None
    for fr in frames:
        n_frames += 1
        if prev is not None and prev.play_mode == "play_on" and fr.play_mode == "play_on" \
                and fr.cycle == prev.cycle + 1 and fr.stopped == 0:
            n_trans += 1
            pos, vel, body, neck, stamina = _state(prev)
            present = np.ones(N_OBJECTS, dtype=bool)
            present[1:] = ~np.isnan(prev.players[:, 0]) & ~np.isnan(fr.players[:, 0])
            cmds, bad = commands.for_cycle(prev.cycle, present)
            where = f"{rcg}: frame {prev.frame}"
            truth = frame_types(header.player_types, prev.players, params, where)
            types = truth if (faithful or use_log_types) else type0
            energy = _energy(prev.players, params)
            effort = energy.effort if (faithful or use_log_effort) else np.ones(N_OBJECTS)
            state = np.where(present[1:], fr.players[:, _F["state"]], 0).astype(np.int64)
            tackle_ok = (state & _TACKLE > 0) & (state & _TACKLE_FAULT == 0)
            locked = locked_until[1:] >= prev.cycle
            body_cmd = cmds.kind != NONE
            locked_cmds += int((locked & body_cmd).sum())
            cmds.kind[locked] = NONE  # the server ignores body commands during the tackle lockout
            tackled = cmds.kind == TACKLE
            locked_until[1:][tackled] = prev.cycle + params.tackle_cycles - 1
            pos0 = np.where(present[:, None], pos, _PARKED)  # absent players: apart, off the field
            vel0 = np.where(present[:, None], vel, 0.0)
            out = one_step(params, types, effort, pos0, vel0, np.nan_to_num(body), np.nan_to_num(neck), energy, cmds,
                           tackle_ok=tackle_ok, foul=commands.last_foul, order=commands.last_order, field=field)
            locked_until[1:][out.foul_tackles] = -1
            locked_until[1:][out.charged] = np.maximum(locked_until[1:][out.charged],
                                                       prev.cycle + params.foul_cycles - 1)
            tpos, tvel, tbody, tneck, tstam = _state(fr)
            tenergy = _energy(fr.players, params)
            err = np.hypot(*(out.pos - tpos).T)
            bound = noise_bound(rand, out.vprime)
            ok = err <= bound
            decay = np.concatenate([[params.ball_decay], types.player_decay[1:]])
            verr = np.hypot(*(out.vel - tvel).T)
            vbound = decay * (bound - ROUNDING) + ROUNDING
            use = present.copy()
            use[1:] &= ~bad[1:]
            excluded += int(bad.sum())
            for i in np.nonzero(use[1:])[0] + 1:
                cat = "collision" if state[i - 1] & _COLLIDE else _KIND_NAME[int(cmds.kind[i - 1])]
                players[cat].add(err[i], bound[i], f"cycle {prev.cycle} {'lr'[(i - 1) // 11]}_{(i - 1) % 11 + 1}")
                players_vel[cat].add(verr[i], vbound[i])
                players_state[cat].add(max(err[i] / bound[i], verr[i] / vbound[i]), 1.0)
                if cmds.kind[i - 1] == TURN and not state[i - 1] & _COLLIDE:
                    d = abs(math.degrees(_wrap(out.body[i] - tbody[i])))
                    turned = abs(math.degrees(_wrap(out.body[i] - body[i])))
                    turn_body.add(d, params.player_rand * turned + _BODY_DEG_TOL)
                neck_n += 1
                neck_ok += abs(math.degrees(out.neck[i] - tneck[i])) <= _BODY_DEG_TOL
                stam_err.append(abs(out.stamina[i] - tstam[i]))
                eff_err.append(abs(out.energy.effort[i] - tenergy.effort[i]))
            if (state & _BALL_COLLIDE).any():
                bcat = "collision"
            elif tackle_ok.any():
                bcat = "tackled"
            elif ((state & _KICK) & ~((state & _KICK_FAULT) >> 1)).any():
                bcat = "kicked"
            elif ((state & _CATCH) & ~((state & _CATCH_FAULT) >> 1)).any():
                bcat = "caught"
            else:
                bcat = "free"
            if bcat in ("kicked", "collision", "tackled"):  # kick/tackle noise widens the ball's bound
                extra = out.tackle_noise
                for i in np.nonzero((cmds.kind == KICK) & (state & _KICK > 0) & (state & _KICK_FAULT == 0))[0]:
                    j = i + 1
                    extra += kick_noise_bound(params, truth.kick_rand[j], pos[j], body[j], pos[BALL], vel[BALL],
                                              cmds.power[i], kickable_margin=truth.kickable_margin[j],
                                              player_size=truth.player_size[j])
                bound[BALL] += extra
                ok[BALL] = err[BALL] <= bound[BALL]
            ball[bcat].add(err[BALL], bound[BALL], f"cycle {prev.cycle} ball")
            all_ok += bool(ok[present].all())
        prev = fr
        if max_frames is not None and n_frames >= max_frames:
            break
    p_sum = {c: players[c].summary() for c in PLAYER_CATEGORIES}
    b_sum = {c: ball[c].summary() for c in BALL_CATEGORIES}
    s_sum = {c: players_state[c].summary() for c in PLAYER_CATEGORIES}

    def share(groups: dict, names) -> float | None:
        n = sum(groups[c]["n"] for c in names)
        return None if n == 0 else sum(groups[c]["n"] * groups[c]["within_noise"] for c in names if groups[c]["n"]) / n

    st = commands.stats
    return {
        "game_dir": str(game_dir), "rcg": str(rcg), "rcl": str(rcl), "model": model,
        "use_log_effort": use_log_effort, "use_log_types": use_log_types,
        "frames": n_frames, "transitions": n_trans,
        "player_steps": sum(v["n"] for v in p_sum.values()),
        "player_steps_within_noise": share(p_sum, PLAYER_CATEGORIES),
        "collision_free_player_steps_within_noise": share(p_sum, [c for c in PLAYER_CATEGORIES if c != "collision"]),
        "player_states_within_noise": share(s_sum, PLAYER_CATEGORIES),
        "ball_steps_within_noise": share(b_sum, BALL_CATEGORIES),
        "cycles_all_within_noise": None if n_trans == 0 else all_ok / n_trans,
        "players": p_sum, "players_vel": {c: players_vel[c].summary() for c in PLAYER_CATEGORIES},
        "players_state": {c: {"n": v["n"], "within_noise": v.get("within_noise")} for c, v in s_sum.items()},
        "ball": b_sum,
        "body_after_turn": turn_body.summary(),
        "neck_exact": None if neck_n == 0 else neck_ok / neck_n,
        "stamina": {"n": len(stam_err), "err_mean": float(np.mean(stam_err)) if stam_err else None,
                    "exact": float(np.mean(np.array(stam_err) <= _STAMINA_TOL)) if stam_err else None,
                    "effort_exact": float(np.mean(np.array(eff_err) <= 1e-5)) if eff_err else None},
        "body_commands_in_tackle_lockout": locked_cmds,
        "input": {"rcl_lines": st.get("lines", 0), "rcl_bad_lines": st.get("bad_lines", 0),
                  "rcl_bad_examples": st.get("first_bad", []),
                  "unknown_commands": commands.unknown, "unknown_examples": commands.unknown_examples,
                  "malformed_commands": commands.malformed, "malformed_examples": commands.malformed_examples,
                  "player_steps_excluded": excluded,
                  "commands_for_absent_players": commands.absent, "absent_examples": commands.absent_examples,
                  "commands_of_other_teams": commands.unknown_team,
                  "second_body_commands_ignored": commands.second_body,
                  "player_types_in_log": len(header.player_types)},
    }


def _pct(x) -> str:
    return "   -  " if x is None else f"{100 * x:5.1f}%"


def format_check_physics(r: dict) -> str:
    """The summary of :func:`check_physics` as text: headline shares, then one line per category."""
    flags = [f for f in ("use_log_effort", "use_log_types") if r[f]]
    lines = [f"{r['rcg']}: {r['transitions']} play_on transitions, model {r['model']}"
             + (f" + {', '.join(flags)}" if flags else ""),
             f"  player steps within noise {_pct(r['player_steps_within_noise'])} of {r['player_steps']} "
             f"(collision-free {_pct(r['collision_free_player_steps_within_noise'])}; position and velocity "
             f"{_pct(r['player_states_within_noise'])}), "
             f"ball {_pct(r['ball_steps_within_noise'])}, cycles with all objects {_pct(r['cycles_all_within_noise'])}",
             "  category       n  pos-ok  vel-ok    both  err mean  median     p90  floor  (m)"]
    for group, cats in (("players", PLAYER_CATEGORIES), ("ball", BALL_CATEGORIES)):
        for c in cats:
            s = r[group][c]
            if not s["n"]:
                continue
            v = r["players_vel"][c]["within_noise"] if group == "players" else None
            both = r["players_state"][c]["within_noise"] if group == "players" else None
            lines.append(f"  {group[0]}:{c:10s} {s['n']:6d}  {_pct(s['within_noise'])} {_pct(v)} {_pct(both)}  "
                         f"{s['err_mean']:.4f}  {s['err_median']:.4f}  {s['err_p90']:.4f}  {s['noise_floor']:.4f}")
    t = r["body_after_turn"]
    if t["n"]:
        lines.append(f"  body after turn within noise {_pct(t['within_noise'])} of {t['n']} "
                     f"(error mean {t['err_mean']:.3f} deg)")
    se = r["stamina"]["err_mean"]
    lines.append(f"  neck exact {_pct(r['neck_exact'])}; stamina error mean {se if se is None else round(se, 1)}")
    inp = r["input"]
    lines.append(f"  input: {inp['rcl_bad_lines']} bad rcl lines, {inp['unknown_commands']} unknown and "
                 f"{inp['malformed_commands']} malformed commands, {inp['commands_for_absent_players']} for players "
                 f"not on the field, {inp['commands_of_other_teams']} of other teams, "
                 f"{inp['player_types_in_log']} player types in the rcg")
    for ex in inp["rcl_bad_examples"] + inp["unknown_examples"] + inp["malformed_examples"] + inp["absent_examples"]:
        lines.append(f"    {ex}")
    return "\n".join(lines)
