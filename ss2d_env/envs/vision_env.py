"""``SS2DVision-v0``: one player learns where and how wide to look."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..core.commands import turn_neck_to
from ..core.match import Match
from .common import (
    OBS_SIZE,
    BeliefReward,
    EnvConfig,
    agent_index,
    discrete_nvec,
    obs_bounds,
    observe,
    parse_discrete,
    weighted_error,
)

__all__ = ["SS2DVisionEnv"]


class SS2DVisionEnv(gym.Env):
    """RoboCup SS2D active vision for one player.

    ## Description
    A full 11 v 11 match of scripted teams (pymunk field, rcssserver 19 movement model) in
    which one player (default ``left_9``) chooses its view width each cycle, and optionally its
    neck angle. Its body is moved by its scripted team. It senses with the rcssserver 19 visual
    sensor (log-quantised distances, identities lost with distance, a see every 1/2/3 cycles for
    narrow/normal/wide) and keeps a librcsc-style world model with ``pos_count`` per object.

    ## Action Space
    ``Discrete(3)``: 0 narrow (60 deg, a see every cycle), 1 normal (120 deg, every 2nd), 2 wide
    (180 deg, every 3rd). With ``neck_bins=N``: ``MultiDiscrete([3, N])``, the second entry
    picks a neck angle in ``linspace(-90, 90, N)`` degrees relative to the body. With
    ``focus_bins=F`` a further entry picks the v18 focus distance in ``linspace(0, 40, F)`` m
    (towards the cone centre): ``MultiDiscrete([3, (N,) F])``.

    ## Observation Space
    ``Box(float32, (266,))``: a self block (x, y, vx, vy, body, neck, view one-hot, saw, since_see,
    stamina, cycle fraction) then 23 rows (ball, left_1..11, right_1..11) of believed x, y, vx,
    vy, body, pos_count, vel_count, body_count, seen, ident, known. Global rcssserver frame
    (metres, m/cycle, radians). See ``ss2d_env.envs.common``.

    ## Rewards
    Minus the weighted mean error [m] of the positions believed by the agent's estimator
    (``estimator``, default ``helios``: librcsc-like; ``last_seen`` (the last sighting) or ``kalman``
    possible) against the truth: ball weight 2, players ``exp(-d_ball^2 / (2 * 20^2))``.
    Narrow sees fresh but little; wide sees much but every third cycle only.

    ## Starting State
    Kick-off positions of both formations; see-counter phases drawn from ``np_random``.

    ## Episode End
    Truncation after ``match.max_cycles`` cycles (default 3000, one half); no termination.

    ## Arguments
    | name | default | meaning |
    | --- | --- | --- |
    | ``config`` | ``EnvConfig()`` | an :class:`EnvConfig` or a Mapping of its fields |
    | ``render_mode`` | None | ``"rgb_array"`` or ``"human"`` |
    | ``**overrides`` | | fields of EnvConfig (e.g. ``agent="left_5"``, ``neck_bins=7``) |

    ## Copying
    ``pickle`` and ``copy.deepcopy`` give the env as it is, mid-episode included: the match, the
    random streams and the estimator; stepping the copy and the original with the same actions
    gives the same results (tested). Only the renderer is not copied (a new one on ``render()``).
    The PettingZoo env behaves the same.

    ## Version History
    * v0: first release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    def __init__(self, config: EnvConfig | dict | None = None, render_mode: str | None = None,
                 **overrides: Any) -> None:
        self.config = EnvConfig.coerce(config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self._agent = agent_index(self.config.agent)
        nvec = discrete_nvec(self.config)
        if len(nvec) > 1:
            self.action_space = spaces.MultiDiscrete(nvec)
        else:
            self.action_space = spaces.Discrete(3)
        lo, hi = obs_bounds()
        self.observation_space = spaces.Box(lo, hi, shape=(OBS_SIZE,), dtype=np.float32)
        self.match: Match | None = None
        self._renderer = None
        self._belief = BeliefReward(self.config.estimator, [self._agent])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start a new match (a fresh pymunk space) seeded from ``np_random``."""
        super().reset(seed=seed)
        self.match = self.config.new_match()
        self.match.reset(rng=self.np_random)
        self._belief.reset(self.match)
        return observe(self.match, self._agent), self._info()

    def step(self, action):
        """Apply the view (and neck) choice, play one cycle, return the Gymnasium 5-tuple."""
        if self.match is None:
            raise RuntimeError("call reset() before step()")
        if self.match.done:
            raise RuntimeError("episode is over; call reset()")
        width, neck_target, focus_dist = parse_discrete(action, self.config)
        view = np.full(23, -1)
        view[self._agent] = width
        neck = np.full(23, np.nan)
        if not np.isnan(neck_target):
            neck[self._agent] = turn_neck_to(neck_target, self.match.field.neck[self._agent])
        focus = None
        if not np.isnan(focus_dist):
            focus = np.full((23, 2), np.nan)
            focus[self._agent] = (focus_dist, 0.0)
        self.match.step(view=view, neck=neck, focus=focus)
        obs = observe(self.match, self._agent)
        believed = self._belief.believed(self.match, self._agent)
        err = weighted_error(self.match, self._agent, believed, self.config)
        truncated = self.match.done
        if self.render_mode == "human":
            self.render()
        return obs, -err, False, truncated, self._info(err)

    def _info(self, err: float | None = None) -> dict:
        state = self.match.true_state()
        info = {"true_state": state, "saw": bool(self.match.saw[self._agent])}
        # what the server tells a player of its own team: (change_player_type unum type)
        first = 1 if self._agent < 12 else 12
        info["teammate_types"] = self.match.types.ids[first:first + 11].copy()
        if err is not None:
            info["weighted_error"] = err
        return info

    def render(self):
        """``rgb_array``: an (H, W, 3) uint8 frame; ``human``: draw in a window."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode")
            return None
        from .render import FieldRenderer

        if self._renderer is None:
            self._renderer = FieldRenderer(human=self.render_mode == "human")
        frame = self._renderer.draw(self.match, self._agent)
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
