"""PettingZoo ParallelEnv: all 22 players choose view width and neck each cycle."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from ..core.commands import turn_neck_to
from ..core.match import Match
from ..core.referee import PLAY_MODES
from .common import (
    OBS_SIZE,
    BeliefReward,
    EnvConfig,
    agent_index,
    agent_names,
    discrete_nvec,
    obs_bounds,
    observe,
    parse_discrete,
    weighted_error,
)

__all__ = ["SS2DVisionParallelEnv", "parallel_env", "STATE_FEATURES", "STATE_SIZE", "state_vector"]

STATE_OBJECT_FEATURES = ("x", "y", "vx", "vy", "body", "neck")  # per object [m, m/cycle, rad]
STATE_FEATURES = tuple(f"{obj}.{feat}" for obj in ["ball"] + agent_names() for feat in STATE_OBJECT_FEATURES) \
    + tuple(f"play_mode.{m}" for m in PLAY_MODES) + ("cycle_frac",)
STATE_SIZE = len(STATE_FEATURES)
_STATE_OBJ_HI = np.array([60.0, 40.0, 3.0, 3.0, np.pi, np.pi / 2], dtype=np.float32)
_STATE_HI = np.concatenate([np.tile(_STATE_OBJ_HI, 23), np.ones(len(PLAY_MODES) + 1, np.float32)])
_STATE_LO = np.concatenate([-np.tile(_STATE_OBJ_HI, 23), np.zeros(len(PLAY_MODES) + 1, np.float32)])


def state_vector(match: Match) -> np.ndarray:
    """The true state of ``match`` as the float32 (STATE_SIZE,) vector of ``state()``."""
    f = match.field
    objs = np.column_stack([f.pos, f.vel, f.body, f.neck])
    mode = np.zeros(len(PLAY_MODES))
    mode[PLAY_MODES.index(match.referee.play_mode)] = 1.0
    out = np.concatenate([objs.ravel(), mode, [match.cycle / match.end_cycle]])
    return np.clip(out, _STATE_LO, _STATE_HI).astype(np.float32)


class SS2DVisionParallelEnv(ParallelEnv):
    """All 22 players (or one team: ``parallel_agents``) look; the scripted teams move their bodies.

    ## Agents
    ``left_1..left_11, right_1..right_11`` (``parallel_agents="left"``: only the left team's;
    the others look with the scripted behaviour). Agents missing from an action dict keep the
    scripted look for that cycle.

    ## Action Space (``parallel_action``)
    * ``"dict"`` (default): ``Dict(view_width=Discrete(3), neck=Box(-90, 90, (1,)))`` with
      ``neck`` the wanted neck angle [deg, relative to the body]; with ``focus_bins > 0`` also
      ``focus=Box([0, -90], [40, 90])``: the v18 focus point (distance [m], direction [deg]
      relative to the head).
    * ``"multidiscrete"`` (needs ``neck_bins=N >= 2``; what SB3 and SuperSuit take):
      ``MultiDiscrete([3, N])`` = [view width 0/1/2, neck bin into ``linspace(-90, 90, N)`` deg],
      plus a focus bin into ``linspace(0, 40, F)`` m (towards the cone centre) with
      ``focus_bins=F``: ``MultiDiscrete([3, N, F])``. The same bins as ``SS2DVision-v0``.

    ## Observation Space and Rewards
    Per agent as in ``SS2DVision-v0``: a flat float32 ``Box(266,)``; minus the weighted mean
    error [m] of its estimator's beliefs. ``info[agent]["true_state"]`` holds the truth.

    ## State (centralised critics)
    ``state()`` is the true state as float32 ``state_space = Box(156,)``: for each of the 23
    objects (ball, left_1..11, right_1..11) ``x, y`` [m], ``vx, vy`` [m/cycle], ``body`` [rad,
    global], ``neck`` [rad, relative to the body] (0 for the ball), in the global rcssserver frame
    (clipped to the space: |x| <= 60, |y| <= 40, |v| <= 3); then a one-hot of the play mode over
    ``ss2d_env.core.referee.PLAY_MODES`` (15) and the cycle fraction ``cycle / end_cycle``.
    Layout names: :data:`STATE_FEATURES`, :data:`STATE_SIZE`.

    ## Episode End
    Every agent truncates after ``match.max_cycles`` cycles; nobody terminates.

    ## Copying
    ``pickle`` / ``copy.deepcopy`` copy the env as it is, mid-episode included (match, random
    streams, estimators): the copy steps on exactly like the original (tested). The renderer is
    not copied. Same rule as ``SS2DVision-v0``.
    """

    metadata = {"name": "ss2d_vision_parallel_v0", "render_modes": ["rgb_array", "human"],
                "render_fps": 10}

    def __init__(self, config: EnvConfig | dict | None = None, render_mode: str | None = None,
                 **overrides: Any) -> None:
        self.config = EnvConfig.coerce(config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.possible_agents = agent_names(self.config.parallel_agents)
        self.agents: list[str] = []
        self._index = {a: agent_index(a) for a in self.possible_agents}
        self.match: Match | None = None
        self._renderer = None
        self._seed_rng = np.random.default_rng()
        self._belief = BeliefReward(self.config.estimator, list(self._index.values()))
        self.state_space = spaces.Box(_STATE_LO, _STATE_HI, dtype=np.float32)

    @functools.cache
    def observation_space(self, agent: str) -> spaces.Box:
        """Flat float32 Box, same layout as SS2DVision-v0."""
        lo, hi = obs_bounds()
        return spaces.Box(lo, hi, shape=(OBS_SIZE,), dtype=np.float32)

    @functools.cache
    def action_space(self, agent: str) -> spaces.Dict | spaces.MultiDiscrete:
        """View width, wanted neck angle [deg] and, with ``focus_bins``, the focus point (or their bins)."""
        if self.config.parallel_action == "multidiscrete":
            return spaces.MultiDiscrete(discrete_nvec(self.config))
        parts = {"view_width": spaces.Discrete(3),
                 "neck": spaces.Box(-90.0, 90.0, shape=(1,), dtype=np.float32)}
        if self.config.focus_bins:
            # (distance [m], direction [deg] relative to the head; clamped to the cone)
            parts["focus"] = spaces.Box(np.array([0.0, -90.0], np.float32), np.array([40.0, 90.0], np.float32),
                                        dtype=np.float32)
        return spaces.Dict(parts)

    def reset(self, seed: int | None = None, options: dict | None = None):
        """New match; the same seed gives the same game and observations."""
        if seed is not None:
            self._seed_rng = np.random.default_rng(seed)
        rng = np.random.default_rng(self._seed_rng.integers(2**63))
        self.match = self.config.new_match()
        self.match.reset(rng=rng)
        self._belief.reset(self.match)
        self.agents = list(self.possible_agents)
        obs = {a: observe(self.match, self._index[a]) for a in self.agents}
        return obs, {a: {} for a in self.agents}

    def state(self) -> np.ndarray:
        """The true state (float32, ``state_space``; layout in the class docstring)."""
        if self.match is None:
            raise RuntimeError("call reset() before state()")
        return state_vector(self.match)

    def _parse(self, actions: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        if not isinstance(actions, dict):
            raise TypeError(f"actions must be a dict agent -> action, got {type(actions).__name__}")
        unknown = set(actions) - set(self.agents)
        if unknown:
            raise ValueError(f"actions for unknown or finished agents: {sorted(unknown)}")
        view = np.full(23, -1)
        neck = np.full(23, np.nan)
        focus = np.full((23, 2), np.nan)
        keys = {"view_width", "neck"} | ({"focus"} if self.config.focus_bins else set())
        for agent, act in actions.items():
            i = self._index[agent]
            if self.config.parallel_action == "multidiscrete":
                view[i], target, focus[i, 0] = parse_discrete(act, self.config, f"{agent}: action")
                neck[i] = turn_neck_to(target, self.match.field.neck[i])
                focus[i, 1] = 0.0  # towards the cone centre
                continue
            if not isinstance(act, dict) or set(act) != keys:
                raise ValueError(f"{agent}: action must be a dict with keys {sorted(keys)}, got {act!r}")
            if "focus" in act:
                fo = np.asarray(act["focus"], dtype=np.float64).reshape(-1)
                if fo.shape != (2,) or not np.isfinite(fo).all() or not (0 <= fo[0] <= 40 and -90 <= fo[1] <= 90):
                    raise ValueError(f"{agent}: focus must be (distance in [0, 40] m, direction in [-90, 90] deg), "
                                     f"got {act['focus']!r}")
                focus[i] = fo
            w = np.asarray(act["view_width"])
            bad_w = w.shape not in ((), (1,)) or not np.issubdtype(w.dtype, np.integer)
            if bad_w or not 0 <= int(w.reshape(-1)[0]) < 3:
                raise ValueError(f"{agent}: view_width must be an integer 0/1/2, got {act['view_width']!r}")
            n = np.asarray(act["neck"], dtype=np.float64).reshape(-1)
            if n.shape != (1,) or not np.isfinite(n[0]) or not -90.0 <= n[0] <= 90.0:
                raise ValueError(f"{agent}: neck must be one finite angle in [-90, 90] deg, got {act['neck']!r}")
            view[i] = int(w.reshape(-1)[0])
            neck[i] = turn_neck_to(n[0], self.match.field.neck[i])
        return view, neck, (focus if self.config.focus_bins else None)

    def step(self, actions: dict):
        """One cycle for all agents; agents missing from ``actions`` keep the scripted look."""
        if self.match is None or not self.agents:
            raise RuntimeError("call reset() before step()")
        view, neck, focus = self._parse(actions)
        self.match.step(view=view, neck=neck, focus=focus)
        obs, rew, term, trunc, info = {}, {}, {}, {}, {}
        done = self.match.done
        state = self.match.true_state()
        for a in self.agents:
            i = self._index[a]
            obs[a] = observe(self.match, i)
            err = weighted_error(self.match, i, self._belief.believed(self.match, i), self.config)
            rew[a] = -err
            term[a] = False
            trunc[a] = done
            info[a] = {"weighted_error": err, "true_state": state}
        if done:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, rew, term, trunc, info

    def render(self):
        """Frame of the field with every agent's cone (believed positions of left_9)."""
        if self.render_mode is None:
            return None
        from .render import FieldRenderer

        if self._renderer is None:
            self._renderer = FieldRenderer(human=self.render_mode == "human")
        frame = self._renderer.draw(self.match, agent_index(self.config.agent), all_cones=True)
        return None if self.render_mode == "human" else frame

    def __getstate__(self) -> dict:
        """Everything but the renderer: a pickle is the env mid-episode (match, streams, estimators)."""
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state

    def close(self) -> None:
        """Release the renderer (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def parallel_env(config: EnvConfig | dict | None = None, render_mode: str | None = None,
                 **overrides: Any) -> SS2DVisionParallelEnv:
    """The PettingZoo ParallelEnv of all 22 players."""
    return SS2DVisionParallelEnv(config, render_mode=render_mode, **overrides)


def raw_env(config: EnvConfig | dict | None = None, render_mode: str | None = None, **overrides: Any):
    """The same game as an AEC env (PettingZoo's ``raw_env``: ``parallel_to_aec_wrapper``, no order check).

    The agents act in turn within a cycle; the cycle is played once the last agent has acted.
    """
    from pettingzoo.utils.conversions import parallel_to_aec_wrapper

    return parallel_to_aec_wrapper(parallel_env(config, render_mode=render_mode, **overrides))


def env(config: EnvConfig | dict | None = None, render_mode: str | None = None, **overrides: Any):
    """The AEC env as PettingZoo's ``env()`` constructors give it: :func:`raw_env` with the order check."""
    from pettingzoo.utils.wrappers import OrderEnforcingWrapper

    return OrderEnforcingWrapper(raw_env(config, render_mode=render_mode, **overrides))
