"""What a new user hits (issue 22): each test failed on main before its fix."""

from __future__ import annotations

import gymnasium as gym
import pytest

import ss2d_env  # noqa: F401  (registers SS2DVision-v0)
from ss2d_env.core.match import MatchConfig
from ss2d_env.core.params import ServerParams
from ss2d_env.envs.common import EnvConfig
from ss2d_env.envs.parallel_env import SS2DVisionParallelEnv

# ---------------------------------------------------------------- 1. partial overrides keep the defaults

def test_a_partial_match_override_keeps_the_episode_length():
    env = gym.make("SS2DVision-v0", match={"communication": False})
    cfg = env.unwrapped.config
    assert cfg.match.max_cycles == 3000 and cfg.match.communication is False
    env.close()


def test_a_config_and_a_keyword_merge_when_they_name_different_fields():
    cfg = EnvConfig.coerce({"match": {"max_cycles": 500}}, match={"communication": False})
    assert cfg.match.max_cycles == 500 and cfg.match.communication is False
    assert cfg.match.left_team == "possession"  # an untouched default


def test_the_same_field_given_twice_is_an_error_naming_both():
    with pytest.raises(ValueError, match=r"EnvConfig\.match\.max_cycles is given twice: 500 .* 100"):
        EnvConfig.coerce({"match": {"max_cycles": 500}}, match={"max_cycles": 100})
    with pytest.raises(ValueError, match=r"EnvConfig\.agent is given twice"):
        EnvConfig.coerce({"agent": "left_9"}, agent="left_10")
    # the same value twice is not a conflict
    assert EnvConfig.coerce({"agent": "left_10"}, agent="left_10").agent == "left_10"


def test_the_parallel_env_merges_too():
    env = SS2DVisionParallelEnv(match={"communication": False})
    assert env.config.match.max_cycles == 3000 and env.config.match.communication is False


def test_nested_params_merge_onto_the_defaults():
    m = MatchConfig.coerce({"params": {"ball_decay": 0.9}})
    assert m.params.ball_decay == 0.9 and m.params.player_decay == ServerParams().player_decay
    cfg = EnvConfig.coerce(None, match={"params": {"ball_decay": 0.9}})
    assert cfg.match.max_cycles == 3000 and cfg.match.params.ball_decay == 0.9


def test_keywords_on_an_instance_replace_its_fields():
    base = EnvConfig.coerce(None, match={"max_cycles": 200})
    cfg = EnvConfig.coerce(base, match={"communication": False})
    assert cfg.match.max_cycles == 200 and cfg.match.communication is False


# ---------------------------------------------------------------- 2, 3. plug-ins by module:Class everywhere

PLUGIN = '''
import numpy as np
from estimators.base import WorldEstimate


class Centre:
    """Believes every object stands on the centre spot."""

    def reset(self, *, params, seed=None):
        pass

    def update(self, obs):
        pass

    def predict(self):
        return WorldEstimate(np.zeros((23, 2)), np.zeros((23, 2)), np.ones(23))


class Trained(Centre):
    needs_checkpoint = True
'''


