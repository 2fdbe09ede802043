"""Teams that play on their beliefs: each player decides from its own world model.

With ``Match(..., decision_hook=BeliefPlay(("left",)))`` (or ``EnvConfig.belief_sides``) a side's
11 players no longer see the true state when they decide: each runs an estimator (default ``helios``) on its own
tracker slots (what it has seen, with pos_count) and the scripted team logic is evaluated once
per player on that player's believed ball, team-mates and opponents (its own pose is exact, as
for the observers). The looking of scripted players also follows the believed ball distance. So
a player that has lost the ball chases where it believes the ball is, passes go to where it
believes team-mates are, and better looking or estimation changes the game.

Frames: the estimators work in the global rcssserver frame [m]; decisions are made in each
side's own frame (attacking +x), as in :class:`~ss2d_env.core.teams.scripted.TeamPair`.
"""

from __future__ import annotations

import numpy as np

from estimators.base import Observation, check_online_estimator, checked_estimate, make_estimator

from ..core.match import DecisionHook

__all__ = ["BeliefPlay", "SIDES"]

SIDES = {"left": 0, "right": 1}


class BeliefPlay(DecisionHook):
    """The match's decision hook for belief sides: estimators of their players, per-player decisions.

    Args:
        sides: "left" and/or "right": the sides whose players decide on their beliefs.
        estimator: what each of those players estimates with (an estimator that needs no
            checkpoint: ``last_seen``, ``helios``, ``kalman`` ...).
    """

    def __init__(self, sides: tuple[str, ...] = ("left",), estimator: str = "helios") -> None:
        sides = tuple(sides)
        if not sides or not set(sides) <= set(SIDES):
            raise ValueError(f"belief_sides must hold 'left' and/or 'right', got {sides!r}")
        check_online_estimator(estimator, "belief_estimator")
        self.side_names, self.estimator = sides, estimator
        self.sides = sorted({SIDES[s] for s in sides})
        self.agents = [1 + 11 * s + i for s in self.sides for i in range(11)]

    def reset(self, match) -> None:
        """New game: a fresh estimator per belief player; nothing believed yet."""
        self.est = {a: make_estimator(self.estimator) for a in self.agents}
        for e in self.est.values():
            e.reset(params=match.params)
        self.pos = np.zeros((23, 23, 2))  # believed positions [observer, object] (global frame, m)
        self.vel = np.zeros((23, 23, 2))

    def after_sense(self, match) -> None:
        """Feed this cycle's tracker slots to every belief player's estimator."""
        for a in self.agents:
            e = self.est[a]
            e.update(Observation.from_match(match, a))
            w = checked_estimate(e, self.estimator)
            # never-seen objects (NaN): the player assumes them at the centre spot, at rest
            self.pos[a], self.vel[a] = np.nan_to_num(w.pos), np.nan_to_num(w.vel)
            self.pos[a, a], self.vel[a, a] = match.field.pos[a], match.field.vel[a]  # its own pose is exact

    def ball_distance(self, match) -> np.ndarray:
        """(22,) ball distance [m] for the scripted looking: believed for belief players, else true."""
        f = match.field
        d = np.hypot(*(f.pos[1:] - f.pos[0]).T)
        for a in self.agents:
            d[a - 1] = float(np.hypot(*(self.pos[a, 0] - f.pos[a])))
        return d

    def decide(self, match, decide_fn, sign: np.ndarray, body: np.ndarray, kind, power, direction) -> None:
        """Overwrite the belief players' commands (``kind``/``power``/``direction``, (2, 11)).

        ``decide_fn(ball, ball_vel, mates, mates_vel, body, opp)`` is the team logic on
        side-frame inputs with a leading side axis (2, ...); it is called once per belief player
        with that player's beliefs on its own side's row (the other row is ignored).
        """
        f = match.field
        ball = f.pos[0][None, :] * sign[:, 0]
        ball_vel = f.vel[0][None, :] * sign[:, 0]
        mates = f.pos[1:].reshape(2, 11, 2) * sign
        mates_vel = f.vel[1:].reshape(2, 11, 2) * sign
        opp = mates[::-1].copy()
        for a in self.agents:
            s, i = divmod(a - 1, 11)
            bp, bv = self.pos[a] * sign[s, 0], self.vel[a] * sign[s, 0]
            b, bvel, m, mv, o = ball.copy(), ball_vel.copy(), mates.copy(), mates_vel.copy(), opp.copy()
            b[s], bvel[s] = bp[0], bv[0]
            own, other = slice(1 + 11 * s, 12 + 11 * s), slice(12 - 11 * s, 23 - 11 * s)
            m[s], mv[s], o[s] = bp[own], bv[own], bp[other]
            k, pw, di = decide_fn(b, bvel, m, mv, body, o)
            kind[s, i], power[s, i], direction[s, i] = k[s, i], pw[s, i], di[s, i]
