"""View-policy files load without unpickling: same actions as SB3, planted pickles never run, bad files refused."""

from __future__ import annotations

import base64
import hashlib
import io
import json
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.view.policies import LEARNED_PATH, LEARNED_TEAM_PATH, SB3Policy, make_policy
from ss2d_env.view.rl import policy_file
from ss2d_env.view.rl.normalize import ObsNormalizer, normalizer_path
from ss2d_env.view.rl.policy_file import load_policy, read_sb3_zip

torch = pytest.importorskip("torch")
sb3 = pytest.importorskip("stable_baselines3")


class _Touch:
    """A pickle payload that creates a marker file when unpickled (stands for any code)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def _observations(space, norm: ObsNormalizer | None, n: int = 3000) -> np.ndarray:
    """Raw observations: uniform over the Box, plus real ones from a short SS2DVision-v0 rollout."""
    import gymnasium as gym

    import ss2d_env  # noqa: F401

    rng = np.random.default_rng(7)
    obs = [rng.uniform(space.low, space.high, size=(n, space.shape[0])).astype(np.float32)]
    if norm is not None:  # around the training distribution too (mean +- 3 sd)
        obs.append((norm.mean + 3 * np.sqrt(norm.var) * rng.uniform(-1, 1, (n, len(norm.mean)))).astype(np.float32))
    env = gym.make("SS2DVision-v0", neck_bins=3, match={"max_cycles": 150})
    o, _ = env.reset(seed=3)
    real = [o]
    for _ in range(149):
        o, *_ = env.step(env.action_space.sample())
        real.append(o)
    return np.concatenate([*obs, np.stack(real)])


def _sb3_actions(model, obs: np.ndarray, norm: ObsNormalizer | None, flat_necks: int = 0) -> np.ndarray:
    a, _ = model.predict(obs if norm is None else norm(obs), deterministic=True)
    a = np.asarray(a).reshape(len(obs), -1)
    return np.concatenate(np.divmod(a, flat_necks), axis=1) if flat_necks else a


@pytest.mark.parametrize("name", ["learned", "learned_team"])
def test_shipped_policy_acts_exactly_as_sb3_loads_it(name):
    """The shipped safetensors policy = SB3's own load of the shipped zip (our file: unpickling it is fine here)."""
    from stable_baselines3 import DQN, PPO

    path = LEARNED_PATH if name == "learned" else LEARNED_TEAM_PATH
    assert path.suffix == ".safetensors"
    pol = make_policy(name)
    zip_path = path.with_suffix(".zip")
    model = (DQN if name == "learned" else PPO).load(zip_path, device="cpu")
    norm = ObsNormalizer.load(normalizer_path(zip_path))
    obs = _observations(model.observation_space, norm)
    expected = _sb3_actions(model, obs, norm, flat_necks=3 if name == "learned" else 0)
    ours = pol.predict(obs)
    assert ours.shape == expected.shape == (len(obs), 2)
    assert np.array_equal(ours, expected)
    assert len(np.unique(expected, axis=0)) >= 4  # the comparison covers several different actions
    assert np.array_equal(SB3Policy(str(zip_path)).predict(obs), expected)  # the zip read safely: same


def _tiny_models(tmp_path):
    """A tiny PPO (MultiDiscrete, ReLU, one hidden layer), a PPO Discrete(3) and a DQN Discrete(9), saved."""
    from stable_baselines3 import DQN, PPO
    from torch import nn

    from ss2d_env.envs.vision_env import SS2DVisionEnv
    from ss2d_env.view.rl import FlatViewNeck, save_model

    out = {}
    env = SS2DVisionEnv({"match": {"max_cycles": 40}, "neck_bins": 3})
    ppo = PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0, verbose=0,
              policy_kwargs={"net_arch": [32], "activation_fn": nn.ReLU})
    out["ppo_relu"] = (ppo.learn(32), 0)
    env0 = SS2DVisionEnv({"match": {"max_cycles": 40}, "neck_bins": 0})
    out["ppo_width"] = (PPO("MlpPolicy", env0, n_steps=32, batch_size=32, n_epochs=1, seed=1, verbose=0).learn(32), 0)
    dqn = DQN("MlpPolicy", FlatViewNeck(SS2DVisionEnv({"match": {"max_cycles": 40}, "neck_bins": 3})),
              learning_starts=8, train_freq=4, seed=2, verbose=0)
    out["dqn"] = (dqn.learn(48), 3)
    for k, (m, _) in out.items():
        save_model(m, tmp_path / f"{k}.zip")
    return out


