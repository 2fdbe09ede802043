"""View policies (where and how wide to look) with one interface, for baselines and evaluation.

``policy.act(match, agent) -> (view_width, neck_deg)``: the view width (0 narrow, 1 normal,
2 wide) to request now and the wanted neck angle [deg, relative to the body] or NaN for the
scripted neck. Baselines: fixed widths, round robin, random, and HELIOS's heuristics
(``View_Tactical`` + ``Neck_ScanPlayers``, ESTIMATION_NOTES.md).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ViewPolicy", "FixedWidth", "RoundRobin", "RandomView", "HeliosView", "SB3Policy", "make_policy",
           "POLICIES"]


class ViewPolicy:
    """Base class: ``reset(seed)`` per episode, ``act(match, agent)`` per cycle."""

    name = "policy"

    def reset(self, seed: int | None = None) -> None:
        """Start an episode."""

    def act(self, match, agent: int) -> tuple[int, float]:
        """(view width 0/1/2, wanted neck [deg] or NaN)."""
        raise NotImplementedError


class FixedWidth(ViewPolicy):
    """Always the same width; the scripted neck."""

    def __init__(self, width: int) -> None:
        if width not in (0, 1, 2):
            raise ValueError(f"width must be 0, 1 or 2, got {width!r}")
        self.width = width
        self.name = ("narrow", "normal", "wide")[width]

    def act(self, match, agent: int) -> tuple[int, float]:
        """The fixed width."""
        return self.width, math.nan


class RoundRobin(ViewPolicy):
    """narrow, normal, wide, narrow, ... one width per see."""

    name = "round_robin"

    def reset(self, seed: int | None = None) -> None:
        """Start with narrow."""
        self.width = 0

    def act(self, match, agent: int) -> tuple[int, float]:
        """Next width after each see."""
        if match.saw[agent]:
            self.width = (self.width + 1) % 3
        return self.width, math.nan


class RandomView(ViewPolicy):
    """A uniformly random width each cycle (seeded)."""

    name = "random"

    def reset(self, seed: int | None = None) -> None:
        """Seed the draws."""
        self.rng = np.random.default_rng(seed)

    def act(self, match, agent: int) -> tuple[int, float]:
        """A random width."""
        return int(self.rng.integers(3)), math.nan


class HeliosView(ViewPolicy):
    """HELIOS base: ``View_Tactical`` width and ``Neck_ScanPlayers`` neck, on the agent's beliefs.

    Width: wide if the ball is unknown or farther than 40 m, normal beyond 20 m, else narrow
    (synchronised with the see cycle). Neck: among candidate neck angles, the cone that
    maximises the sum over believed players inside it of ``(seen_pos_count + 1)^2 *
    exp(-d^2 / (2 * 20^2))`` (d: distance from the agent).
    """

    name = "helios"

    def act(self, match, agent: int) -> tuple[int, float]:
        """Width from the believed ball distance, neck by the scan score."""
        tr = match.tracker
        row = agent - 1
        me = match.field.pos[agent]
        ball_known = tr.pos_count[row, 0] < 10
        d_ball = float(np.hypot(*(tr.pos[row, 0] - me))) if ball_known else math.inf
        width = 2 if d_ball > 40.0 else 1 if d_ball > 20.0 else 0
        half = math.radians((30.0, 60.0, 90.0)[width])
        known = tr.pos_count[row] < 1000
        known[0] = known[agent] = False
        if not known.any():
            return width, math.nan
        rel = tr.pos[row, known] - me
        d = np.hypot(rel[:, 0], rel[:, 1])
        weight = (tr.seen_pos_count[row, known] + 1.0) ** 2 * np.exp(-(d ** 2) / (2 * 20.0 ** 2))
        ang = np.arctan2(rel[:, 1], rel[:, 0])
        body = match.field.body[agent]
        best, best_neck = -1.0, math.nan
        for neck in np.linspace(-90.0, 90.0, 13):
            face = body + math.radians(neck)
            inside = np.abs(np.angle(np.exp(1j * (ang - face)))) < half
            score = float(weight[inside].sum())
            if score > best:
                best, best_neck = score, float(neck)
        return width, best_neck


class SB3Policy(ViewPolicy):
    """A trained stable-baselines3 policy (``.zip`` from experiments/train_view_ppo.py).

    Its action space decides the meaning: Discrete(3) width, or MultiDiscrete([3, N]) width and
    one of N neck angles in ``linspace(-90, 90, N)``.
    """

    def __init__(self, path: str) -> None:
        from stable_baselines3 import PPO

        from .envs.common import neck_targets

        try:
            self.model = PPO.load(path, device="cpu")
        except (ValueError, OSError, KeyError) as exc:
            raise ValueError(f"{path}: not a loadable stable-baselines3 PPO policy ({exc})") from None
        self.name = str(path)
        space = self.model.action_space
        self.necks = neck_targets(int(space.nvec[1])) if hasattr(space, "nvec") and len(space.nvec) > 1 else None

    def act(self, match, agent: int) -> tuple[int, float]:
        """The policy's action on the agent's observation."""
        from .envs.common import observe

        action, _ = self.model.predict(observe(match, agent), deterministic=True)
        a = np.atleast_1d(action)
        return int(a[0]), float(self.necks[int(a[1])]) if self.necks is not None else math.nan


POLICIES = {"narrow": lambda: FixedWidth(0), "normal": lambda: FixedWidth(1), "wide": lambda: FixedWidth(2),
            "round_robin": RoundRobin, "random": RandomView, "helios": HeliosView}


def make_policy(name: str) -> ViewPolicy:
    """A baseline by name, or a trained policy by the path of its ``.zip``.

    (The name ``learned`` is reserved for a policy shipped with the package; none is shipped yet.)
    """
    if name.endswith(".zip"):
        import os

        if not os.path.exists(name):
            raise FileNotFoundError(f"policy file not found: {name}")
        return SB3Policy(name)
    if name not in POLICIES:
        raise ValueError(f"unknown view policy {name!r}; known: {sorted(POLICIES)}")
    return POLICIES[name]()