@pytest.fixture
def plugin_dir(tmp_path, monkeypatch):
    (tmp_path / "ss2d_user_plugin.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    import sys

    sys.modules.pop("ss2d_user_plugin", None)


def test_a_module_class_estimator_runs_in_a_subprocess_env(plugin_dir):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = make_vec_env("ss2d_env:SS2DVision-v0", n_envs=1, vec_env_cls=SubprocVecEnv,
                        vec_env_kwargs={"start_method": "spawn"},  # a fresh process: nothing registered there
                        env_kwargs={"estimator": "ss2d_user_plugin:Centre", "match": {"max_cycles": 20}})
    try:
        venv.reset()
        _, reward, _, _ = venv.step([1])
        assert reward[0] < 0  # the centre-spot belief is metres off
    finally:
        venv.close()


def test_an_unregistered_name_says_register_is_per_process():
    with pytest.raises(ValueError, match="register\\(\\) is per process.*module:Class"):
        EnvConfig(estimator="frozen")


def test_a_learned_module_class_is_refused_where_no_checkpoint_is_given(plugin_dir):
    with pytest.raises(ValueError, match="needs a trained checkpoint"):
        EnvConfig(estimator="ss2d_user_plugin:Trained")


@pytest.mark.parametrize("argv", [
    ["benchmark", "--data", ".", "--out", "o", "--estimators", "no_such_pkg.estimators:Frozen"],
    ["view", "evaluate", "--estimator", "no_such_pkg:Frozen"],
])
def test_an_unimportable_plugin_is_one_line_saying_how_to_make_it_importable(argv, capsys):
    from ss2d_env.cli import main

    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "cannot import module 'no_such_pkg" in err[-1] and "PYTHONPATH" in err[-1]
    assert not any("Traceback" in line for line in err)


def test_view_evaluate_takes_a_module_class_estimator(plugin_dir, tmp_path, capsys):
    from ss2d_env.cli import main

    assert main(["view", "evaluate", "--estimator", "ss2d_user_plugin:Centre", "--policy", "normal",
                 "--episodes", "1", "--cycles", "15", "--out", str(tmp_path / "v")]) == 0


# ---------------------------------------------------------------- 4. checkpoints checked before the work

def _no_work(*a, **k):
    raise AssertionError("the game was read before the checkpoints were checked")


@pytest.mark.parametrize("ckpt, message", [(None, "needs --checkpoint-dir"), ("nope", "checkpoint")])
def test_compare_beliefs_checks_the_checkpoints_before_reading_the_game(monkeypatch, tmp_path, ckpt, message):
    import ss2d_env.realgames.compare_beliefs as cb

    monkeypatch.setattr(cb, "read_rcg", _no_work)
    monkeypatch.setattr(cb, "observer_files", _no_work)
    with pytest.raises((ValueError, FileNotFoundError), match=message):
        cb.compare_beliefs(tmp_path / "game", ["l_9"], ["dnn"], tmp_path / "out",
                           checkpoint_dir=None if ckpt is None else str(tmp_path / ckpt))


def test_rcg_replay_checks_the_checkpoints_before_converting(monkeypatch, tmp_path):
    from pathlib import Path

    import ss2d_env.io.rcg as rcg
    from ss2d_env.realgames.replay import replay_rcg

    monkeypatch.setattr(rcg, "rcg_episodes", _no_work)
    log = Path(__file__).parent / "data" / "game1_first200.rcg.gz"
    with pytest.raises((ValueError, FileNotFoundError), match="checkpoint"):
        replay_rcg(log, ["dnn"], tmp_path / "out", checkpoint_dir=str(tmp_path / "nope"))


# ---------------------------------------------------------------- 8. names and errors

@pytest.mark.parametrize("agent, index", [("left_9", 9), ("l_9", 9), (9, 9), ("9", 9), ("r_5", 16), (16, 16),
                                          ("right_5", 16)])
def test_the_env_takes_every_player_name_the_cli_takes(agent, index):
    from ss2d_env.envs.common import agent_index

    cfg = EnvConfig(agent=agent)
    assert agent_index(cfg.agent) == index and cfg.agent == ("left_9" if index == 9 else "right_5")
    env = gym.make("SS2DVision-v0", agent=agent, match={"max_cycles": 5})
    env.reset(seed=0)
    assert env.unwrapped._agent == index
    env.close()


@pytest.mark.parametrize("bad", ["l_12", 0, 23, "left", True, None, 9.5])
def test_a_bad_agent_is_one_error_naming_the_forms(bad):
    with pytest.raises(ValueError, match=r"agent must be left_1\.\.right_11, l_1\.\.r_11 or an index 1\.\.22"):
        EnvConfig(agent=bad)


def test_rcg_stats_takes_a_game_folder_and_names_a_folder_without_a_log(tmp_path, capsys):
    import shutil
    from pathlib import Path

    from ss2d_env.cli import main

    game = tmp_path / "game9"
    (game / "raw").mkdir(parents=True)
    shutil.copy(Path(__file__).parent / "data" / "game1_first200.rcg.gz", game / "raw" / "game.rcg.gz")
    assert main(["rcg", "stats", str(game), "--json"]) == 0
    import json

    assert list(json.loads(capsys.readouterr().out)) == ["game9"]
    assert main(["rcg", "stats", str(tmp_path)]) != 0
    err = capsys.readouterr().err
    assert "no game log" in err and "Errno 21" not in err


class _Short:
    """A plug-in that forgot the ball: (22, 2) positions."""

    def reset(self, *, params, seed=None):
        pass

    def update(self, obs):
        pass

    def predict(self):
        import numpy as np

        from estimators.base import WorldEstimate

        return WorldEstimate(np.zeros((22, 2)), np.zeros((22, 2)), np.ones(22))


def test_a_wrong_shaped_estimate_names_the_estimator_and_the_shape():
    env = gym.make("SS2DVision-v0", estimator="tests.test_new_user:_Short", match={"max_cycles": 5})
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"estimator 'tests.test_new_user:_Short': predict\(\).pos has shape "
                                         r"\(22, 2\), expected \(23, 2\)"):
        env.step(1)