def test_trained_policies_from_both_files_act_as_sb3(tmp_path):
    models = _tiny_models(tmp_path)
    for k, (m, flat) in models.items():
        assert (tmp_path / f"{k}.safetensors").exists() and (tmp_path / f"{k}.policy.json").exists()
        obs = _observations(m.observation_space, None, n=1500)
        expected = _sb3_actions(m, obs, None)
        for f in (f"{k}.zip", f"{k}.safetensors"):
            net = load_policy(tmp_path / f)
            assert np.array_equal(net(obs), expected), (k, f)
        pol = make_policy(str(tmp_path / f"{k}.safetensors"))
        assert np.array_equal(pol.predict(obs).reshape(len(obs), -1), _sb3_actions(m, obs, None, flat)), k
    assert load_policy(tmp_path / "ppo_relu.zip").spec.activation == "relu"  # read from policy_kwargs' plain text
    assert load_policy(tmp_path / "ppo_width.zip").spec.activation == "tanh"  # SB3's actor-critic default
    assert load_policy(tmp_path / "dqn.zip").spec.activation == "relu"  # SB3's DQN default


@pytest.fixture(scope="module")
def ppo_zip(tmp_path_factory):
    from stable_baselines3 import PPO

    from ss2d_env.envs.vision_env import SS2DVisionEnv

    d = tmp_path_factory.mktemp("ppo")
    model = PPO("MlpPolicy", SS2DVisionEnv({"match": {"max_cycles": 40}, "neck_bins": 3}), n_steps=32, batch_size=32,
                n_epochs=1, seed=0, verbose=0)
    model.save(d / "p.zip")
    return d / "p.zip"


