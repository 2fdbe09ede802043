"""Estimator contract over the registry, learned checkpoints, training and benchmark smoke runs."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from estimators import REGISTRY, learned_estimators, make_estimator
from estimators.base import trainable_estimators
from ss2d_env.core.match import MatchConfig
from ss2d_env.io.episodes import read_episode
from ss2d_env.study.evaluate import observations
from ss2d_env.study.generate import generate

LEARNED = learned_estimators()


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """Three 150-cycle games and one tiny checkpoint per learned estimator."""
    from estimators.learned.train import TrainConfig, train

    root = tmp_path_factory.mktemp("tiny")
    data = root / "data"
    generate(3, data, cycles=150, workers=1, seed=1, progress=False)
    ck = root / "ck"
    small = {"dnn": {"hidden": [32]}, "lstm": {"lstm_hidden": 16, "dense": 16},
             "joint": {"d_model": 16, "heads": 2, "layers": 1}}
    for kind in trainable_estimators():  # dnn_online runs the dnn's checkpoint (ck/dnn beside ck/dnn_online)
        train(TrainConfig(estimator=kind, data=str(data), out=str(ck / kind), epochs=1, observers=[9, 20],
                          chunk=16, model=small[kind]), progress=False)
    return data, ck


def _make(name, ck):
    return make_estimator(name, checkpoint=ck / name) if name in LEARNED else make_estimator(name)


def _run(est, ep, observer=9, cycles=None):
    est.reset(params=ep.params)
    outs = []
    for t, obs in observations(ep, observer):
        est.update(obs)
        outs.append(est.predict().pos.copy())
        if cycles and t >= cycles:
            break
    return np.array(outs)


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_contract(name, tiny):
    data, ck = tiny
    ep = read_episode(sorted(data.glob("game_*.npz"))[0])
    est = _make(name, ck)
    out = _run(est, ep, cycles=80)
    assert out.shape == (81, 23, 2) and not np.isinf(out).any()
    first = est.predict()
    assert first.pos.shape == (23, 2) and first.error.shape == (23,)
    # missing (NaN) exactly where the estimator knows nothing (error inf); learned ones always guess
    unknown = np.isinf(first.error)
    assert (np.isnan(first.pos).any(axis=1) == (unknown & (name not in LEARNED))).all()
    # the observer's own slot is exact
    np.testing.assert_allclose(out[-1][9], ep.arrays["pos"][80, 9], atol=1e-9)
    # reset clears the state, and the same input gives the same output
    again = _run(est, ep, cycles=80)
    np.testing.assert_array_equal(out, again)
    fresh = _run(_make(name, ck), ep, cycles=80)
    np.testing.assert_array_equal(out, fresh)


def test_all_unseen_frame():
    from estimators.base import Observation

    counts = np.full((4, 23), 1000)
    counts[:, 9] = 0  # nothing seen yet; the observer knows only itself
    pos = np.zeros((23, 2))
    pos[9] = (-10.0, 5.0)
    obs = Observation.from_arrays(0, 9, pos, np.zeros((23, 2)), np.zeros(23), counts, np.zeros(23, bool),
                                  np.zeros(23, bool))
    for name in ("last_seen", "helios", "kalman"):
        est = make_estimator(name)
        est.reset(params=None)
        est.update(obs)
        p = est.predict()
        assert p.pos.shape == (23, 2)
        # never-seen objects are missing: NaN, error inf; the observer itself is known exactly
        others = np.arange(23) != 9
        assert np.isnan(p.pos[others]).all() and np.isnan(p.vel[others]).all() and np.isinf(p.error[others]).all()
        assert tuple(p.pos[9]) == (-10.0, 5.0) and p.error[9] < 0.01


@pytest.mark.parametrize("kind", trainable_estimators())
def test_checkpoint_reloads_bit_identically(kind, tiny):
    from estimators.learned.checkpoint import load_checkpoint, save_checkpoint

    _, ck = tiny
    model, cfg, _ = load_checkpoint(ck / kind)
    save_checkpoint(ck / f"{kind}_copy", model, cfg)
    again, _, _ = load_checkpoint(ck / f"{kind}_copy")
    for (k1, v1), (k2, v2) in zip(model.state_dict().items(), again.state_dict().items(), strict=True):
        assert k1 == k2 and bool((v1 == v2).all())


def test_bad_checkpoints_and_names(tiny, tmp_path):
    _, ck = tiny
    with pytest.raises(ValueError, match="unknown estimator"):
        make_estimator("oracle")
    with pytest.raises(ValueError, match="needs a checkpoint"):
        make_estimator("lstm")
    with pytest.raises(FileNotFoundError):
        make_estimator("dnn", checkpoint=tmp_path / "nothing")
    (tmp_path / "bad.json").write_text((ck / "dnn.json").read_text())
    (tmp_path / "bad.safetensors").write_bytes((ck / "dnn.safetensors").read_bytes()[:100])
    with pytest.raises(ValueError, match="corrupt or truncated"):
        make_estimator("dnn", checkpoint=tmp_path / "bad")
    with pytest.raises(ValueError, match="holds a 'dnn' model"):
        make_estimator("lstm", checkpoint=ck / "dnn")


def test_train_and_benchmark_cli(tiny, tmp_path):
    data, ck = tiny
    cmd = [sys.executable, "-m", "ss2d_env.cli"]
    subprocess.run(cmd + ["train", "--estimator", "dnn", "--data", str(data), "--out", str(tmp_path / "d"),
                          "--epochs", "1", "--observers", "9", "--model-config", '{"hidden": [16]}'],
                   check=True, capture_output=True, timeout=300)
    assert (tmp_path / "d.safetensors").exists() and (tmp_path / "d.log.csv").exists()
    info = json.loads((tmp_path / "d.json").read_text())["info"]
    assert set(info["train_games"]).isdisjoint(info["val_games"])
    out = tmp_path / "bench"
    subprocess.run(cmd + ["benchmark", "--data", str(data), "--estimators", "last_seen,helios,kalman,dnn",
                          "--checkpoint-dir", str(ck), "--out", str(out), "--min-n", "5"],
                   check=True, capture_output=True, timeout=300)
    s = json.loads((out / "summary.json").read_text())
    assert list(s["players"]["pos_count"]) == ["0", "1", "2", "3", "4", "5", "6-10", ">10"]
    assert list(s["players"]["distance"]) == ["0-10", "10-20", "20-40", ">40"]
    cell = s["players"]["pos_count"]["0"]["helios"]
    assert set(cell) == {"mean", "median", "p90", "n", "nonfinite"} and cell["n"] > 0 and cell["nonfinite"] == 0
    assert set(s["speed_ms"]) == {"last_seen", "helios", "kalman", "dnn"}
    for f in ("heatmap_pair.png", "heatmap_all.png", "better_all.png", "summary.md", "config.json"):
        assert (out / f).stat().st_size > 100
    bad = subprocess.run(cmd + ["benchmark", "--data", str(data), "--estimators", "lstm", "--out", str(out)],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "checkpoint" in bad.stderr


def test_generate_cli_rejects_bad_teams(tmp_path):
    res = subprocess.run([sys.executable, "-m", "ss2d_env.cli", "generate", "--games", "1", "--out", str(tmp_path),
                          "--teams", "possession,tikitaka"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "tikitaka" in res.stderr
    assert MatchConfig.coerce(left_team="counter").left_team == "counter"
