"""Where the scripted players turn their necks: helios-base's ``Neck_TurnToBallOrScan(0)``, vectorised.

Read in librcsc's public source (``neck_turn_to_ball_or_scan``, ``basic_actions`` Neck_TurnToBall,
``neck_scan_field``, ``neck_scan_players``), reimplemented. Each cycle, for each player, from its
own world model (``core.tracker``):

- the ball was seen in this cycle's see (its ``pos_count`` is 0) -> **scan** (``Neck_ScanField``):
  if the world model knows all 21 other players, the neck angle in the whole neck range whose
  cone holds the most valuable players (``Neck_ScanPlayers``), else the angle whose cone holds
  the directions not looked at for longest (``calcAngleDefault`` on the 72 direction sectors);
- else -> **turn to the ball** (``Neck_TurnToBall``): the same player choice restricted to the
  neck angles that keep the ball expected next cycle ``view_half = width / 2 - 10`` deg inside
  the next cone (when the 11 opponents are known), else whichever end of that window sees the
  older directions.

The value of a cone (``Neck_ScanPlayers::calculate_score``): over the other players the world
model knows, expected next cycle at ``pos + vel``, those inside the cone narrowed by 5 deg on each
side count ``(seen_pos_count + 1)^2 * exp(-d^2 / (2 * 20^2))`` (``d`` [m] their believed distance
now); the sum is multiplied by ``1 + buffer / 90``, ``buffer`` the smallest angle [deg] between a
counted player and the cone's edges (at most 90). Candidate neck angles step through the window
as librcsc's ``get_best_angle`` (37 of them, the first best kept). Left out: the doubled value of
teammates ahead of the ball when our team holds it (it needs librcsc's intercept table) and the
ghost counts.

Direction sectors (:class:`DirCounts`, librcsc's ``dirCount``): 72 sectors of 5 deg around each
player, each counting the cycles since it was inside a see's cone (capped at 10).

Angles are degrees; neck angles are relative to the body expected next cycle; positions are
metres in one frame (any, the same for all inputs).
"""

from __future__ import annotations

import numpy as np

from ..kernels import AVAILABLE, njit

__all__ = ["SCAN_SIGMA", "N_CANDIDATES", "N_SECTORS", "DirCounts", "best_neck", "best_neck_numpy", "look_inputs",
           "neck_targets", "look_all"]

SCAN_SIGMA = 20.0  # [m] distance scale of a player's value (exp(-d^2 / (2 * 20^2)))
N_CANDIDATES = 37  # neck angles tried between the window's ends (librcsc: range / 36 steps)
EDGE = 5.0  # [deg] the cone is narrowed by this on each side when counting players
BALL_MARGIN = 10.0  # [deg] the ball is kept this far inside the cone's edge when turning to it
N_SECTORS = 72  # direction sectors of 5 deg
SECTOR_CAP = 10  # cycles: a sector's count stops there
_STEPS = np.linspace(0.0, 1.0, N_CANDIDATES)
_SECTOR_DEG = 360.0 / N_SECTORS
_SECTOR_CENTRES = -180.0 + _SECTOR_DEG * (np.arange(N_SECTORS) + 0.5)  # [deg, global]


def _wrap_deg(a: np.ndarray) -> np.ndarray:
    """Angles [deg] within (-540, 540) to [-180, 180] with one correction each way."""
    a = np.where(a > 180.0, a - 360.0, a)
    return np.where(a < -180.0, a + 360.0, a)


class DirCounts:
    """Each player's 72 direction sectors: cycles since each was inside one of its see cones (capped at 10)."""

    def __init__(self, n_players: int = 22) -> None:
        self.count = np.full((n_players, N_SECTORS), float(SECTOR_CAP))

    def update(self, face_deg: np.ndarray, half_width_deg: np.ndarray, saw: np.ndarray) -> None:
        """One cycle: every count + 1 (capped), then the sectors whose centre lies in a see's cone set to 0.

        ``face_deg`` (P,) the face direction of the see [deg, global]; ``half_width_deg`` (P,) half its cone;
        ``saw`` (P,) whether the player saw this cycle.
        """
        if AVAILABLE:
            _dir_update_compiled(self.count, np.ascontiguousarray(face_deg, dtype=np.float64),
                                 np.ascontiguousarray(half_width_deg, dtype=np.float64),
                                 np.ascontiguousarray(saw, dtype=np.bool_), float(SECTOR_CAP), _SECTOR_CENTRES)
            return
        self.update_numpy(face_deg, half_width_deg, saw)

    def update_numpy(self, face_deg: np.ndarray, half_width_deg: np.ndarray, saw: np.ndarray) -> None:
        """:meth:`update` in numpy (the reference of the compiled update)."""
        np.minimum(self.count + 1.0, SECTOR_CAP, out=self.count)
        off = np.abs(_wrap_deg(_SECTOR_CENTRES[None, :] - _wrap_deg(np.asarray(face_deg))[:, None]))
        self.count[(off < np.asarray(half_width_deg)[:, None]) & np.asarray(saw, dtype=bool)[:, None]] = 0.0


