"""The vectorised part of ``TeamPair.decide`` in one numba kernel (the numpy code in ``scripted`` is its reference).

For both teams (own frames, attacking +x) it computes what ``TeamPair.decide`` computes before
the per-player kick choice: the formation targets shifted with the ball, the chasers, dash /
turn toward the target, the idle turn to the ball, the goalie's box rule, the foul tackles
against a ball holder, and who may kick or catch (``can``). The kick and catch commands of the
players in ``can`` stay in Python (``ScriptedTeam.kick_command``: rare, and they draw from the
match's random stream). Same formulas, same order as the numpy code; transcendental functions
are libm's where numpy may use its SIMD versions, so a value can differ in the last bit and a
comparison at its threshold could rarely go the other way (tested equal on random and real
match states).

Units: metres, m/cycle, radians in; command powers and angles in protocol units (deg).
"""

from __future__ import annotations

import numpy as np

from ..commands import DASH, TACKLE, TURN
from ..kernels import njit

__all__ = ["decide_core", "side_frames", "formation_targets"]

_PI = np.pi
_TWO_PI = 2.0 * np.pi


@njit(cache=True, nogil=True, error_model="numpy")
def _wrap(a):  # pragma: no cover - compiled; (a + pi) % (2 pi) - pi as fastmath.wrap_angle
    return (a + _PI) % _TWO_PI - _PI


@njit(cache=True, nogil=True, error_model="numpy")
def _clip(x, lo, hi):  # pragma: no cover - compiled
    return min(max(x, lo), hi)


@njit(cache=True, nogil=True, error_model="numpy")
def _grid_value(grid, geom, n, s, g, i, k, bx, by):  # pragma: no cover - compiled; fitted.bilinear
    """Bilinear value ``k`` of side ``s``'s fitted table (group ``g``, player ``i``) at ball (bx, by)."""
    nx, ny = n[s, 0], n[s, 1]
    fx = min(max((bx - geom[s, 0]) / geom[s, 1], 0.0), nx - 1.0)
    fy = min(max((by - geom[s, 2]) / geom[s, 3], 0.0), ny - 1.0)
    a = min(int(fx), nx - 2)
    b = min(int(fy), ny - 2)
    u, v = fx - a, fy - b
    return ((1 - u) * (1 - v) * grid[s, g, i, a, b, k] + u * (1 - v) * grid[s, g, i, a + 1, b, k]
            + (1 - u) * v * grid[s, g, i, a, b + 1, k] + u * v * grid[s, g, i, a + 1, b + 1, k])


@njit(cache=True, nogil=True, error_model="numpy")
def _side_targets(s, ball_pos, ball_vel, opp_pos, home, follow_x, follow_y, line_offset, fitted, tx,
                  ty):  # pragma: no cover - compiled
    """Side ``s``'s formation targets (own frame) into ``tx``, ``ty`` (11,): ``TeamPair.targets``' rule.

    ``fitted`` = (use (2,) bool, group (2,) int64, table (2, 4, 11, nx, ny, 2), geometry (2, 4) x0 dx y0 dy,
    sizes (2, 2) nx ny): a side with ``use`` reads its places from its fitted table (``teams.fitted``).
    """
    bx, by = ball_pos[s, 0], ball_pos[s, 1]
    use, group, grid, geom, n = fitted
    if use[s]:
        for i in range(11):
            tx[i] = _clip(_grid_value(grid, geom, n, s, group[s], i, 0, bx, by), -52.0, 52.0)
            ty[i] = _clip(_grid_value(grid, geom, n, s, group[s], i, 1, bx, by), -33.5, 33.5)
        _goalie_shot(s, ball_pos, ball_vel, tx, ty)
        return
    # the second-last opponent's x: the second largest of 11
    first, second = -np.inf, -np.inf
    for j in range(11):
        x = opp_pos[s, j, 0]
        if x > first:
            second = first
            first = x
        elif x > second:
            second = x
    last_opp = second
    for i in range(11):
        tx[i] = home[s, i, 0]
        ty[i] = home[s, i, 1]
        if i >= 1:
            tx[i] += follow_x[s] * (bx + 10.0) + line_offset[s]
            ty[i] = ty[i] * 0.85 + follow_y[s] * by
        if 1 <= i <= 4:
            tx[i] = min(tx[i], bx - 5.0)
        if i >= 1:
            tx[i] = min(tx[i], max(last_opp + 1.0, bx + 1.0))
        tx[i] = _clip(tx[i], -50.0, 50.0)
        ty[i] = _clip(ty[i], -32.0, 32.0)
    tx[0] = -50.5 + _clip((bx + 40.0) * 0.05, 0.0, 3.0)
    ty[0] = _clip(by * 0.25, -6.0, 6.0)
    _goalie_shot(s, ball_pos, ball_vel, tx, ty)


