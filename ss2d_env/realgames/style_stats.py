"""How a team plays, as numbers: the same statistics from real logs and simulated episodes, and their comparison.

:func:`team_stats` pools every game and every side a team plays (each side in its own frame:
it attacks +x, :func:`~.team_frames.side_view`) and measures

- ``role_zone_mean``: the pitch is cut into a 6 x 4 grid of ball zones of 17.5 m x 17 m (own
  frame; zone ``(ix, iy)`` holds ``-52.5 + 17.5 ix <= x < -52.5 + 17.5 (ix + 1)`` and
  ``-34 + 17 iy <= y < -34 + 17 (iy + 1)``: a ball on a boundary belongs to the zone above it; a
  ball off the pitch to the nearest edge zone). For each unum 1..11 and zone, the mean (x, y) of
  that player over the frames with the ball in the zone (every play mode; only frames where the
  ball's and the player's positions are finite) and the frame count. ``role_zone_mean_play_on``:
  the same over the play_on group only (:data:`~.team_frames.MODE_GROUPS`);
- ``play_mode_shares``: the share of frames per play-mode group (the team's point of view) and per
  rcssserver mode kind (:data:`MODE_KINDS`: the mode without its ``_l``/``_r`` suffix;
  ``indirect_free_kick`` counts as ``free_kick``, ``before_kick_off`` as ``kick_off``; every other
  mode - ``drop_ball``, ``time_over``, ``foul_push``, ``back_pass``... - is ``other``), and
  ``play_on_share`` = frames in play_on / all frames (stoppage frames included, as STATS.md);
- ``spread``: over the play_on frames where all 10 field players (unums 2..11; unum 1 is the
  goalie) are finite, the mean of their mean distance to their centroid [m] (``mean_dist_m``), and
  the mean x extent (``length_m``, max x - min x) and y extent (``width_m``);
- ``speed``: |v| [m/cycle] of the field players in play_on frames (the logged velocity, after
  decay): p50, p90, mean;
- ``kicks``: kick events found the same way in real and simulated games (:func:`detect_kicks`;
  episodes carry no kick flags), linked into passes, dribbles and shots (:func:`classify_kicks`).

:func:`compare` puts two such sets side by side (``ss2d style compare A B``) and checks them
against :data:`TARGETS`; :func:`format_compare` prints it, :func:`plot_compare` draws the roles.

Kick detection (:func:`detect_kicks`): frame t is a kick when the ball's velocity changed by more
than the decay explains, ``|v_ball(t) - ball_decay * v_ball(t-1)| > 0.3`` m/cycle, the ball moves
at more than 0.5 m/cycle after it, frame t is not a stoppage frame (``stopped == 0``) and some
player was within the kickable area + 0.2 m of the ball at frame t-1 (player_size + ball_size +
kickable_margin = 1.085 m, + 0.2 m for the heterogeneous types' larger margins): the kicker is the
nearest such player. The kick position is the ball's position at frame t-1. Checked against the
truth's PlayerState flag 0x2 (kick) on ``shared/data/helios_games/game0`` (6899 frames, 1124
frames with a flagged kicker; :func:`kick_flag_agreement`): 653 kicks found, 635 (97.2 %) on a
frame with a flagged kick and the other 18 all on a frame with a tackle (flag 0x1000: a tackle
moves the ball like a kick); the nearest player is a flagged kicker in 632 of the 635 (99.5 %).
Every flagged kick that changed the ball as much (the same two velocity thresholds) is found
(635 of 635); the flagged kicks left out (489, 44 %) are soft touches - stopping, holding or
nudging the ball - below those thresholds. The flag lies on the same frame as the velocity
change (at lags -1 / +1 only 26 % / 24 % of the found kicks have one). game1 / game7 agree as
well: 98.2 / 97.5 % of the found kicks on a kick flag, every other one on a tackle, the kicker
right in 99.3 / 100 %, every strong flagged kick found. A tackle is credited to the nearest
player, who need not be the tackler (the tackle reach is 2 m): rare (18 of 653 in game0).

Linking (:func:`classify_kicks`), kick k at frame t_k and the game's next kick k+1, with every
frame strictly between them in play_on (a restart in between cuts the link):

- a **shot**: within 30 frames after t_k and before the next kick the ball enters the opponent
  goal (own-frame x > 52.5 with |y| < goal_width / 2 + ball_size, or the play mode becomes
  ``goal_<kicker side>``, or - simulated episodes log no goal mode - it turns from play_on to
  ``kick_off_<other side>`` with the ball beyond own-frame x = 50.5 the frame before); or the
  kick sends the ball at > 2 m/cycle towards the goal mouth (its straight path crosses x = 52.5
  with |y| < goal_width / 2) from within 30 m of the goal centre. Shots are counted before the
  links below;
- a **pass**: the next kick is by a team-mate (same side, different player); its length is the
  distance between the two kick positions, its direction the angle of that vector in the own
  frame (:data:`DIRECTION_BINS_DEG`: 8 bins of 45 deg centred on 0 = towards the opponent goal,
  90 = +y, 180 = backwards, -90 = -y);
- a **dribble**: the next kick is by the same player (a multi-step kick counts as dribbles too);
- ``other``: the rest (the next kick is an opponent's, or play stopped, or there is none).

Shares per ball zone are over the kicks whose kick position is in that zone.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..core.params import ServerParams
from .team_frames import MODE_GROUPS, PLAY_ON, GameFrames, load_games, side_view, team_sides

__all__ = ["team_stats", "compare", "format_compare", "plot_compare", "detect_kicks", "classify_kicks",
           "kick_flag_agreement", "zone_index", "mode_kind", "summary", "MODE_KINDS", "TARGETS", "GRID",
           "MIN_ZONE_FRAMES", "DIRECTION_BINS_DEG"]

NX, NY = 6, 4
X0, Y0, DX, DY = -52.5, -34.0, 17.5, 17.0
GRID = {"nx": NX, "ny": NY, "x0": X0, "y0": Y0, "dx": DX, "dy": DY}
MIN_ZONE_FRAMES = 30  # both sides need this many frames in a zone for its role error to count
MODE_KINDS = ("play_on", "kick_in", "corner_kick", "goal_kick", "free_kick", "foul_charge", "kick_off", "goal",
              "offside", "other")
_KIND_ALIASES = {"indirect_free_kick": "free_kick", "before_kick_off": "kick_off"}
DIRECTION_BINS_DEG = (0, 45, 90, 135, 180, -135, -90, -45)  # bin centres, own frame
KICK_DV = 0.3  # [m/cycle] velocity change beyond decay
KICK_SPEED_AFTER = 0.5  # [m/cycle]
KICK_REACH_EXTRA = 0.2  # [m] beyond the type-0 kickable area
SHOT_FRAMES = 30
SHOT_SPEED = 2.0  # [m/cycle]
SHOT_RANGE = 30.0  # [m] from the goal centre
FIELD = slice(1, 11)  # unums 2..11
# the targets of compare(): name -> (the result key holding the error, the largest error that passes)
TARGETS = {"role_zone": ("max_role_zone_error_m", 3.0), "play_on_share": ("play_on_share_diff", 0.03),
           "spread": ("spread_rel_error", 0.15), "speed_p50": ("speed_p50_rel_error", 0.15),
           "speed_p90": ("speed_p90_rel_error", 0.15), "pass_length": ("pass_length_rel_error", 0.15)}
_KINDS = ("pass", "dribble", "shot", "other")


# ---------------------------------------------------------------------------------------------- helpers

def zone_index(x, y) -> tuple[np.ndarray, np.ndarray]:
    """Ball zone ``(ix, iy)`` of own-frame positions (see the module docstring); -1 where x or y is not finite."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    ok = np.isfinite(x) & np.isfinite(y)
    with np.errstate(invalid="ignore"):
        ix = np.clip(np.floor((np.where(ok, x, 0.0) - X0) / DX), 0, NX - 1).astype(np.int64)
        iy = np.clip(np.floor((np.where(ok, y, 0.0) - Y0) / DY), 0, NY - 1).astype(np.int64)
    return np.where(ok, ix, -1), np.where(ok, iy, -1)


