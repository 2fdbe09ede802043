"""Episodes: write/read round trip, exact replay of observations, bad files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.io import episodes as episodes_mod
from ss2d_env.io.episodes import Episode, check_episode, read_episode, record_game, replay_observations, write_episode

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


def _edit_sidecar(path, change):
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    change(meta)
    side.write_text(json.dumps(meta))


def _refused(path, *problem, reader=read_episode):
    with pytest.raises(ValueError) as info:
        reader(path)
    msg = str(info.value)
    assert path.stem in msg and "\n" not in msg, msg  # names the file, on one line
    for p in problem:
        assert p in msg, msg


def test_same_episode_same_bytes(tmp_path, episode):
    write_episode(tmp_path / "a.npz", episode)
    write_episode(tmp_path / "b.npz", episode)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


@pytest.mark.parametrize("name, where", [("pos", np.nan), ("vel", np.inf), ("body", -np.inf), ("focus", np.nan)])
def test_non_finite_states_are_refused(tmp_path, episode, name, where):
    arrays = {k: v.copy() for k, v in episode.arrays.items()}
    arrays[name][7, 3] = where
    path = tmp_path / "game_00000.npz"
    write_episode(path, Episode(arrays, episode.meta))
    _refused(path, repr(name), "NaN or inf", "cycle 7")


@pytest.mark.parametrize("change, problem", [
    (lambda m: m.update(version=99), "unknown episode version 99"),
    (lambda m: m.update(cycles=m["cycles"] - 1), "'pos' has shape"),
    (lambda m: m.pop("sensor_seed"), "lacks the key 'sensor_seed'"),
    (lambda m: m.pop("params"), "lacks the key 'params'"),
    (lambda m: m.update(cycles="150"), "'cycles' must be of type int"),
    (lambda m: m["params"].update(no_such_param=1), "bad params"),
    (lambda m: m.update(format="other"), "not an ss2d-vision episode sidecar"),
])
@pytest.mark.parametrize("reader", [read_episode, check_episode])
def test_bad_sidecars_are_refused(tmp_path, episode, change, problem, reader):
    path = tmp_path / "game_00000.npz"
    write_episode(path, episode)
    _edit_sidecar(path, change)
    _refused(path, problem, reader=reader)


@pytest.mark.parametrize("text, problem", [("null", "a JSON object expected, got NoneType"),
                                           ("[1, 2]", "a JSON object expected, got list"),
                                           ("{not json", "corrupt sidecar"), ("\udcff", "corrupt sidecar")])
@pytest.mark.parametrize("reader", [read_episode, check_episode])
def test_sidecars_that_are_not_objects(tmp_path, episode, text, problem, reader):
    path = tmp_path / "game_00000.npz"
    write_episode(path, episode)
    path.with_suffix(".json").write_bytes(text.encode("utf-8", "surrogateescape"))
    _refused(path, problem, reader=reader)


@pytest.mark.parametrize("reader", [read_episode, check_episode])
def test_npz_not_matching_its_sidecar(tmp_path, episode, reader):
    path = tmp_path / "game_00000.npz"
    arrays = {k: v for k, v in episode.arrays.items() if k != "saw"}
    write_episode(path, Episode(arrays, episode.meta))
    _refused(path, "lacks the array 'saw'", reader=reader)
    short = {k: v[:-1] for k, v in episode.arrays.items()}
    write_episode(path, Episode(short, episode.meta))
    _refused(path, "'pos' has shape (150, 23, 2), expected (151, 23, 2)", "150 cycles", reader=reader)
    wide = {**episode.arrays, "pos": np.zeros((151, 22, 2))}
    write_episode(path, Episode(wide, episode.meta))
    _refused(path, "'pos' has shape (151, 22, 2)", reader=reader)
    write_episode(path, episode)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    _refused(path, "corrupt or truncated", reader=reader)
    path.write_bytes(b"PK\x03\x04" + bytes(range(256)) * 4)
    _refused(path, "corrupt or truncated", reader=reader)


def test_check_episode_returns_the_sidecar_without_the_hash(tmp_path, episode):
    path = tmp_path / "game_00000.npz"
    write_episode(path, episode)
    assert check_episode(path) == episode.meta == read_episode(path).meta
    assert "npz_sha256" in json.loads(path.with_suffix(".json").read_text())
    _edit_sidecar(path, lambda m: m.pop("npz_sha256"))  # an older writer: read in full
    assert check_episode(path) == episode.meta


def test_a_torn_pair_is_refused(tmp_path, episode, monkeypatch):
    """Killed between the two renames: the new npz beside the old sidecar is not read as one game."""
    path = tmp_path / "game_00000.npz"
    write_episode(path, episode)
    other = record_game(CFG, seed=6, game_index=3)

    def killed(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(episodes_mod, "atomic_write_text", killed)
    with pytest.raises(KeyboardInterrupt):
        write_episode(path, other)
    monkeypatch.undo()
    _refused(path, "torn pair")
    _refused(path, "torn pair", reader=check_episode)
    assert not list(tmp_path.glob(".tmp-*"))
    write_episode(path, other)
    np.testing.assert_array_equal(read_episode(path).arrays["pos"], other.arrays["pos"])


def test_generate_is_resumable_and_deterministic(tmp_path):
    from ss2d_env.study.generate import generate

    a = tmp_path / "a"
    s1 = generate(3, a, cycles=40, workers=2, seed=4, progress=False)
    assert s1["generated"] == 3
    first = (a / "game_00001.npz").read_bytes()
    (a / "game_00002.json").unlink()  # as if killed before the sidecar
    s2 = generate(3, a, cycles=40, workers=1, seed=4, progress=False)
    assert s2["generated"] == 1 and s2["skipped_existing"] == 2 and "no sidecar" in s2["regenerated"]["2"]
    b = tmp_path / "b"
    generate(3, b, cycles=40, workers=1, seed=4, progress=False)
    for i in range(3):
        ea, eb = read_episode(a / f"game_{i:05d}.npz"), read_episode(b / f"game_{i:05d}.npz")
        assert all(np.array_equal(ea.arrays[k], eb.arrays[k]) for k in ea.arrays)
        for suffix in (".npz", ".json"):  # 2 workers then a resume with 1 = one uninterrupted worker, byte for byte
            assert (a / f"game_{i:05d}{suffix}").read_bytes() == (b / f"game_{i:05d}{suffix}").read_bytes()
    assert (a / "game_00001.npz").read_bytes() == first
    assert not list(a.glob(".tmp-*"))


def test_ray_backend_without_ray_is_a_clear_error(tmp_path):
    import importlib.util

    from ss2d_env.study.generate import generate

    if importlib.util.find_spec("ray") is not None:
        pytest.skip("ray is installed: the error path does not apply")
    with pytest.raises(ImportError, match="pip install"):
        generate(1, tmp_path, cycles=10, backend="ray", progress=False)


def test_a_game_with_wait_requests_replays_bit_exact(tmp_path):
    """Seed 3's first 260 cycles hold set plays whose movers say helios-base's wait request ``w``.

    The replay cannot recompute who asked to wait (stamina and capacity are not recorded): the
    episode keeps the flags, and the replayed world models equal the live ones to the bit.
    """
    cfg = MatchConfig(max_cycles=260)
    ep = record_game(cfg, seed=3)
    assert ep.arrays["wait_requests"].sum() > 10  # the case this test is about
    path = tmp_path / "game_00000.npz"
    write_episode(path, ep)
    back = read_episode(path)
    np.testing.assert_array_equal(back.arrays["wait_requests"], ep.arrays["wait_requests"])
    assert check_episode(path)["cycles"] == 260
    live = Match(cfg, seed=3)
    rep = replay_observations(back, list(range(1, 23)))
    for t in range(1, 261):
        live.step()
        np.testing.assert_array_equal(rep["pos"][t], live.tracker.pos, err_msg=f"cycle {t}")
        np.testing.assert_array_equal(rep["counts"][t], live.tracker.counts, err_msg=f"cycle {t}")


def test_an_episode_without_wait_requests_still_reads(tmp_path):
    """Episodes written before the wait requests lack the array: read, and replayed without them."""
    ep = record_game(MatchConfig(max_cycles=30), seed=1)
    del ep.arrays["wait_requests"]
    path = tmp_path / "game_00000.npz"
    write_episode(path, ep)
    assert "wait_requests" not in read_episode(path).arrays
    assert check_episode(path)["cycles"] == 30
    rep = replay_observations(read_episode(path), [5])
    assert rep["pos"].shape == (31, 1, 23, 2)


def test_a_wait_requests_array_of_the_wrong_shape_is_refused(tmp_path):
    ep = record_game(MatchConfig(max_cycles=30), seed=1)
    ep.arrays["wait_requests"] = ep.arrays["wait_requests"][:10]
    path = tmp_path / "game_00000.npz"
    write_episode(path, ep)
    with pytest.raises(ValueError, match="wait_requests"):
        read_episode(path)
    with pytest.raises(ValueError, match="wait_requests"):
        check_episode(path)


def test_a_game_with_recovery_messages_replays_bit_exact(tmp_path, monkeypatch):
    """Tired players (recovery 0.9 from the start) make the current senders say helios-base's ``r`` at kick-offs.

    ``r`` takes room in the message, so the replay needs the recorded recovery to hear the same;
    without the array it would not (shown by deleting it).
    """
    import ss2d_env.core.match as match_module
    from ss2d_env.core.stamina import recover_all

    def tired(p, effort_max):
        s = recover_all(p, effort_max)
        s.recovery = np.full(s.recovery.shape, 0.9)
        return s

    monkeypatch.setattr(match_module, "recover_all", tired)
    cfg = MatchConfig(max_cycles=80)
    ep = record_game(cfg, seed=2)
    assert (ep.arrays["recovery"] == 0.9).all()
    live = Match(cfg, seed=2)
    said_r = 0
    for _ in range(80):
        live.step()
        said_r += sum(text.startswith(("r", "wr")) for _, text in live.audio.pending)
    assert said_r > 3  # the case this test is about
    rep = replay_observations(ep, list(range(1, 23)))
    np.testing.assert_array_equal(rep["pos"][80], live.tracker.pos)
    np.testing.assert_array_equal(rep["counts"][80], live.tracker.counts)
    del ep.arrays["recovery"]
    blind = replay_observations(ep, list(range(1, 23)))
    assert not all(np.array_equal(blind["pos"][t], rep["pos"][t]) for t in range(81))
