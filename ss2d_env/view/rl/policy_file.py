"""View-policy files that load without unpickling anything a user gave us.

Two readers, one network:

- ``X.safetensors`` + ``X.policy.json`` (ours; :func:`export_zip` writes them beside every
  ``X.zip`` the training scripts save): the policy network's linear layers and a JSON
  description (algorithm, spaces, activation, the weights' SHA-256).
- a stable-baselines3 ``X.zip`` (PPO/A2C ``MlpPolicy`` or DQN ``MlpPolicy``), read **without**
  SB3's loader, which cloudpickles its ``data`` entries (code runs on load). Only two entries
  are read, after their sizes are checked: ``data`` as plain JSON (its ``:serialized:`` values
  are never decoded; the spaces are read from their plain ``n`` / ``nvec`` / ``_shape`` fields)
  and ``policy.pth`` through ``torch.load(weights_only=True)``, torch's tensors-only unpickler.

The network is rebuilt from the tensors' shapes: PPO's ``mlp_extractor.policy_net`` +
``action_net`` (Tanh between layers, SB3's default for actor-critic policies) or DQN's
``q_net.q_net`` (ReLU). Deterministic actions are computed as SB3's ``predict(deterministic=True)``
does (argmax of the categorical probabilities per action dimension, argmax of the Q-values), so
they are identical to SB3's own. Anything unexpected is a one-line ``ValueError`` naming the file.
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import zipfile
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ...io.atomic import atomic_write_bytes, atomic_write_text

__all__ = ["PolicySpec", "PolicyNet", "read_sb3_zip", "save_policy_file", "load_policy_file", "load_policy",
           "export_zip", "policy_file_paths", "FORMAT", "VERSION", "MAX_TENSOR_BYTES", "MAX_DATA_BYTES"]

FORMAT = "ss2d-vision view policy"
VERSION = 1
MAX_TENSOR_BYTES = 64 * 2**20  # policy.pth or .safetensors: our MLPs are < 1 MiB
MAX_DATA_BYTES = 16 * 2**20  # the zip's data JSON
MAX_ENTRIES = 64  # entries in an SB3 zip (SB3 writes 6)
ACTIVATIONS = ("tanh", "relu")
_SB3_ACTIVATION = {"<class 'torch.nn.modules.activation.Tanh'>": "tanh",
                   "<class 'torch.nn.modules.activation.ReLU'>": "relu"}
# policy_kwargs that change nothing in a deterministic forward pass of an MLP policy
_HARMLESS_KWARGS = {"net_arch", "activation_fn", "ortho_init", "optimizer_class", "optimizer_kwargs",
                    "share_features_extractor", "normalize_images"}
_SPACE_TYPES = {"<class 'gymnasium.spaces.discrete.Discrete'>": False,
                "<class 'gymnasium.spaces.multi_discrete.MultiDiscrete'>": True}
_AC_KEY = re.compile(r"(mlp_extractor\.(policy_net|value_net)\.(\d+)|action_net|value_net)\.(weight|bias)")
_DQN_KEY = re.compile(r"(q_net|q_net_target)\.q_net\.(\d+)\.(weight|bias)")


@dataclass(frozen=True)
class PolicySpec:
    """What a policy network is: algorithm family, activation, observation size, action space."""

    algo: str  # "actor_critic" (PPO, A2C: categorical heads) or "dqn" (argmax of Q-values)
    activation: str  # "tanh" or "relu", between the linear layers
    obs_size: int  # length of the flat float32 observation
    nvec: tuple  # action sizes: (n,) for Discrete(n), (n1, n2, ...) for MultiDiscrete
    multi: bool  # MultiDiscrete (one categorical head per entry of nvec)

    def __post_init__(self) -> None:
        if self.algo not in ("actor_critic", "dqn"):
            raise ValueError(f"algo must be actor_critic or dqn, got {self.algo!r}")
        if self.activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {ACTIVATIONS}, got {self.activation!r}")
        if not self.nvec or not all(isinstance(n, int) and n >= 1 for n in self.nvec):
            raise ValueError(f"action sizes must be positive integers, got {self.nvec!r}")
        if not self.multi and len(self.nvec) != 1:
            raise ValueError(f"a Discrete action has one size, got {self.nvec!r}")
        if self.algo == "dqn" and self.multi:
            raise ValueError("a DQN policy has a Discrete action, not MultiDiscrete")


class PolicyNet:
    """A loaded policy: ``net(obs)`` -> deterministic actions, as SB3's ``predict(deterministic=True)``.

    ``layers``: ``[(weight (out, in), bias (out,)), ...]`` float32 tensors, activation between them.
    """

    def __init__(self, spec: PolicySpec, layers: list, source: str = "policy", names: list | None = None) -> None:
        import torch
        from torch import nn

        _check_layers(spec, layers, source, names or [f"linear.{k}" for k in range(len(layers))])
        mods: list = []
        for k, (w, b) in enumerate(layers):
            lin = nn.Linear(w.shape[1], w.shape[0])
            with torch.no_grad():
                lin.weight.copy_(w)
                lin.bias.copy_(b)
            mods.append(lin)
            if k < len(layers) - 1:
                mods.append(nn.Tanh() if spec.activation == "tanh" else nn.ReLU())
        self.net = nn.Sequential(*mods).eval()
        self.spec, self.layers, self.source = spec, layers, source

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Actions (B, len(nvec)) int64 for float32 observations (B, obs_size) (or one (obs_size,) row)."""
        import torch
        from torch.distributions import Categorical

        x = torch.as_tensor(np.asarray(obs, dtype=np.float32).reshape(-1, self.spec.obs_size))
        with torch.no_grad():
            out = self.net(x)
            if self.spec.algo == "dqn":
                acts = out.argmax(dim=1)[:, None]
            else:
                parts = torch.split(out, list(self.spec.nvec), dim=1)
                acts = torch.stack([torch.argmax(Categorical(logits=p).probs, dim=1) for p in parts], dim=1)
        return acts.numpy().astype(np.int64)