# ---------------------------------------------------------------- 10. missing pieces

def test_make_policy_is_importable_from_the_view_package():
    from ss2d_env.view import make_policy

    assert make_policy("helios") is not None


def test_the_aec_constructors_pass_pettingzoos_api_test():
    from pettingzoo.test import api_test

    import ss2d_env as pkg

    aec = pkg.env(match={"max_cycles": 3})
    api_test(aec, num_cycles=3)
    raw = pkg.raw_env(match={"max_cycles": 3})
    raw.reset(seed=0)
    assert raw.agent_selection == "left_1" and len(raw.agents) == 22


# ---------------------------------------------------------------- 11. faults still found

def test_a_resumed_generate_refuses_a_sidecar_of_an_unknown_version_and_leaves_it(tmp_path):
    import json

    from ss2d_env.study.generate import generate

    out = tmp_path / "d"
    generate(2, out, teams=("possession", "counter"), cycles=10, workers=1, progress=False)
    side = out / "game_00001.json"
    meta = json.loads(side.read_text())
    side.write_text(json.dumps({**meta, "version": 7}))
    before = side.read_bytes(), (out / "game_00001.npz").read_bytes()
    with pytest.raises(ValueError, match=r"game_00001.json: episode version 7, unknown to this ss2d.*refusing"):
        generate(2, out, teams=("possession", "counter"), cycles=10, workers=1, progress=False)
    assert (side.read_bytes(), (out / "game_00001.npz").read_bytes()) == before


def test_train_refuses_an_output_inside_the_data_folder(tmp_path):
    from ss2d_env.study.generate import generate
    from ss2d_env.study.train import train_estimator

    data = tmp_path / "d"
    generate(1, data, teams=("possession", "counter"), cycles=10, workers=1, progress=False)
    listing = sorted(p.name for p in data.iterdir())
    with pytest.raises(ValueError, match="inside the data folder"):
        train_estimator("dnn", data, data / "ckpt" / "dnn", epochs=1)
    with pytest.raises(ValueError, match="inside the data folder"):
        train_estimator("dnn", data, data / "dnn", epochs=1)
    assert sorted(p.name for p in data.iterdir()) == listing


def test_an_empty_fidelity_file_is_an_error(tmp_path, capsys):
    from ss2d_env.cli import main

    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n\n")
    assert main(["fidelity", "score", str(empty)]) != 0
    assert "no see records" in capsys.readouterr().err


def test_a_negative_seed_is_named(tmp_path, capsys):
    from ss2d_env.cli import main
    from ss2d_env.study.generate import generate

    with pytest.raises(SystemExit):
        main(["generate", "--games", "1", "--out", str(tmp_path / "d"), "--seed", "-3"])
    assert "--seed: must be an integer >= 0" in capsys.readouterr().err
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        generate(1, tmp_path / "e", seed=-3, progress=False)


# ---------------------------------------------------------------- 6. the scorings of one real game

def test_rcg_replay_and_from_rcg_plus_benchmark_score_the_same_rows(tmp_path):
    """Same sensor draws (seed 0), same hearing model, same rows: the two routes give one table."""
    import json
    import shutil
    from pathlib import Path

    from ss2d_env.realgames.check_hear import model_heard_logs
    from ss2d_env.realgames.replay import replay_rcg
    from ss2d_env.study.accuracy import run_benchmark
    from ss2d_env.study.generate import generate_from_rcg

    data = Path(__file__).parent / "data"
    game = tmp_path / "game"
    game.mkdir()
    shutil.copy(data / "game1_first200.rcg.gz", game / "game.rcg.gz")
    shutil.copy(data / "game1_first200.rcl.gz", game / "game.rcl.gz")
    a = replay_rcg(game / "game.rcg.gz", ["last_seen", "helios"], tmp_path / "replay", observers=["l_9"],
                   min_n=1, progress=False)
    generate_from_rcg(game, tmp_path / "eps", hearing=model_heard_logs)
    b = run_benchmark(tmp_path / "eps", ["last_seen", "helios"], tmp_path / "bench", observers=[9], min_n=1,
                      progress=False)
    assert a["players"]["pos_count"] == b["players"]["pos_count"]
    assert sum(c["helios"]["n"] for c in a["players"]["pos_count"].values()) > 1000
    assert json.loads(json.dumps(a["players"])) == json.loads(json.dumps(b["players"]))


