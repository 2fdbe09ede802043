"""Merge episode folders into one training folder (links, renumbered): ``merge_episodes.py OUT IN...``.

``ss2d train --data`` takes one folder; the sim-to-real set is played in several (one per pairing
of styles). The episodes are linked (symlinks, or copies where links are not possible), not moved.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

from ss2d_env.io.episodes import episode_paths


def merge(out: str, inputs: list[str]) -> int:
    """Link every complete episode of ``inputs`` into ``out`` as game_00000.npz, ...; returns the count."""
    dest = Path(out)
    dest.mkdir(parents=True, exist_ok=True)
    if any(dest.glob("game_*.npz")):
        raise SystemExit(f"merge_episodes: {dest} already holds episodes; give an empty folder")
    n = 0
    for folder in inputs:
        for npz in episode_paths(folder):
            for src, suffix in ((npz, ".npz"), (npz.with_suffix(".json"), ".json")):
                target = dest / f"game_{n:05d}{suffix}"
                try:
                    os.symlink(src.resolve(), target)
                except OSError:
                    shutil.copyfile(src, target)
            n += 1
    return n


if __name__ == "__main__":
    if len(sys.argv) < 3:
        raise SystemExit("usage: merge_episodes.py OUT IN [IN ...]")
    print(f"{merge(sys.argv[1], sys.argv[2:])} episodes linked into {sys.argv[1]}")
