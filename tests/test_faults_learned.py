"""Bad values are one-line errors: view evaluation/goals arguments, learned checkpoints, ``ss2d train``."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from ss2d_env.view.evaluate import evaluate_policies, short_labels
from ss2d_env.view.goals import evaluate_goals

torch = pytest.importorskip("torch")


def _one_line(exc_info, *parts: str) -> None:
    msg = str(exc_info.value)
    assert "\n" not in msg
    for p in parts:
        assert p in msg, (p, msg)


@pytest.mark.parametrize(("policies", "words"), [([], ["non-empty"]), ("wide", ["non-empty"]), ([""], ["empty name"]),
                                                 (["narrow", " "], ["empty name"]),
                                                 (["wide", "wide"], ["more than once"]),
                                                 (["wide", "psychic"], ["psychic", "helios", "learned_team"])])
def test_evaluate_rejects_bad_policy_lists(policies, words):
    with pytest.raises(ValueError) as e:
        evaluate_policies(policies, episodes=1, cycles=5, progress=False)
    _one_line(e, *words)


@pytest.mark.parametrize(("kwargs", "word"), [({"agent": 0}, "agent"), ({"agent": 23}, "agent"),
                                              ({"agent": True}, "agent"), ({"episodes": 0}, "episodes"),
                                              ({"cycles": -1}, "cycles"), ({"episodes": 1.5}, "episodes"),
                                              ({"estimator": "oracle"}, "oracle")])
def test_evaluate_rejects_bad_numbers(kwargs, word):
    with pytest.raises(ValueError) as e:
        evaluate_policies(["wide"], **{"episodes": 1, "cycles": 5, "progress": False, **kwargs})
    _one_line(e, word)


def test_evaluate_checks_everything_before_any_episode(tmp_path, monkeypatch):
    import ss2d_env.view.evaluate as ev

    ran = []
    monkeypatch.setattr(ev, "_run", lambda *a: ran.append(a))
    with pytest.raises(ValueError, match="psychic"):
        evaluate_policies(["wide", "psychic"], episodes=1, cycles=5, progress=False)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        evaluate_policies(["wide"], episodes=1, cycles=5, progress=False, out=str(tmp_path / "file"))
    assert ran == []


@pytest.mark.parametrize(("kwargs", "word"), [({"games": 0}, "games"), ({"cycles": 0}, "cycles"),
                                              ({"workers": 0}, "workers"), ({"conditions": []}, "non-empty"),
                                              ({"conditions": ["true_state", ""]}, "empty name"),
                                              ({"conditions": ["psychic"]}, "known"),
                                              ({"estimator": "oracle"}, "oracle")])
def test_goals_rejects_bad_values(kwargs, word):
    args = {"conditions": ["true_state"], "games": 1, "cycles": 5, "progress": False, **kwargs}
    with pytest.raises(ValueError) as e:
        evaluate_goals(args.pop("conditions"), **args)
    _one_line(e, word)


def test_cli_comma_only_policy_list_is_a_clear_error(tmp_path):
    res = subprocess.run([sys.executable, "-m", "ss2d_env.cli", "view", "evaluate", "--policy", ",", "--episodes",
                          "1", "--cycles", "5"], capture_output=True, text=True, timeout=120)
    assert res.returncode != 0 and "non-empty" in res.stderr and "Traceback" not in res.stderr


def test_short_labels_of_run_paths():
    run = "runs/view_dqn/SS2DVision-v0__dqn__1__1797182604"
    labels = short_labels(["helios", f"{run}/best_model.zip", f"{run}/final_model.safetensors", "a/p.zip", "b/p.zip",
                           "/tmp/a_very_long_policy_name_here.zip"])
    assert labels[:5] == ["helios", "dqn__1/best", "dqn__1/final", "p", "p#2"]
    assert all(len(line) <= 12 for line in labels[5].split("\n")) and labels[5].replace("\n", "").startswith("a_very")


def test_policies_plot_with_run_paths(tmp_path):
    from ss2d_env.view.evaluate import plot_summary

    run = "runs/view_dqn/SS2DVision-v0__dqn__1__1797182604"
    s = {n: {"players_error": 3.0, "ball_error": None if i else 1.0,
             "width_share": {"narrow": 0.2, "normal": 0.3, "wide": 0.5}}
         for i, n in enumerate(["wide", f"{run}/best_model.zip", f"{run}/final_model.zip"])}
    plot_summary(s, tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 5000


# --- learned estimators: checkpoints and training ---------------------------------------------------------------


@pytest.fixture(scope="module")
def games(tmp_path_factory):
    from ss2d_env.study.generate import generate

    data = tmp_path_factory.mktemp("games")
    generate(2, data, cycles=120, workers=1, seed=3, progress=False)
    return data


def _cfg(games, out, **kw):
    from estimators.learned.train import TrainConfig

    return TrainConfig(**{"estimator": "dnn", "data": str(games), "out": str(out), "epochs": 1, "observers": [9],
                          "model": {"hidden": [8]}, **kw})


@pytest.fixture(scope="module")
def checkpoint(games, tmp_path_factory):
    from estimators.learned.train import train

    out = tmp_path_factory.mktemp("ck") / "dnn"
    info = train(_cfg(games, out), progress=False)
    return out, info


def test_train_outputs_are_strict_json(checkpoint):
    out, info = checkpoint
    def no_constants(c):
        raise AssertionError(f"non-strict JSON constant {c}")

    for f in (out.with_suffix(".json"), out.with_suffix(".train.json")):
        json.loads(f.read_text(), parse_constant=no_constants)
    assert math.isfinite(info["best_val_error_m"]) and info["best_val_error_m"] > 0


def _copy(checkpoint, tmp_path, meta_change=None, tensors=None):
    from safetensors.torch import load, save

    out, _ = checkpoint
    meta = json.loads(out.with_suffix(".json").read_text())
    if meta_change:
        meta_change(meta)
    (tmp_path / "c.json").write_text(json.dumps(meta))
    state = load(out.with_suffix(".safetensors").read_bytes())
    (tmp_path / "c.safetensors").write_bytes(save(tensors(state) if tensors else state))
    return tmp_path / "c"


def test_nan_checkpoint_is_refused_naming_file_and_tensor(checkpoint, tmp_path):
    from estimators import make_estimator

    def poison(state):
        state["net.0.bias"] = torch.full_like(state["net.0.bias"], float("nan"))
        return state

    bad = _copy(checkpoint, tmp_path, tensors=poison)
    with pytest.raises(ValueError) as e:
        make_estimator("dnn", checkpoint=bad)
    _one_line(e, "c.safetensors", "net.0.bias", "NaN")
    make_estimator("dnn", checkpoint=_copy(checkpoint, tmp_path))  # the unpoisoned copy loads


def test_save_checkpoint_refuses_nan_weights(checkpoint, tmp_path):
    from estimators.learned.checkpoint import load_checkpoint, save_checkpoint

    model, cfg, _ = load_checkpoint(checkpoint[0])
    with torch.no_grad():
        next(model.parameters()).fill_(float("inf"))
    with pytest.raises(ValueError, match="NaN or inf"):
        save_checkpoint(tmp_path / "x", model, cfg)
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize(("change", "words"), [
    (lambda m: m.update(format="pytorch pickle"), ["unknown checkpoint format", "pytorch pickle"]),
    (lambda m: m.update(version=99), ["unsupported checkpoint version 99"]),
    (lambda m: m.pop("version"), None),  # checkpoints from before versions were recorded still load
    (lambda m: m["model"].update(hiden=[8]), ["unknown model key", "hiden"]),
    (lambda m: m["model"].update(hidden="8"), ["'hidden'"]),
    (lambda m: m["model"].update(residual="yes"), ["'residual'"]),
    (lambda m: m.update(model=[1, 2]), ["JSON object"])])
def test_checkpoint_config_checks(checkpoint, tmp_path, change, words):
    from estimators.learned.checkpoint import load_checkpoint

    path = _copy(checkpoint, tmp_path, meta_change=change)
    if words is None:
        load_checkpoint(path)
        return
    with pytest.raises(ValueError) as e:
        load_checkpoint(path)
    _one_line(e, "c.json", *words)


@pytest.mark.parametrize(("kw", "words"), [({"model": {"hiden": [8]}}, ["hiden"]),
                                           ({"model": {"heads": "2"}}, ["'heads'"]),
                                           ({"model": {"kind": "lstm"}}, ["'kind'"]),
                                           ({"device": "gpu0"}, ["device", "gpu0"]),
                                           ({"device": "cuda:7"}, ["cuda:7"]),
                                           ({"lr": float("nan")}, ["lr"]),
                                           ({"burn_in": 40, "chunk": 32}, ["burn_in"])])
def test_train_config_rejects_bad_values(games, tmp_path, kw, words):
    with pytest.raises(ValueError) as e:
        _cfg(games, tmp_path / "x", **kw)
    _one_line(e, *words)


def test_train_checks_the_output_before_training(games, tmp_path, monkeypatch):
    import estimators.learned.train as tr
    from estimators.learned.train import train

    (tmp_path / "afile").write_text("x")
    monkeypatch.setattr(tr, "split_games", lambda *a: pytest.fail("training started"))
    with pytest.raises(ValueError, match="not a folder"):
        train(_cfg(games, tmp_path / "afile" / "dnn"), progress=False)
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "dnn.log.csv").mkdir()  # a folder where an output file goes
    with pytest.raises(ValueError, match="is a folder"):
        train(_cfg(games, tmp_path / "d" / "dnn"), progress=False)


def test_diverging_training_is_an_error_and_writes_nothing(games, tmp_path):
    from estimators.learned.train import train

    with pytest.raises(ValueError) as e:
        train(_cfg(games, tmp_path / "out" / "dnn", lr=1e30, epochs=3, batch=16), progress=False)
    _one_line(e, "training diverged at epoch 1", "try a lower --lr")
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").iterdir())