def mode_kind(mode: str) -> str:
    """The :data:`MODE_KINDS` entry of an rcssserver play mode name."""
    kind, _, suffix = str(mode).rpartition("_")
    if suffix not in ("l", "r"):
        kind = str(mode)
    kind = _KIND_ALIASES.get(kind, kind)
    return kind if kind in MODE_KINDS else "other"


def _f(v, nd: int = 4):
    """A JSON-able float (None for NaN / inf / None)."""
    if v is None:
        return None
    v = float(v)
    return round(v, nd) if math.isfinite(v) else None


def _nested(a: np.ndarray, nd: int = 3):
    """An array as nested lists, NaN as None."""
    if a.ndim == 0:
        return _f(a, nd)
    return [_nested(x, nd) for x in a]


def _as_array(nested) -> np.ndarray:
    return np.array(nested, dtype=np.float64)  # None -> NaN


# ---------------------------------------------------------------------------------------------- kicks

def detect_kicks(game: GameFrames, params: ServerParams | None = None) -> dict:
    """The kicks of ``game`` (both teams; the rule in the module docstring).

    Returns arrays over the kicks, in frame order: ``frame`` (t), ``player`` (0..21: l1..l11,
    r1..r11), ``pos`` (N, 2) the ball at t-1 and ``vel`` (N, 2) the ball's velocity at t (global frame).
    """
    p = params or ServerParams()
    reach = p.player_size + p.ball_size + p.kickable_margin + KICK_REACH_EXTRA
    b = np.asarray(game.ball, dtype=np.float64)
    empty = {"frame": np.zeros(0, np.int64), "player": np.zeros(0, np.int64), "pos": np.zeros((0, 2)),
             "vel": np.zeros((0, 2))}
    if len(b) < 2:
        return empty
    v = b[:, 2:4]
    with np.errstate(invalid="ignore"):
        dv = np.linalg.norm(v[1:] - p.ball_decay * v[:-1], axis=1)
        after = np.linalg.norm(v[1:], axis=1)
        d = np.linalg.norm(game.players[:-1, :, :2] - b[:-1, None, :2], axis=2)
    d = np.where(np.isfinite(d), d, np.inf)
    near = d.argmin(axis=1)
    dmin = d[np.arange(len(d)), near]
    with np.errstate(invalid="ignore"):
        hit = (dv > KICK_DV) & (after > KICK_SPEED_AFTER) & (dmin <= reach) & (np.asarray(game.stopped)[1:] == 0)
    t = np.nonzero(hit)[0] + 1
    if len(t) == 0:
        return empty
    return {"frame": t.astype(np.int64), "player": near[t - 1].astype(np.int64), "pos": b[t - 1, :2].copy(),
            "vel": v[t].copy()}


