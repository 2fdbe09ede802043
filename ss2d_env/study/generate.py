"""Data-set generation (``ss2d generate``): N recorded games, in parallel, resumable and safe.

Game ``i`` of a run with seed ``S`` is seeded from ``SeedSequence([S, i])``: the same (seed,
index) always gives the same game, byte for byte, whatever the number of workers, the order
they finish in or how often the run was interrupted and resumed.

A run into ``OUT``:

1. locks ``OUT/.lock`` (:mod:`ss2d_env.io.lock`): a second run into the same folder is refused
   with the owner's pid; a lock left by a killed run does not block (the kernel released it);
2. removes the temp files (``.tmp-*``) that killed runs left;
3. checks the run's identity against ``OUT/dataset.json`` (kind, episode and package version,
   seed, cycles, teams, params): a different one is refused naming the differing field, so two
   data sets never mix; then writes it with ``status: incomplete``;
4. verifies every existing game: it counts only if :func:`~ss2d_env.io.episodes.check_episode`
   accepts it (npz opens, arrays of the expected shapes, sidecar matching its npz) and its
   sidecar is this run's game (seed, index, cycles, teams, params, version); otherwise it is
   regenerated, and the summary (and stderr, with ``progress``) says why;
5. plays the missing games (each written atomically, the sidecar last) and rewrites
   ``dataset.json`` with ``status: complete`` and the timings.

Ctrl-C (``KeyboardInterrupt``) stops promptly: pending games are cancelled, the worker
processes terminated, finished games kept, one line printed, and the interrupt re-raised. The
workers ignore SIGINT (the parent stops them) and die with the parent (``PR_SET_PDEATHSIG`` on
Linux, and a watchdog thread on ``os.getppid()`` everywhere), so a killed run leaves no orphans.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ss2d_env.core.match import MatchConfig
from ss2d_env.core.teams.fitted import is_style_name, style_digest
from ss2d_env.core.teams.scripted import STYLES, known_style
from ss2d_env.io.atomic import atomic_write_text, clean_temp_files
from ss2d_env.io.episodes import EPISODE_VERSION, check_episode, record_game, write_episode
from ss2d_env.io.lock import folder_lock
from ss2d_env.io.paths import check_output_dir

__all__ = ["game_seed", "generate", "parse_teams", "generate_from_rcg", "run_identity"]

KIND = "ss2d generate"
KIND_RCG = "ss2d generate --from-rcg"
_IDENTITY = ("kind", "version", "package_version", "seed", "cycles", "teams", "communication", "params")


def _positive_int(name: str, value, *, none_ok: bool = False) -> None:
    if value is None and none_ok:
        return
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
        raise ValueError(f"{name} must be a positive integer{' or None' if none_ok else ''}, got {value!r}")


def _read_dataset_json(out: Path) -> dict | None:
    path = out / "dataset.json"
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: corrupt dataset.json ({exc}); move it away or use another folder") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: corrupt dataset.json (not a JSON object); move it away or use another folder")
    return data


def generate_from_rcg(folder, out, *, halves: bool = False, parts: int = 1, seed: int = 0, hearing=None) -> dict:
    """Episodes from every ``*.rcg`` / ``*.rcg.gz`` below ``folder`` (real games); written atomically.

    ``halves`` (bool) splits each game at the second half; ``parts`` (>= 1) cuts each piece into
    that many episodes. ``out`` is locked while writing, and a folder holding an ``ss2d generate``
    data set of simulated games is refused. Each log's text log beside it (``game.rcl.gz`` beside
    ``game.rcg.gz``: ``io.rcg.rcl_beside``) gives its episodes the real game's hearing
    (``io.rcg.rcg_episodes``); a log without one gives episodes without hearing, with a one-line
    note on stderr (and in ``dataset.json``'s ``no_hearing``). ``hearing``: the hearing rules
    (``realgames.check_hear.model_heard_logs``; the command passes them; None: no hearing). A malformed or truncated rcl
    stops the run with an error naming the file.
    """
    from ss2d_env.io.rcg import rcg_episodes, rcl_beside

    if not isinstance(halves, (bool, np.bool_)):
        raise ValueError(f"halves must be True or False, got {halves!r}")
    _positive_int("parts", parts)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"folder of game logs not found: {folder}")
    logs = sorted([*folder.rglob("*.rcg"), *folder.rglob("*.rcg.gz")])
    if not logs:
        raise FileNotFoundError(f"no .rcg or .rcg.gz files below {folder}")
    out = check_output_dir(out, [folder])
    with folder_lock(out):
        clean_temp_files(out)
        prev = _read_dataset_json(out)
        if prev is not None and prev.get("kind") == KIND:
            raise ValueError(f"{out} holds a data set of simulated games (ss2d generate); use another folder")
        n = 0
        deaf = []
        for log in tqdm(logs, desc="rcg", unit="log"):
            if rcl_beside(log) is None or hearing is None:
                deaf.append(str(log))
                tqdm.write(f"note: no text log (.rcl) beside {log}: its episodes have no hearing", file=sys.stderr)
            for ep in rcg_episodes(log, seed=seed + n, halves=bool(halves), parts=int(parts), hearing=hearing):
                ep.meta["game_index"] = n
                write_episode(_game_path(out, n), ep)
                n += 1
        summary = {"kind": KIND_RCG, "logs": [str(p) for p in logs], "episodes": n, "halves": bool(halves),
                   "parts": int(parts), "no_hearing": deaf}
        atomic_write_text(out / "dataset.json", json.dumps(summary, indent=1))
    return summary


def game_seed(seed: int, index: int) -> int:
    """The match seed of game ``index`` in a run seeded ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint64)[0])


