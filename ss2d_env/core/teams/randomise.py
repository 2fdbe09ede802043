"""Style randomisation for training data: roles permuted across unums, the formation jittered.

A learned estimator trained on one team's games learns *that* team: where its unum 5 stands for a
given ball. Against a new team that prior is wrong. Randomising the teams of the training games
(``MatchConfig.permute_roles``, ``MatchConfig.formation_jitter``) teaches a model what holds for
every team instead (how far a player can have moved, how a formation follows the ball).

Per game and side, from a stream of its own (seeded from the match's sensor seed, so that the
same seed gives the same game and a game without randomisation draws nothing):

* ``permute_roles``: the ten field players' places are shuffled across unums 2..11 (the goalie,
  unum 1, keeps its own): unum ``k`` plays the role of unum ``perm[k]`` in every play-mode group,
  at kick-off and in the scripted formation;
* ``formation_jitter`` sigma [m]: each field player's places get one constant offset per game,
  drawn N(0, sigma^2) per axis (own frame), clipped to the field; kick-off places are shifted the
  same way and kept in the own half, outside the centre circle.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .fitted import FittedFormation

__all__ = ["randomise_style", "role_permutation"]

HALF_LENGTH = 52.5  # [m]
HALF_WIDTH = 34.0  # [m]
KICKOFF_MARGIN = 0.5  # [m] kick-off places stay this far inside the own half
CENTRE_CIRCLE = 9.15  # [m] the opponents' distance at a kick-off (the kicker's side stands outside too)


def role_permutation(rng: np.random.Generator, permute: bool) -> np.ndarray:
    """(11,) index: unum ``k+1`` takes the places of unum ``perm[k]+1``; the goalie (index 0) keeps its own."""
    perm = np.arange(11)
    if permute:
        perm[1:] = 1 + rng.permutation(10)
    return perm


def _clip_field(xy: np.ndarray) -> np.ndarray:
    out = xy.copy()
    out[..., 0] = np.clip(out[..., 0], -HALF_LENGTH, HALF_LENGTH)
    out[..., 1] = np.clip(out[..., 1], -HALF_WIDTH, HALF_WIDTH)
    return out


def _kickoff_place(xy: np.ndarray) -> np.ndarray:
    """Kick-off places (11, 2) [m, own frame] kept in the own half and outside the centre circle."""
    out = _clip_field(xy)
    out[:, 0] = np.minimum(out[:, 0], -KICKOFF_MARGIN)
    r = np.hypot(out[:, 0], out[:, 1])  # >= KICKOFF_MARGIN > 0
    inside = r < CENTRE_CIRCLE
    out[inside] *= (CENTRE_CIRCLE / r[inside])[:, None]
    return out


def randomise_style(style, rng: np.random.Generator, *, permute_roles: bool, formation_jitter: float):
    """A copy of ``style`` (a ``TeamStyle``) with its roles permuted and its places jittered.

    ``formation_jitter`` [m] is the standard deviation of each field player's offset. With neither
    option the style itself is returned and ``rng`` is not drawn from.
    """
    if not permute_roles and formation_jitter == 0.0:
        return style
    if formation_jitter < 0 or not np.isfinite(formation_jitter):
        raise ValueError(f"formation_jitter must be a finite number >= 0 [m], got {formation_jitter!r}")
    perm = role_permutation(rng, permute_roles)
    offset = rng.normal(0.0, formation_jitter, (11, 2)) if formation_jitter > 0 else np.zeros((11, 2))
    offset[0] = 0.0  # the goalie keeps its goal
    formation = _clip_field(np.asarray(style.formation, dtype=np.float64)[perm] + offset)
    changes = {"formation": tuple(map(tuple, formation))}
    if style.fitted is not None:
        f = style.fitted
        table = _clip_field(f.table[:, perm] + offset[None, :, None, None, :])
        changes["fitted"] = FittedFormation(table, f.x0, f.x1, f.y0, f.y1)
    if len(style.kickoff):
        kickoff = np.asarray(style.kickoff, dtype=np.float64)[perm] + offset
        changes["kickoff"] = tuple(map(tuple, _kickoff_place(kickoff)))
    return replace(style, **changes)