def _check_layers(spec: PolicySpec, layers: list, source: str, names: list) -> None:
    import torch

    if not layers:
        raise ValueError(f"{source}: the policy has no layers")
    width = spec.obs_size
    for k, (w, b) in enumerate(layers):
        for name, t in ((f"tensor {names[k]}.weight", w), (f"tensor {names[k]}.bias", b)):
            if not isinstance(t, torch.Tensor) or t.dtype != torch.float32:
                raise ValueError(f"{source}: {name} must be a float32 tensor, got "
                                 f"{getattr(t, 'dtype', type(t).__name__)}")
            if not torch.isfinite(t).all():
                raise ValueError(f"{source}: {name} holds NaN or inf values")
        if w.ndim != 2 or w.shape[1] != width or b.shape != (w.shape[0],):
            raise ValueError(f"{source}: layer {names[k]} has weight {tuple(w.shape)} and bias {tuple(b.shape)}, "
                             f"expected (out, {width}) and (out,)")
        width = w.shape[0]
    if width != sum(spec.nvec):
        raise ValueError(f"{source}: the last layer has {width} outputs, the action space needs {sum(spec.nvec)}")


def _read_entry(zf: zipfile.ZipFile, info: zipfile.ZipInfo, limit: int, path) -> bytes:
    """An entry's bytes, refusing one larger than ``limit`` before reading (zip bombs)."""
    if info.file_size > limit:
        raise ValueError(f"{path}: entry {info.filename} is {info.file_size} bytes, more than the {limit} allowed")
    try:
        with zf.open(info) as fh:
            data = fh.read(limit + 1)
    except Exception as exc:  # noqa: BLE001  (BadZipFile, zlib.error, EOFError, ... on a corrupt entry)
        raise ValueError(f"{path}: corrupt zip entry {info.filename} ({type(exc).__name__}: {exc})") from None
    if len(data) > limit:
        raise ValueError(f"{path}: entry {info.filename} is larger than the {limit} bytes allowed")
    return data


def _space(data: dict, path) -> tuple[tuple, bool]:
    """(nvec, multi) from the plain fields of the data JSON's action_space (never its pickle)."""
    sp = data.get("action_space")
    if not isinstance(sp, dict) or sp.get(":type:") not in _SPACE_TYPES:
        kind = sp.get(":type:") if isinstance(sp, dict) else type(sp).__name__
        raise ValueError(f"{path}: action space {kind} is not Discrete or MultiDiscrete")
    multi = _SPACE_TYPES[sp[":type:"]]
    try:
        if multi:
            nvec = tuple(int(t) for t in str(sp["nvec"]).strip("[]").split())
            start = [int(t) for t in str(sp.get("start", "0")).strip("[]").split()]
        else:
            nvec, start = (int(str(sp["n"])),), [int(str(sp.get("start", "0")))]
    except (KeyError, ValueError) as exc:
        raise ValueError(f"{path}: unreadable action space in the data entry ({exc!r})") from None
    if any(start):
        raise ValueError(f"{path}: action space starts at {start}, only 0 is supported")
    return nvec, multi