def parse_teams(text: str) -> tuple[str, str]:
    """``"possession,pressing"`` -> the two style names (checked; an unknown one lists the known).

    A style fitted from real logs is ``style:PATH`` (``ss2d style fit``); its file must load.
    """
    if not isinstance(text, str):
        raise ValueError(f"teams must be a string 'left,right', got {text!r}")
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2 or not all(parts):
        raise ValueError(f"--teams must be two styles separated by a comma, got {text!r}")
    for p in parts:
        if not known_style(p):
            raise ValueError(f"unknown team style {p!r}; known: {sorted(STYLES)} or style:PATH (ss2d style fit)")
    return parts[0], parts[1]


def _game_path(out: Path, index: int) -> Path:
    return out / f"game_{index:05d}.npz"


def run_identity(*, teams: tuple[str, str], seed: int, cycles: int | None, communication: bool = True,
                 permute_roles: bool = False, formation_jitter: float = 0.0) -> dict:
    """What makes two runs the same data set (stored in ``dataset.json``; compared on resume).

    ``cycles`` is resolved (None -> the params' ``game_cycles``); the dict is JSON-normalised.
    The style randomisation (``randomise``) is part of it only when asked for, so that a data set
    of plain games keeps the identity it had before the option existed.
    """
    config = MatchConfig(left_team=teams[0], right_team=teams[1], max_cycles=cycles, communication=communication,
                         permute_roles=permute_roles, formation_jitter=formation_jitter)
    from ss2d_env import __version__

    ident = {"kind": KIND, "version": EPISODE_VERSION, "package_version": __version__, "seed": int(seed),
             "cycles": int(config.max_cycles or config.params.game_cycles), "teams": list(teams),
             "communication": bool(communication), "params": dataclasses.asdict(config.params)}
    if any(is_style_name(t) for t in teams):  # a fitted style is its file's content: a changed file is another data set
        ident["style_sha256"] = [style_digest(t) if is_style_name(t) else None for t in teams]
    if config.permute_roles or config.formation_jitter > 0:
        ident["randomise"] = {"permute_roles": config.permute_roles, "formation_jitter": config.formation_jitter}
    return json.loads(json.dumps(ident))


def _differs(field: str, old, new) -> str:
    if field == "params" and isinstance(old, dict):
        keys = sorted(k for k in {*old, *new} if old.get(k) != new.get(k))
        return f"params ({', '.join(keys[:5])}{', ...' if len(keys) > 5 else ''})"
    return f"{field}: {old!r} there, {new!r} in this run"


