"""The real-game table of the learned estimators: ``ss2d rcg compare-beliefs`` on real games, pooled.

Runs compare-beliefs on each game folder (the five field observers l_5, l_9, l_10, r_5, r_9, with
hearing: the recorded heard files where the folder has them, else the hearing model from the
rcl's says) and prints, per pos_count bucket, the mean error [m] of the real librcsc belief, of
``helios`` and of each learned estimator, each game and pooled over the games (row-weighted), and
the checks of docs/sim2real.md: the best learned estimator at pos_count >= 3 against 0.8 x the
real belief, at 0-2 against 1.05 x our helios. Outside CI (minutes per game)::

    python benchmarks/real_games_table.py --checkpoint-dir pretrained --games ../shared/data/helios_games/game{0,1,7}
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ss2d_env.realgames.compare_beliefs import compare_beliefs
from ss2d_env.realgames.game_dir import heard_paths

OBSERVERS = ["l_5", "l_9", "l_10", "r_5", "r_9"]
BUCKETS = ["0", "1", "2", "3", "4", "5", "6-10", ">10"]


def second_half(game: str) -> tuple[int, int]:
    """(first, stop) frames of the second half of a game folder's log (cycle > half time)."""
    from ss2d_env.io.rcg import read_rcg
    from ss2d_env.realgames.game_dir import rcg_path

    header, frames = read_rcg(rcg_path(game))
    half = int(header.server_param.get("half_time", 300) * 10)
    n, first = 0, None
    for fr in frames:
        if first is None and fr.cycle > half:
            first = fr.frame
        n += 1
    return first, n


def run(games: list[str], checkpoint_dir: str, estimators: list[str], out: Path, *, second: bool = False) -> dict:
    """{game: summary["field"]["players"]} after compare-beliefs on each game (cached in ``out``).

    ``second``: score only the second half (the first half is the real-log route's training data).
    """
    tables = {}
    for g in games:
        name = Path(g).name
        dest = out / name
        summary_path = dest / "summary.json"
        want = ["helios", *estimators]
        if summary_path.exists():
            s = json.loads(summary_path.read_text())
            if (s["config"]["estimators"] == want and s["config"]["checkpoint_dir"] == str(checkpoint_dir)
                    and bool(s["config"]["score_frames"]) == second):
                tables[name] = s["field"]["players"]
                continue
        hear = "recorded" if heard_paths(g) else "model"
        frames = second_half(g) if second else None
        s = compare_beliefs(g, OBSERVERS, want, dest, checkpoint_dir=checkpoint_dir, hear=hear, progress=False,
                            score_frames=frames)
        tables[name] = s["field"]["players"]
    return tables


def pooled(tables: dict) -> dict:
    """{bucket: {estimator: (mean, n)}} pooled over games, row-weighted."""
    out = {}
    for b in BUCKETS:
        out[b] = {}
        for est in next(iter(tables.values()))[b]:
            num = n = 0
            for t in tables.values():
                c = t[b][est]
                if c["n"] and c["mean"] is not None:
                    num += c["mean"] * c["n"]
                    n += c["n"]
            out[b][est] = (num / n if n else float("nan"), n)
    return out


def pooled_range(tables: dict, buckets: list[str], est: str) -> float:
    num = n = 0
    for t in tables.values():
        for b in buckets:
            c = t[b][est]
            if c["n"] and c["mean"] is not None:
                num += c["mean"] * c["n"]
                n += c["n"]
    return num / n if n else float("nan")


def report(tables: dict, estimators: list[str]) -> str:
    """Markdown: per-game and pooled tables, and the checks."""
    cols = ["real_belief", "helios", *estimators]
    lines = []
    for name, t in [*tables.items(), ("pooled", None)]:
        lines.append(f"\n**{name}** (field observers, mean error [m]; ratio to the real belief)\n")
        lines.append("| pos_count | n | " + " | ".join(cols) + " |")
        lines.append("|" + "---|" * (len(cols) + 2))
        rows = pooled(tables) if t is None else {b: {e: (t[b][e]["mean"], t[b][e]["n"]) for e in cols} for b in BUCKETS}
        for b in BUCKETS:
            real = rows[b]["real_belief"][0]
            cells = []
            for e in cols:
                v = rows[b][e][0]
                cells.append("-" if v is None else f"{v:.2f}" + ("" if e == "real_belief" or not real else
                                                               f" ({v / real:.2f}x)"))
            lines.append(f"| {b} | {rows[b]['real_belief'][1]} | " + " | ".join(cells) + " |")
    hi, lo = ["3", "4", "5", "6-10", ">10"], ["0", "1", "2"]
    real_hi, helios_lo = pooled_range(tables, hi, "real_belief"), pooled_range(tables, lo, "helios")
    lines.append("\n**Checks** (pooled over the games)\n")
    for e in estimators:
        r_hi = pooled_range(tables, hi, e) / real_hi
        r_lo = pooled_range(tables, lo, e) / helios_lo
        worst_hi = max(pooled(tables)[b][e][0] / pooled(tables)[b]["real_belief"][0] for b in hi)
        lines.append(f"- {e}: pos_count >= 3 {r_hi:.2f}x the real belief (worst bucket {worst_hi:.2f}x; target "
                     f"<= 0.8x): {'pass' if r_hi <= 0.8 else 'FAIL'}; pos_count 0-2 {r_lo:.2f}x our helios "
                     f"(target <= 1.05x): {'pass' if r_lo <= 1.05 else 'FAIL'}")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--games", nargs="+", required=True, help="real game folders (shared/data/helios_games/gameN)")
    ap.add_argument("--checkpoint-dir", required=True, help="checkpoint folder, or pretrained")
    ap.add_argument("--estimators", default="dnn", help="learned estimators, comma-separated")
    ap.add_argument("--out", default="out/real_games", help="folder for each game's compare-beliefs output")
    ap.add_argument("--second-half", action="store_true", help="score the second halves only")
    args = ap.parse_args(argv)
    ests = [e for e in args.estimators.split(",") if e]
    tables = run(args.games, args.checkpoint_dir, ests, Path(args.out), second=args.second_half)
    text = report(tables, ests)
    print(text)
    (Path(args.out) / "table.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