def _window(ball_rel_deg, half_width_deg, ball_seen, neck_min, neck_max):
    """(lo, hi) of the candidate neck angles: the whole range when scanning, the ball window otherwise."""
    view_half = np.maximum(0.0, half_width_deg - BALL_MARGIN)
    lo = np.where(ball_seen, neck_min, np.clip(ball_rel_deg - view_half, neck_min, neck_max))
    hi = np.where(ball_seen, neck_max, np.clip(ball_rel_deg + view_half, neck_min, neck_max))
    return lo, hi


def best_neck_numpy(players_next: np.ndarray, self_pos: np.ndarray, body_next_deg: np.ndarray,
                    half_width_deg: np.ndarray, known_next: np.ndarray, known_pos: np.ndarray,
                    seen_count: np.ndarray, known: np.ndarray, all_known: np.ndarray, opp_known: np.ndarray,
                    dir_count: np.ndarray, ball_rel_deg: np.ndarray, ball_seen: np.ndarray, *,
                    neck_min: float = -90.0, neck_max: float = 90.0) -> np.ndarray:
    """The neck angle [deg, relative to the next body] each player wants at its next see (numpy reference).

    Args:
        players_next: (P, 2) each looking player's own position expected next cycle [m].
        self_pos: (P, 2) its position now [m].
        body_next_deg: (P,) its body direction expected next cycle [deg, global].
        half_width_deg: (P,) half of its next view cone [deg].
        known_next: (P, M, 2) the positions its world model expects next cycle for M objects [m].
        known_pos: (P, M, 2) their believed positions now [m].
        seen_count: (P, M) their ``seen_pos_count`` [cycles].
        known: (P, M) True where the object counts (a known other player; False for self, ball).
        all_known: (P,) the world model knows all 21 other players (players may be scored).
        opp_known: (P,) it knows the 11 opponents (the ball window may be scored by players).
        dir_count: (P, 72) its direction sectors (:class:`DirCounts`), sector k centred at
            ``-180 + 5 * (k + 0.5)`` deg.
        ball_rel_deg: (P,) the ball expected next cycle, relative to the next body [deg].
        ball_seen: (P,) True where this cycle's see showed the ball (scan), else turn to it.

    Returns:
        (P,) neck angles within ``[neck_min, neck_max]``.
    """
    body = _wrap_deg(body_next_deg)
    rel = known_next - players_next[:, None, :]
    now = known_pos - self_pos[:, None, :]
    dist2 = np.einsum("pmk,pmk->pm", now, now)
    weight = np.where(known, (seen_count + 1.0) ** 2 * np.exp(-dist2 / (2.0 * SCAN_SIGMA ** 2)), 0.0)
    rel_dir = _wrap_deg(np.rad2deg(np.arctan2(rel[..., 1], rel[..., 0])) - body[:, None])
    lo, hi = _window(ball_rel_deg, half_width_deg, ball_seen, neck_min, neck_max)
    cand = lo[:, None] + (hi - lo)[:, None] * _STEPS[None, :]  # (P, C)
    off = _wrap_deg(rel_dir[:, None, :] - cand[:, :, None])  # (P, C, M)
    half = half_width_deg[:, None, None]
    inside = (np.abs(off) < half - EDGE) & (weight[:, None, :] != 0.0)
    buf = np.minimum(np.abs(off + half), np.abs(off - half))  # to the cone's edges
    buffer = np.minimum(90.0, np.where(inside, buf, np.inf).min(axis=2))
    scores = np.einsum("pcm,pm->pc", inside, weight) * (1.0 + buffer / 90.0)
    rows = np.arange(len(cand))
    pick = np.argmax(scores, axis=1)
    by_players = cand[rows, pick]
    # the direction sectors: the cone centred on each candidate (scan) or on the window's ends (ball)
    sector_rel = _wrap_deg(_SECTOR_CENTRES[None, :] - body[:, None])  # (P, 72)
    sec = _wrap_deg(sector_rel[:, None, :] - cand[:, :, None])  # (P, C, 72)
    sector_sum = np.einsum("pcs,ps->pc", np.abs(sec) < half, dir_count)
    by_sectors = cand[rows, np.argmax(sector_sum, axis=1)]
    ends = np.where(sector_sum[:, 0] > sector_sum[:, -1], lo, hi)
    scored = np.where(ball_seen, all_known, opp_known) & (scores[rows, pick] > 1e-5)
    return np.where(scored, by_players, np.where(ball_seen, by_sectors, ends))


