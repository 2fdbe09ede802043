"""Third-party estimators: registered by name or by entry point, then used by library code (the env reward)."""

from __future__ import annotations

import textwrap

import gymnasium as gym
import numpy as np
import pytest

import estimators.base as base
import ss2d_env  # noqa: F401  (registers SS2DVision-v0)

PLUGIN = textwrap.dedent('''
    """A third party's estimators (written to a temporary folder by the test)."""
    import numpy as np

    from estimators.base import WorldEstimate

    CALLS = []


    class Centre:
        """Believes every object stands on the centre spot (0, 0) [m], at rest."""

        def reset(self, *, params, seed=None):
            CALLS.append(("reset", params.ball_decay))

        def update(self, obs):
            CALLS.append(("update", obs.observer, obs.cycle, obs.pos.shape))

        def predict(self):
            return WorldEstimate(np.zeros((23, 2)), np.zeros((23, 2)), np.ones(23))


    class Trained(Centre):
        """Marked as learned: needs a checkpoint."""

        needs_checkpoint = True

        def __init__(self, checkpoint=None):
            self.checkpoint = checkpoint
''')


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """The plugin module importable as ``ss2d_test_plugin``; the registry restored afterwards."""
    (tmp_path / "ss2d_test_plugin.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(base, "REGISTRY", dict(base.REGISTRY))
    monkeypatch.setattr(base, "_entry_points_loaded", False)
    import ss2d_test_plugin

    ss2d_test_plugin.CALLS.clear()
    yield ss2d_test_plugin
    import sys

    sys.modules.pop("ss2d_test_plugin", None)


def _expected_reward(pos: np.ndarray, agent: int) -> float:
    """Minus the env's weighted error of believing (0, 0) for every object (docs/envs.md's weights)."""
    err = np.minimum(np.hypot(pos[:, 0], pos[:, 1]), 150.0)
    w = np.exp(-np.hypot(*(pos - pos[0]).T) ** 2 / (2 * 20.0 ** 2))
    w[0], w[agent] = 2.0, 0.0
    return -float((w * err).sum() / w.sum())


def test_registered_estimator_drives_the_env_reward(plugin):
    base.register("centre_test", "ss2d_test_plugin:Centre")
    assert "centre_test" in base.online_estimators() and "centre_test" in base.known_estimators()
    env = gym.make("SS2DVision-v0", config={"match": {"max_cycles": 40}}, estimator="centre_test")
    env.reset(seed=0)
    for _ in range(5):
        _, reward, _, _, info = env.step(1)
        assert reward == pytest.approx(_expected_reward(info["true_state"]["pos"], 9), rel=1e-12)
    assert plugin.CALLS[0] == ("reset", 0.94)
    assert plugin.CALLS[1:] == [("update", 9, c, (23, 2)) for c in range(1, 6)]
    with pytest.raises(ValueError, match="already registered"):
        base.register("centre_test", "ss2d_test_plugin:Trained")


def test_removed_registration_is_unknown(plugin):
    assert "centre_test" not in base.REGISTRY  # the previous test's registration did not leak
    with pytest.raises(ValueError, match="EnvConfig.estimator"):
        gym.make("SS2DVision-v0", estimator="centre_test")


def _dist_info(tmp_path, entries: dict[str, str]) -> None:
    """A throwaway installed distribution whose entry points are ``entries`` (name -> module:Class)."""
    info = tmp_path / "ss2d_test_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: ss2d-test-plugin\nVersion: 0.1\n")
    lines = "".join(f"{name} = {target}\n" for name, target in entries.items())
    (info / "entry_points.txt").write_text(f"[{base.ENTRY_POINT_GROUP}]\n{lines}")


def test_entry_point_estimators_are_found(plugin, tmp_path):
    assert base.ENTRY_POINT_GROUP == "ss2d_vision.estimators"
    _dist_info(tmp_path, {"centre_ep": "ss2d_test_plugin:Centre", "trained_ep": "ss2d_test_plugin:Trained"})
    assert "centre_ep" in base.online_estimators()
    assert "trained_ep" in base.learned_estimators() and "trained_ep" not in base.online_estimators()
    assert base.REGISTRY["trained_ep"].target == "ss2d_test_plugin:Trained"
    est = base.estimator_with_checkpoints("trained_ep", "ckpts")
    assert isinstance(est, plugin.Trained) and est.checkpoint.endswith("ckpts/trained_ep")
    with pytest.raises(ValueError, match="needs --checkpoint-dir"):
        base.estimator_with_checkpoints("trained_ep")
    with pytest.raises(ValueError, match="no checkpoint needed"):
        gym.make("SS2DVision-v0", estimator="trained_ep")
    env = gym.make("SS2DVision-v0", config={"match": {"max_cycles": 40}}, estimator="centre_ep")
    env.reset(seed=1)
    _, reward, _, _, info = env.step(2)
    assert reward == pytest.approx(_expected_reward(info["true_state"]["pos"], 9), rel=1e-12)


def test_entry_points_via_monkeypatched_metadata(plugin, monkeypatch):
    from importlib.metadata import EntryPoint

    seen = []

    def fake_entry_points(*, group):
        seen.append(group)
        return [EntryPoint("centre_mp", "ss2d_test_plugin:Centre", group)]

    monkeypatch.setattr("importlib.metadata.entry_points", fake_entry_points)
    assert isinstance(base.make_estimator("centre_mp"), plugin.Centre)
    base.known_estimators()
    assert seen == [base.ENTRY_POINT_GROUP]  # loaded once, then cached in _entry_points_loaded
