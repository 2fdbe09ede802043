"""A constant-velocity Kalman filter per object, measurement noise from the quantisation.

State ``[x, y, vx, vy]`` per object (global frame, metres, metres/cycle). Prediction every
cycle: ``x += v`` and, for the ball, ``v *= ball_decay``; process noise from the acceleration
players can produce (``player_accel_max``, plus ``player_rand`` of the speed) and, for the ball,
``ball_rand`` of its speed plus occasional kicks. A sighting measures the position with the
covariance of its quantisation: along the ray the distance interval's half-width (uniform:
``/sqrt(3)``), across it the direction's +-0.5 deg; a velocity from dist_chg/dir_chg is measured
too. A sighting outside the 4-sigma gate re-initialises the track (a new identity guess or a kick).
An unseen player's velocity fades by ``coast_decay`` (0.8) per cycle and is dropped after ``coast``
(5) cycles (librcsc stops extrapolating there too): a free run rarely lasts.
Hearing: a position heard this cycle (``Observation.heard_pos``) of an object not seen this cycle
is a position measurement with ``heard_sigma`` (0.6 m per axis: the say grid, 0.63-1 m, plus the
speaker's own error), a heard velocity (``heard_vel``) one with ``heard_vel_sigma`` (0.1 m/cycle);
outside the gate it re-initialises the track, like a sighting.
``update(None)``-style missing data simply skips the correction (filterpy's convention).
"""

from __future__ import annotations

import numpy as np

from ss2d_env.core.params import ServerParams

from .base import Observation, WorldEstimate

__all__ = ["Kalman"]


