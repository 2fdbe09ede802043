"""Shared pieces of the two fronts: observation layout, reward, action validation.

Observation of one agent (float32, DESIGN.md section 6), global rcssserver frame:
``self`` block (``SELF_FEATURES``; ``since_see``: cycles since its last see, capped at 3 — the
agent knows its see timing, and where the neck points matters only in a see cycle) then 23
object rows (``OBJECT_FEATURES``) in the order
ball, left_1..11, right_1..11. Believed values are the tracker's last sightings; a never-seen
object has zeros with ``pos_count = COUNT_MAX`` (1000) and ``known = 0`` (missing is flagged, not faked).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.constants import COUNT_MAX
from ..core.match import Match, MatchConfig
from ..core.params import coerce_config, register_config_type

__all__ = ["SELF_FEATURES", "OBJECT_FEATURES", "EnvConfig", "observe", "weighted_error",
           "agent_names", "agent_index", "agent_name", "OBS_SIZE", "obs_bounds", "discrete_nvec", "parse_discrete"]

SELF_FEATURES = ("x", "y", "vx", "vy", "body", "neck", "narrow", "normal", "wide", "saw",
                 "since_see", "stamina", "cycle_frac")
OBJECT_FEATURES = ("x", "y", "vx", "vy", "body", "pos_count", "vel_count", "body_count",
                   "seen", "ident", "known")
OBS_SIZE = len(SELF_FEATURES) + 23 * len(OBJECT_FEATURES)

_SELF_HI = np.array([60, 40, 3, 3, np.pi, np.pi / 2, 1, 1, 1, 1, 3, 1, 1], dtype=np.float32)
_OBJ_HI = np.array([200, 200, 10, 10, np.pi, COUNT_MAX, COUNT_MAX, COUNT_MAX, 1, 1, 1], dtype=np.float32)


def obs_bounds() -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the flat observation vector."""
    hi = np.concatenate([_SELF_HI, np.tile(_OBJ_HI, 23)])
    lo = -hi
    lo[len(SELF_FEATURES):] = np.tile(np.array([-200, -200, -10, -10, -np.pi, 0, 0, 0, 0, 0, 0],
                                               dtype=np.float32), 23)
    lo[6:13] = 0.0
    return lo.astype(np.float32), hi.astype(np.float32)


def agent_names(team: str = "all") -> list[str]:
    """PettingZoo agent names: left_1..left_11, right_1..right_11 (or one team's)."""
    sides = ("left", "right") if team == "all" else (team,)
    return [f"{side}_{i}" for side in sides for i in range(1, 12)]


def agent_index(name: str | int) -> int:
    """Object index (1..22) of a player named ``left_9``, ``l_9``, ``9`` or the int 9 (as the CLI takes them)."""
    from ..core.constants import player_index

    if isinstance(name, bool) or not isinstance(name, str | int | np.integer):
        raise ValueError(f"agent must be left_1..right_11, l_1..r_11 or an index 1..22, got {name!r}")
    try:
        return player_index(str(int(name)) if not isinstance(name, str) else name)
    except ValueError:
        raise ValueError(f"agent must be left_1..right_11, l_1..r_11 or an index 1..22, got {name!r}") from None


def agent_name(index: int) -> str:
    """``left_9`` / ``right_5``: the PettingZoo agent name of object ``index`` (1..22)."""
    return f"{'left' if index <= 11 else 'right'}_{index - (0 if index <= 11 else 11)}"