def classify_kicks(game: GameFrames, kicks: dict, params: ServerParams | None = None) -> dict:
    """Link ``kicks`` (:func:`detect_kicks`) into passes, dribbles and shots (the rules in the module docstring).

    Returns ``kind`` (N,) str of :data:`_KINDS` (``pass``, ``dribble``, ``shot``, ``other``), ``side``
    (N,) the kicker's side, and for passes ``pass_vec`` (N, 2): the vector to the receiver's kick
    position in the kicker's own frame (NaN for the other kinds).
    """
    p = params or ServerParams()
    t = kicks["frame"]
    n = len(t)
    side = (kicks["player"] >= 11).astype(np.int64)
    kind = np.full(n, "other", dtype=object)
    vec = np.full((n, 2), np.nan)
    if n == 0:
        return {"kind": kind.astype(str), "side": side, "pass_vec": vec}
    modes = np.asarray(game.play_mode).astype(str)
    not_on = np.concatenate([[0], np.cumsum(modes != "play_on")])  # not_on[j] = non-play_on frames among 0..j-1
    ball = np.asarray(game.ball, dtype=np.float64)
    half_goal = p.goal_width / 2.0
    line = p.pitch_length / 2.0
    nframes = len(modes)
    for k in range(n):
        s = side[k]
        sg = 1.0 if s == 0 else -1.0
        end = min(nframes, t[k] + SHOT_FRAMES + 1)
        if k + 1 < n:
            end = min(end, t[k + 1])
        # the goal entered within SHOT_FRAMES, before the next kick
        shot = False
        seg = slice(t[k] + 1, end)
        bx, by = sg * ball[seg, 0], sg * ball[seg, 1]
        with np.errstate(invalid="ignore"):
            if np.any((bx > line) & (np.abs(by) < half_goal + p.ball_size)):
                shot = True
        mseg = modes[seg]
        if not shot and np.any(mseg == "goal_" + "lr"[s]):
            shot = True
        if not shot:
            ko = "kick_off_" + "lr"[1 - s]
            for j in range(t[k] + 1, end):
                if modes[j] == ko and modes[j - 1] == "play_on" and sg * ball[j - 1, 0] > line - 2.0:
                    shot = True
                    break
        if not shot:  # a hard kick at the goal mouth from close enough
            x0, y0 = sg * kicks["pos"][k]
            vx, vy = sg * kicks["vel"][k]
            if math.hypot(vx, vy) > SHOT_SPEED and math.hypot(line - x0, y0) <= SHOT_RANGE and vx > 0:
                bx0, by0 = sg * ball[t[k], 0], sg * ball[t[k], 1]
                y_line = by0 + vy * (line - bx0) / vx
                shot = abs(y_line) < half_goal
        if shot:
            kind[k] = "shot"
            continue
        if k + 1 >= n or not_on[t[k + 1]] - not_on[t[k] + 1] > 0:
            continue  # no next kick, or play stopped in between
        nxt = kicks["player"][k + 1]
        if nxt == kicks["player"][k]:
            kind[k] = "dribble"
        elif (nxt >= 11) == (s == 1):
            kind[k] = "pass"
            vec[k] = sg * (kicks["pos"][k + 1] - kicks["pos"][k])
    return {"kind": kind.astype(str), "side": side, "pass_vec": vec}


