"""Data-set generation (``ss2d generate``): N recorded games, in parallel, resumable.

Game ``i`` of a run with seed ``S`` is seeded from ``SeedSequence([S, i])``: the same (seed,
index) always gives the same game, whatever the number of workers or the order they finish
in. Each game is written atomically (temp file, then rename; the sidecar last), so a killed run
restarted with the same arguments skips the finished games and redoes only the others.
"""

from __future__ import annotations

import json
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ss2d_env.core.match import MatchConfig
from ss2d_env.core.teams.scripted import STYLES
from ss2d_env.io.atomic import atomic_write_text
from ss2d_env.io.episodes import record_game, write_episode

__all__ = ["game_seed", "generate", "parse_teams", "generate_from_rcg"]


def generate_from_rcg(folder, out, *, halves: bool = False, parts: int = 1, seed: int = 0) -> dict:
    """Episodes from every ``*.rcg`` / ``*.rcg.gz`` below ``folder`` (real games); written atomically."""
    from ss2d_env.io.rcg import rcg_episodes

    folder, out = Path(folder), Path(out)
    logs = sorted([*folder.rglob("*.rcg"), *folder.rglob("*.rcg.gz")])
    if not logs:
        raise FileNotFoundError(f"no .rcg or .rcg.gz files below {folder}")
    out.mkdir(parents=True, exist_ok=True)
    n = 0
    for log in tqdm(logs, desc="rcg", unit="log"):
        for ep in rcg_episodes(log, seed=seed + n, halves=halves, parts=parts):
            ep.meta["game_index"] = n
            write_episode(_game_path(out, n), ep)
            n += 1
    summary = {"logs": [str(p) for p in logs], "episodes": n, "halves": halves, "parts": parts}
    atomic_write_text(out / "dataset.json", json.dumps(summary, indent=1))
    return summary


def game_seed(seed: int, index: int) -> int:
    """The match seed of game ``index`` in a run seeded ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint64)[0])


def parse_teams(text: str) -> tuple[str, str]:
    """``"possession,pressing"`` -> the two style names (checked)."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2 or not all(parts):
        raise ValueError(f"--teams must be two styles separated by a comma, got {text!r}")
    for p in parts:
        if p not in STYLES:
            raise ValueError(f"unknown team style {p!r}; known: {sorted(STYLES)}")
    return parts[0], parts[1]


def _game_path(out: Path, index: int) -> Path:
    return out / f"game_{index:05d}.npz"


def _play_one(args) -> tuple[int, float]:
    index, seed, config_dict, out = args
    t0 = time.perf_counter()
    cfg = MatchConfig.coerce(config_dict)
    ep = record_game(cfg, game_seed(seed, index), game_index=index)
    ep.meta["run_seed"] = seed
    write_episode(_game_path(Path(out), index), ep)
    return index, time.perf_counter() - t0


def generate(games: int, out: str | os.PathLike[str], *, teams: tuple[str, str] = ("possession", "pressing"),
             workers: int | None = None, seed: int = 0, cycles: int | None = None, backend: str = "process",
             ray_address: str | None = None, progress: bool = True) -> dict:
    """Generate ``games`` episodes into ``out``; return a summary (timings, skipped games)."""
    if not isinstance(games, int) or games < 1:
        raise ValueError(f"games must be a positive integer, got {games!r}")
    if backend not in ("process", "ray"):
        raise ValueError(f"backend must be 'process' or 'ray', got {backend!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    config = MatchConfig(left_team=teams[0], right_team=teams[1], max_cycles=cycles)
    cfg_dict = {"left_team": teams[0], "right_team": teams[1], "max_cycles": cycles}
    done = {i for i in range(games) if _game_path(out, i).with_suffix(".json").exists() and _game_path(out, i).exists()}
    todo = [i for i in range(games) if i not in done]
    skipped = games - len(todo)
    workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
    t0 = time.perf_counter()
    tasks = [(i, seed, cfg_dict, str(out)) for i in todo]
    bar = tqdm(total=len(todo), desc="games", unit="game", disable=not progress)
    if backend == "ray":
        _run_ray(tasks, bar, ray_address)
    elif workers == 1:
        for task in tasks:
            _play_one(task)
            bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for fut in as_completed([pool.submit(_play_one, t) for t in tasks]):
                fut.result()
                bar.update(1)
    bar.close()
    wall = time.perf_counter() - t0
    summary = {"games": games, "generated": len(todo), "skipped_existing": skipped, "workers": workers,
               "backend": backend, "seed": seed, "teams": list(teams), "cycles": config.max_cycles or 6000,
               "wall_s": round(wall, 2),
               "games_per_minute": round(len(todo) / wall * 60.0, 2) if todo and wall > 0 else None}
    atomic_write_text(out / "dataset.json", json.dumps(summary, indent=1))
    return summary


def _run_ray(tasks, bar, address) -> None:  # pragma: no cover - needs a Ray installation
    try:
        import ray
    except ImportError:
        raise ImportError('the ray backend needs Ray: pip install "ss2d-vision[ray]"') from None
    ray.init(address=address, ignore_reinit_error=True)
    remote = ray.remote(_play_one)
    pending = [remote.remote(t) for t in tasks]
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        ray.get(done)
        bar.update(len(done))
