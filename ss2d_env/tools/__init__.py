"""Tools around the simulation: ``speed`` (the speed benchmarks behind ``ss2d bench``), ``demo``.

May import anything in ``ss2d_env`` except the CLI.
"""