@njit(cache=True, nogil=True, error_model="numpy")
def _goalie_shot(s, ball_pos, ball_vel, tx, ty):  # pragma: no cover - compiled
    """On a shot (the ball fast towards the own goal), the goalie's target moves to where it crosses its line."""
    bx, by = ball_pos[s, 0], ball_pos[s, 1]
    vx = ball_vel[s, 0]
    if vx < -0.5 and bx < -20.0:
        cross_y = by + ball_vel[s, 1] * (tx[0] - bx) / vx
        if abs(cross_y) < 9.0:
            ty[0] = cross_y


@njit(cache=True, nogil=True, error_model="numpy")
def decide_core(ball_pos, ball_vel, mates_pos, mates_vel, mates_body, opp_pos, home, follow_x, follow_y,
                line_offset, fitted, n_chasers, press_from_x, dash_power, walk_gain, kickable_area, inertia_moment,
                idle_turn_tol, restart_side, taker, taker_may_kick, catch_reach, opp_kick_area, tackle_dist,
                tackle_width, foul_exponent):  # pragma: no cover - compiled
    """(kind (2, 11) int8, power (2, 11), direction (2, 11), can (2, 11) bool): see the module docstring.

    ``restart_side`` -1 in play_on; ``taker`` the restart taker's index (or -1).
    """
    kind = np.full((2, 11), DASH, dtype=np.int8)
    power = np.zeros((2, 11))
    direction = np.zeros((2, 11))
    can = np.zeros((2, 11), dtype=np.bool_)
    for s in range(2):
        bx, by = ball_pos[s, 0], ball_pos[s, 1]
        # formation targets (TeamPair.targets)
        tx = np.empty(11)
        ty = np.empty(11)
        _side_targets(s, ball_pos, ball_vel, opp_pos, home, follow_x, follow_y, line_offset, fitted, tx, ty)
        # chasers: the nearest non-goalies to the ball in 3 cycles
        fx, fy = bx + ball_vel[s, 0] * 3.0, by + ball_vel[s, 1] * 3.0
        dfut = np.empty(11)
        dball = np.empty(11)
        for i in range(11):
            dball[i] = np.hypot(bx - mates_pos[s, i, 0], by - mates_pos[s, i, 1])
            dfut[i] = np.inf if i == 0 else np.hypot(fx - mates_pos[s, i, 0], fy - mates_pos[s, i, 1])
        order = np.argsort(dfut)
        n_chase = n_chasers[s] if bx > press_from_x[s] else 1
        chase = np.zeros(11, dtype=np.bool_)
        for k in range(n_chase):
            chase[order[k]] = True
        if dball[0] < 12.0 and bx < -36.0 and abs(by) < 20.0:
            chase[:] = False
            chase[0] = True
        if restart_side >= 0:
            chase[:] = False
            if s == restart_side:
                chase[taker] = True
                fx, fy = bx, by
        tol_idle = idle_turn_tol
        for i in range(11):
            gx, gy = (fx, fy) if chase[i] else (tx[i], ty[i])
            rx, ry = gx - mates_pos[s, i, 0], gy - mates_pos[s, i, 1]
            dist_t = np.hypot(rx, ry)
            pw = min(dist_t * walk_gain[s], dash_power[s])
            err = np.rad2deg(_wrap(np.arctan2(ry, rx) - mates_body[s, i]))
            speed = np.hypot(mates_vel[s, i, 0], mates_vel[s, i, 1])
            tol = 60.0 if dist_t < 3.0 else 20.0
            turn = abs(err) > tol and dist_t > 0.8
            k = DASH
            if turn:
                k = TURN
                pw = _clip(err * (1.0 + inertia_moment[s, i] * speed), -180.0, 180.0)
            elif dist_t <= 0.8:
                pw = 0.0
                ball_err = np.rad2deg(_wrap(np.arctan2(by - mates_pos[s, i, 1], bx - mates_pos[s, i, 0])
                                            - mates_body[s, i]))
                if not chase[i] and abs(ball_err) > tol_idle:
                    k = TURN
                    pw = _clip(ball_err * (1.0 + inertia_moment[s, i] * speed), -180.0, 180.0)
            kind[s, i] = k
            power[s, i] = pw
            can[s, i] = dball[i] <= kickable_area[s, i]
        if restart_side < 0:
            # foul tackles against a ball holder (TeamPair._tackles)
            opp_has = False
            for j in range(11):
                if np.hypot(opp_pos[s, j, 0] - bx, opp_pos[s, j, 1] - by) <= opp_kick_area:
                    opp_has = True
            if opp_has:
                for i in range(1, 11):
                    if can[s, i] or not dball[i] < tackle_dist + 0.5:
                        continue
                    rx, ry = bx - mates_pos[s, i, 0], by - mates_pos[s, i, 1]
                    c, sn = np.cos(mates_body[s, i]), np.sin(mates_body[s, i])
                    x = rx * c + ry * sn
                    y = -rx * sn + ry * c
                    if x <= 0.0:
                        continue
                    fail = (x / tackle_dist) ** foul_exponent + (abs(y) / tackle_width) ** foul_exponent
                    if fail < 0.1:
                        to_goal = np.arctan2(-mates_pos[s, i, 1], 52.5 - mates_pos[s, i, 0])
                        kind[s, i] = TACKLE
                        power[s, i] = np.rad2deg(_wrap(to_goal - mates_body[s, i]))
                        direction[s, i] = 1.0
        if bx < -36.0 and abs(by) < 20.0 and dball[0] <= catch_reach:
            can[s, 0] = True
    if restart_side >= 0:
        can[:, :] = False
        bx, by = ball_pos[restart_side, 0], ball_pos[restart_side, 1]
        d = np.hypot(bx - mates_pos[restart_side, taker, 0], by - mates_pos[restart_side, taker, 1])
        can[restart_side, taker] = taker_may_kick and d <= kickable_area[restart_side, taker]
    return kind, power, direction, can


