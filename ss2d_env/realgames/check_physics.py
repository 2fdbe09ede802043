"""One-step physics replay of a real game: the rcl's commands on the rcg's states (``ss2d rcg check-physics``).

For every ``play_on`` transition (rcg frame at cycle ``t`` -> the frame at ``t + 1``, both
``play_on``), the true state of frame ``t`` and the commands each player sent in cycle ``t``
(rcl lines stamped ``t,0``) are stepped *without noise* by :func:`one_step` and compared with
the real frame ``t + 1``. rcssserver 19 adds one random vector per object per cycle,
``polar(U(0, rand * |v'|), U(-pi, pi))`` (``player_rand`` 0.1, ``ball_rand`` 0.05; ``v'`` the
velocity after acceleration and speed clipping), so a step is *within noise* when its position
error is at most ``rand * |v'| + 3e-4`` m (the log rounds positions to 1e-4 m; ``v'`` is the
model's). A faithful model puts ~100 % of collision-free steps within noise.

:func:`one_step` runs the project's own functions (``core.commands``: ``turn_amount``,
``dash_accel``, ``kick_accel``, ``kickable``; ``core.field.Field.step``; the neck and stamina
lines of ``core.match.Match._execute``) on per-player constants given as arrays
(:class:`PlayerModel`). Those functions read a type's constants from one ``ServerParams``, so
:func:`one_step` calls them once per player with ``dataclasses.replace``-d parameters; ``Field``
takes per-object ``decay`` and ``speed_max`` arrays. ``--model project`` is today's model (every
player type 0, effort 1); ``use_log_effort`` / ``use_log_types`` substitute the log's effort
(the show's ``(s stamina effort recovery capacity)``) and the log's heterogeneous types (the
rcg's ``player_type`` lines and each player's type in the show) to measure what each explains.

Frames: the server's global frame (metres, metres/cycle); angles in the log and reports are
degrees, radians inside :func:`one_step` as in ``core``.
"""

from __future__ import annotations

import dataclasses
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.commands import CATCH, DASH, KICK, NONE, TURN, Commands, dash_accel, kick_accel, kickable, turn_amount
from ..core.fastmath import clip
from ..core.fastmath import wrap_angle as _wrap
from ..core.field import BALL, N_OBJECTS, Field
from ..core.params import ServerParams
from ..io.rcg import PLAYER_FIELDS, read_rcg
from ..io.rcl import RclCommand, read_rcl
from .game_dir import rcg_path, rcl_path

__all__ = ["check_physics", "format_check_physics", "one_step", "OneStep", "PlayerModel", "project_model",
           "log_model", "noise_bound", "kick_noise_bound", "ZeroNoise", "rcl_path", "MODELS", "TACKLE", "MOVE",
           "ROUNDING"]

MODELS = ("project",)
TACKLE, MOVE = 5, 6  # body commands core.commands has no code for (the project ignores them)
ROUNDING = 3e-4  # [m] the log's rounding of positions (1e-4 at t and at t + 1) and velocities
_BODY_DEG_TOL = 2e-3  # [deg] the log rounds angles to 1e-3 deg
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


@dataclass(frozen=True)
class PlayerModel:
    """Per-player constants of the one-step model: arrays (22,), players l1..l11, r1..r11.

    ``dash_power_rate`` [m/cycle^2 per power unit], ``player_decay`` (velocity factor per cycle),
    ``inertia_moment`` (turn divisor factor per m/cycle), ``kickable_margin`` [m], ``kick_rand``
    (kick noise factor), ``player_speed_max`` [m/cycle], ``effort`` (dash factor, 0..1).
    """

    dash_power_rate: np.ndarray
    player_decay: np.ndarray
    inertia_moment: np.ndarray
    kickable_margin: np.ndarray
    kick_rand: np.ndarray
    player_speed_max: np.ndarray
    effort: np.ndarray

    _TYPE_FIELDS = ("dash_power_rate", "player_decay", "inertia_moment", "kickable_margin", "kick_rand",
                    "player_speed_max")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            a = np.asarray(getattr(self, f.name), dtype=np.float64)
            if a.shape != (22,):
                raise ValueError(f"PlayerModel.{f.name} must have shape (22,), got {a.shape}")
            if not np.isfinite(a).all() or (a < 0).any():
                raise ValueError(f"PlayerModel.{f.name} must be finite and >= 0")
            object.__setattr__(self, f.name, a)

    def params(self, base: ServerParams, i: int, cache: dict) -> ServerParams:
        """``base`` with player ``i``'s (0..21) type constants, the way the core functions read them."""
        key = tuple(float(getattr(self, n)[i]) for n in self._TYPE_FIELDS)
        p = cache.get(key)
        if p is None:
            p = cache[key] = dataclasses.replace(base, **dict(zip(self._TYPE_FIELDS, key)))
        return p


