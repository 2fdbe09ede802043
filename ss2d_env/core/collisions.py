"""Same-step collision resolution, rcssserver 19's rule (``Stadium::collisions``, ``calcCollisionPos``).

After every object has moved, up to 10 passes are made while any pair overlaps (centre
distance < the sum of the two sizes, strictly):

- the ball and each player (in order l1..l11, r1..r11; a goalie holding the ball is skipped):
  in ``play_on`` both are moved apart from their midpoint (below); otherwise the ball stays and
  the player is put at ``ball + (player - ball)`` scaled to ``size_sum + EPS``;
- each pair of players ``i < j``: both moved apart from their midpoint;
- "moved apart": ``mid = (a + b) / 2``; each goes to ``mid + (its offset from mid)`` scaled to
  ``size_sum / 2 + EPS`` (grown by 0.01 % up to 10 times while still overlapping); two objects
  on the same point are separated along the x axis (the server draws a random angle; a
  deterministic one keeps games reproducible and happens only for exactly coincident centres);
- every object goes to the mean of the positions its collisions of the pass gave it.

Objects that collided in any pass are flagged; the caller multiplies their (decayed) velocity
by -0.1 (``MPObject::updateCollisionVel``). Positions [m] in the global frame, sizes [m].
The same function runs compiled by numba when it is installed (identical arithmetic).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["resolve", "resolve_python", "resolve_kernel", "EPS", "MAX_PASSES"]

EPS = 1.0e-10  # rcssserver's EPS
MAX_PASSES = 10


def _pair(ax, ay, bx, by, half):
    """New positions of two overlapping objects moved apart from their midpoint."""
    mx, my = (ax + bx) / 2.0, (ay + by) / 2.0
    dax, day, dbx, dby = ax - mx, ay - my, bx - mx, by - my
    ra, rb = math.sqrt(dax * dax + day * day), math.sqrt(dbx * dbx + dby * dby)
    target = half + EPS
    if (ax == bx and ay == by) or (ra < EPS and rb < EPS):
        dax, day, dbx, dby = target, 0.0, -target, 0.0
    else:
        dax, day = dax * target / ra, day * target / ra
        dbx, dby = dbx * target / rb, dby * target / rb
    need = (2.0 * half) * (2.0 * half)
    count = 0
    while count < 10:
        ex, ey = (mx + dax) - (mx + dbx), (my + day) - (my + dby)
        if ex * ex + ey * ey >= need:
            break
        dax, day, dbx, dby = dax * 1.0001, day * 1.0001, dbx * 1.0001, dby * 1.0001
        count += 1
    return mx + dax, my + day, mx + dbx, my + dby


def resolve_python(pos, size, play_on, catcher, collided, ball_collided, player_collided):
    """Resolve overlaps of ``pos`` (N, 2) in place (object 0 = the ball); set the three (N,) flag arrays.

    ``size`` (N,) radii [m]; ``play_on`` (bool) picks the ball rule; ``catcher`` the object index
    of a goalie holding the ball (-1: none). Returns the number of passes made.
    """
    n = pos.shape[0]
    acc = np.zeros((n, 2))
    cnt = np.zeros(n)
    passes = 0
    for _ in range(MAX_PASSES):
        passes += 1
        col = False
        for i in range(n):
            acc[i, 0] = 0.0
            acc[i, 1] = 0.0
            cnt[i] = 0.0
        bx, by = pos[0, 0], pos[0, 1]
        for i in range(1, n):
            if i == catcher:
                continue
            s = size[0] + size[i]
            dx, dy = pos[i, 0] - bx, pos[i, 1] - by
            if dx * dx + dy * dy < s * s:
                col = True
                ball_collided[i] = True
                if play_on:
                    ax, ay, px, py = _pair(bx, by, pos[i, 0], pos[i, 1], s / 2.0)
                else:
                    ax, ay = bx, by
                    d = math.sqrt(dx * dx + dy * dy)
                    if d == 0.0:
                        px, py = bx + s + EPS, by
                    else:
                        px, py = bx + dx * (s + EPS) / d, by + dy * (s + EPS) / d
                acc[0, 0] += ax
                acc[0, 1] += ay
                cnt[0] += 1.0
                acc[i, 0] += px
                acc[i, 1] += py
                cnt[i] += 1.0
        for i in range(1, n - 1):
            for j in range(i + 1, n):
                s = size[i] + size[j]
                dx, dy = pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1]
                if dx * dx + dy * dy < s * s:
                    col = True
                    player_collided[i] = True
                    player_collided[j] = True
                    ax, ay, bx2, by2 = _pair(pos[i, 0], pos[i, 1], pos[j, 0], pos[j, 1], s / 2.0)
                    acc[i, 0] += ax
                    acc[i, 1] += ay
                    cnt[i] += 1.0
                    acc[j, 0] += bx2
                    acc[j, 1] += by2
                    cnt[j] += 1.0
        for i in range(n):
            if cnt[i] > 0.0:
                pos[i, 0] = acc[i, 0] / cnt[i]
                pos[i, 1] = acc[i, 1] / cnt[i]
                collided[i] = True
        if not col:
            break
    return passes


try:  # the compiled twin (same source); SS2D_KERNELS=numpy keeps the Python one
    import os

    if os.environ.get("SS2D_KERNELS", "").lower() == "numpy":
        raise ImportError
    from numba import njit

    # resolve_python looks _pair up as a global: the compiled resolve gets the compiled _pair
    _pair = njit(cache=True, nogil=True)(_pair)
    _resolve_compiled = njit(cache=True, nogil=True)(resolve_python)
    COMPILED = True
except ImportError:  # pragma: no cover - numba absent
    _resolve_compiled = None
    COMPILED = False

# what other kernels call (``field_kernels.move_finish``): the compiled twin, or the Python one
resolve_kernel = _resolve_compiled if _resolve_compiled is not None else resolve_python


def resolve(pos, size, play_on, catcher, collided, ball_collided, player_collided):
    """:func:`resolve_python`, compiled when numba is installed (same arithmetic, same results)."""
    if _resolve_compiled is not None:
        return _resolve_compiled(pos, size, bool(play_on), int(catcher), collided, ball_collided, player_collided)
    return resolve_python(pos, size, play_on, catcher, collided, ball_collided, player_collided)
