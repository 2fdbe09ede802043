"""The CYRUS estimation study: generate games, evaluate estimators on them, benchmark, pipeline.

``generate`` (episodes from simulated games or real logs; process pool or Ray), ``evaluate``
(the engine: replay an episode's observations into estimators, error rows), ``accuracy`` (the
paper's accuracy benchmark: tables by pos_count and distance, heatmaps, pairwise maps — not a
speed benchmark, those live in ``ss2d_env.tools.speed``), ``pipeline`` (all three on a small
default). May import ``core``, ``io``, ``estimators``; never ``envs``, ``view`` or ``realgames``.
"""