# ---------------------------------------------------------------- 9. observations for RL

def test_own_frame_mirrors_a_right_agent_and_reorders_the_rows_by_hand():
    import numpy as np

    from ss2d_env.envs.common import OBS_SIZE, SELF_FEATURES
    from ss2d_env.envs.own_frame import own_frame

    raw = np.zeros(OBS_SIZE, dtype=np.float32)
    raw[:5] = (10.5, -6.8, 0.5, 0.2, np.pi / 2)  # self: x, y, vx, vy, body
    rows = raw[len(SELF_FEATURES):].reshape(23, 11)
    rows[12] = (21.0, 17.0, 1.5, 0.0, 0.0, 45, 3, 1000, 1, 1, 1)  # right_1, a teammate of right_5
    rows[1] = (-5.25, 3.4, 0.0, 0.0, 0.0, 2, 2, 2, 0, 1, 1)  # left_1, an opponent
    out = own_frame(raw, 16)  # right_5
    assert out[:5] == pytest.approx([-0.2, 0.2, -0.5 / 1.05, -0.2 / 1.05, -0.5], abs=1e-6)
    o = out[len(SELF_FEATURES):].reshape(23, 11)
    # teammate right_1 is row 1 now: mirrored, scaled, pos_count clipped at 30, body 0 -> pi -> -pi
    assert o[1] == pytest.approx([-0.4, -0.5, -0.5, 0.0, -1.0, 1.0, 0.1, 1.0, 1, 1, 1], abs=1e-6)
    assert o[12] == pytest.approx([0.1, -0.1, 0, 0, -1.0, 2 / 30, 2 / 30, 2 / 30, 0, 1, 1], abs=1e-6)
    left = own_frame(raw, 9)  # a left agent: no mirror, no reorder, only the scales
    assert left[len(SELF_FEATURES) + 11] == pytest.approx(-0.1)  # left_1 x = -5.25 / 52.5
    with pytest.raises(ValueError, match="shape"):
        own_frame(raw[:10], 9)


def test_the_own_frame_wrapper_passes_sb3s_env_checker():
    from stable_baselines3.common.env_checker import check_env

    from ss2d_env.envs.own_frame import OwnFrameObservation

    env = OwnFrameObservation(gym.make("SS2DVision-v0", agent="r_9", match={"max_cycles": 30}))
    check_env(env, warn=False)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs) and abs(obs).max() <= 4.0


def test_conflicts_between_a_mapping_and_an_instance_or_a_scalar_are_named():
    with pytest.raises(ValueError, match=r"EnvConfig\.match is given twice"):
        EnvConfig.coerce({"match": {"max_cycles": 500}}, match=MatchConfig())
    with pytest.raises(ValueError, match=r"MatchConfig\.team_names is given twice"):
        MatchConfig.coerce({"team_names": ["A", "B"]}, team_names=5)
    # a JSON list and a tuple of the same values are one value
    assert MatchConfig.coerce({"team_names": ["A", "B"]}, team_names=("A", "B")).team_names == ("A", "B")


def test_a_field_default_comes_from_its_factory():
    import dataclasses

    from ss2d_env.core.params import _field_default

    params = {f.name: f for f in dataclasses.fields(MatchConfig)}["params"]
    assert params.default is dataclasses.MISSING and isinstance(_field_default(params), ServerParams)
    agent = {f.name: f for f in dataclasses.fields(EnvConfig)}["agent"]
    assert _field_default(agent) == "left_9"


def test_own_order_puts_the_observers_team_first():
    from ss2d_env.core.constants import own_order

    assert own_order(9) == tuple(range(23))
    right = own_order(16)
    assert right[:2] == (0, 12) and right[11] == 22 and right[12] == 1 and right[22] == 11
    assert sorted(right) == list(range(23))
