"""Where a real game folder keeps its files (the layout of ``shared/data/helios_games/gameN``).

``raw/game.rcg[.gz]`` (the server's game log), ``raw/game.rcl[.gz]`` (every command),
``see_<side>_<unum>.csv.gz`` (what a logged player saw), ``belief_<side>_<unum>.csv.gz`` (what
its librcsc world model believed), ``heard_<side>_<unum>.txt.gz`` (what it heard).
"""

from __future__ import annotations

import csv
import gzip
import io
from collections import defaultdict
from pathlib import Path

__all__ = ["rcg_path", "see_paths", "load_see_csv"]


def rcg_path(game_dir: str | Path) -> Path:
    """The game log of ``game_dir``; ``FileNotFoundError`` naming the folder if there is none."""
    game_dir = Path(game_dir)
    if not game_dir.is_dir():
        raise FileNotFoundError(f"{game_dir}: not a game folder")
    for name in ("raw/game.rcg.gz", "raw/game.rcg", "game.rcg.gz", "game.rcg"):
        if (game_dir / name).exists():
            return game_dir / name
    raise FileNotFoundError(f"no game log (raw/game.rcg[.gz]) in {game_dir}")


def see_paths(game_dir: str | Path) -> dict[str, Path]:
    """``{"l_9": path, ...}``: the see logs of the recorded players of ``game_dir``."""
    return {p.name[len("see_"):-len(".csv.gz")]: p for p in sorted(Path(game_dir).glob("see_*.csv.gz"))}


def load_see_csv(path: str | Path) -> dict[int, list[dict]]:
    """Rows of a see CSV grouped by frame (frames >= 0), in message order.

    Raises ``ValueError`` naming the file and line for a corrupt file (bad gzip, missing
    ``frame`` column, a non-integer frame).
    """
    out: dict[int, list[dict]] = defaultdict(list)
    try:
        with io.TextIOWrapper(gzip.open(path, "rb"), encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            for row in reader:
                try:
                    f = int(row["frame"])
                except (KeyError, TypeError, ValueError):
                    raise ValueError(f"{path}:{reader.line_num}: bad or missing 'frame' value") from None
                if f >= 0:
                    out[f].append(row)
    except (OSError, EOFError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: corrupt see log ({exc})") from None
    return out