def kick_flag_agreement(truth_path: str | Path) -> dict:
    """Agreement of :func:`detect_kicks` with the truth's kick flag (PlayerState 0x2) of a real ``truth.npz``.

    ``precision``: share of the found kicks on a frame where some player has the kick flag;
    ``tackle_share_of_rest``: of the others, the share on a frame with a tackle flag (0x1000);
    ``kicker_agreement``: of the flagged found kicks, the share whose nearest player is flagged;
    ``recall``: share of the flagged frames found; ``recall_strong``: the same over the flagged
    frames whose ball velocity passes both thresholds of the rule.
    """
    truth_path = Path(truth_path)
    if truth_path.is_dir():
        truth_path = truth_path / "truth.npz"
    game = load_games(truth_path.parent)[0]
    with np.load(truth_path, allow_pickle=False) as z:
        fields = [str(f) for f in z["player_fields"]]
        state = np.nan_to_num(z["players"][:, :, fields.index("state")]).astype(np.int64)
    kicks = detect_kicks(game)
    t, who = kicks["frame"], kicks["player"]
    flag = (state & 0x2) > 0
    tackle = (state & 0x1000) > 0
    on_flag = flag[t].any(axis=1)
    v = game.ball[:, 2:4]
    with np.errstate(invalid="ignore"):
        strong = np.zeros(len(v), bool)
        strong[1:] = (np.linalg.norm(v[1:] - ServerParams().ball_decay * v[:-1], axis=1) > KICK_DV) & (
            np.linalg.norm(v[1:], axis=1) > KICK_SPEED_AFTER)
    flagged = np.nonzero(flag.any(axis=1))[0]
    found = np.zeros(len(v), bool)
    found[t] = True
    rest = ~on_flag
    return {"frames": len(game), "flagged_frames": int(len(flagged)), "found": int(len(t)),
            "found_on_flag": int(on_flag.sum()), "precision": _f(on_flag.mean() if len(t) else np.nan),
            "tackle_share_of_rest": _f(tackle[t[rest]].any(axis=1).mean() if rest.any() else np.nan),
            "kicker_agreement": _f(flag[t[on_flag], who[on_flag]].mean() if on_flag.any() else np.nan),
            "recall": _f(found[flagged].mean() if len(flagged) else np.nan),
            "recall_strong": _f(found[flagged[strong[flagged]]].mean() if strong[flagged].any() else np.nan)}


# ---------------------------------------------------------------------------------------------- team_stats

def _games_of(games_or_path) -> tuple[list[GameFrames], str]:
    if isinstance(games_or_path, GameFrames):
        return [games_or_path], games_or_path.source
    if isinstance(games_or_path, (str, Path)):
        return load_games(games_or_path), str(games_or_path)
    games = list(games_or_path)
    if not games or not all(isinstance(g, GameFrames) for g in games):
        raise ValueError("expected a path or a non-empty list of GameFrames")
    return games, "the given games"


def _resolve_sides(games: list[GameFrames], team: str | None, where: str) -> list[tuple[GameFrames, int]]:
    seen = sorted({str(t) for g in games for t in g.teams})
    if team is None:
        if all(g.simulated for g in games):
            team = "left"
        else:
            raise ValueError(f"a team is required for the real games under {where} (teams seen: {', '.join(seen)})")
    out = [(g, s) for g in games for s in team_sides(g, team)]
    if not out:
        raise ValueError(f"team {team!r} plays in none of the {len(games)} games under {where} "
                         f"(teams seen: {', '.join(seen)})")
    return out


class _RoleAcc:
    def __init__(self) -> None:
        self.sum = np.zeros((11, NX * NY, 2))
        self.n = np.zeros((11, NX * NY), np.int64)

    def add(self, zone: np.ndarray, mates: np.ndarray, keep: np.ndarray) -> None:
        for u in range(11):
            ok = keep & (zone >= 0) & np.isfinite(mates[:, u]).all(axis=1)
            z = zone[ok]
            self.n[u] += np.bincount(z, minlength=NX * NY)
            for c in range(2):
                self.sum[u, :, c] += np.bincount(z, weights=mates[ok, u, c], minlength=NX * NY)

    def result(self) -> dict:
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(self.n[..., None] > 0, self.sum / np.maximum(self.n[..., None], 1), np.nan)
        return {"mean": _nested(mean.reshape(11, NX, NY, 2)), "frames": self.n.reshape(11, NX, NY).tolist()}