@register_config_type
@dataclass(frozen=True, kw_only=True)
class EnvConfig:
    """Settings of both fronts (the match settings are nested in ``match``)."""

    match: MatchConfig = MatchConfig(max_cycles=3000)  # episode = one half by default
    agent: str = "left_9"  # the learner in SS2DVision-v0
    neck_bins: int = 0  # 0: the scripted neck; N >= 2: the agent picks one of N neck angles
    focus_bins: int = 0  # 0: default focus; N >= 2: the agent picks one of N focus distances [0, 40] m
    ball_weight: float = 2.0  # reward weight of the ball
    near_ball_sigma: float = 20.0  # [m] players weighted by exp(-d_ball^2 / (2 sigma^2))
    estimator: str = "helios"  # whose error the reward measures: helios (librcsc-like), kalman, last_seen
    parallel_agents: str = "all"  # PettingZoo env: "all" 22 players are agents, or one team ("left"/"right")
    parallel_action: str = "dict"  # PettingZoo action: "dict" (width, neck [deg]) or "multidiscrete" (bins)
    belief_sides: tuple = ()  # "left"/"right": those players decide on their own world model (BeliefPlay)
    belief_estimator: str = "helios"  # what the belief players estimate with (no checkpoint needed)

    def __post_init__(self) -> None:
        if isinstance(self.match, dict):
            object.__setattr__(self, "match", MatchConfig.coerce(self.match))
        object.__setattr__(self, "agent", agent_name(agent_index(self.agent)))  # l_9, 9 -> left_9
        if self.parallel_agents not in ("all", "left", "right"):
            raise ValueError("EnvConfig.parallel_agents must be 'all', 'left' or 'right', "
                             f"got {self.parallel_agents!r}")
        for name in ("neck_bins", "focus_bins"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v == 1 or v < 0:
                raise ValueError(f"EnvConfig.{name} must be 0 or an int >= 2, got {v!r}")
        if self.parallel_action not in ("dict", "multidiscrete"):
            raise ValueError("EnvConfig.parallel_action must be 'dict' or 'multidiscrete', "
                             f"got {self.parallel_action!r}")
        if self.parallel_action == "multidiscrete" and not self.neck_bins:
            raise ValueError("EnvConfig.parallel_action='multidiscrete' needs neck_bins >= 2 (the neck bins)")
        if not (self.ball_weight >= 0 and np.isfinite(self.ball_weight)):
            raise ValueError("EnvConfig.ball_weight must be a finite number >= 0")
        if not (self.near_ball_sigma > 0 and np.isfinite(self.near_ball_sigma)):
            raise ValueError("EnvConfig.near_ball_sigma must be a finite number > 0")
        from estimators.base import check_online_estimator

        check_online_estimator(self.estimator, "EnvConfig.estimator")
        object.__setattr__(self, "belief_sides", tuple(self.belief_sides))
        if not set(self.belief_sides) <= {"left", "right"}:
            raise ValueError(f"EnvConfig.belief_sides must hold 'left' and/or 'right', got {self.belief_sides!r}")
        check_online_estimator(self.belief_estimator, "EnvConfig.belief_estimator")

    @classmethod
    def coerce(cls, config=None, **overrides) -> EnvConfig:
        """From an EnvConfig, a Mapping (spec JSON) or None, plus keyword overrides."""
        return coerce_config(cls, config, **overrides)

    def new_match(self) -> Match:
        """The env's match (seeded later by ``reset``), with the belief sides' decision hook if any."""
        hook = None
        if self.belief_sides:
            from .belief_team import BeliefPlay

            hook = BeliefPlay(self.belief_sides, self.belief_estimator)
        return Match(self.match, seed=None, decision_hook=hook)


def observe(match: Match, agent: int) -> np.ndarray:
    """Flat float32 observation of object ``agent`` (1..22)."""
    f, tr = match.field, match.tracker
    row = agent - 1  # the tracker holds all 22 observers in object order
    w = int(match.view_width[agent])
    own = np.array([f.pos[agent, 0], f.pos[agent, 1], f.vel[agent, 0], f.vel[agent, 1], f.body[agent],
                    f.neck[agent], w == 0, w == 1, w == 2, match.saw[agent],
                    min(match.cycle - match.last_see_cycle[agent], 3),
                    f.stamina[agent] / match.params.stamina_max, match.cycle / match.end_cycle],
                   dtype=np.float64)
    known = tr.pos_count[row] < COUNT_MAX
    objs = np.zeros((23, len(OBJECT_FEATURES)))
    objs[:, 0:2] = np.where(known[:, None], tr.pos[row], 0.0)
    objs[:, 2:4] = np.where((tr.vel_count[row] < COUNT_MAX)[:, None], tr.vel[row], 0.0)
    objs[:, 4] = np.where(tr.body_count[row] < COUNT_MAX, tr.body[row], 0.0)
    objs[:, 5] = tr.pos_count[row]
    objs[:, 6] = tr.vel_count[row]
    objs[:, 7] = tr.body_count[row]
    objs[:, 8] = tr.seen[row]
    objs[:, 9] = tr.ident[row]
    objs[:, 10] = known
    out = np.concatenate([own, objs.ravel()])
    lo, hi = _BOUNDS
    return np.clip(out, lo, hi).astype(np.float32)


_BOUNDS = obs_bounds()


def weighted_error(match: Match, agent: int, believed: np.ndarray, cfg: EnvConfig) -> float:
    """Weighted mean error [m] of ``believed`` (23, 2) positions against the truth.

    Weights: ball ``cfg.ball_weight``; each other player ``exp(-d^2 / (2 sigma^2))`` with d its
    true distance to the ball; the agent itself is excluded (its pose is exact).
    """
    truth = match.field.pos
    # a missing (NaN, never seen) estimate counts as a guess at the centre spot
    err = np.hypot(*(np.nan_to_num(believed) - truth).T)
    d_ball = np.hypot(*(truth - truth[0]).T)
    w = np.exp(-(d_ball ** 2) / (2.0 * cfg.near_ball_sigma ** 2))
    w[0] = cfg.ball_weight
    w[agent] = 0.0
    return float((w * np.minimum(err, 150.0)).sum() / w.sum())


class BeliefReward:
    """Per-agent estimator fed from the tracker every cycle; its estimate is what the reward scores."""

    def __init__(self, name: str, agents: list[int]) -> None:
        from estimators.base import make_estimator

        self.agents = agents
        self.name = name
        self.fast_last_seen = name == "last_seen"
        self.est = {} if self.fast_last_seen else {a: make_estimator(name) for a in agents}

    def reset(self, match: Match) -> None:
        """New episode."""
        for e in self.est.values():
            e.reset(params=match.params)

    def believed(self, match: Match, agent: int) -> np.ndarray:
        """Update the agent's estimator with this cycle's slots; its positions (23, 2) [m]."""
        from estimators.base import Observation, checked_estimate

        tr, row = match.tracker, agent - 1
        if self.fast_last_seen:  # the same positions as estimators.last_seen, without the object churn
            return np.where((tr.pos_count[row] < COUNT_MAX)[:, None], tr.pos[row], np.nan)
        e = self.est[agent]
        e.update(Observation.from_match(match, agent))
        return checked_estimate(e, self.name).pos


def focus_targets(bins: int) -> np.ndarray:
    """Focus distances [m] of the ``bins`` discrete focus actions (direction: the cone centre)."""
    return np.linspace(0.0, 40.0, bins)


def neck_targets(bins: int) -> np.ndarray:
    """Neck angles [deg, relative to body] of the ``bins`` discrete neck actions."""
    return np.linspace(-90.0, 90.0, bins)


def discrete_nvec(cfg: EnvConfig) -> list[int]:
    """Sizes of the discrete action: ``[3]`` (view width), then ``neck_bins`` and ``focus_bins`` if set."""
    return [3] + [n for n in (cfg.neck_bins, cfg.focus_bins) if n]


def parse_discrete(action, cfg: EnvConfig, who: str = "action") -> tuple[int, float, float]:
    """Check one discrete action; (view width, wanted neck [deg, rel. body] or NaN, focus [m] or NaN).

    ``action`` is an integer view width (``Discrete(3)``) when ``cfg`` has no bins, else the
    integers of ``MultiDiscrete(discrete_nvec(cfg))``. ``who`` prefixes the error messages.
    """
    nvec = discrete_nvec(cfg)
    a = np.asarray(action)
    if not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"{who} must be integer(s), got {action!r}")
    if len(nvec) == 1:
        if a.shape not in ((), (1,)):
            raise ValueError(f"{who} must be one integer view width 0/1/2, got {action!r}")
        a = a.reshape(1)
    elif a.shape != (len(nvec),):
        raise ValueError(f"{who} must be {len(nvec)} integers for MultiDiscrete({nvec}), got {action!r}")
    if not (0 <= int(a[0]) < 3):
        raise ValueError(f"{who}: view width must be 0 (narrow), 1 (normal) or 2 (wide), got {int(a[0])}")
    for value, n in zip(a[1:], nvec[1:]):
        if not 0 <= int(value) < n:
            raise ValueError(f"{who} {action!r} outside MultiDiscrete({nvec})")
    rest = [int(v) for v in a[1:]]
    neck = float(neck_targets(cfg.neck_bins)[rest.pop(0)]) if cfg.neck_bins else float("nan")
    focus = float(focus_targets(cfg.focus_bins)[rest.pop(0)]) if cfg.focus_bins else float("nan")
    return int(a[0]), neck, focus
