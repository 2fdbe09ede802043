"""View policies (where and how wide to look) with one interface, for baselines and evaluation.

``policy.act(match, agent) -> (view_width, neck_deg)``: the view width (0 narrow, 1 normal,
2 wide) to request now and the wanted neck angle [deg, relative to the body] or NaN for the
scripted neck. Baselines: fixed widths, round robin, random, and HELIOS's heuristics
(``View_Tactical`` + ``Neck_ScanPlayers``, ESTIMATION_NOTES.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ss2d_env.core.commands import turn_neck_to
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.sensor import half_cone_rad

__all__ = ["ViewPolicy", "FixedWidth", "RoundRobin", "RandomView", "HeliosView", "WideScan", "SB3Policy",
           "make_policy", "look_commands", "POLICIES", "LEARNED_PATH",
           "LEARNED_TEAM_PATH"]


class ViewPolicy:
    """Base class: ``reset(seed)`` per episode, ``act(match, agent)`` per cycle."""

    name = "policy"

    def reset(self, seed: int | None = None) -> None:
        """Start an episode."""

    def act(self, match, agent: int) -> tuple[int, float]:
        """(view width 0/1/2, wanted neck [deg] or NaN)."""
        raise NotImplementedError

    def act_many(self, match, agents: list[int]) -> list[tuple[int, float]]:
        """``act`` for several agents (one policy instance may serve a whole team)."""
        return [self.act(match, a) for a in agents]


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
        """Every agent starts with narrow."""
        self.width = {}

    def act(self, match, agent: int) -> tuple[int, float]:
        """Next width after each see."""
        w = self.width.get(agent, 0)
        if match.saw[agent]:
            w = (w + 1) % 3
        self.width[agent] = w
        return w, math.nan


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
        half = float(half_cone_rad(width, match.params))
        known = tr.pos_count[row] < COUNT_MAX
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


class WideScan(ViewPolicy):
    """Wide, and the neck to the other side (+90 / -90 deg) after each see: 360 deg every two sees.

    Not one of HELIOS's behaviours: a hand-made baseline that shows how much the neck alone buys.
    Stateless (it reads the current neck), so it can also label states it did not lead to.
    """

    name = "wide_scan"

    def act(self, match, agent: int) -> tuple[int, float]:
        """Wide; flip the neck side whenever a see arrived, else hold it."""
        side = 1.0 if match.field.neck[agent] >= 0.0 else -1.0
        return 2, 90.0 * (-side if match.saw[agent] else side)


class SB3Policy(ViewPolicy):
    """A trained view policy (PPO or DQN from experiments/train_view_*.py), loaded without unpickling.

    ``path``: ``X.safetensors`` (+ ``X.policy.json``, written by the training scripts beside
    ``X.zip``) or a stable-baselines3 ``X.zip``, read by :mod:`ss2d_env.view.rl.policy_file`
    (nothing from the file is executed; the actions are SB3's deterministic ones). Its action
    space decides the meaning: Discrete(3) width, or MultiDiscrete([3, N]) width and one of N
    neck angles in ``linspace(-90, 90, N)``. A flat Discrete(3 N) space (DQN) is read as width
    ``a // N``, neck ``a % N``. If ``X.normalize.json`` lies beside (training behind
    VecNormalize), observations are normalised with it first.
    """

    def __init__(self, path: str, name: str | None = None) -> None:
        from ss2d_env.envs.common import OBS_SIZE, neck_targets
        from ss2d_env.view.rl.normalize import ObsNormalizer, normalizer_path
        from ss2d_env.view.rl.policy_file import load_policy

        self.net = load_policy(path)
        spec = self.net.spec
        if spec.obs_size != OBS_SIZE:
            raise ValueError(f"{path}: observation shape ({spec.obs_size},), SS2DVision-v0 has ({OBS_SIZE},)")
        self.name = name or str(path)
        norm = normalizer_path(path)
        self.normalize = ObsNormalizer.load(norm) if norm.exists() else None
        if self.normalize is not None and self.normalize.mean.shape != (OBS_SIZE,):
            raise ValueError(f"{norm}: normaliser of shape {self.normalize.mean.shape}, expected ({OBS_SIZE},)")
        self.flat_necks, self.necks = 0, None
        nvec = spec.nvec
        if spec.multi:
            if nvec[0] != 3 or len(nvec) > 2 or (len(nvec) == 2 and nvec[1] < 1):
                raise ValueError(f"{path}: MultiDiscrete({list(nvec)}) is not [3] or [3, N] (width, neck)")
            if len(nvec) == 2:
                self.necks = neck_targets(nvec[1])
        elif nvec[0] != 3:
            if nvec[0] % 3:
                raise ValueError(f"{path}: Discrete({nvec[0]}) is not 3 widths x N necks")
            self.flat_necks = nvec[0] // 3
            self.necks = neck_targets(self.flat_necks)

    def _actions(self, obs: np.ndarray) -> np.ndarray:
        o = np.asarray(obs, dtype=np.float32)
        if self.normalize is not None:
            o = self.normalize(o)
        return self.net(o)  # (B, 1) or (B, 2)

    def act(self, match, agent: int) -> tuple[int, float]:
        """The policy's action on the agent's observation."""
        return self.act_many(match, [agent])[0]

    def predict(self, obs: np.ndarray) -> np.ndarray:
        """The action for raw SS2DVision-v0 observation(s), in the env's ``MultiDiscrete([3, N])`` form.

        Use it in a plain env loop: ``env = gym.make("SS2DVision-v0", neck_bins=N)`` with the
        policy's N (``policy.neck_bins``); a flat DQN action is unflattened.
        """
        a = self._actions(obs)
        if self.flat_necks:
            a = np.concatenate(np.divmod(a, self.flat_necks), axis=1)
        if a.shape[1] == 1:
            a = a[:, 0]
        return a[0] if np.ndim(obs) == 1 else a

    @property
    def neck_bins(self) -> int:
        """N of the policy's neck angles (0: width only)."""
        return 0 if self.necks is None else len(self.necks)

    def act_many(self, match, agents: list[int]) -> list[tuple[int, float]]:
        """One batched forward pass for several agents."""
        from ss2d_env.envs.common import observe

        out = []
        for a in self._actions(np.stack([observe(match, a) for a in agents])):
            if self.flat_necks:
                w, n = divmod(int(a[0]), self.flat_necks)
                out.append((w, float(self.necks[n])))
            else:
                out.append((int(a[0]), float(self.necks[int(a[1])]) if self.necks is not None else math.nan))
        return out


