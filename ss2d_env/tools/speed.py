"""Environment speed benchmark (``ss2d bench env``): cycles/s of the core and the two fronts."""

from __future__ import annotations

import time

import numpy as np

from ss2d_env.core.match import Match, MatchConfig

__all__ = ["bench_env"]


def bench_env(cycles: int = 3000, seed: int = 0) -> dict:
    """Measure full-game cycles/s (22 observers sensing + tracking), gym and PettingZoo steps/s."""
    import gymnasium as gym

    from ss2d_env import parallel_env

    match = Match(MatchConfig(max_cycles=cycles), seed=seed)
    t0 = time.perf_counter()
    while not match.done:
        match.step()
    full = cycles / (time.perf_counter() - t0)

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
    return {"full_game_cycles_per_s": full, "gym_steps_per_s": gym_rate, "parallel_steps_per_s": par_rate,
            "cycles": cycles, "front_steps": n, "score": list(match.referee.score)}