def team_stats(games_or_path, team: str | None = None) -> dict:
    """Statistics of how ``team`` plays (module docstring), pooled over its games and sides; JSON-able.

    Args:
        games_or_path: a path :func:`~.team_frames.load_games` reads, a :class:`GameFrames` or a list of them.
        team: a team name or ``left`` / ``right`` (:func:`~.team_frames.team_sides`); ``None`` is
            ``left`` when every game is a simulated episode and an error otherwise.

    Raises:
        ValueError: the team plays in none of the games (one line, with the team names seen).
    """
    games, where = _games_of(games_or_path)
    views = _resolve_sides(games, team, where)
    params = ServerParams()
    role, role_on = _RoleAcc(), _RoleAcc()
    group_n = np.zeros(len(MODE_GROUPS), np.int64)
    kind_n = dict.fromkeys(MODE_KINDS, 0)
    spread_d, spread_len, spread_wid, speeds = [], [], [], []
    kick_kind, kick_zone, pass_vecs = [], [], []
    sides_meta, frames = [], 0
    for game, s in views:
        sv = side_view(game, s)
        n = len(sv.group)
        frames += n
        sides_meta.append({"source": game.source, "side": "lr"[s], "team": sv.team})
        ix, iy = zone_index(sv.ball[:, 0], sv.ball[:, 1])
        zone = np.where(ix >= 0, ix * NY + iy, -1)
        on = sv.group == PLAY_ON
        role.add(zone, sv.mates, np.ones(n, bool))
        role_on.add(zone, sv.mates, on)
        group_n += np.bincount(sv.group.astype(np.int64), minlength=len(MODE_GROUPS))
        modes, counts = np.unique(np.asarray(sv.play_mode).astype(str), return_counts=True)
        for m, c in zip(modes, counts):
            kind_n[mode_kind(m)] += int(c)
        field = sv.mates[on][:, FIELD]  # (M, 10, 2)
        full = np.isfinite(field).all(axis=(1, 2))
        fp = field[full]
        if len(fp):
            cen = fp.mean(axis=1, keepdims=True)
            spread_d.append(np.linalg.norm(fp - cen, axis=2).mean(axis=1))
            spread_len.append(fp[:, :, 0].max(axis=1) - fp[:, :, 0].min(axis=1))
            spread_wid.append(fp[:, :, 1].max(axis=1) - fp[:, :, 1].min(axis=1))
        sp = np.linalg.norm(sv.mates_vel[on][:, FIELD], axis=2).ravel()
        speeds.append(sp[np.isfinite(sp)])
        kicks = detect_kicks(game, params)
        cls = classify_kicks(game, kicks, params)
        mine = cls["side"] == s
        sg = 1.0 if s == 0 else -1.0
        kx, ky = zone_index(sg * kicks["pos"][mine, 0], sg * kicks["pos"][mine, 1])
        kick_kind.append(cls["kind"][mine])
        kick_zone.append(np.where(kx >= 0, kx * NY + ky, -1))
        pass_vecs.append(cls["pass_vec"][mine][cls["kind"][mine] == "pass"])
    total = max(frames, 1)
    spread_d = np.concatenate(spread_d) if spread_d else np.zeros(0)
    spread_len = np.concatenate(spread_len) if spread_len else np.zeros(0)
    spread_wid = np.concatenate(spread_wid) if spread_wid else np.zeros(0)
    speeds = np.concatenate(speeds) if speeds else np.zeros(0)
    return {
        "team": team if team is not None else "left",
        "meta": {"games": len({id(g) for g, _ in views}), "sides": len(views), "frames": int(frames),
                 "sources": sorted({g.source for g, _ in views}), "side_list": sides_meta,
                 "simulated": all(g.simulated for g, _ in views)},
        "grid": dict(GRID),
        "role_zone_mean": role.result(),
        "role_zone_mean_play_on": role_on.result(),
        "play_mode_shares": {"groups": {g: _f(group_n[i] / total) for i, g in enumerate(MODE_GROUPS)},
                             "kinds": {k: _f(kind_n[k] / total) for k in MODE_KINDS}},
        "play_on_share": _f(group_n[PLAY_ON] / total),
        "spread": {"mean_dist_m": _f(_mean(spread_d)), "length_m": _f(_mean(spread_len)),
                   "width_m": _f(_mean(spread_wid)), "frames": int(len(spread_d))},
        "speed": {"p50": _f(_pct(speeds, 50)), "p90": _f(_pct(speeds, 90)), "mean": _f(_mean(speeds)),
                  "samples": int(len(speeds))},
        "kicks": _kick_summary(np.concatenate(kick_kind) if kick_kind else np.zeros(0, str),
                               np.concatenate(kick_zone) if kick_zone else np.zeros(0, np.int64),
                               np.concatenate(pass_vecs) if pass_vecs else np.zeros((0, 2))),
    }


