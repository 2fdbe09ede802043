"""Calibration table: the STATS.md statistics of the real games beside simulated games of the scripted teams.

    nice .venv/bin/python benchmarks/calibration.py --games 3 --cycles 6000 --out out/calibration.md

prints and writes (markdown, and the same numbers as JSON beside it) one column per real game
(game1, game0, game7 l/r, read from ``../shared/data/helios_games`` when present) and, for each
simulated match (possession v pressing, the default match, and counter v pressing), the two teams
together and each team alone, pooled over ``--games`` games (seeds ``--seed``, ``--seed`` + 1, ...).
``--baseline`` takes the JSON of an earlier run (e.g. on older code) and adds the statistics that
moved by more than 10 % and whether they are now further from the real helios-base games.

To run it on another checkout (e.g. the code before a physics change), put that checkout first:
``PYTHONPATH=/path/to/old /work/main/.venv/bin/python /work/main/benchmarks/calibration.py ...``.
The simulation then comes from the old code (it needs only ``record_game``, ``episode_frames`` and
``read_rcg``); the statistics module is this repository's file when the old code lacks it.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import ss2d_env
from ss2d_env.io.rcg import read_rcg

HERE = Path(__file__).resolve().parent
try:
    from ss2d_env.realgames import game_stats
except ImportError:  # an older checkout first on the path: this repository's module file, in its package
    _spec = importlib.util.spec_from_file_location("ss2d_env.realgames.game_stats",
                                                   HERE.parent / "ss2d_env" / "realgames" / "game_stats.py")
    game_stats = importlib.util.module_from_spec(_spec)
    sys.modules[_spec.name] = game_stats
    _spec.loader.exec_module(game_stats)

REAL = {"game1": ("game1", None), "game0": ("game0", None), "game7 l": ("game7", "l"), "game7 r": ("game7", "r")}
MATCHES = (("possession", "pressing"), ("counter", "pressing"))
REFERENCE = ("game1", "game0")  # helios-base mirror games: what the scripted teams were calibrated against


def real_rows(folder: Path) -> dict:
    """STATS.md's columns from the real game logs under ``folder`` (one pass per log); {} if absent."""
    rows = {}
    for game in dict.fromkeys(g for g, _ in REAL.values()):
        path = folder / game / "raw" / "game.rcg.gz"
        if not path.exists():
            print(f"skipped {game}: {path} not found", file=sys.stderr)
            continue
        accs = {col: game_stats.StatsAccumulator(side) for col, (g, side) in REAL.items() if g == game}
        for frame in read_rcg(path)[1]:
            for acc in accs.values():
                acc.add(frame)
        rows.update({col: acc.result() for col, acc in accs.items()})
    return rows


def simulated_rows(games: int, cycles: int, seed: int) -> dict:
    """Columns of the simulated matches: both teams, then each team (``"... l"``, ``"... r"``)."""
    rows = {}
    for left, right in MATCHES:
        t0 = time.perf_counter()
        out = game_stats.simulated_statistics({"left_team": left, "right_team": right}, range(seed, seed + games),
                                              cycles)
        for key, suffix in (("both", ""), ("l", " l"), ("r", " r")):
            rows[f"sim {left} v {right}{suffix}"] = out[key]
        print(f"{left} v {right}: {games} x {cycles} cycles in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return rows


def code_version() -> str:
    """Where the simulation code comes from: the package folder and its git commit (dirty if edited)."""
    root = Path(ss2d_env.__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "ss2d_env"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return f"{root} at {head}" + (" + uncommitted changes in ss2d_env/" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return f"{root} (not a git checkout)"


def reference_value(rows: dict, stat: str, per_team: bool) -> float:
    """The real helios-base figure a simulated column is compared with (mean of REFERENCE; goals per team halved)."""
    vals = [rows[c][stat] for c in REFERENCE if c in rows]
    if not vals:
        return math.nan
    value = sum(vals) / len(vals)
    return value / 2 if per_team and stat == "goals" else value


def moved(before: dict, after: dict, threshold: float = 0.10) -> list[str]:
    """Markdown lines: simulated statistics that changed by more than ``threshold`` from ``before`` to ``after``."""
    lines = ["| column | statistic | before | after | change | real | further from real |",
             "|---|---|---|---|---|---|---|"]
    for col, stats in after.items():
        if not col.startswith("sim ") or col not in before:
            continue
        per_team = col.endswith((" l", " r"))
        for stat in game_stats.STATISTICS:
            b, a = before[col].get(stat, math.nan), stats.get(stat, math.nan)
            if not (math.isfinite(a) and math.isfinite(b)):
                continue
            change = (a - b) / abs(b) if b else (math.inf if a else 0.0)
            if abs(change) <= threshold:
                continue
            ref = reference_value(after, stat, per_team)
            further = "" if not math.isfinite(ref) else ("yes" if abs(a - ref) > abs(b - ref) else "no")
            lines.append(f"| {col} | {stat} | {b:.3g} | {a:.3g} | {change:+.0%} | {ref:.3g} | {further} |")
    return lines


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("--games", type=int, default=3, help="simulated games per match")
    ap.add_argument("--cycles", type=int, default=6000, help="cycles per simulated game (6000 = a full game)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the first simulated game")
    ap.add_argument("--out", type=Path, default=Path("calibration.md"), help="markdown output (JSON beside it)")
    ap.add_argument("--shared", type=Path, default=HERE.parent.parent / "shared" / "data" / "helios_games",
                    help="folder of the real games (game1/, game0/, game7/)")
    ap.add_argument("--baseline", type=Path, default=None, help="JSON of an earlier run to compare with")
    ap.add_argument("--no-real", action="store_true", help="skip the real games")
    ap.add_argument("--label", default=None, help="name of the simulation code (default: its folder and commit)")
    args = ap.parse_args(argv)
    if args.games < 1 or args.cycles < 1:
        ap.error("--games and --cycles must be positive")
    baseline = None
    if args.baseline is not None:
        if not args.baseline.exists():
            raise FileNotFoundError(f"--baseline: {args.baseline} not found")
        try:
            baseline = json.loads(args.baseline.read_text(encoding="utf-8"))["rows"]
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise ValueError(f"--baseline {args.baseline}: not a calibration JSON ({exc})") from None
    rows = {} if args.no_real else real_rows(args.shared)
    rows.update(simulated_rows(args.games, args.cycles, args.seed))
    code = args.label or code_version()
    table = game_stats.format_statistics(rows)
    text = [f"Simulation code: {code}; {args.games} games x {args.cycles} cycles per match, seeds from {args.seed}.",
            "", table]
    if baseline is not None:
        text += ["", f"Moved by more than 10 % against {args.baseline.name} (real = mean of {', '.join(REFERENCE)}):",
                 "", *moved(baseline, rows)]
    out = "\n".join(text) + "\n"
    print(out)
    from ss2d_env.io.atomic import atomic_write_text

    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, out)
    atomic_write_text(args.out.with_suffix(".json"), json.dumps({"code": code, "games": args.games,
                                                                  "cycles": args.cycles, "seed": args.seed,
                                                                  "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