@njit(cache=True, nogil=True, error_model="numpy")
def _wrap1(a):  # pragma: no cover - compiled
    if a > 180.0:
        a -= 360.0
    if a < -180.0:
        a += 360.0
    return a


@njit(cache=True, nogil=True, error_model="numpy")
def _best_neck_compiled(players_next, self_pos, body_next_deg, half_width_deg, known_next, known_pos, seen_count,
                        known, all_known, opp_known, dir_count, ball_rel_deg, ball_seen, neck_min, neck_max,
                        steps, sector_centres):  # pragma: no cover - compiled
    n_p, n_m = known.shape
    n_c = steps.shape[0]
    n_s = sector_centres.shape[0]
    neck = np.empty(n_p)
    weight = np.zeros(n_m)
    rel_dir = np.zeros(n_m)
    prefix = np.zeros(2 * n_s + 1)
    cands, accs, buffers = np.empty(n_c), np.empty(n_c), np.empty(n_c)
    two_sigma2 = 2.0 * SCAN_SIGMA * SCAN_SIGMA
    narrow = neck_min >= -90.0 and neck_max <= 90.0  # the candidates' range (the fast count's condition)
    for i in range(n_p):
        body = _wrap1(body_next_deg[i])
        half = half_width_deg[i]
        view_half = max(0.0, half - BALL_MARGIN)
        if ball_seen[i]:
            lo, hi = neck_min, neck_max
        else:
            lo = min(max(ball_rel_deg[i] - view_half, neck_min), neck_max)
            hi = min(max(ball_rel_deg[i] + view_half, neck_min), neck_max)
        players = all_known[i] if ball_seen[i] else opp_known[i]
        best, best_c = -1.0, lo
        if players:
            for m in range(n_m):
                weight[m] = 0.0
                if known[i, m]:
                    nx = known_pos[i, m, 0] - self_pos[i, 0]
                    ny = known_pos[i, m, 1] - self_pos[i, 1]
                    weight[m] = (seen_count[i, m] + 1.0) ** 2 * np.exp(-(nx * nx + ny * ny) / two_sigma2)
                    dx = known_next[i, m, 0] - players_next[i, 0]
                    dy = known_next[i, m, 1] - players_next[i, 1]
                    rel_dir[m] = _wrap1(np.rad2deg(np.arctan2(dy, dx)) - body)
            # members outside, candidates inside: each candidate's sum still adds the members in
            # order (the same float result), and the inner loop has no dependency to vectorise
            for c in range(n_c):
                cands[c] = lo + (hi - lo) * steps[c]
                accs[c] = 0.0
                buffers[c] = 90.0
            inner = half - EDGE
            for m in range(n_m):
                w = weight[m]
                if w == 0.0:
                    continue
                r = rel_dir[m]
                if narrow and inner < 90.0:
                    # r in [-180, 180] and the candidates in [-90, 90]: x = r - cand lies in
                    # [-270, 270], where |wrap(x)| < inner < 90 holds exactly when |x| < inner
                    # (a wrapped x is 90 or more from 0); x falls as the candidates rise, so the
                    # members' candidates are one run: skip to it, stop after it
                    c = 0
                    while c < n_c and r - cands[c] >= inner:
                        c += 1
                    while c < n_c:
                        d = r - cands[c]
                        if d <= -inner:
                            break
                        accs[c] += w
                        buffers[c] = min(buffers[c], abs(d + half), abs(d - half))
                        c += 1
                    continue
                for c in range(n_c):
                    d = _wrap1(r - cands[c])
                    if abs(d) < inner:
                        accs[c] += w
                        buffers[c] = min(buffers[c], abs(d + half), abs(d - half))
            for c in range(n_c):
                acc = accs[c] * (1.0 + buffers[c] / 90.0)
                if acc > best:
                    best, best_c = acc, cands[c]
        if players and best > 1e-5:
            neck[i] = best_c
            continue
        best_s, best_sc = -1.0, lo
        first_s, last_s = 0.0, 0.0
        # prefix sums over the sectors, twice round: a cone's sum is one difference. Sector k
        # (centre -180 + width * (k + 0.5)) is inside a cone centred at a when its centre is
        # less than half from a: k from floor((a - half + 180) / width - 0.5) + 1 to
        # ceil((a + half + 180) / width - 0.5) - 1 (the direct comparison in best_neck_numpy)
        prefix[0] = 0.0
        for k in range(2 * n_s):
            prefix[k + 1] = prefix[k] + dir_count[i, k % n_s]
        width = 360.0 / n_s
        for c in range(n_c):
            if not ball_seen[i] and 0 < c < n_c - 1:
                continue  # turning to the ball: only the window's ends are compared
            cand = lo + (hi - lo) * steps[c]
            a = _wrap1(body + cand)
            k_lo = int(np.floor((a - half + 180.0) / width - 0.5)) + 1
            k_hi = int(np.ceil((a + half + 180.0) / width - 0.5)) - 1
            shift = (k_lo // n_s) * n_s
            k_lo -= shift
            k_hi -= shift
            acc = prefix[k_hi + 1] - prefix[k_lo] if k_hi >= k_lo else 0.0
            if c == 0:
                first_s = acc
            last_s = acc
            if acc > best_s:
                best_s, best_sc = acc, cand
        if ball_seen[i]:
            neck[i] = best_sc
        else:
            neck[i] = lo if first_s > last_s else hi
    return neck


def best_neck(players_next: np.ndarray, self_pos: np.ndarray, body_next_deg: np.ndarray,
              half_width_deg: np.ndarray, known_next: np.ndarray, known_pos: np.ndarray,
              seen_count: np.ndarray, known: np.ndarray, all_known: np.ndarray, opp_known: np.ndarray,
              dir_count: np.ndarray, ball_rel_deg: np.ndarray, ball_seen: np.ndarray, *,
              neck_min: float = -90.0, neck_max: float = 90.0) -> np.ndarray:
    """The neck angle [deg, relative to the next body] each player wants at its next see.

    The arguments and result of :func:`best_neck_numpy`; numba-compiled (``SS2D_KERNELS=numpy``
    runs the numpy reference: the same rule; exp/atan2 may differ in the last bit, so a tie
    between two cones can rarely go the other way).
    """
    if not AVAILABLE:
        return best_neck_numpy(players_next, self_pos, body_next_deg, half_width_deg, known_next, known_pos,
                               seen_count, known, all_known, opp_known, dir_count, ball_rel_deg, ball_seen,
                               neck_min=neck_min, neck_max=neck_max)
    f64, b = np.float64, np.bool_
    c = np.ascontiguousarray
    return _best_neck_compiled(c(players_next, f64), c(self_pos, f64), c(body_next_deg, f64),
                               c(half_width_deg, f64), c(known_next, f64), c(known_pos, f64), c(seen_count, f64),
                               c(known, b), c(all_known, b), c(opp_known, b), c(dir_count, f64),
                               c(ball_rel_deg, f64), c(ball_seen, b), float(neck_min), float(neck_max),
                               _STEPS, _SECTOR_CENTRES)


def look_inputs(pos: np.ndarray, vel: np.ndarray, body_rad: np.ndarray, turn_moment: np.ndarray,
                inertia_moment: np.ndarray, tr_pos: np.ndarray, tr_vel: np.ndarray, tr_pos_count: np.ndarray,
                tr_seen_count: np.ndarray, dir_count: np.ndarray, count_max: int) -> dict:
    """The keyword arguments of :func:`best_neck` (but the half widths and neck range) from a match's arrays.

    Args:
        pos, vel: (23, 2) true positions [m] and velocities [m/cycle] now (0 = ball, 1..22 players).
        body_rad: (23,) bodies [rad, global]; turn_moment: (22,) each player's turn command this
            cycle [deg, clipped to the server's range; 0 when it does not turn].
        inertia_moment: (22,) the players' types' inertia moments.
        tr_pos, tr_vel, tr_pos_count, tr_seen_count: (22, 23, ...) each player's world model
            (``core.tracker``, rows in player order).
        dir_count: (22, 72) the players' direction sectors; count_max: the tracker's "never seen".

    Noise-free predictions, as a player makes them: itself and the ball at ``pos + vel`` next cycle
    (the ball from its world model where it knows it), its body turned by
    ``moment / (1 + inertia_moment * speed)``; the other players at their believed ``pos + vel``,
    counted while known for fewer than 30 cycles (librcsc forgets them then).
    """
    me = pos[1:] + vel[1:]
    speed = np.hypot(vel[1:, 0], vel[1:, 1])
    body = np.rad2deg(body_rad[1:]) + turn_moment / (1.0 + inertia_moment * speed)
    believed = tr_pos + tr_vel
    ball = np.where((tr_pos_count[:, 0] < count_max)[:, None], believed[:, 0], pos[0] + vel[0])
    rel = ball - me
    ball_rel = _wrap_deg(np.rad2deg(np.arctan2(rel[:, 1], rel[:, 0])) - body)
    known = tr_pos_count < 30
    known[:, 0] = False
    known[np.arange(22), np.arange(1, 23)] = False  # self
    n_opp = np.where(np.arange(22)[:, None] < 11, known[:, 12:], known[:, 1:12]).sum(axis=1)
    return {"players_next": me, "self_pos": pos[1:], "body_next_deg": body, "known_next": believed,
            "known_pos": tr_pos, "seen_count": tr_seen_count, "known": known,
            "all_known": known.sum(axis=1) >= 21, "opp_known": n_opp >= 11, "dir_count": dir_count,
            "ball_rel_deg": ball_rel, "ball_seen": tr_pos_count[:, 0] == 0}


@njit(cache=True, nogil=True, error_model="numpy")
def _neck_targets_compiled(pos, vel, body_rad, turn_moment, inertia_moment, tr_pos, tr_vel, tr_pos_count,
                           tr_seen_count, dir_count, count_max, half_width_deg, neck_min, neck_max, steps,
                           sector_centres):  # pragma: no cover - compiled
    n_p, n_m = tr_pos_count.shape
    players_next = np.empty((n_p, 2))
    body = np.empty(n_p)
    ball_rel = np.empty(n_p)
    known_next = tr_pos + tr_vel
    known = np.zeros((n_p, n_m), dtype=np.bool_)
    all_known = np.zeros(n_p, dtype=np.bool_)
    opp_known = np.zeros(n_p, dtype=np.bool_)
    ball_seen = np.zeros(n_p, dtype=np.bool_)
    for i in range(n_p):
        j = i + 1
        players_next[i, 0] = pos[j, 0] + vel[j, 0]
        players_next[i, 1] = pos[j, 1] + vel[j, 1]
        speed = np.hypot(vel[j, 0], vel[j, 1])
        body[i] = np.rad2deg(body_rad[j]) + turn_moment[i] / (1.0 + inertia_moment[i] * speed)
        if tr_pos_count[i, 0] < count_max:
            bx, by = known_next[i, 0, 0], known_next[i, 0, 1]
        else:
            bx, by = pos[0, 0] + vel[0, 0], pos[0, 1] + vel[0, 1]
        ball_rel[i] = _wrap1(np.rad2deg(np.arctan2(by - players_next[i, 1], bx - players_next[i, 0])) - body[i])
        ball_seen[i] = tr_pos_count[i, 0] == 0
        n_all, n_opp = 0, 0
        for m in range(1, n_m):
            if m != j and tr_pos_count[i, m] < 30:
                known[i, m] = True
                n_all += 1
                if (m <= 11) != (j <= 11):
                    n_opp += 1
        all_known[i] = n_all >= 21
        opp_known[i] = n_opp >= 11
    return _best_neck_compiled(players_next, pos[1:], body, half_width_deg, known_next, tr_pos,
                               tr_seen_count.astype(np.float64), known, all_known, opp_known, dir_count, ball_rel,
                               ball_seen, neck_min, neck_max, steps, sector_centres)


def neck_targets(pos: np.ndarray, vel: np.ndarray, body_rad: np.ndarray, turn_moment: np.ndarray,
                 inertia_moment: np.ndarray, tr_pos: np.ndarray, tr_vel: np.ndarray, tr_pos_count: np.ndarray,
                 tr_seen_count: np.ndarray, dir_count: np.ndarray, count_max: int, *, half_width_deg: np.ndarray,
                 neck_min: float = -90.0, neck_max: float = 90.0) -> np.ndarray:
    """(22,) the neck angle [deg, relative to the next body] of each player, from a match's arrays.

    :func:`look_inputs` then :func:`best_neck`, in one compiled kernel (``SS2D_KERNELS=numpy``:
    the numpy functions themselves).
    """
    if not AVAILABLE:
        look = look_inputs(pos, vel, body_rad, turn_moment, inertia_moment, tr_pos, tr_vel, tr_pos_count,
                           tr_seen_count, dir_count, count_max)
        return best_neck_numpy(half_width_deg=half_width_deg, neck_min=neck_min, neck_max=neck_max, **look)
    f64, c = np.float64, np.ascontiguousarray
    return _neck_targets_compiled(c(pos, f64), c(vel, f64), c(body_rad, f64), c(turn_moment, f64),
                                  c(inertia_moment, f64), c(tr_pos, f64), c(tr_vel, f64), c(tr_pos_count),
                                  c(tr_seen_count), c(dir_count, f64), int(count_max), c(half_width_deg, f64),
                                  float(neck_min), float(neck_max), _STEPS, _SECTOR_CENTRES)


@njit(cache=True, nogil=True, error_model="numpy")
def _dir_update_compiled(count, face_deg, half_width_deg, saw, cap, sector_centres):  # pragma: no cover
    n_p, n_s = count.shape
    for i in range(n_p):
        for k in range(n_s):
            count[i, k] = min(count[i, k] + 1.0, cap)
        if saw[i]:
            face = _wrap1(face_deg[i])
            for k in range(n_s):
                if abs(_wrap1(sector_centres[k] - face)) < half_width_deg[i]:
                    count[i, k] = 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _look_compiled(ball_dist, view_far, view_near, half_table, pos, vel, body_rad, kind, power, turn_code,
                   min_moment, max_moment, inertia_moment, tr_pos, tr_vel, tr_pos_count, tr_seen_count, dir_count,
                   count_max, neck_min, neck_max, neck_deg, steps, sector_centres):  # pragma: no cover - compiled
    n = ball_dist.shape[0]
    req = np.empty(n, dtype=np.int8)
    half = np.empty(n)
    turn = np.empty(n)
    for i in range(n):
        d = ball_dist[i]
        req[i] = 2 if d > view_far[i] else (1 if d > view_near[i] else 0)
        half[i] = half_table[req[i]]
        turn[i] = min(max(power[i + 1], min_moment), max_moment) if kind[i + 1] == turn_code else 0.0
    target = _neck_targets_compiled(pos, vel, body_rad, turn, inertia_moment, tr_pos, tr_vel, tr_pos_count,
                                    tr_seen_count, dir_count, count_max, half, neck_min, neck_max, steps,
                                    sector_centres)
    moment = np.empty(n)
    for i in range(n):
        moment[i] = min(max(target[i] - neck_deg[i], -180.0), 180.0)
    return req, moment


def look_all(ball_dist: np.ndarray, view_far: np.ndarray, view_near: np.ndarray, half_table_deg: np.ndarray,
             pos: np.ndarray, vel: np.ndarray, body_rad: np.ndarray, kind: np.ndarray, power: np.ndarray,
             turn_code: int, min_moment: float, max_moment: float, inertia_moment: np.ndarray, tr_pos: np.ndarray,
             tr_vel: np.ndarray, tr_pos_count: np.ndarray, tr_seen_count: np.ndarray, dir_count: np.ndarray,
             count_max: int, neck_min: float, neck_max: float, neck_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 22 players' view-width requests and turn_neck moments in one compiled call (the match's hot path).

    What ``TeamPair.view_and_neck`` with ``look`` computes, and ``Match._look_inputs`` before it:
    the width 2 beyond ``view_far`` [m] from the ball, 1 beyond ``view_near``, else 0; the half
    cone of that width (``half_table_deg`` (3,) [deg]); each player's turn moment this cycle (its
    ``power`` clipped to [min_moment, max_moment] where ``kind`` is ``turn_code``, else 0; ``kind``
    and ``power`` (23,) in object order); :func:`neck_targets`; the moment ``clip(target -
    neck_deg, -180, 180)`` [deg]. The other arguments as :func:`neck_targets`' (C-contiguous, the
    match's dtypes). Returns (requests (22,) int8, moments (22,) [deg]). Needs numba
    (``AVAILABLE``); the numpy path is ``view_and_neck`` itself.
    """
    return _look_compiled(ball_dist, view_far, view_near, half_table_deg, pos, vel, body_rad, kind, power,
                          int(turn_code), float(min_moment), float(max_moment), inertia_moment, tr_pos, tr_vel,
                          tr_pos_count, tr_seen_count, dir_count, int(count_max), float(neck_min), float(neck_max),
                          neck_deg, _STEPS, _SECTOR_CENTRES)
