"""How often players see the ball: the share of see messages that show it, and show its velocity.

A helios-base field player's see shows the ball in 77-86 % of its sees, with the ball's velocity
(``dist_chg``/``dir_chg``, sent when the ball is near enough) in 45-59 % (game0, game1): the
neck keeps the ball in view (``Neck_TurnToBallOrScan``). This module measures the same shares
on a real game's ``see_<side>_<unum>.csv.gz`` files (see cycles with ``stopped == 0``) and on
simulated games (each field player's sees, play_on cycles; the ball counts as shown when the
see put its tracker slot at pos_count 0, with velocity when its vel_count is 0 too).
"""

from __future__ import annotations

import csv
import gzip
import os
from pathlib import Path

import numpy as np

REAL_OBSERVERS = ("l_5", "l_9", "l_10", "r_5", "r_9")  # the field-player observers of the real games

__all__ = ["REAL_OBSERVERS", "see_file_ball_watch", "real_ball_watch", "simulated_ball_watch", "count_ball_watch",
           "ball_watch_shares"]


def see_file_ball_watch(path: str | os.PathLike[str]) -> dict:
    """``{"sees", "ball", "ball_velocity"}`` of a real see file: its sees, the shares showing the ball (velocity)."""
    sees, ball, vel = set(), set(), set()
    try:
        with gzip.open(path, "rt", newline="") as fh:
            for line, r in enumerate(csv.DictReader(fh), start=2):
                try:
                    if r["stopped"] != "0":
                        continue
                    cycle = int(r["cycle"])
                    sees.add(cycle)
                    if r["obj"] == "ball":
                        ball.add(cycle)
                        if r["dist_chg"] != "":
                            vel.add(cycle)
                except (KeyError, ValueError, TypeError) as exc:
                    raise ValueError(f"{path}:{line}: bad see row ({exc})") from None
    except FileNotFoundError:
        raise
    except (EOFError, OSError, UnicodeDecodeError, csv.Error) as exc:  # cut short, not gzip, not text
        raise ValueError(f"{path}: unreadable see file ({exc})") from None
    if not sees:
        raise ValueError(f"{path}: no see rows in play")
    return {"sees": len(sees), "ball": len(ball) / len(sees), "ball_velocity": len(vel) / len(sees)}


def real_ball_watch(game_dir: str | os.PathLike[str], observers=REAL_OBSERVERS) -> dict:
    """:func:`see_file_ball_watch` of each observer's see file in ``game_dir`` that exists, and their mean."""
    game_dir = Path(game_dir)
    per = {o: see_file_ball_watch(game_dir / f"see_{o}.csv.gz") for o in observers
           if (game_dir / f"see_{o}.csv.gz").exists()}
    if not per:
        raise FileNotFoundError(f"{game_dir}: none of see_{{{','.join(observers)}}}.csv.gz")
    return {"observers": per, "mean": _mean(list(per.values()))}


def _mean(rows: list[dict]) -> dict:
    return {"sees": int(sum(r["sees"] for r in rows)), "ball": float(np.mean([r["ball"] for r in rows])),
            "ball_velocity": float(np.mean([r["ball_velocity"] for r in rows]))}


def count_ball_watch(match, rows: np.ndarray, field: np.ndarray, acc: dict) -> None:
    """Add one cycle of ``match`` (after its step) to ``acc`` ``{"sees", "ball", "vel"}``: play_on sees of ``field``."""
    if match.referee.play_mode != "play_on":
        return
    saw = match.saw[field]
    shown = saw & (match.tracker.pos_count[rows, 0] == 0)
    acc["sees"] = acc.get("sees", 0) + int(saw.sum())
    acc["ball"] = acc.get("ball", 0) + int(shown.sum())
    acc["vel"] = acc.get("vel", 0) + int((shown & (match.tracker.counts[2][rows, 0] == 0)).sum())


def ball_watch_shares(acc: dict) -> dict:
    """``{"sees", "ball", "ball_velocity"}`` from the counts :func:`count_ball_watch` gathered."""
    if not acc.get("sees"):
        raise ValueError("no sees in play_on: play more cycles")
    return {"sees": acc["sees"], "ball": acc["ball"] / acc["sees"], "ball_velocity": acc["vel"] / acc["sees"]}


def simulated_ball_watch(*, games: int = 1, cycles: int = 3000, seed: int = 100, config: dict | None = None) -> dict:
    """The shares of the 20 field players' play_on sees that showed the ball (its velocity), over ``games`` games."""
    from ss2d_env.core.match import Match, MatchConfig

    if games < 1 or cycles < 1:
        raise ValueError(f"games and cycles must be >= 1, got games={games}, cycles={cycles}")
    field = np.array([i for i in range(1, 23) if i not in (1, 12)])
    acc: dict = {}
    for g in range(games):
        m = Match(MatchConfig(**{**(config or {}), "max_cycles": cycles}), seed=seed + g)
        rows = m.tracker.rows(field)
        while not m.done:
            m.step()
            count_ball_watch(m, rows, field, acc)
    return ball_watch_shares(acc)