def project_model(params: ServerParams) -> PlayerModel:
    """Today's project: every player of type 0 (``params``' constants) with effort 1."""
    full = np.ones(22)
    return PlayerModel(dash_power_rate=full * params.dash_power_rate, player_decay=full * params.player_decay,
                       inertia_moment=full * params.inertia_moment, kickable_margin=full * params.kickable_margin,
                       kick_rand=full * params.kick_rand, player_speed_max=full * params.player_speed_max,
                       effort=full)


def log_model(base: PlayerModel, players: np.ndarray, player_types: list, *, use_log_effort: bool = False,
              use_log_types: bool = False, where: str = "") -> PlayerModel:
    """``base`` with the log's values substituted for the ones asked for.

    Effort comes from ``players`` (22, F) of an rcg frame, types from its ``type`` column looked
    up in ``player_types`` (the header's ``player_type`` dicts). Absent players (NaN rows) keep
    ``base``'s values. ``where`` names the frame in errors.
    """
    kw = {}
    present = ~np.isnan(players[:, _F["x"]])
    if use_log_effort:
        eff = players[:, _F["effort"]]
        kw["effort"] = np.where(present & np.isfinite(eff), eff, base.effort)
    if use_log_types:
        ids = np.where(present, players[:, _F["type"]], 0).astype(int)
        if ids.max(initial=0) >= len(player_types):
            raise ValueError(f"{where}: player type {ids.max()} but the log has {len(player_types)} player_type lines")
        for name in PlayerModel._TYPE_FIELDS:
            vals = np.array([float(player_types[t][name]) for t in ids])
            kw[name] = np.where(present, vals, getattr(base, name))
    return dataclasses.replace(base, **kw) if kw else base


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


def noise_bound(rand, vprime) -> np.ndarray:
    """The server's largest movement noise ``rand * |v'|`` [m] plus the log's rounding ``ROUNDING``.

    >>> round(float(noise_bound(0.1, np.array([[0.3, 0.4]]))[0]), 6)
    0.0503
    """
    vprime = np.asarray(vprime, dtype=np.float64)
    return np.asarray(rand) * np.hypot(vprime[..., 0], vprime[..., 1]) + ROUNDING


def kick_noise_bound(params: ServerParams, kick_rand, player_pos, body, ball_pos, ball_vel, power) -> float:
    """Largest kick noise [m/cycle^2] of one kick: ``kick_rand * power / maxpower * (pos_rate + speed_rate)``.

    ``pos_rate = 0.5 + 0.25 * (dir_diff / pi + gap / kickable_margin)`` (``dir_diff`` [rad] the ball's
    angle from the body, ``gap`` [m] the distance between the surfaces), ``speed_rate = 0.5 + 0.5 *
    |ball_vel| / (ball_speed_max * ball_decay)``; ``params.kickable_margin`` is the kicker's type's.
    """
    rel = np.asarray(ball_pos, dtype=np.float64) - np.asarray(player_pos, dtype=np.float64)
    gap = max(0.0, float(np.hypot(*rel)) - params.player_size - params.ball_size)
    dir_diff = abs(float(_wrap(np.arctan2(rel[1], rel[0]) - body)))
    pos_rate = 0.5 + 0.25 * (dir_diff / np.pi + gap / params.kickable_margin)
    speed_rate = 0.5 + 0.5 * float(np.hypot(*ball_vel)) / (params.ball_speed_max * params.ball_decay)
    power = float(clip(power, 0.0, params.maxpower))
    return float(kick_rand) * power / params.maxpower * (pos_rate + speed_rate)