def _activation(data: dict, algo: str, path) -> str:
    """SB3's default activation (Tanh for actor-critic, ReLU for DQN) or the one named in policy_kwargs."""
    kw = data.get("policy_kwargs", {})
    if not isinstance(kw, dict):
        raise ValueError(f"{path}: policy_kwargs is not a mapping")
    extra = set(kw) - _HARMLESS_KWARGS - {":type:", ":serialized:"}
    if extra:
        raise ValueError(f"{path}: unsupported policy_kwargs {sorted(extra)} (only MLP policies can be read)")
    if "activation_fn" not in kw:
        return "tanh" if algo == "actor_critic" else "relu"
    act = _SB3_ACTIVATION.get(str(kw["activation_fn"]))
    if act is None:
        raise ValueError(f"{path}: unsupported activation_fn {str(kw['activation_fn'])[:80]} (Tanh or ReLU)")
    return act


def _layers_from_state(state: dict, path) -> tuple[str, list, list]:
    """(algo, [(weight, bias), ...], layer names) of the acting network from an SB3 policy state dict."""
    keys = list(state)
    if any(not isinstance(k, str) for k in keys):
        raise ValueError(f"{path}: policy.pth has non-string keys")
    if all(_AC_KEY.fullmatch(k) for k in keys) and "action_net.weight" in state:
        algo, prefix = "actor_critic", "mlp_extractor.policy_net."
    elif all(_DQN_KEY.fullmatch(k) for k in keys) and keys:
        algo, prefix = "dqn", "q_net.q_net."
    else:
        odd = next((k for k in keys if not (_AC_KEY.fullmatch(k) or _DQN_KEY.fullmatch(k))), keys[:1])
        raise ValueError(f"{path}: policy.pth is not an SB3 MLP policy (unexpected tensor {odd!r})")
    idx = sorted({int(k[len(prefix):].split(".")[0]) for k in keys if k.startswith(prefix)})
    if idx != list(range(0, 2 * len(idx), 2)):
        raise ValueError(f"{path}: {prefix}* layers {idx} are not Linear layers at 0, 2, 4, ...")
    names = [f"{prefix}{i}" for i in idx] + (["action_net"] if algo == "actor_critic" else [])
    layers = []
    for n in names:
        if f"{n}.weight" not in state or f"{n}.bias" not in state:
            raise ValueError(f"{path}: tensor {n}.weight or {n}.bias is missing")
        layers.append((state[f"{n}.weight"], state[f"{n}.bias"]))
    return algo, layers, names


