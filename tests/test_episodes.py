"""Episodes: write/read round trip, exact replay of observations, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.io.episodes import read_episode, record_game, replay_observations, write_episode

CFG = MatchConfig(max_cycles=150)


@pytest.fixture(scope="module")
def episode():
    return record_game(CFG, seed=5, game_index=3)


def test_round_trip(tmp_path, episode):
    path = tmp_path / "game_00003.npz"
    write_episode(path, episode)
    back = read_episode(path)
    assert back.meta == episode.meta
    for k, v in episode.arrays.items():
        np.testing.assert_array_equal(back.arrays[k], v)


def test_replay_is_bit_exact(episode):
    live = Match(CFG, seed=5)
    rep = replay_observations(episode, list(range(1, 23)))
    for t in range(1, episode.cycles + 1):
        live.step()
        if t in (1, 77, episode.cycles):
            np.testing.assert_array_equal(rep["pos"][t], live.tracker.pos)
            np.testing.assert_array_equal(rep["counts"][t], live.tracker.counts)
            np.testing.assert_array_equal(rep["ident"][t], live.tracker.ident)
    np.testing.assert_array_equal(episode.arrays["pos"][-1], live.field.pos)


def test_same_seed_same_episode():
    a = record_game(MatchConfig(max_cycles=60), seed=9)
    b = record_game(MatchConfig(max_cycles=60), seed=9)
    c = record_game(MatchConfig(max_cycles=60), seed=10)
    assert all(np.array_equal(a.arrays[k], b.arrays[k]) for k in a.arrays)
    assert not np.array_equal(a.arrays["pos"], c.arrays["pos"])


def test_bad_files(tmp_path, episode):
    path = tmp_path / "game_00000.npz"
    write_episode(path, episode)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="corrupt or truncated"):
        read_episode(path)
    path.with_suffix(".json").write_text("{not json")
    with pytest.raises(ValueError, match="corrupt sidecar"):
        read_episode(path)
    path.with_suffix(".json").unlink()
    with pytest.raises(ValueError, match="no sidecar"):
        read_episode(path)
    with pytest.raises(ValueError, match="observers"):
        replay_observations(episode, [0])


def test_generate_is_resumable_and_deterministic(tmp_path):
    from ss2d_env.study.generate import generate

    a = tmp_path / "a"
    s1 = generate(3, a, cycles=40, workers=2, seed=4, progress=False)
    assert s1["generated"] == 3
    first = (a / "game_00001.npz").read_bytes()
    (a / "game_00002.json").unlink()  # as if killed before the sidecar
    s2 = generate(3, a, cycles=40, workers=1, seed=4, progress=False)
    assert s2["generated"] == 1 and s2["skipped_existing"] == 2
    b = tmp_path / "b"
    generate(3, b, cycles=40, workers=1, seed=4, progress=False)
    for i in range(3):
        ea, eb = read_episode(a / f"game_{i:05d}.npz"), read_episode(b / f"game_{i:05d}.npz")
        assert all(np.array_equal(ea.arrays[k], eb.arrays[k]) for k in ea.arrays)
    assert (a / "game_00001.npz").read_bytes() == first
    assert not list(a.glob(".tmp-*"))


def test_ray_backend_without_ray_is_a_clear_error(tmp_path):
    import importlib.util

    from ss2d_env.study.generate import generate

    if importlib.util.find_spec("ray") is not None:
        pytest.skip("ray is installed: the error path does not apply")
    with pytest.raises(ImportError, match="pip install"):
        generate(1, tmp_path, cycles=10, backend="ray", progress=False)
