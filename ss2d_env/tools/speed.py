"""Environment speed benchmark (``ss2d bench env``): cycles/s of the core and the two fronts."""

from __future__ import annotations

import time

import numpy as np

from ss2d_env.core.match import Match, MatchConfig

__all__ = ["bench_env", "profile_game", "format_bench_env"]


def profile_game(cycles: int = 3000, seed: int = 0, top: int = 15) -> str:
    """Play ``cycles`` cycles of one game under cProfile; the ``top`` functions by own time, as text."""
    import cProfile
    import io
    import pstats

    if cycles < 1 or top < 1:
        raise ValueError(f"cycles and top must be >= 1, got cycles={cycles}, top={top}")
    match = Match(MatchConfig(max_cycles=cycles), seed=seed)
    prof = cProfile.Profile()
    prof.enable()
    while not match.done:
        match.step()
    prof.disable()
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(top)
    return buf.getvalue()


def format_bench_env(res: dict) -> str:
    """The rates of :func:`bench_env` as aligned lines (cycles/s of the core, steps/s of the fronts)."""
    runs = len(res.get("full_game_runs", [])) or 1
    return (f"full game, communication on (22 observers sensing, tracking, hearing): "
            f"{res['full_game_cycles_per_s']:.0f} cycles/s (median of {runs})\n"
            f"full game, communication off:                                          "
            f"{res['full_game_no_comm_cycles_per_s']:.0f} cycles/s\n"
            f"SS2DVision-v0:                                                         "
            f"{res['gym_steps_per_s']:.0f} steps/s\n"
            f"PettingZoo parallel env (22 agents):                                   "
            f"{res['parallel_steps_per_s']:.0f} steps/s\n"
            f"(first-call load of the compiled kernels, excluded above: {res['warmup_s']:.2f} s)")


def _game_rate(cycles: int, seed: int, communication: bool) -> float:
    match = Match(MatchConfig(max_cycles=cycles, communication=communication), seed=seed)
    t0 = time.perf_counter()
    while not match.done:
        match.step()
    return cycles / (time.perf_counter() - t0)


def bench_env(cycles: int = 3000, seed: int = 0, repeats: int = 3) -> dict:
    """Full-game cycles/s (22 observers sensing + tracking, with and without communication), gym and PettingZoo steps/s.

    A short game first loads the compiled kernels (numba's cache; ``warmup_s``, excluded); then
    ``repeats`` games of ``cycles`` cycles with communication (the default) give the median
    rate (each run in ``full_game_runs``), one without communication, and the two fronts.
    """
    if cycles < 1 or repeats < 1:
        raise ValueError(f"cycles and repeats must be >= 1, got cycles={cycles}, repeats={repeats}")
    import gymnasium as gym

    from ss2d_env import parallel_env

    t0 = time.perf_counter()
    warm = Match(MatchConfig(max_cycles=50), seed=seed)
    while not warm.done:
        warm.step()
    warmup = time.perf_counter() - t0
    runs = [_game_rate(cycles, seed, True) for _ in range(repeats)]
    full = float(np.median(runs))
    no_comm = _game_rate(cycles, seed, False)

    n = max(200, cycles // 3)
    env = gym.make("SS2DVision-v0", match={"max_cycles": n + 1}, disable_env_checker=True)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    for _ in range(n):
        env.step(int(rng.integers(3)))
    gym_rate = n / (time.perf_counter() - t0)
    env.close()

    penv = parallel_env(match={"max_cycles": n + 1})
    penv.reset(seed=seed)
    acts = {a: {"view_width": 1, "neck": np.zeros(1, np.float32)} for a in penv.agents}
    t0 = time.perf_counter()
    for _ in range(n):
        penv.step(acts)
    par_rate = n / (time.perf_counter() - t0)
    return {"full_game_cycles_per_s": full, "full_game_runs": runs, "full_game_no_comm_cycles_per_s": no_comm,
            "gym_steps_per_s": gym_rate, "parallel_steps_per_s": par_rate, "warmup_s": warmup,
            "cycles": cycles, "front_steps": n}