# safetensors + .policy.json converted from the SB3 zips beside them (kept for fine-tuning)
LEARNED_PATH = Path(__file__).parent / "data" / "learned_view.safetensors"  # DQN, left_9's estimation error
LEARNED_TEAM_PATH = Path(__file__).parent / "data" / "learned_team_view.safetensors"  # team PPO, on beliefs


def _shipped(path: Path, name: str) -> SB3Policy:
    if not path.exists():
        raise FileNotFoundError(f"the shipped policy {path} is missing from this installation")
    return SB3Policy(str(path), name=name)


def look_commands(match, choices: dict[int, tuple[int, float]]) -> tuple[np.ndarray, np.ndarray]:
    """``Match.step`` view and neck arrays from ``{agent: (width, wanted neck [deg] or NaN)}``.

    The wanted neck angle (relative to the body) becomes a turn_neck moment from the current
    neck; NaN keeps the scripted neck, agents not named keep the scripted look.
    """
    view, neck = np.full(23, -1), np.full(23, np.nan)
    for a, (w, wanted) in choices.items():
        view[a] = w
        if not np.isnan(wanted):
            neck[a] = turn_neck_to(wanted, match.field.neck[a])
    return view, neck


POLICIES = {"narrow": lambda: FixedWidth(0), "normal": lambda: FixedWidth(1), "wide": lambda: FixedWidth(2),
            "round_robin": RoundRobin, "random": RandomView, "helios": HeliosView, "wide_scan": WideScan,
            "learned": lambda: _shipped(LEARNED_PATH, "learned"),
            "learned_team": lambda: _shipped(LEARNED_TEAM_PATH, "learned_team")}


def make_policy(name: str) -> ViewPolicy:
    """A baseline by name, or a trained policy by the path of its ``.safetensors`` or SB3 ``.zip``.

    Shipped with the package (docs/view.md says how they were trained and what they measure):
    ``learned`` (``data/learned_view.safetensors``, DQN, trained on left_9's estimation error) and
    ``learned_team`` (``data/learned_team_view.safetensors``, one PPO policy for a whole team,
    trained while the team played on its beliefs). Policy files are read without unpickling.
    """
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"empty view policy name {name!r}; known: {sorted(POLICIES)} or a .safetensors/.zip path")
    if name.endswith((".zip", ".safetensors")):
        return SB3Policy(name)
    if name not in POLICIES:
        raise ValueError(f"unknown view policy {name!r}; known: {sorted(POLICIES)} or a .safetensors/.zip path")
    return POLICIES[name]()
