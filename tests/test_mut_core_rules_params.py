"""Known-answer and fault tests for core/params.py (mutation-driven).

server.conf lines are rcssserver's ``[server::|player::]name = value`` with ``#`` comments;
numbers keep their int/float kind as written, booleans are true/false/on/off (any case).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import pytest

from ss2d_env.core.params import (
    ServerParams,
    _parse_number,
    coerce_config,
    load_server_conf,
    rcssserver_server_param,
    register_config_type,
)


# ---------------------------------------------------------------- numbers and booleans
@pytest.mark.parametrize("raw, want, kind", [
    ("true", 1, int), ("on", 1, int), ("TRUE", 1, int), ("On", 1, int), ("false", 0, int), ("off", 0, int),
    ("FALSE", 0, int), ("OFF", 0, int), (" 'true' ", 1, int), ('"off"', 0, int), ("'3'", 3, int),
    ('"2.5"', 2.5, float), ("3", 3, int), ("-7", -7, int), ("3.0", 3.0, float), ("1e2", 100.0, float),
    ("1E2", 100.0, float), ("0.25", 0.25, float),
])
def test_parse_number_keeps_the_written_kind(raw, want, kind):
    got = _parse_number(raw, "f:1: x")
    assert got == want and type(got) is kind


@pytest.mark.parametrize("raw", ["3X", "X3", "fast", ""])
def test_parse_number_rejects_words_and_stray_letters(raw):
    with pytest.raises(ValueError, match=r"^f:1: x: expected a number, got "):
        _parse_number(raw, "f:1: x")


def test_parse_number_error_names_the_place():
    with pytest.raises(ValueError, match=r"^f\.conf:4: ball_decay: expected a number, got 'fast'$"):
        _parse_number("fast", "f.conf:4: ball_decay")


# ---------------------------------------------------------------- server.conf lines
def _conf(tmp_path, text):
    path = tmp_path / "s.conf"
    path.write_text(text, encoding="utf-8")
    return path


def test_load_server_conf_comments_prefixes_and_equals_in_values(tmp_path):
    path = _conf(tmp_path, "# header\n\nserver::ball_decay = 0.9 # a # b\nplayer_decay=0.5\n"
                           "server::team_l_start = x=y\nplayer::pt_max = 3\n")
    assert load_server_conf(path) == {"ball_decay": (3, "0.9"), "player_decay": (4, "0.5"),
                                      "team_l_start": (5, "x=y"), "pt_max": (6, "3")}


@pytest.mark.parametrize("line", ["ball_decay =", "server::ball_decay = ", " = 3", "server::a::b = 1",
                                  "bad-name = 1", "just words", "_ = 1", "__ = 2"])
def test_load_server_conf_rejects_malformed_lines_naming_file_and_line(tmp_path, line):
    path = _conf(tmp_path, f"ball_size = 0.085\n{line}\n")
    with pytest.raises(ValueError, match=r":2: expected 'name = value', got ") as info:
        load_server_conf(path)
    assert str(info.value) == f"{path}:2: expected 'name = value', got {line.rstrip()!r}"


def test_from_server_conf_skips_unknown_keys_and_keeps_reading(tmp_path):
    path = _conf(tmp_path, "server::wind_force = 3\nserver::ball_decay = 0.9\nserver::half_time = 150\n")
    p = ServerParams.from_server_conf(path)
    assert p.ball_decay == 0.9 and p.half_time == 150 and p.half_cycles == 1500
    with pytest.raises(ValueError, match=r"keys not modelled by ServerParams: \['wind_force'\]"):
        ServerParams.from_server_conf(path, strict=True)


def test_from_server_conf_bad_number_names_file_line_and_key(tmp_path):
    path = _conf(tmp_path, "server::ball_size = 0.085\nserver::ball_decay = slow\n")
    with pytest.raises(ValueError, match=r"s\.conf:2: ball_decay: expected a number, got 'slow'"):
        ServerParams.from_server_conf(path)


# ---------------------------------------------------------------- validation
@pytest.mark.parametrize("kw, msg", [
    ({"ball_decay": "0.9"}, r"^ServerParams\.ball_decay must be a number, got '0\.9'$"),
    ({"ball_decay": True}, r"^ServerParams\.ball_decay must be a number, got True$"),
    ({"ball_rand": float("nan")}, r"^ServerParams\.ball_rand must be finite, got nan$"),
    ({"ball_size": 0.0}, r"^ServerParams\.ball_size must be > 0, got 0\.0$"),
    ({"player_decay": 1.5}, r"^ServerParams\.player_decay must be in \[0, 1\], got 1\.5$"),
    ({"ball_decay": -0.1}, r"^ServerParams\.ball_decay must be in \[0, 1\], got -0\.1$"),
    ({"minneckang": 10.0, "maxneckang": 5.0}, r"^ServerParams\.minneckang must be <= maxneckang$"),
])
def test_server_params_errors_name_the_field(kw, msg):
    with pytest.raises(ValueError, match=msg):
        ServerParams(**kw)


def test_server_params_closed_ranges_are_allowed():
    p = ServerParams(ball_decay=0.0, player_decay=1.0, minneckang=30.0, maxneckang=30.0)
    assert (p.ball_decay, p.player_decay, p.minneckang) == (0.0, 1.0, 30.0)
    assert ServerParams(ball_decay=1.0, player_decay=0.0).player_decay == 0.0


def test_half_and_game_cycles():
    # 300 s * 1000 / 100 ms = 3000 cycles per half; 3 halves of 150 s with 50 ms steps = 9000
    assert ServerParams().half_cycles == 3000 and ServerParams().game_cycles == 6000
    p = ServerParams(half_time=150, simulator_step=50, nr_normal_halfs=3)
    assert p.half_cycles == 3000 and p.game_cycles == 9000


# ---------------------------------------------------------------- replace / coerce_config
def test_replace_changes_only_the_named_fields():
    p = ServerParams(ball_rand=0.07)
    q = p.replace(ball_decay=0.5)
    assert isinstance(q, ServerParams) and q.ball_decay == 0.5 and q.ball_rand == 0.07
    assert p.ball_decay == 0.94  # frozen original untouched
    with pytest.raises(ValueError, match=r"unknown config keys \['bal_decay'\]"):
        p.replace(bal_decay=0.5)


def test_coerce_config_instance_none_mapping_and_other():
    p = ServerParams(ball_rand=0.07)
    assert coerce_config(ServerParams, p) is p
    q = coerce_config(ServerParams, p, ball_decay=0.5)
    assert q.ball_decay == 0.5 and q.ball_rand == 0.07
    assert coerce_config(ServerParams, None) == ServerParams()
    assert coerce_config(ServerParams, None, ball_rand=0.2).ball_rand == 0.2
    assert coerce_config(ServerParams, {"ball_rand": 0.2}, ball_decay=0.5).ball_decay == 0.5
    with pytest.raises(TypeError, match=r"^ServerParams: expected ServerParams, a Mapping or None, got int$"):
        coerce_config(ServerParams, 3)


def _classes():
    """Config classes built inside the test (module-level code runs before a mutant is switched on)."""

    @dataclass(frozen=True, kw_only=True)
    class _Inner:
        x: int = 1

    assert register_config_type(_Inner) is _Inner

    @dataclass(frozen=True, kw_only=True)
    class _Outer:
        params: ServerParams | None = None
        inner: _Inner = field(default_factory=_Inner)
        names: tuple = ("a", "b")
        count: object = 1

    # annotations as given (not strings): what a module without ``from __future__ import annotations``
    # gives; and a string annotation written without spaces around "|"
    real = dataclasses.make_dataclass("_Real", [("params", ServerParams, field(default_factory=ServerParams)),
                                                ("extra", dict, field(default_factory=dict)),
                                                ("count", int, field(default=1)),
                                                ("tight", "ServerParams|None", field(default=None))],
                                      kw_only=True, frozen=True)
    return _Inner, _Outer, real


def test_coerce_config_nested_mappings_by_string_annotation():
    inner, outer, _ = _classes()
    o = coerce_config(outer, {"params": {"ball_decay": 0.5}, "inner": {"x": 2}, "names": ["c", "d"]})
    assert isinstance(o.params, ServerParams) and o.params.ball_decay == 0.5
    assert o.inner == inner(x=2)
    assert o.names == ("c", "d")
    # a list for a field whose default is not a tuple stays a list; a string stays a string
    o = coerce_config(outer, {"count": [1, 2], "names": "xy"})
    assert o.count == [1, 2] and o.names == "xy"


def test_coerce_config_nested_mappings_by_real_annotation():
    _, _, real = _classes()
    r = coerce_config(real, {"params": {"ball_decay": 0.5}, "extra": {"a": 1}, "tight": {"ball_rand": 0.2}})
    assert isinstance(r.params, ServerParams) and r.params.ball_decay == 0.5
    assert isinstance(r.tight, ServerParams) and r.tight.ball_rand == 0.2
    # a Mapping for a non-dataclass field is kept as given
    assert r.extra == {"a": 1}
    assert coerce_config(real, {"count": {"a": 1}}).count == {"a": 1}


# ---------------------------------------------------------------- the server_param table
def test_rcssserver_server_param_overrides_bools_and_ignores_foreign_names():
    t = rcssserver_server_param({"synch_mode": False, "ball_decay": 0.9, "pitch_length": 90.0})
    assert t["synch_mode"] == 0 and type(t["synch_mode"]) is int
    assert t["ball_decay"] == 0.9 and "pitch_length" not in t
    assert rcssserver_server_param({"use_offside": True})["use_offside"] == 1
    t = rcssserver_server_param(ServerParams(ball_rand=0.07))
    assert t["ball_rand"] == 0.07 and t["max_dash_power"] == 100 and "max_focus_dist" not in t
    assert rcssserver_server_param()["ball_rand"] == 0.05


def test_server_conf_with_a_non_ascii_comment_reads_under_the_c_locale(tmp_path):
    # the file is UTF-8 whatever the locale: under LC_ALL=C (ASCII default encoding) it still reads
    import os
    import subprocess
    import sys
    from pathlib import Path

    import ss2d_env

    path = tmp_path / "s.conf"
    path.write_bytes("# côté gauche\nserver::ball_decay = 0.9\n".encode())
    assert load_server_conf(path) == {"ball_decay": (2, "0.9")}  # here (and so known to cover the reader)
    env = dict(os.environ, LC_ALL="C", LANG="C", PYTHONCOERCECLOCALE="0", PYTHONUTF8="0",
               PYTHONPATH=str(Path(ss2d_env.__file__).resolve().parent.parent))
    code = "import sys; from ss2d_env.core.params import ServerParams; " \
           "print(ServerParams.from_server_conf(sys.argv[1]).ball_decay)"
    out = subprocess.run([sys.executable, "-c", code, str(path)], env=env, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr[-500:]
    assert out.stdout.strip() == "0.9"