def _mean(a: np.ndarray) -> float:
    return float(a.mean()) if len(a) else float("nan")


def _pct(a: np.ndarray, q: float) -> float:
    return float(np.percentile(a, q)) if len(a) else float("nan")


def _kick_summary(kind: np.ndarray, zone: np.ndarray, vec: np.ndarray) -> dict:
    length = np.linalg.norm(vec, axis=1) if len(vec) else np.zeros(0)
    ang = np.degrees(np.arctan2(vec[:, 1], vec[:, 0])) if len(vec) else np.zeros(0)
    bins = np.floor(((ang + 22.5) % 360.0) / 45.0).astype(np.int64) % 8
    hist = np.bincount(bins, minlength=8)
    zshares = {}
    nz = np.bincount(zone[zone >= 0], minlength=NX * NY)
    for k in _KINDS[:3]:
        c = np.bincount(zone[(zone >= 0) & (kind == k)], minlength=NX * NY)
        with np.errstate(invalid="ignore", divide="ignore"):
            zshares[k] = _nested(np.where(nz > 0, c / np.maximum(nz, 1), np.nan).reshape(NX, NY), 4)
    zshares["kicks"] = nz.reshape(NX, NY).tolist()
    n = len(kind)
    return {"count": int(n), "passes": int((kind == "pass").sum()), "dribbles": int((kind == "dribble").sum()),
            "shots": int((kind == "shot").sum()), "other": int((kind == "other").sum()),
            "pass_length_p50": _f(_pct(length, 50)), "pass_length_mean": _f(_mean(length)),
            "pass_direction_bins_deg": list(DIRECTION_BINS_DEG),
            "pass_direction_hist": [_f(h / max(len(vec), 1)) for h in hist],
            "zone_shares": zshares}


# ---------------------------------------------------------------------------------------------- compare

def _stats_of(x, team) -> dict:
    if isinstance(x, dict) and "role_zone_mean" in x:
        return x
    return team_stats(x, team)


def _rel(a, b):
    if a is None or b is None:
        return None
    if b == 0:
        return 0.0 if a == 0 else None
    return abs(a - b) / abs(b)


def _role_errors(a: dict, b: dict) -> tuple[np.ndarray, np.ndarray]:
    ma, mb = _as_array(a["mean"]), _as_array(b["mean"])
    fa, fb = np.asarray(a["frames"]), np.asarray(b["frames"])
    err = np.linalg.norm(ma - mb, axis=-1)
    ok = (fa >= MIN_ZONE_FRAMES) & (fb >= MIN_ZONE_FRAMES) & np.isfinite(err)
    return np.where(ok, err, np.nan), ok


def summary(stats: dict) -> dict:
    """``stats`` without the per-zone arrays (``role_zone_mean*``, the kicks' ``zone_shares``)."""
    out = {k: v for k, v in stats.items() if not k.startswith("role_zone_mean")}
    out["kicks"] = {k: v for k, v in stats["kicks"].items() if k != "zone_shares"}
    out["meta"] = {k: v for k, v in stats["meta"].items() if k != "side_list"}
    return out