def _rewrite(src: Path, dst: Path, **entries: bytes | None) -> Path:
    """Copy an SB3 zip, replacing (bytes) or dropping (None) entries."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            if info.filename in entries:
                if entries[info.filename] is not None:
                    zout.writestr(info.filename, entries[info.filename])
            else:
                zout.writestr(info, zin.read(info))
    return dst


def test_planted_pickle_in_policy_pth_is_refused_and_never_runs(ppo_zip, tmp_path):
    marker = tmp_path / "pwned"
    buf = io.BytesIO()
    state = torch.load(io.BytesIO(zipfile.ZipFile(ppo_zip).read("policy.pth")), weights_only=True)
    torch.save({**state, "action_net.bias": _Touch(marker)}, buf)
    evil = _rewrite(ppo_zip, tmp_path / "evil.zip", **{"policy.pth": buf.getvalue()})
    for load in (lambda: make_policy(str(evil)), lambda: read_sb3_zip(evil)):
        with pytest.raises(ValueError, match="policy.pth is not a plain tensor file, refused"):
            load()
        assert not marker.exists()
    torch.load(io.BytesIO(buf.getvalue()), weights_only=False)  # the payload is live: a full unpickler runs it
    assert marker.exists()


def test_planted_pickle_in_data_is_never_decoded(ppo_zip, tmp_path):
    from stable_baselines3 import PPO

    marker = tmp_path / "pwned"
    data = json.loads(zipfile.ZipFile(ppo_zip).read("data"))
    data["action_space"][":serialized:"] = base64.b64encode(pickle.dumps(_Touch(marker))).decode()
    evil = _rewrite(ppo_zip, tmp_path / "evil.zip", data=json.dumps(data).encode())
    pol = make_policy(str(evil))  # loads: the spaces are read from their plain JSON fields
    assert pol.neck_bins == 3 and not marker.exists()
    try:  # the payload is live: SB3's own loader decodes it
        PPO.load(evil, device="cpu")
    except Exception:  # noqa: BLE001  (what SB3 does after the payload ran does not matter)
        pass
    assert marker.exists()


def test_bad_zips_are_refused_with_one_line_errors(ppo_zip, tmp_path, monkeypatch):
    def refused(path, match):
        with pytest.raises(ValueError, match=match) as e:
            make_policy(str(path))
        assert "\n" not in str(e.value) and str(path) in str(e.value)

    refused(_rewrite(ppo_zip, tmp_path / "nopth.zip", **{"policy.pth": None}), "no policy.pth entry")
    refused(_rewrite(ppo_zip, tmp_path / "nodata.zip", data=None), "no data entry")
    (tmp_path / "junk.zip").write_bytes(b"PK\x03\x04 not really")
    refused(tmp_path / "junk.zip", "loadable")
    refused(_rewrite(ppo_zip, tmp_path / "nojson.zip", data=b"\x80\x04not json"), "not JSON")
    state = torch.load(io.BytesIO(zipfile.ZipFile(ppo_zip).read("policy.pth")), weights_only=True)

    def with_state(name, **changes):
        buf = io.BytesIO()
        torch.save({**state, **changes}, buf)
        return _rewrite(ppo_zip, tmp_path / name, **{"policy.pth": buf.getvalue()})

    w = state["mlp_extractor.policy_net.0.weight"]
    refused(with_state("nan.zip", **{"mlp_extractor.policy_net.0.weight": w.clone().fill_(float("nan"))}),
            "mlp_extractor.policy_net.0.weight holds NaN or inf")
    refused(with_state("f64.zip", **{"action_net.weight": state["action_net.weight"].double()}),
            "action_net.weight must be a float32")
    refused(with_state("shape.zip", **{"mlp_extractor.policy_net.0.weight": w[:, :-1].clone()}),
            "expected \\(out, 266\\)")
    refused(with_state("extra.zip", **{"features_extractor.cnn.0.weight": w}), "not an SB3 MLP policy")
    # a zip bomb: 65 MiB of zeros that deflate to ~64 KiB; refused from the declared size, before reading
    big = tmp_path / "bomb.zip"
    with zipfile.ZipFile(big, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("data", zipfile.ZipFile(ppo_zip).read("data"))
        z.writestr("policy.pth", bytes(policy_file.MAX_TENSOR_BYTES + 1))
    assert big.stat().st_size < 1_000_000
    refused(big, "more than the 67108864 allowed")
    read = []
    monkeypatch.setattr(zipfile.ZipExtFile, "read", lambda *a: read.append(a) or b"")
    with pytest.raises(ValueError):
        read_sb3_zip(big)
    assert len(read) == 1  # only the small data entry was read


def _write_pair(tmp_path, net, tensors=None, **meta_changes) -> Path:
    """A .safetensors + .policy.json pair with consistent checksum, from ``net`` with optional changes."""
    from safetensors.torch import save

    p = policy_file.save_policy_file(net, tmp_path / "x.zip")
    meta = json.loads(p.with_suffix(".policy.json").read_text())
    if tensors is not None:
        blob = save(tensors)
        p.write_bytes(blob)
        meta["weights_sha256"] = hashlib.sha256(blob).hexdigest()
    meta.update(meta_changes)
    p.with_suffix(".policy.json").write_text(json.dumps(meta))
    return p


def test_bad_safetensors_pairs_are_refused(ppo_zip, tmp_path):
    net = read_sb3_zip(ppo_zip)
    good = {f"linear.{k}.{n}": t for k, wb in enumerate(net.layers) for n, t in zip(("weight", "bias"), wb)}
    cases = [({**good, "linear.1.bias": torch.full_like(good["linear.1.bias"], float("inf"))}, {},
              "linear.1.bias holds NaN or inf"),
             ({**good, "linear.0.weight": good["linear.0.weight"].half()}, {}, "must be a float32"),
             ({k: v for k, v in good.items() if k != "linear.2.bias"}, {}, "unexpected or missing"),
             (None, {"version": 2}, "unsupported version 2"),
             (None, {"format": "something else"}, "not a 'ss2d-vision view policy' file"),
             (None, {"weights_sha256": "0" * 64}, "stale or altered pair"),
             (None, {"activation": "gelu"}, "activation must be one of")]
    for tensors, meta, match in cases:
        p = _write_pair(tmp_path, net, tensors, **meta)
        with pytest.raises(ValueError, match=match):
            make_policy(str(p))
    p = _write_pair(tmp_path, net)
    assert np.array_equal(load_policy(p)(np.zeros((2, 266))), net(np.zeros((2, 266))))  # the pair itself is fine
    p.with_suffix(".policy.json").unlink()
    with pytest.raises(FileNotFoundError, match="policy.json"):
        make_policy(str(p))
    with pytest.raises(ValueError, match="safetensors"):
        load_policy(tmp_path / "x.pkl")
