"""Teams that play on their beliefs: each player decides from its own world model.

With ``MatchConfig.belief_sides`` a side's 11 players no longer see the true state when they
decide: each runs an estimator (``MatchConfig.belief_estimator``, default ``helios``) on its own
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

__all__ = ["BeliefPlay", "tracker_observation"]

SIDES = {"left": 0, "right": 1}


def tracker_observation(match, agent: int):
    """The estimator input (``estimators.base.Observation``) of object ``agent`` (1..22) now."""
    from estimators.base import Observation

    tr, row = match.tracker, agent - 1
    return Observation.from_arrays(match.cycle, agent, tr.pos[row], tr.vel[row], tr.body[row], tr.counts[:, row],
                                   tr.seen[row], tr.ident[row], saw=bool(match.saw[agent]),
                                   view_width=int(match.view_width[agent]),
                                   face=float(match.field.body[agent] + match.field.neck[agent]),
                                   dist_error=tr.dist_error[row])


class BeliefPlay:
    """Estimators of the belief sides' players and their per-player decisions."""

    def __init__(self, match, sides: tuple[str, ...], estimator: str) -> None:
        from estimators.base import make_estimator

        self.sides = sorted({SIDES[s] for s in sides})
        self.agents = [1 + 11 * s + i for s in self.sides for i in range(11)]
        self.est = {a: make_estimator(estimator) for a in self.agents}
        for e in self.est.values():
            e.reset(params=match.params)
        self.pos = np.zeros((23, 23, 2))  # believed positions [observer, object] (global frame, m)
        self.vel = np.zeros((23, 23, 2))

    def update(self, match) -> None:
        """Feed this cycle's tracker slots to every belief player's estimator."""
        for a in self.agents:
            e = self.est[a]
            e.update(tracker_observation(match, a))
            w = e.predict()
            self.pos[a], self.vel[a] = w.pos, w.vel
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
