"""The learned models' reach-bounded correction and the shipped ("pretrained") checkpoints."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from estimators.base import estimator_with_checkpoints, make_estimator
from estimators.learned.checkpoint import PRETRAINED_DIR, resolve_checkpoint, shipped_checkpoints
from estimators.learned.features import SCALE
from estimators.learned.models import ModelConfig, build_model


def _inputs(pos_count: float) -> torch.Tensor:
    x = torch.zeros(1, 23, 8)
    x[..., 0] = 10.0 / SCALE[0]  # every slot at (10, -5) m
    x[..., 1] = -5.0 / SCALE[1]
    x[..., 2] = pos_count / 30.0
    return x


def _saturated(kind: str, sign: float) -> torch.nn.Module:
    """A model whose raw output is +-1000 everywhere (tanh = +-1): the correction at its bound."""
    cfg = ModelConfig(kind=kind, reach=True, hidden=[8], lstm_hidden=8, dense=8, d_model=8, heads=2, layers=1)
    model = build_model(cfg)
    last = {"dnn": lambda m: m.net[-1], "lstm": lambda m: m.head[-1], "joint": lambda m: m.out}[kind](model)
    with torch.no_grad():
        for p in model.parameters():
            p.zero_()
        last.bias.fill_(1000.0 * sign)
    return model.eval()


@pytest.mark.parametrize("kind", ["dnn", "lstm", "joint"])
@pytest.mark.parametrize("pos_count, reach_m", [(0, 2.0), (1, 3.2), (5, 8.0), (30, 38.0)])
def test_the_correction_is_bounded_by_the_reach(kind, pos_count, reach_m):
    # reach = reach_m0 + reach_per_cycle * pos_count = 2.0 + 1.2 * pos_count metres per axis
    for sign in (1.0, -1.0):
        model = _saturated(kind, sign)
        x = _inputs(pos_count)
        with torch.no_grad():
            if kind == "dnn":
                out = model(x)
            elif kind == "lstm":
                out = model(x[:, None])[0][:, 0]
            else:
                out = model(x[:, None].repeat(1, model.window, 1, 1))
        metres = out[0].numpy() * SCALE
        assert np.allclose(metres[:, 0], 10.0 + sign * reach_m, atol=1e-4)
        assert np.allclose(metres[:, 1], -5.0 + sign * reach_m, atol=1e-4)


def test_without_reach_the_correction_is_unbounded():
    cfg = ModelConfig(kind="dnn", hidden=[8])
    model = build_model(cfg)
    with torch.no_grad():
        for p in model.parameters():
            p.zero_()
        model.net[-1].bias.fill_(1.0)  # +1 half pitch
    out = model(_inputs(0))[0].detach().numpy() * SCALE
    assert np.allclose(out[:, 0], 10.0 + 52.5, atol=1e-4)


@pytest.mark.parametrize("bad, message", [
    ({"reach": "yes"}, "'reach' must be true or false"),
    ({"reach": True, "residual": False}, "'reach' needs 'residual'"),
    ({"reach_m0": 0}, "'reach_m0' must be a finite number > 0"),
    ({"reach_per_cycle": float("nan")}, "'reach_per_cycle' must be a finite number > 0"),
])
def test_reach_settings_are_checked(bad, message):
    with pytest.raises(ValueError, match=message):
        ModelConfig(kind="dnn", **bad)


def test_old_configs_without_reach_load_unbounded():
    cfg = ModelConfig.from_dict({"kind": "dnn", "hidden": [8], "residual": True})
    assert cfg.reach is False


def test_pretrained_resolves_to_the_shipped_checkpoints():
    assert resolve_checkpoint("some/path", "dnn") == "some/path"
    for kind in shipped_checkpoints():
        assert resolve_checkpoint("pretrained", kind) == PRETRAINED_DIR / kind
        est = make_estimator(kind, checkpoint="pretrained")
        assert est.cfg.kind == kind
        assert estimator_with_checkpoints(kind, "pretrained").cfg.kind == kind
    missing = sorted({"dnn", "lstm", "joint"} - set(shipped_checkpoints()))
    for kind in missing:
        with pytest.raises(ValueError, match=f"no pretrained '{kind}' checkpoint ships"):
            resolve_checkpoint("pretrained", kind)


def _still_model(tmp_path):
    """A dnn checkpoint whose correction is 0 (zero weights, reach): it predicts the slots as they are."""
    from estimators.learned.checkpoint import save_checkpoint

    cfg = ModelConfig(kind="dnn", reach=True, hidden=[4])
    model = build_model(cfg)
    with torch.no_grad():
        for p in model.parameters():
            p.zero_()
    save_checkpoint(tmp_path / "dnn", model, cfg)
    return tmp_path / "dnn_online"  # not there: the dnn beside it is read


def _obs(pos_j, count_j, observer=9, j=16):
    from estimators.base import Observation

    pos = np.zeros((23, 2))
    pos[observer] = (-10.0, 0.0)
    pos[j] = pos_j
    counts = np.full(23, 1000)
    counts[observer] = 0
    counts[j] = count_j
    seen = counts == 0
    return Observation(0, observer, pos, np.zeros((23, 2)), np.zeros(23), counts, counts, counts, seen, seen)


def test_online_adaptation_learns_the_error_of_a_resighting_by_hand(tmp_path):
    from estimators.learned.online import OnlineDNNEstimator

    est = OnlineDNNEstimator(_still_model(tmp_path), rate=0.2, min_gap=3, ramp=10, prior_model_error=1.0)
    est.update(_obs((0.0, 0.0), 0))
    for k in range(1, 6):  # unseen 5 cycles: the model keeps (0, 0)
        est.update(_obs((0.0, 0.0), k))
    assert est.predict().pos[16] == pytest.approx([0.0, 0.0])
    est.update(_obs((3.0, 0.0), 0))  # seen again 3 m away: bias = 0.2 x (3, 0)
    assert est.bias[16] == pytest.approx([0.6, 0.0]) and est.resightings[16] == 1
    assert est.predict().pos[16] == pytest.approx([3.0, 0.0])  # a fresh sighting is kept
    for k in range(1, 6):
        est.update(_obs((3.0, 0.0), k))
    # unseen 5 cycles: the model's (3, 0) plus 5/10 of the bias
    assert est.predict().pos[16] == pytest.approx([3.3, 0.0])
    est.update(_obs((3.0, 0.0), 0))  # seen again where the model said: the bias decays to 0.8 x 0.6
    assert est.bias[16] == pytest.approx([0.48, 0.0])
    est.reset()
    assert not est.bias.any()


def test_online_adaptation_ignores_short_gaps(tmp_path):
    from estimators.learned.online import OnlineDNNEstimator

    est = OnlineDNNEstimator(_still_model(tmp_path), min_gap=3)
    est.update(_obs((0.0, 0.0), 0))
    est.update(_obs((0.0, 0.0), 1))
    est.update(_obs((5.0, 0.0), 0))  # unseen only 1 cycle: not a re-sighting
    assert not est.bias.any()
    with pytest.raises(ValueError, match="need 0 < rate <= 1"):
        OnlineDNNEstimator(_still_model(tmp_path), rate=0.0)


def test_the_trust_gate_falls_back_to_the_slot_when_the_model_is_wrong(tmp_path):
    from estimators.learned.checkpoint import save_checkpoint
    from estimators.learned.online import OnlineDNNEstimator

    model = _saturated("dnn", 1.0)  # always the slot + the whole reach on both axes: a wrong model
    save_checkpoint(tmp_path / "dnn", model, model.cfg)
    est = OnlineDNNEstimator(tmp_path / "dnn", rate=0.2, min_gap=3, ramp=10, prior_model_error=1.0)
    est.update(_obs((0.0, 0.0), 0))
    for k in range(1, 6):
        est.update(_obs((0.0, 0.0), k))
    assert est.predict().pos[16] == pytest.approx([2.0 + 6.0, 8.0])  # reach at pos_count 5: 2 + 1.2 x 5
    est.update(_obs((0.0, 0.0), 0))  # seen again where it was: the model was 8 m x sqrt 2 off, the slot 0
    # err_model = 1 + 0.2 (11.31 - 1) = 3.06, err_slot = 1 + 0.2 (0 - 1) = 0.8: g = (0.8 / 3.06)^4 = 0.0047
    assert est.trust()[16] == pytest.approx((0.8 / (1 + 0.2 * (8.0 * 2 ** 0.5 - 1))) ** 4)
    for k in range(1, 6):
        est.update(_obs((0.0, 0.0), k))
    assert np.hypot(*est.predict().pos[16]) < 0.05  # the slot, nearly
    assert est.trust()[0] == 1.0 and est.trust()[5] == 1.0  # untouched players keep the model (prior 1 m)


def test_the_default_prior_distrusts_a_player_until_it_is_re_sighted(tmp_path):
    from estimators.learned.checkpoint import save_checkpoint
    from estimators.learned.online import OnlineDNNEstimator

    model = _saturated("dnn", 1.0)
    save_checkpoint(tmp_path / "dnn", model, model.cfg)
    est = OnlineDNNEstimator(tmp_path / "dnn")
    assert est.prior_model_error == 1.5
    assert est.trust()[16] == pytest.approx((1 / 1.5) ** 4)  # 0.1975
    est.update(_obs((0.0, 0.0), 0))
    for k in range(1, 6):
        est.update(_obs((0.0, 0.0), k))
    # the slot (0, 0) + 0.1975 x the saturated model's (8, 8) + the bias (none yet)
    assert est.predict().pos[16] == pytest.approx([8.0 * (1 / 1.5) ** 4] * 2)
    with pytest.raises(ValueError, match="prior_model_error"):
        OnlineDNNEstimator(tmp_path / "dnn", prior_model_error=0.0)


@pytest.mark.parametrize("kind", ["dnn", "joint"])
def test_the_shipped_checkpoints_are_simulation_only_bounded_and_match_their_provenance(kind):
    import hashlib
    import json

    assert kind in shipped_checkpoints()
    prov = json.loads((PRETRAINED_DIR / "provenance.json").read_text())
    sha = hashlib.sha256((PRETRAINED_DIR / f"{kind}.safetensors").read_bytes()).hexdigest()
    assert prov["checkpoints"][kind]["sha256"] == sha  # the file is the one the provenance describes
    assert prov["checkpoints"][kind]["train"]["wall_s"] > 0
    assert prov["data"] and sum(d["episodes"] for d in prov["data"]) >= 40  # simulated games (the script refuses
    styles = {t for d in prov["data"] for t in d["teams"]}                  # --from-rcg data): no real game
    assert styles == {"style:helios-base", "style:cyrus2dbase"}
    est = make_estimator(kind, checkpoint="pretrained")
    assert est.cfg.reach and est.cfg.residual
    # a player seen this cycle is kept within the reach bound (2 m per axis)
    est.reset()
    for _ in range(3):
        est.update(_obs((5.0, -3.0), 0))
    assert np.all(np.abs(est.predict().pos[16] - (5.0, -3.0)) <= est.cfg.reach_m0 + 1e-6)