def compare(a, b, *, team_a: str | None = None, team_b: str | None = None) -> dict:
    """Compare how two teams play: the one JSON object of ``ss2d style compare A B``.

    Args:
        a, b: each a path (real game folders / logs, an episode folder), a list of
            :class:`GameFrames`, or a :func:`team_stats` result. ``b`` is the reference: relative
            errors are ``|a - b| / b``.
        team_a, team_b: the team in each (:func:`team_stats`; ``None``: ``left`` for episodes).

    The role-zone errors are the distances between a's and b's mean positions of each unum in each
    ball zone where both have >= :data:`MIN_ZONE_FRAMES` frames, over every play mode
    (``role_zone_mean``; the ``*_play_on`` keys: over play_on only). ``pass_length_rel_error`` is
    of the median pass length (``pass_length_mean_rel_error``: of the mean). ``checks`` holds each
    :data:`TARGETS` entry's error, its limit and whether it passes (an error that cannot be
    computed fails); ``median_`` / ``p90_role_zone_error_m`` are the robust companions of the max.

    The noise floor, helios-base against itself in another game (game0 vs game1, both sides
    each): role zone max 13.7 m (median 2.1, p90 5.5, mean 2.8 m over 264 cells: the max is a
    low-count zone in the opponent box), play_on share 0.018 apart, spread 0.6 %, speed p50 7.1 %
    / p90 0.2 %, pass length p50 2.4 %: every check but the role-zone max passes.
    """
    sa, sb = _stats_of(a, team_a), _stats_of(b, team_b)
    err, ok = _role_errors(sa["role_zone_mean"], sb["role_zone_mean"])
    err_on, ok_on = _role_errors(sa["role_zone_mean_play_on"], sb["role_zone_mean_play_on"])
    per_unum = [_f(np.nanmax(err[u]) if ok[u].any() else None, 3) for u in range(11)]
    res = {
        "max_role_zone_error_m": _f(np.nanmax(err) if ok.any() else None, 3),
        "mean_role_zone_error_m": _f(np.nanmean(err) if ok.any() else None, 3),
        "median_role_zone_error_m": _f(np.nanmedian(err) if ok.any() else None, 3),
        "p90_role_zone_error_m": _f(np.nanpercentile(err, 90) if ok.any() else None, 3),
        "role_zone_cells_compared": int(ok.sum()),
        "role_zone_error_m": _nested(err, 3),
        "role_zone_error_max_per_unum_m": per_unum,
        "max_role_zone_error_play_on_m": _f(np.nanmax(err_on) if ok_on.any() else None, 3),
        "mean_role_zone_error_play_on_m": _f(np.nanmean(err_on) if ok_on.any() else None, 3),
        "play_on_share": {"a": sa["play_on_share"], "b": sb["play_on_share"]},
        "play_on_share_diff": _f(abs(sa["play_on_share"] - sb["play_on_share"])
                                 if sa["play_on_share"] is not None and sb["play_on_share"] is not None else None),
        "spread_rel_error": _f(_rel(sa["spread"]["mean_dist_m"], sb["spread"]["mean_dist_m"])),
        "spread_length_rel_error": _f(_rel(sa["spread"]["length_m"], sb["spread"]["length_m"])),
        "spread_width_rel_error": _f(_rel(sa["spread"]["width_m"], sb["spread"]["width_m"])),
        "speed_p50_rel_error": _f(_rel(sa["speed"]["p50"], sb["speed"]["p50"])),
        "speed_p90_rel_error": _f(_rel(sa["speed"]["p90"], sb["speed"]["p90"])),
        "pass_length_rel_error": _f(_rel(sa["kicks"]["pass_length_p50"], sb["kicks"]["pass_length_p50"])),
        "pass_length_mean_rel_error": _f(_rel(sa["kicks"]["pass_length_mean"], sb["kicks"]["pass_length_mean"])),
    }
    values = {"role_zone": (res["max_role_zone_error_m"], res["max_role_zone_error_m"]),
              "play_on_share": (sa["play_on_share"], sb["play_on_share"]),
              "spread": (sa["spread"]["mean_dist_m"], sb["spread"]["mean_dist_m"]),
              "speed_p50": (sa["speed"]["p50"], sb["speed"]["p50"]),
              "speed_p90": (sa["speed"]["p90"], sb["speed"]["p90"]),
              "pass_length": (sa["kicks"]["pass_length_p50"], sb["kicks"]["pass_length_p50"])}
    checks = {}
    for name, (key, limit) in TARGETS.items():
        e = res[key]
        va, vb = values[name]
        if name == "role_zone":
            va = vb = None
        checks[name] = {"error": e, "limit": limit, "a": va, "b": vb, "pass": bool(e is not None and e <= limit)}
    res["checks"] = checks
    res["all_pass"] = all(c["pass"] for c in checks.values())
    res["a"], res["b"] = summary(sa), summary(sb)
    return res


_CHECK_LABELS = {"role_zone": ("role zone max error", "m"), "play_on_share": ("play_on share", "abs"),
                 "spread": ("team spread (mean dist to centroid)", "rel"), "speed_p50": ("speed p50", "rel"),
                 "speed_p90": ("speed p90", "rel"), "pass_length": ("pass length p50", "rel")}


def _fmt(v, nd: int = 3) -> str:
    return "-" if v is None else f"{v:.{nd}g}" if abs(v) < 1000 else f"{v:.0f}"


