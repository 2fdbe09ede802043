"""Everything measured against real rcssserver logs (``shared/data/helios_games`` layout).

``game_dir`` (where a game folder keeps its rcg, rcl, see, belief and heard files),
``sensor_fidelity`` (our see messages against recorded ones), ``check_sensor`` (a real game's
true states through our sensor against what its players saw), ``check_hear`` (the say/hear rules
against what its players heard), ``check_physics`` (one-step replay: the rcl's commands on the
rcg's states against the server's noise bound), ``says`` (librcsc say messages decoded),
``heard_feed`` (a heard file as decoded objects per frame), ``compare_beliefs`` (estimators
against the real librcsc belief, hearing what the observer heard), ``replay`` (a game log
through sensor, tracker and estimators). May import ``core``, ``io``, ``estimators`` and
``study``; never ``envs`` or ``view``.
"""