@njit(cache=True, nogil=True, error_model="numpy")
def side_frames(pos, vel, body):  # pragma: no cover - compiled
    """The decision inputs in each side's own frame (the right team mirrored: x, y -> -x, -y).

    From the global (23, 2) positions, velocities and (23,) bodies [rad] (0 = ball, 1..11 left,
    12..22 right): (ball (2, 2), ball velocity (2, 2), own players (2, 11, 2), their velocities
    (2, 11, 2), their bodies (2, 11) [rad; the right's turned by pi, wrapped], the other team
    (2, 11, 2)) — what ``Match.step`` builds in numpy with ``_SIDE_SIGN``, value for value.
    """
    ball = np.empty((2, 2))
    ball_vel = np.empty((2, 2))
    mates = np.empty((2, 11, 2))
    mates_vel = np.empty((2, 11, 2))
    bodies = np.empty((2, 11))
    opp = np.empty((2, 11, 2))
    for k in range(2):
        ball[0, k], ball[1, k] = pos[0, k], -pos[0, k]
        ball_vel[0, k], ball_vel[1, k] = vel[0, k], -vel[0, k]
    for j in range(11):
        left, right = 1 + j, 12 + j
        for k in range(2):
            mates[0, j, k], mates[1, j, k] = pos[left, k], -pos[right, k]
            mates_vel[0, j, k], mates_vel[1, j, k] = vel[left, k], -vel[right, k]
            opp[0, j, k], opp[1, j, k] = pos[right, k], -pos[left, k]
        bodies[0, j] = body[left]
        bodies[1, j] = _wrap(body[right] + _PI)
    return ball, ball_vel, mates, mates_vel, bodies, opp


@njit(cache=True, nogil=True, error_model="numpy")
def formation_targets(ball_pos, ball_vel, opp_pos, home, follow_x, follow_y, line_offset, fitted):  # pragma: no cover
    """(2, 11, 2) both teams' formation targets [m, own frames]: ``TeamPair.targets``, compiled.

    The inputs as :func:`decide_core` takes them (own frames: ball (2, 2), its velocity (2, 2),
    the other team (2, 11, 2); the teams' style arrays; ``fitted`` the fitted tables' tuple).
    """
    out = np.empty((2, 11, 2))
    tx = np.empty(11)
    ty = np.empty(11)
    for s in range(2):
        _side_targets(s, ball_pos, ball_vel, opp_pos, home, follow_x, follow_y, line_offset, fitted, tx, ty)
        for i in range(11):
            out[s, i, 0], out[s, i, 1] = tx[i], ty[i]
    return out