def format_compare(result: dict) -> str:
    """``result`` of :func:`compare` as markdown: the checks table, then the role-zone error per unum."""
    a, b = result["a"], result["b"]
    lines = [f"a: {a['team']} ({a['meta']['games']} games, {a['meta']['sides']} sides, {a['meta']['frames']} frames)"
             f"  b: {b['team']} ({b['meta']['games']} games, {b['meta']['sides']} sides, {b['meta']['frames']} frames)",
             "", "| check | a | b | error | target | result |", "|---|---|---|---|---|---|"]
    for name, c in result["checks"].items():
        label, unit = _CHECK_LABELS.get(name, (name, ""))
        target = f"<= {c['limit']:g} m" if unit == "m" else f"<= {c['limit']:g}" if unit == "abs" \
            else f"<= {100 * c['limit']:g} %"
        err = _fmt(c["error"]) if unit != "rel" or c["error"] is None else f"{100 * c['error']:.1f} %"
        lines.append(f"| {label} | {_fmt(c['a'])} | {_fmt(c['b'])} | {err} | {target} | "
                     f"{'pass' if c['pass'] else 'FAIL'} |")
    lines += ["", f"mean role zone error {_fmt(result['mean_role_zone_error_m'])} m over "
              f"{result['role_zone_cells_compared']} (unum, zone) cells with >= {MIN_ZONE_FRAMES} frames in both; "
              f"play_on only: max {_fmt(result['max_role_zone_error_play_on_m'])} m, "
              f"mean {_fmt(result['mean_role_zone_error_play_on_m'])} m", "",
              "| unum | max error over zones [m] | worst zone (ix, iy) | zones compared |", "|---|---|---|---|"]
    err = _as_array(result["role_zone_error_m"])
    for u in range(11):
        e = err[u]
        n = int(np.isfinite(e).sum())
        if n:
            ix, iy = np.unravel_index(np.nanargmax(e), e.shape)
            lines.append(f"| {u + 1} | {np.nanmax(e):.2f} | ({ix}, {iy}) | {n} |")
        else:
            lines.append(f"| {u + 1} | - | - | 0 |")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------- plot

def plot_compare(a_stats: dict, b_stats: dict, path: str | Path, zones: Sequence[tuple[int, int]] | None = None,
                 play_on: bool = False) -> Path:
    """Draw each unum's mean position for a (dots) and b (crosses), a line between, for a few ball zones.

    ``zones``: the ``(ix, iy)`` zones to draw; by default the 6 with the most frames in both.
    ``play_on``: draw ``role_zone_mean_play_on`` instead of ``role_zone_mean``. Returns ``path``.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import Rectangle
    except ImportError as exc:  # pragma: no cover - the render extra
        raise RuntimeError("plot_compare needs matplotlib (pip install 'ss2d-vision[render]')") from exc
    key = "role_zone_mean_play_on" if play_on else "role_zone_mean"
    ma, mb = _as_array(a_stats[key]["mean"]), _as_array(b_stats[key]["mean"])
    fa, fb = np.asarray(a_stats[key]["frames"]), np.asarray(b_stats[key]["frames"])
    if zones is None:
        both = np.minimum(fa.min(axis=0), fb.min(axis=0))  # (NX, NY)
        order = np.argsort(-both.ravel(), kind="stable")[:6]
        zones = [tuple(int(v) for v in np.unravel_index(i, both.shape)) for i in order if both.ravel()[i] > 0]
        zones = sorted(zones) or [(2, 1)]
    ncol = min(3, len(zones))
    nrow = math.ceil(len(zones) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 4.0 * nrow), squeeze=False)
    for ax in axes.ravel()[len(zones):]:
        ax.axis("off")
    for ax, (ix, iy) in zip(axes.ravel(), zones):
        ax.add_patch(Rectangle((-52.5, -34), 105, 68, fill=False, lw=1, color="0.4"))
        ax.plot([0, 0], [-34, 34], color="0.6", lw=0.8)
        ax.add_patch(Rectangle((52.5, -7.01), 1.5, 14.02, fill=False, lw=1, color="0.4"))
        ax.add_patch(Rectangle((-54, -7.01), 1.5, 14.02, fill=False, lw=1, color="0.4"))
        ax.add_patch(Rectangle((X0 + ix * DX, Y0 + iy * DY), DX, DY, color="gold", alpha=0.25, lw=0))
        for u in range(11):
            pa, pb = ma[u, ix, iy], mb[u, ix, iy]
            if np.isfinite(pa).all() and np.isfinite(pb).all():
                ax.plot([pa[0], pb[0]], [pa[1], pb[1]], color="0.5", lw=0.8)
            if np.isfinite(pa).all():
                ax.plot(pa[0], pa[1], "o", color="tab:blue", ms=5)
                ax.annotate(str(u + 1), pa, fontsize=7, xytext=(3, 3), textcoords="offset points")
            if np.isfinite(pb).all():
                ax.plot(pb[0], pb[1], "x", color="tab:red", ms=6)
        ax.set_xlim(-55, 55)
        ax.set_ylim(35, -35)  # +y down, as the monitor
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"ball zone ({ix}, {iy}): {int(fa[:, ix, iy].min())} / {int(fb[:, ix, iy].min())} frames",
                     fontsize=9)
    fig.legend(handles=[plt.Line2D([], [], ls="", marker="o", color="tab:blue", label=f"a: {a_stats.get('team')}"),
                        plt.Line2D([], [], ls="", marker="x", color="tab:red", label=f"b: {b_stats.get('team')}")],
               loc="lower center", ncol=2, fontsize=9)
    fig.suptitle("mean position per unum by ball zone (own frame, attacking +x)", fontsize=10)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