def read_sb3_zip(path: str | Path) -> PolicyNet:
    """A PPO/A2C/DQN ``MlpPolicy`` zip read safely (see the module docstring); ValueError if anything is off."""
    import torch

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"policy file not found: {path}")
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as exc:
        raise ValueError(f"{path}: not a loadable stable-baselines3 policy zip ({exc})") from None
    with zf:
        infos = zf.infolist()
        if len(infos) > MAX_ENTRIES:
            raise ValueError(f"{path}: {len(infos)} entries, a stable-baselines3 zip has at most {MAX_ENTRIES}")
        by_name = {i.filename: i for i in infos}
        for need in ("data", "policy.pth"):
            if need not in by_name:
                raise ValueError(f"{path}: no {need} entry; not a loadable stable-baselines3 policy zip")
        raw = _read_entry(zf, by_name["data"], MAX_DATA_BYTES, path)
        pth = _read_entry(zf, by_name["policy.pth"], MAX_TENSOR_BYTES, path)
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: the data entry is not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: the data entry is not a JSON object")
    try:
        state = torch.load(io.BytesIO(pth), map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001  (torch raises UnpicklingError, RuntimeError, ... on foreign data)
        msg = str(exc).splitlines()[0] if str(exc) else ""
        raise ValueError(f"{path}: policy.pth is not a plain tensor file, refused "
                         f"({type(exc).__name__}: {msg[:200]})") from None
    if not isinstance(state, dict):
        raise ValueError(f"{path}: policy.pth holds a {type(state).__name__}, not a state dict")
    algo, layers, names = _layers_from_state(state, path)
    nvec, multi = _space(data, path)
    obs = data.get("observation_space", {})
    shape = obs.get("_shape") if isinstance(obs, dict) else None
    if not (isinstance(shape, list) and len(shape) == 1 and isinstance(shape[0], int)):
        raise ValueError(f"{path}: the observation space is not a flat Box (shape {shape})")
    spec = PolicySpec(algo=algo, activation=_activation(data, algo, path), obs_size=shape[0], nvec=nvec,
                      multi=multi)
    return PolicyNet(spec, layers, source=str(path), names=names)


def policy_file_paths(path: str | Path) -> tuple[Path, Path]:
    """(weights, description) of ``X``, ``X.safetensors`` or ``X.zip``: ``X.safetensors``, ``X.policy.json``."""
    p = Path(path)
    if p.suffix in (".safetensors", ".zip"):
        p = p.with_suffix("")
    return p.with_suffix(".safetensors"), p.with_suffix(".policy.json")


def save_policy_file(net: PolicyNet, path: str | Path) -> Path:
    """Write ``X.safetensors`` (layer tensors) then ``X.policy.json`` (spec + weights SHA-256), atomically."""
    from safetensors.torch import save

    weights, desc = policy_file_paths(path)
    blob = save({f"linear.{k}.{n}": t.detach().contiguous().cpu() for k, wb in enumerate(net.layers)
                 for n, t in zip(("weight", "bias"), wb)})
    atomic_write_bytes(weights, blob)
    meta = {"format": FORMAT, "version": VERSION, **asdict(net.spec), "nvec": list(net.spec.nvec),
            "layers": len(net.layers), "weights_sha256": hashlib.sha256(blob).hexdigest()}
    atomic_write_text(desc, json.dumps(meta, indent=1, allow_nan=False))
    return weights


def load_policy_file(path: str | Path) -> PolicyNet:
    """A policy from ``X.safetensors`` + ``X.policy.json``; ValueError naming the file if anything is off."""
    from safetensors import SafetensorError
    from safetensors.torch import load

    weights, desc = policy_file_paths(path)
    for f in (weights, desc):
        if not f.is_file():
            raise FileNotFoundError(f"policy file not found: {f}")
    if desc.stat().st_size > MAX_DATA_BYTES or weights.stat().st_size > MAX_TENSOR_BYTES:
        raise ValueError(f"{weights}: policy files larger than allowed ({MAX_TENSOR_BYTES} bytes)")
    try:
        meta = json.loads(desc.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{desc}: corrupt policy description ({exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        fmt = meta.get("format") if isinstance(meta, dict) else None
        raise ValueError(f"{desc}: not a {FORMAT!r} file (format {fmt!r})")
    if meta.get("version") != VERSION:
        raise ValueError(f"{desc}: unsupported version {meta.get('version')!r} (this package reads {VERSION})")
    blob = weights.read_bytes()
    if hashlib.sha256(blob).hexdigest() != meta.get("weights_sha256"):
        raise ValueError(f"{weights}: does not match {desc.name} (weights_sha256 differs): a stale or altered pair")
    try:
        spec = PolicySpec(algo=meta["algo"], activation=meta["activation"], obs_size=int(meta["obs_size"]),
                          nvec=tuple(meta["nvec"]), multi=bool(meta["multi"]))
        n = int(meta["layers"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{desc}: bad policy description ({exc})") from None
    try:
        state = load(blob)
    except (SafetensorError, ValueError) as exc:
        raise ValueError(f"{weights}: corrupt safetensors file ({exc})") from None
    expected = {f"linear.{k}.{x}" for k in range(n) for x in ("weight", "bias")}
    if set(state) != expected:
        raise ValueError(f"{weights}: tensors {sorted(set(state) ^ expected)[:4]} unexpected or missing")
    layers = [(state[f"linear.{k}.weight"], state[f"linear.{k}.bias"]) for k in range(n)]
    return PolicyNet(spec, layers, source=str(weights))


def load_policy(path: str | Path) -> PolicyNet:
    """``X.safetensors`` (with ``X.policy.json``) or an SB3 ``X.zip``, both read without unpickling code."""
    p = Path(path)
    if p.suffix == ".safetensors":
        return load_policy_file(p)
    if p.suffix == ".zip":
        return read_sb3_zip(p)
    raise ValueError(f"{p}: a view policy file is X.safetensors (+ X.policy.json) or an SB3 X.zip")


def export_zip(zip_path: str | Path) -> Path:
    """Read an SB3 ``X.zip`` safely and write ``X.safetensors`` + ``X.policy.json`` beside it."""
    return save_policy_file(read_sb3_zip(zip_path), zip_path)
