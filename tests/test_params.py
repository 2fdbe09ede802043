"""ServerParams and config coercion: defaults, server.conf, bad input."""

from __future__ import annotations

import pytest

from ss2d_env.core.match import MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.envs.common import EnvConfig

from .conftest import shared_file


def test_defaults_are_rcssserver_v19():
    p = ServerParams()
    assert (p.ball_decay, p.player_decay, p.player_rand, p.ball_rand) == (0.94, 0.4, 0.1, 0.05)
    assert (p.quantize_step, p.quantize_step_l, p.visible_distance) == (0.1, 0.01, 3.0)
    assert p.game_cycles == 6000


def test_server_conf_roundtrip(tmp_path):
    f = tmp_path / "server.conf"
    f.write_text("# comment\nserver::ball_decay = 0.9\nserver::quantize_step = 0.2\nserver::clang_win_size = 300\n")
    p = ServerParams.from_server_conf(f)
    assert p.ball_decay == 0.9 and p.quantize_step == 0.2
    with pytest.raises(ValueError, match="clang_win_size"):
        ServerParams.from_server_conf(f, strict=True)


def test_malformed_server_conf(tmp_path):
    f = tmp_path / "server.conf"
    f.write_text("server::ball_decay = 0.9\nthis line is wrong\n")
    with pytest.raises(ValueError, match=r"server.conf:2"):
        ServerParams.from_server_conf(f)
    f.write_text("server::ball_decay = fast\n")
    with pytest.raises(ValueError, match="ball_decay"):
        ServerParams.from_server_conf(f)


def test_real_server_generated_defaults(tmp_path):
    text = shared_file("rcssserver", "server_params.txt").read_text()
    lines = [ln for ln in text.splitlines() if ln.startswith("server::")]
    f = tmp_path / "server.conf"
    f.write_text("\n".join(lines) + "\n")
    p = ServerParams.from_server_conf(f)
    assert p == ServerParams(half_time=p.half_time)


@pytest.mark.parametrize("bad", [{"ball_decay": float("nan")}, {"ball_decay": 2.0}, {"quantize_step": 0},
                                 {"nonsense": 1}])
def test_bad_params(bad):
    with pytest.raises(ValueError):
        ServerParams.from_mapping(bad)


def test_bad_configs():
    with pytest.raises(ValueError, match="unknown config keys"):
        EnvConfig.coerce({"agnet": "left_9"})
    with pytest.raises(ValueError, match="left_12"):
        EnvConfig.coerce(agent="left_12")
    with pytest.raises(ValueError, match="style"):
        MatchConfig.coerce(left_team="tiki-taka")
    with pytest.raises(ValueError, match="sensor_mode"):
        MatchConfig.coerce(sensor_mode="perfect")
    cfg = EnvConfig.coerce({"match": {"max_cycles": 10, "params": {"ball_decay": 0.9}}})
    assert cfg.match.params.ball_decay == 0.9