def _check_identity(out: Path, ident: dict) -> None:
    """Refuse to resume into ``out`` if it holds another data set; one line naming the field."""
    prev = _read_dataset_json(out)
    if prev is None:
        if any(out.glob("game_*.npz")) or any(out.glob("game_*.json")):
            raise ValueError(f"{out} holds game files but no dataset.json (not an ss2d generate data set of "
                             "this version); use another folder")
        return
    if prev.get("kind") != KIND:
        raise ValueError(f"{out}/dataset.json is not from this version of ss2d generate (kind "
                         f"{prev.get('kind')!r}); use another folder")
    for field in (*_IDENTITY, "randomise"):
        if prev.get(field) != ident.get(field):
            diff = _differs(field, prev.get(field), ident.get(field))
            raise ValueError(f"{out} holds another data set: different {diff}; "
                             "resume with the same arguments or use another folder")


def _refuse_unknown_version(side: Path) -> None:
    """A sidecar of an episode version this ss2d does not know is another writer's: never overwrite it."""
    try:
        meta = json.loads(side.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return  # missing, unreadable or corrupt: a broken game of ours, regenerated
    ours = isinstance(meta, dict) and meta.get("format") == "ss2d-vision episode"
    if ours and meta.get("version") != EPISODE_VERSION:
        raise ValueError(f"{side}: episode version {meta.get('version')!r}, unknown to this ss2d (it writes "
                         f"{EPISODE_VERSION}); refusing to overwrite it: use another folder or the ss2d that wrote it")


def _check_game(out: Path, index: int, ident: dict) -> str | None:
    """Why game ``index`` must be (re)generated: None if it is complete and this run's."""
    path = _game_path(out, index)
    if not path.exists() and not path.with_suffix(".json").exists():
        return "missing"
    _refuse_unknown_version(path.with_suffix(".json"))
    try:
        meta = check_episode(path)
    except (ValueError, FileNotFoundError) as exc:
        return str(exc)
    expected = {"game_index": index, "seed": game_seed(ident["seed"], index), "run_seed": ident["seed"],
                "cycles": ident["cycles"], "teams": ident["teams"], "params": ident["params"],
                "package_version": ident["package_version"]}
    for key, value in expected.items():
        if meta.get(key) != value:
            return f"{path.name}: its sidecar has {_differs(key, meta.get(key), value)}"
    return None


def _die_with_parent() -> None:
    """Make this (worker) process exit when its parent dies, even by ``kill -9``."""
    ppid = os.getppid()
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
        except (OSError, AttributeError):  # pragma: no cover - no libc prctl
            pass

    def watch() -> None:
        while True:
            if os.getppid() != ppid:  # re-parented: the parent is gone
                os._exit(1)
            time.sleep(0.5)

    if os.getppid() != ppid:  # pragma: no cover - the parent died before prctl
        os._exit(1)
    threading.Thread(target=watch, name="ss2d-parent-watchdog", daemon=True).start()


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the whole group: the parent stops us
    _die_with_parent()


def _stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel the pending games and terminate the workers now (the running games are lost)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # no public terminate before 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        p.terminate()
    for p in procs:
        p.join(timeout=5)
        if p.is_alive():  # pragma: no cover - SIGTERM was ignored
            p.kill()
            p.join(timeout=5)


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
             ray_address: str | None = None, progress: bool = True, communication: bool = True,
             permute_roles: bool = False, formation_jitter: float = 0.0) -> dict:
    """Generate games ``0..games-1`` into ``out`` (resuming a run with the same arguments); return a summary.

    Args:
        games: number of games (>= 1).
        out: the data folder (created; locked while the run lasts).
        teams: the left and right styles (names of ``STYLES``).
        workers: processes (>= 1; None: all cores); the data do not depend on it.
        seed: the run's seed; game ``i`` is seeded ``game_seed(seed, i)``.
        cycles: cycles per game (>= 1; None: a full game, 6000).
        communication: the teams talk and hear (``MatchConfig.communication``; part of the run's identity).
        permute_roles: shuffle each team's field roles across unums 2..11, per game (``teams.randomise``).
        formation_jitter: [m] sigma of each field player's per-game formation offset (0: none).
        backend: ``"process"`` (a local process pool) or ``"ray"``.
        ray_address: ``ray.init(address=...)`` for the ray backend.
        progress: show a progress bar and report regenerated games on stderr.

    Returns:
        The run's identity plus ``generated``, ``skipped_existing``, ``regenerated`` ({index: why}),
        ``cleaned_tmp``, ``workers``, ``wall_s``, ``games_per_minute`` (also in ``out/dataset.json``).

    Raises:
        ValueError: a bad argument (named), another data set in ``out`` (the differing field
            named), or ``out`` locked by another run (its pid named).
        KeyboardInterrupt: re-raised after stopping cleanly (finished games are kept).
    """
    _positive_int("games", games)
    _positive_int("workers", workers, none_ok=True)
    _positive_int("cycles", cycles, none_ok=True)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if backend not in ("process", "ray"):
        raise ValueError(f"backend must be 'process' or 'ray', got {backend!r}")
    if isinstance(teams, str) or len(teams) != 2:
        raise ValueError(f"teams must be two style names (left, right), got {teams!r}")
    teams = parse_teams(",".join(teams))
    games, seed = int(games), int(seed)
    if not isinstance(communication, (bool, np.bool_)):
        raise ValueError(f"communication must be True or False, got {communication!r}")
    if not isinstance(permute_roles, (bool, np.bool_)):
        raise ValueError(f"permute_roles must be True or False, got {permute_roles!r}")
    ident = run_identity(teams=teams, seed=seed, cycles=None if cycles is None else int(cycles),
                         communication=bool(communication), permute_roles=bool(permute_roles),
                         formation_jitter=formation_jitter)
    out = check_output_dir(out)
    with folder_lock(out):
        cleaned = clean_temp_files(out)
        _check_identity(out, ident)
        atomic_write_text(out / "dataset.json", json.dumps({**ident, "status": "incomplete", "games": games},
                                                           indent=1))
        why = {i: _check_game(out, i, ident) for i in range(games)}
        todo = [i for i in range(games) if why[i] is not None]
        regenerated = {i: w for i, w in why.items() if w not in (None, "missing")}
        if progress:
            for i, w in regenerated.items():
                print(f"ss2d generate: regenerating game {i}: {w}", file=sys.stderr)
        workers = max(1, min(workers or os.cpu_count() or 1, len(todo) or 1))
        cfg_dict = {"left_team": teams[0], "right_team": teams[1], "max_cycles": ident["cycles"],
                    "communication": ident["communication"], "permute_roles": bool(permute_roles),
                    "formation_jitter": float(formation_jitter)}
        tasks = [(i, seed, cfg_dict, str(out)) for i in todo]
        t0 = time.perf_counter()
        bar = tqdm(total=len(todo), desc="games", unit="game", disable=not progress)
        finished = []

        def tick(index: int) -> None:
            finished.append(index)
            bar.update(1)

        try:
            if backend == "ray":
                _run_ray(tasks, tick, ray_address)
            elif workers == 1:
                for task in tasks:
                    tick(_play_one(task)[0])
            else:
                _run_pool(tasks, tick, workers)
        except KeyboardInterrupt:
            bar.close()
            kept = games - len(todo) + len(finished)
            # the message travels with the exception: the CLI prints it as its one line
            raise KeyboardInterrupt(f"ss2d generate: interrupted; {kept} of {games} games complete in {out} "
                                    "(run the same command again to resume)") from None
        bar.close()
        wall = time.perf_counter() - t0
        summary = {**ident, "status": "complete", "games": games, "generated": len(todo),
                   "skipped_existing": games - len(todo), "regenerated": {str(i): w for i, w in regenerated.items()},
                   "cleaned_tmp": len(cleaned), "workers": workers, "backend": backend, "wall_s": round(wall, 2),
                   "games_per_minute": round(len(todo) / wall * 60.0, 2) if todo and wall > 0 else None}
        atomic_write_text(out / "dataset.json", json.dumps(summary, indent=1))
    return summary


def _run_pool(tasks, tick, workers: int) -> None:
    pool = ProcessPoolExecutor(max_workers=workers, initializer=_worker_init)
    try:
        for fut in as_completed([pool.submit(_play_one, t) for t in tasks]):
            tick(fut.result()[0])
    except BaseException:
        _stop_pool(pool)
        raise
    pool.shutdown()


def _run_ray(tasks, tick, address) -> None:  # pragma: no cover - needs a Ray installation
    try:
        import ray
    except ImportError:
        raise ImportError('the ray backend needs Ray: pip install "ss2d-vision[ray]"') from None
    ray.init(address=address, ignore_reinit_error=True)
    remote = ray.remote(_play_one)
    pending = [remote.remote(t) for t in tasks]
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for index, _ in ray.get(done):
                tick(index)
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