def one_step(params: ServerParams, model: PlayerModel, pos, vel, body, neck, stamina, commands: Commands,
             *, field: Field | None = None) -> OneStep:
    """One noise-free cycle of the project's physics from a given state with per-player constants.

    Args:
        params: server parameters (ball, limits, player_rand); type constants come from ``model``.
        model: per-player constants (22,) (:class:`PlayerModel`).
        pos, vel: (23, 2) positions [m] and velocities [m/cycle] (object order ball, l1..l11, r1..r11).
        body, neck: (23,) body [rad, global] and neck [rad, relative to the body].
        stamina: (23,) stamina (the ball's entry is ignored).
        commands: the 22 players' commands (``kind`` DASH/TURN/KICK/CATCH or :data:`TACKLE`/:data:`MOVE`,
            which the project does not model; ``power``, ``direction`` [deg]; ``neck`` moment [deg]).
        field: a :class:`Field` to reuse (its state is overwritten); a new one if None.

    The order is ``Match._execute``'s: turns (with the speed before the step), dashes, neck,
    stamina, kicks of players within the kickable distance, then ``Field.step``.
    """
    zero = ZeroNoise()
    f = field if field is not None else Field(params)
    pos, vel = np.asarray(pos, dtype=np.float64), np.asarray(vel, dtype=np.float64)
    body = np.array(body, dtype=np.float64)
    stamina = np.array(stamina, dtype=np.float64)
    kind = np.zeros(N_OBJECTS, dtype=np.int8)
    kind[1:] = commands.kind
    power, direction = np.zeros(N_OBJECTS), np.zeros(N_OBJECTS)
    power[1:], direction[1:] = commands.power, commands.direction
    neck_moment = np.zeros(N_OBJECTS)
    neck_moment[1:] = commands.neck
    speed = np.hypot(vel[:, 0], vel[:, 1])
    accel = np.zeros((N_OBJECTS, 2))
    cache: dict = {}
    body_before = body.copy()
    for i in np.nonzero(kind)[0]:
        p = model.params(params, i - 1, cache)
        if kind[i] == TURN:
            body[i] = _wrap(body[i] + turn_amount(p, power[i:i + 1], speed[i:i + 1], zero)[0])
        elif kind[i] == DASH:
            accel[i] = dash_accel(p, body_before[i:i + 1], power[i:i + 1], direction[i:i + 1],
                                  model.effort[i - 1])[0]
            stamina[i] = max(0.0, stamina[i] - abs(power[i]))
    stamina[1:] = np.minimum(params.stamina_max, stamina[1:] + params.stamina_inc_max)
    neck_deg = np.rad2deg(neck) + clip(neck_moment, params.minneckmoment, params.maxneckmoment)
    neck = np.deg2rad(clip(neck_deg, params.minneckang, params.maxneckang))
    neck[BALL] = 0.0
    for i in np.nonzero(kind == KICK)[0]:
        p = model.params(params, i - 1, cache)
        if kickable(p, float(np.hypot(*(pos[i] - pos[BALL])))):
            accel[BALL] += kick_accel(p, pos[i], body_before[i], pos[BALL], vel[BALL], power[i], direction[i], zero)
    f.decay[1:] = model.player_decay
    f.speed_max[1:] = model.player_speed_max
    vprime = vel + accel
    sp = np.hypot(vprime[:, 0], vprime[:, 1])
    over = sp > f.speed_max
    vprime[over] *= (f.speed_max[over] / sp[over])[:, None]
    f.pos, f.vel, f.body, f.neck = pos.copy(), vel.copy(), body, neck
    f.step(accel, zero)
    return OneStep(pos=f.pos.copy(), vel=f.vel.copy(), body=body, neck=neck, stamina=stamina, vprime=vprime,
                   collided=f.collided.copy())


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
                cmds.power[i - 1] = vals[0]
                if c.name in ("dash", "kick"):
                    cmds.direction[i - 1] = vals[1] if len(vals) > 1 else 0.0
        return cmds, bad


