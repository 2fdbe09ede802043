"""PettingZoo ParallelEnv: all 22 players choose view width and neck each cycle."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle
from pettingzoo import ParallelEnv

from ..core.commands import turn_neck_to
from ..core.match import Match
from .common import OBS_SIZE, BeliefReward, EnvConfig, agent_index, agent_names, obs_bounds, observe, weighted_error

__all__ = ["SS2DVisionParallelEnv", "parallel_env"]


class SS2DVisionParallelEnv(ParallelEnv, EzPickle):
    """All 22 players (or one team: ``parallel_agents``) look; the scripted teams move their bodies.

    Agents ``left_1..left_11, right_1..right_11`` (``parallel_agents="left"``: only the left
    team's; the others look with the scripted behaviour). Action per agent:
    ``Dict(view_width=Discrete(3), neck=Box(-90, 90, (1,)))`` with ``neck`` the wanted neck
    angle [deg, relative to the body]; with ``focus_bins > 0`` also
    ``focus=Box([0, -90], [40, 90])``: the v18 focus point (distance [m], direction [deg]).
    Observation and reward per agent as in ``SS2DVision-v0`` (flat float32 Box; minus the
    weighted error of its beliefs).
    Episodes truncate after ``match.max_cycles`` cycles.
    """

    metadata = {"name": "ss2d_vision_parallel_v0", "render_modes": ["rgb_array", "human"],
                "render_fps": 10}

    def __init__(self, config: EnvConfig | dict | None = None, render_mode: str | None = None,
                 **overrides: Any) -> None:
        EzPickle.__init__(self, config, render_mode, **overrides)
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

    @functools.cache
    def observation_space(self, agent: str) -> spaces.Box:
        """Flat float32 Box, same layout as SS2DVision-v0."""
        lo, hi = obs_bounds()
        return spaces.Box(lo, hi, shape=(OBS_SIZE,), dtype=np.float32)

    @functools.cache
    def action_space(self, agent: str) -> spaces.Dict:
        """View width, wanted neck angle [deg] and, with ``focus_bins``, the focus point."""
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

    def _parse(self, actions: dict) -> tuple[np.ndarray, np.ndarray]:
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

    def close(self) -> None:
        """Release the renderer (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def parallel_env(config: EnvConfig | dict | None = None, render_mode: str | None = None,
                 **overrides: Any) -> SS2DVisionParallelEnv:
    """The PettingZoo ParallelEnv of all 22 players."""
    return SS2DVisionParallelEnv(config, render_mode=render_mode, **overrides)
