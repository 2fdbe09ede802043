"""A short demo game (``ss2d demo``): score, sensing statistics and a picture of the field.

Plays ``cycles`` cycles of the two scripted styles with all 22 players sensing, prints the
score and the sensing statistics (sees per view width, mean pos_count of opponents, error of
the last-seen beliefs by pos_count), and writes ``demo.png`` (field, cone, beliefs) and
``stats.json``.
"""

from __future__ import annotations

import json
import os

import numpy as np
from tqdm import tqdm

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.io.atomic import atomic_write_text
from ss2d_env.io.paths import check_output_dir
from ss2d_env.tools.extras import require

__all__ = ["run_demo"]

_BUCKETS = ((0, 0, "0"), (1, 1, "1"), (2, 2, "2"), (3, 3, "3"), (4, 5, "4-5"), (6, 10, "6-10"),
            (11, 999, ">10"))


def run_demo(cycles: int = 1000, seed: int = 0, out: str = "out/demo", observer: int = 9) -> dict:
    """Play, print a summary table, write ``demo.png`` and ``stats.json`` into ``out``.

    Needs matplotlib (``pip install 'ss2d-vision[render]'``), checked before the game is played.
    """
    if cycles < 1:
        raise ValueError(f"cycles must be >= 1, got {cycles}")
    require("matplotlib", "render", what="ss2d demo")
    check_output_dir(out)
    match = Match(MatchConfig(max_cycles=cycles), seed=seed)
    widths = np.zeros(3)
    sees = np.zeros(3)
    errs: dict[str, list[float]] = {b[2]: [] for b in _BUCKETS}
    row = observer - 1
    for _ in tqdm(range(cycles), desc="demo game", unit="cycle", leave=False):
        match.step()
        w = match.view_width[1:]
        widths += np.bincount(w, minlength=3)
        sees += np.bincount(w[match.saw[1:]], minlength=3)
        tr = match.tracker
        pc = tr.pos_count[row]
        err = np.hypot(*(tr.pos[row] - match.field.pos).T)
        for lo, hi, name in _BUCKETS:
            sel = (pc >= lo) & (pc <= hi)
            sel[observer] = False
            errs[name].extend(err[sel].tolist())
    score = match.referee.score
    stats = {
        "cycles": cycles, "seed": seed, "score": list(score),
        "view_width_share": dict(zip(("narrow", "normal", "wide"), (widths / widths.sum()).round(3).tolist())),
        "sees_per_player_cycle": float(sees.sum() / (22 * cycles)),
        "last_seen_error_by_pos_count": {k: {"mean_m": float(np.mean(v)) if v else None, "n": len(v)}
                                         for k, v in errs.items()},
        "mean_pos_count_all_observers": float(match.tracker.pos_count.mean()),
    }
    print(f"score {match.config.team_names[0]} {score[0]} : {score[1]} {match.config.team_names[1]}"
          f"  ({match.config.left_team} vs {match.config.right_team}, {cycles} cycles, seed {seed})")
    print("view width share:", stats["view_width_share"], f"sees/player-cycle {stats['sees_per_player_cycle']:.3f}")
    print(f"last-seen error of left_{observer}'s beliefs by pos_count:")
    print(f"  {'pos_count':>9s} {'mean [m]':>9s} {'n':>7s}")
    for k, v in stats["last_seen_error_by_pos_count"].items():
        mean = "-" if v["mean_m"] is None else f"{v['mean_m']:.2f}"
        print(f"  {k:>9s} {mean:>9s} {v['n']:>7d}")
    os.makedirs(out, exist_ok=True)
    atomic_write_text(os.path.join(out, "stats.json"), json.dumps(stats, indent=2))
    from ss2d_env.envs.render import FieldRenderer

    r = FieldRenderer()
    frame = r.draw(match, observer)
    r.plt.imsave(os.path.join(out, "demo.png"), frame)
    r.close()
    print(f"wrote {out}/demo.png and {out}/stats.json")
    return stats