class _Tally:
    """Errors, bounds and within-noise flags of one category."""

    def __init__(self) -> None:
        self.err: list[float] = []
        self.bound: list[float] = []

    def add(self, err, bound) -> None:
        self.err.extend(np.atleast_1d(err).tolist())
        self.bound.extend(np.atleast_1d(bound).tolist())

    def summary(self) -> dict:
        n = len(self.err)
        if n == 0:
            return {"n": 0}
        e, b = np.array(self.err), np.array(self.bound)
        return {"n": n, "within_noise": float(np.mean(e <= b)), "err_mean": float(e.mean()),
                "err_median": float(np.median(e)), "err_p90": float(np.quantile(e, 0.9)), "err_max": float(e.max()),
                "bound_mean": float(b.mean()), "noise_floor": float(np.mean(np.maximum(b - ROUNDING, 0.0)) / 2.0),
                "ratio_mean": float(np.mean(e / b))}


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


def check_physics(game_dir, *, model: str = "project", use_log_effort: bool = False, use_log_types: bool = False,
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
    base = project_model(params)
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
    kick_cache: dict = {}
    all_ok = n_trans = n_frames = excluded = 0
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
            pm = log_model(base, prev.players, header.player_types, use_log_effort=use_log_effort,
                           use_log_types=use_log_types, where=f"{rcg}: frame {prev.frame}")
            pos0 = np.where(present[:, None], pos, _PARKED)  # absent players: apart, off the field
            vel0 = np.where(present[:, None], vel, 0.0)
            out = one_step(params, pm, pos0, vel0, np.nan_to_num(body), np.nan_to_num(neck),
                           np.nan_to_num(stamina), cmds, field=field)
            tpos, tvel, tbody, tneck, tstam = _state(fr)
            err = np.hypot(*(out.pos - tpos).T)
            bound = noise_bound(rand, out.vprime)
            ok = err <= bound
            decay = np.concatenate([[params.ball_decay], pm.player_decay])
            verr = np.hypot(*(out.vel - tvel).T)
            vbound = decay * (bound - ROUNDING) + ROUNDING
            state = np.where(present[1:], fr.players[:, _F["state"]], 0).astype(np.int64)
            use = present.copy()
            use[1:] &= ~bad[1:]
            excluded += int(bad.sum())
            for i in np.nonzero(use[1:])[0] + 1:
                cat = "collision" if state[i - 1] & _COLLIDE else _KIND_NAME[int(cmds.kind[i - 1])]
                players[cat].add(err[i], bound[i])
                players_vel[cat].add(verr[i], vbound[i])
                players_state[cat].add(max(err[i] / bound[i], verr[i] / vbound[i]), 1.0)
                if cmds.kind[i - 1] == TURN and not state[i - 1] & _COLLIDE:
                    d = abs(math.degrees(_wrap(out.body[i] - tbody[i])))
                    turned = abs(math.degrees(_wrap(out.body[i] - body[i])))
                    turn_body.add(d, params.player_rand * turned + _BODY_DEG_TOL)
                neck_n += 1
                neck_ok += abs(math.degrees(out.neck[i] - tneck[i])) <= _BODY_DEG_TOL
                stam_err.append(abs(out.stamina[i] - tstam[i]))
            if (state & _BALL_COLLIDE).any():
                bcat = "collision"
            elif ((state & _TACKLE) & ~((state & _TACKLE_FAULT) >> 1)).any():
                bcat = "tackled"
            elif ((state & _KICK) & ~((state & _KICK_FAULT) >> 1)).any():
                bcat = "kicked"
            elif ((state & _CATCH) & ~((state & _CATCH_FAULT) >> 1)).any():
                bcat = "caught"
            else:
                bcat = "free"
            if bcat == "kicked":  # the kick noise widens the ball's bound: the truth's types when logged
                truth = log_model(base, prev.players, header.player_types, use_log_types=bool(header.player_types))
                for i in np.nonzero((cmds.kind == KICK) & (state & _KICK > 0) & (state & _KICK_FAULT == 0))[0]:
                    tp = truth.params(params, i, kick_cache)
                    bound[BALL] += kick_noise_bound(tp, tp.kick_rand, pos[i + 1], body[i + 1], pos[BALL], vel[BALL],
                                                    cmds.power[i])
                ok[BALL] = err[BALL] <= bound[BALL]
            ball[bcat].add(err[BALL], bound[BALL])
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
                    "exact": float(np.mean(np.array(stam_err) <= 0.01)) if stam_err else None},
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