class Kalman:
    """23 independent 4-state filters, vectorised (fixed 1-D/2-D shapes, no column vectors)."""

    def __init__(self, player_accel_sigma: float = 0.35, ball_accel_sigma: float = 0.6,
                 gate_sigma: float = 4.0, coast: int = 5, coast_decay: float = 0.8, heard_sigma: float = 0.6,
                 heard_vel_sigma: float = 0.1) -> None:
        if min(player_accel_sigma, ball_accel_sigma, gate_sigma, heard_sigma, heard_vel_sigma) <= 0:
            raise ValueError("Kalman: sigmas must be > 0")
        self.heard_sigma = heard_sigma
        self.heard_vel_sigma = heard_vel_sigma
        self.player_accel_sigma = player_accel_sigma
        self.ball_accel_sigma = ball_accel_sigma
        self.gate_sigma = gate_sigma
        self.coast = coast
        self.coast_decay = coast_decay
        self.reset(params=ServerParams())

    def reset(self, *, params: ServerParams | None = None, seed: int | None = None) -> None:
        """Forget the previous game."""
        self.p = params or ServerParams()
        self.x = np.zeros((23, 4))
        self.P = np.tile(np.diag([1e4, 1e4, 1.0, 1.0]), (23, 1, 1))
        self.known = np.zeros(23, bool)
        self.unseen = np.zeros(23, int)
        decay = np.ones(23)
        decay[0] = self.p.ball_decay
        self.F = np.tile(np.eye(4), (23, 1, 1))
        self.F[:, 0, 2] = 1.0
        self.F[:, 1, 3] = 1.0
        self.F[:, 2, 2] = decay
        self.F[:, 3, 3] = decay

    def _process_noise(self) -> np.ndarray:
        speed = np.hypot(self.x[:, 2], self.x[:, 3])
        sa = np.full(23, self.player_accel_sigma) + self.p.player_rand * speed
        sa[0] = self.ball_accel_sigma * 0.2 + self.p.ball_rand * speed[0]
        q = sa ** 2
        g = np.array([0.5, 0.5, 1.0, 1.0])  # position and velocity response to one cycle of accel
        Q = np.zeros((23, 4, 4))
        for a, b in ((0, 0), (1, 1), (2, 2), (3, 3), (0, 2), (2, 0), (1, 3), (3, 1)):
            Q[:, a, b] = q * g[a] * g[b]
        return Q

    def update(self, obs: Observation) -> None:
        """Predict one cycle, then correct with this cycle's sightings."""
        # like librcsc, a player unseen for more than ``coast`` cycles stops moving: constant
        # velocity is a good model for a few cycles only (players stop, turn, change runs)
        stale = self.unseen >= self.coast
        stale[0] = False
        self.x[stale, 2:] = 0.0
        coasting = (self.unseen > 0) & ~stale
        coasting[0] = False
        self.x[coasting, 2:] *= self.coast_decay  # an unseen player's run fades
        self.x = np.einsum("nij,nj->ni", self.F, self.x)
        self.P = self.F @ self.P @ self.F.transpose(0, 2, 1) + self._process_noise()
        seen = obs.seen & ~np.isnan(obs.pos[:, 0])
        seen[obs.observer] = False
        self.unseen = np.where(seen, 0, self.unseen + 1)
        if seen.any():
            self._correct(obs, seen)
        if obs.heard_pos is not None:
            heard = np.isfinite(obs.heard_pos).all(axis=1) & ~seen
            heard[obs.observer] = False
            if heard.any():
                self._hear(obs, heard)
                self.unseen[heard] = 0  # a heard run is fresh information too
        me = obs.observer
        self.x[me, :2] = obs.pos[me]
        self.x[me, 2:] = np.nan_to_num(obs.vel[me])
        self.P[me] = np.diag([1e-6, 1e-6, 1e-4, 1e-4])
        self.known[me] = True

    def _correct(self, obs: Observation, seen: np.ndarray) -> None:
        idx = np.nonzero(seen)[0]
        z = obs.pos[idx]
        rel = z - obs.self_pos
        d = np.maximum(np.hypot(rel[:, 0], rel[:, 1]), 0.1)
        u = rel / d[:, None]  # along the ray
        w = np.stack([-u[:, 1], u[:, 0]], axis=1)  # across
        de = obs.dist_error[idx] if obs.dist_error is not None else 0.05 * d
        s_r = np.maximum(de, 0.05) / np.sqrt(3.0)
        s_t = d * np.deg2rad(0.5) / np.sqrt(3.0) + 0.02
        R = (s_r ** 2)[:, None, None] * np.einsum("ni,nj->nij", u, u) + (s_t ** 2)[:, None, None] * np.einsum(
            "ni,nj->nij", w, w)
        has_v = (obs.vel_count[idx] == 0) & ~np.isnan(obs.vel[idx, 0])
        fresh = ~self.known[idx]
        # gate: far outside the prediction -> re-initialise (new identity guess, kick, ...)
        innov = z - self.x[idx, :2]
        S = self.P[idx, :2, :2] + R
        m2 = np.einsum("ni,nij,nj->n", innov, np.linalg.inv(S), innov)
        reinit = fresh | (m2 > self.gate_sigma ** 2)
        for n, j in enumerate(idx):
            if reinit[n]:
                self.x[j, :2] = z[n]
                self.x[j, 2:] = obs.vel[j] if has_v[n] else 0.0
                self.P[j] = np.zeros((4, 4))
                self.P[j, :2, :2] = R[n]
                self.P[j, 2:, 2:] = np.eye(2) * (0.05 if has_v[n] else 1.0)
                self.known[j] = True
                continue
            if has_v[n]:
                H = np.eye(4)
                rv = (0.02 * d[n] / np.sqrt(3.0) + 0.02) ** 2 + (d[n] * np.deg2rad(0.05)) ** 2
                Rn = np.zeros((4, 4))
                Rn[:2, :2] = R[n]
                Rn[2:, 2:] = np.eye(2) * rv
                zn = np.r_[z[n], obs.vel[j]]
            else:
                H = np.eye(4)[:2]
                Rn = R[n]
                zn = z[n]
            Pj = self.P[j]
            Sn = H @ Pj @ H.T + Rn
            K = Pj @ H.T @ np.linalg.inv(Sn)
            self.x[j] = self.x[j] + K @ (zn - H @ self.x[j])
            self.P[j] = (np.eye(4) - K @ H) @ Pj

    def _hear(self, obs: Observation, heard: np.ndarray) -> None:
        """Correct with heard positions (and velocities) as measurements of known noise (see the module doc)."""
        sp, sv = self.heard_sigma ** 2, self.heard_vel_sigma ** 2
        for j in np.nonzero(heard)[0]:
            z = obs.heard_pos[j]
            v = obs.heard_vel[j] if obs.heard_vel is not None else np.full(2, np.nan)
            has_v = bool(np.isfinite(v).all())
            innov = z - self.x[j, :2]
            S = self.P[j, :2, :2] + np.eye(2) * sp
            if not self.known[j] or float(innov @ np.linalg.solve(S, innov)) > self.gate_sigma ** 2:
                self.x[j] = np.r_[z, v if has_v else np.zeros(2)]
                self.P[j] = np.diag([sp, sp, sv if has_v else 1.0, sv if has_v else 1.0])
                self.known[j] = True
                continue
            H = np.eye(4) if has_v else np.eye(4)[:2]
            R = np.diag([sp, sp, sv, sv]) if has_v else np.eye(2) * sp
            zn = np.r_[z, v] if has_v else z
            Pj = self.P[j]
            K = Pj @ H.T @ np.linalg.inv(H @ Pj @ H.T + R)
            self.x[j] = self.x[j] + K @ (zn - H @ self.x[j])
            self.P[j] = (np.eye(4) - K @ H) @ Pj

    def predict(self) -> WorldEstimate:
        """Posterior means; never-seen objects are missing (NaN, error inf)."""
        pos = np.where(self.known[:, None], self.x[:, :2], np.nan)
        vel = np.where(self.known[:, None], self.x[:, 2:], np.nan)
        err = np.where(self.known, np.sqrt(np.maximum(self.P[:, 0, 0] + self.P[:, 1, 1], 0.0)), np.inf)
        return WorldEstimate(pos, vel, err)
