"""Mutation-driven tests of ``ss2d_env.io.episodes``: recording, the npz container, the checks, replay.

The reference for what an episode must hold is a live :class:`Match` stepped alongside (its field,
referee, view and focus state each cycle) and the documented file format (npz = a zip of ``.npy``
members, deflated, fixed 1980-01-01 timestamps, no pickles; a JSON sidecar whose ``npz_sha256``
is the SHA-256 of the npz bytes). Corrupt files are built by hand with ``zipfile`` and
``np.lib.format``, never by the writer under test.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import re
import zipfile

import numpy as np
import pytest

import ss2d_env
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.core.referee import PLAY_MODES
from ss2d_env.io import episodes as ep_mod
from ss2d_env.io.episodes import (
    EPISODE_VERSION,
    Episode,
    check_episode,
    episode_paths,
    read_episode,
    record_game,
    replay_observations,
    write_episode,
)

T = 24
CFG = MatchConfig(max_cycles=T)
SHAPES = {"pos": (23, 2), "vel": (23, 2), "body": (23,), "neck": (23,), "view_width": (23,), "focus": (23, 2),
          "saw": (23,), "play_mode": (), "score": (2,)}  # the module docstring's array list


@pytest.fixture(scope="module")
def episode():
    return record_game(CFG, seed=11, game_index=4)


def _npz(members: dict, version=(1, 0)) -> bytes:
    """An npz made by hand: one ``NAME.npy`` member per array, written in npy format ``version``."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, arr in members.items():
            raw = io.BytesIO()
            np.lib.format.write_array(raw, np.asarray(arr), version=version)
            zf.writestr(f"{name}.npy", raw.getvalue())
    return buf.getvalue()


def _pair(tmp_path, data: bytes, meta: dict, *, hashed: bool = True):
    """Write an npz's bytes and a sidecar (with the npz's SHA-256 when ``hashed``) by hand."""
    path = tmp_path / "game_00000.npz"
    path.write_bytes(data)
    side = dict(meta)
    if hashed:
        side["npz_sha256"] = hashlib.sha256(data).hexdigest()
    path.with_suffix(".json").write_text(json.dumps(side))
    return path


# ------------------------------------------------------------------------------------- recording
def test_record_game_holds_the_live_match_state_every_cycle(episode):
    live = Match(CFG, seed=11)
    a = episode.arrays
    # a game played with communication (the default) also records whom each listener heard and
    # who said a wait request
    assert {k: (v.shape[0], v.shape[1:]) for k, v in a.items()} == {
        k: (T + 1, s) for k, s in {**SHAPES, "heard_speaker": (23,), "wait_requests": (23,),
                                   "recovery": (23,)}.items()}
    assert episode.cycles == T
    modes = set()
    for t in range(T + 1):
        if t:
            live.step()
        f = live.field
        np.testing.assert_array_equal(a["pos"][t], f.pos)
        np.testing.assert_array_equal(a["vel"][t], f.vel)
        np.testing.assert_array_equal(a["body"][t], f.body)
        np.testing.assert_array_equal(a["neck"][t], f.neck)
        np.testing.assert_array_equal(a["view_width"][t], live.view_width)
        np.testing.assert_array_equal(a["focus"][t, :, 0], live.focus_dist)
        np.testing.assert_array_equal(a["focus"][t, :, 1], live.focus_dir)
        np.testing.assert_array_equal(a["saw"][t], live.saw)
        np.testing.assert_array_equal(a["heard_speaker"][t], live.audio.heard_speaker)
        want_wait = live.wait_requests if live.wait_requests is not None else np.zeros(23, bool)
        np.testing.assert_array_equal(a["wait_requests"][t], want_wait)
        np.testing.assert_array_equal(a["recovery"][t], live.energy.recovery)
        assert PLAY_MODES[a["play_mode"][t]] == live.referee.play_mode
        assert tuple(a["score"][t]) == tuple(live.referee.score)
        modes.add(live.referee.play_mode)
    assert len(modes) >= 2  # the kick-off changes the play mode inside the recording
    assert a["saw"].any() and not a["saw"].all()
    assert a["view_width"].dtype == np.int8 and a["saw"].dtype == bool
    assert a["play_mode"].dtype == np.int8 and a["score"].dtype == np.int16


def test_record_game_meta(episode):
    live = Match(CFG, seed=11)
    m = episode.meta
    assert m == {
        "format": "ss2d-vision episode", "version": 1, "package_version": ss2d_env.__version__,
        "game_index": 4, "seed": 11, "sensor_seed": live.sensor_seed, "cycles": T,
        "teams": ["possession", "pressing"], "team_names": ["TeamA", "TeamB"], "sensor_mode": "quantize",
        "landmarks": False, "self_localization": False, "params": dataclasses.asdict(CFG.params),
        "communication": True, "player_type_assignment": "helios",
        "player_types": [t.as_dict() for t in live.player_types],
        "player_type_ids": live.type_ids.tolist(), "final_score": [0, 0]}
    assert len(m["player_types"]) == 18 and m["player_type_ids"][0] == 0 and m["player_type_ids"][11] == 0
    assert EPISODE_VERSION == 1
    assert episode.params == CFG.params


def test_record_game_scores_and_progress(monkeypatch):
    class Scoring(Match):
        """A match whose referee awards the right team a goal at cycle 5 and the left one at 9."""

        def step(self, *a, **k):
            super().step(*a, **k)
            if self.cycle == 5:
                self.referee.score = (0, 1)
            elif self.cycle == 9:
                self.referee.score = (2, 1)

    monkeypatch.setattr(ep_mod, "Match", Scoring)
    ticks = []
    e = record_game({"max_cycles": 12, "right_team": "possession", "team_names": ("Us", "Them")}, seed=2,
                    progress=ticks.append)
    assert ticks == [1] * 12
    assert [tuple(s) for s in e.arrays["score"][[0, 4, 5, 8, 9, 12]]] == [(0, 0), (0, 0), (0, 1), (0, 1), (2, 1),
                                                                          (2, 1)]
    assert e.meta["final_score"] == [2, 1] and e.meta["game_index"] == 0
    assert e.meta["teams"] == ["possession", "possession"] and e.meta["team_names"] == ["Us", "Them"]


# ------------------------------------------------------------------------------------- the file
def test_written_npz_is_a_deflated_zip_with_fixed_dates_and_the_hash_in_the_sidecar(tmp_path, episode):
    path = tmp_path / "game_00004.npz"
    write_episode(path, episode)
    data = path.read_bytes()
    with zipfile.ZipFile(path) as zf:
        infos = zf.infolist()
    assert [i.filename for i in infos] == [f"{k}.npy" for k in episode.arrays]
    assert all(i.compress_type == zipfile.ZIP_DEFLATED and i.date_time == (1980, 1, 1, 0, 0, 0) for i in infos)
    assert sum(i.compress_size for i in infos) < sum(i.file_size for i in infos)
    side = json.loads(path.with_suffix(".json").read_text())
    assert side == {**episode.meta, "npz_sha256": hashlib.sha256(data).hexdigest()}
    with np.load(path, allow_pickle=False) as z:
        for k, v in episode.arrays.items():
            assert z[k].dtype == v.dtype
            np.testing.assert_array_equal(z[k], v)


def test_object_arrays_are_never_pickled_into_an_episode(tmp_path):
    with pytest.raises(ValueError, match="pickle"):
        write_episode(tmp_path / "game_00000.npz", Episode({"pos": np.array([{"a": 1}], dtype=object)}, {}))
    assert not (tmp_path / "game_00000.npz").exists()


def test_zero_cycle_episode_round_trips(tmp_path, episode):
    arrays = {k: v[:1] for k, v in episode.arrays.items()}
    path = tmp_path / "game_00000.npz"
    write_episode(path, Episode(arrays, {**episode.meta, "cycles": 0}))
    back = read_episode(path)
    assert back.cycles == 0 and back.meta["cycles"] == 0
    assert check_episode(path)["cycles"] == 0


@pytest.mark.parametrize("key, value", [("version", True), ("cycles", False), ("sensor_seed", 1.5),
                                        ("params", [1]), ("format", None), ("cycles", -1)])
@pytest.mark.parametrize("reader", [read_episode, check_episode])
def test_sidecar_values_of_the_wrong_kind_are_refused(tmp_path, episode, key, value, reader):
    path = tmp_path / "game_00000.npz"
    write_episode(path, episode)
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta[key] = value
    side.write_text(json.dumps(meta))
    with pytest.raises(ValueError) as info:
        reader(path)
    msg = str(info.value)
    assert msg.startswith(f"{side}: ")
    expected = {"format": "not an ss2d-vision episode sidecar (format None)",
                "cycles": "sidecar key 'cycles' must be" if value is not False else "must be of type int, got False"}
    assert expected.get(key, f"sidecar key {key!r} must be of type") in msg
    if key == "cycles" and value == -1:
        assert msg.endswith("sidecar key 'cycles' must be >= 0, got -1")


def test_bad_params_message_and_missing_files(tmp_path, episode):
    path = tmp_path / "game_00000.npz"
    with pytest.raises(FileNotFoundError, match="episode not found: .*game_00000.npz"):
        read_episode(path)
    with pytest.raises(FileNotFoundError, match="episode not found"):
        check_episode(path)
    write_episode(path, episode)
    path.with_suffix(".json").unlink()
    with pytest.raises(ValueError, match=r"game_00000.npz: no sidecar game_00000.json \(an unfinished"):
        check_episode(path)
    write_episode(path, episode)
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["params"]["visible_distance"] = "far"
    side.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"^.*game_00000.json: bad params \(.*visible_distance"):
        read_episode(path)


def test_unknown_version_message(tmp_path, episode):
    path = tmp_path / "game_00000.npz"
    write_episode(path, episode)
    side = path.with_suffix(".json")
    side.write_text(json.dumps({**json.loads(side.read_text()), "version": 2}))
    with pytest.raises(ValueError, match=r"unknown episode version 2 \(this reader knows 1\)$"):
        read_episode(path)


def test_hash_mismatch_names_the_sidecar(tmp_path, episode):
    path = _pair(tmp_path, _npz(episode.arrays), episode.meta, hashed=False)
    side = path.with_suffix(".json")
    side.write_text(json.dumps({**episode.meta, "npz_sha256": "0" * 64}))
    for reader in (read_episode, check_episode):
        with pytest.raises(ValueError, match=r"game_00000.npz: the npz is not the one its sidecar game_00000.json "
                                             r"was written with \(a torn pair or a modified file\)$"):
            reader(path)


def test_hand_made_npz_in_both_npy_versions_is_checked_by_its_headers(tmp_path, episode):
    for version in ((1, 0), (2, 0)):
        path = _pair(tmp_path, _npz(episode.arrays, version), episode.meta)
        assert check_episode(path) == episode.meta  # no hash key left in the returned sidecar
        back = read_episode(path)
        assert back.meta == episode.meta
        np.testing.assert_array_equal(back.arrays["pos"], episode.arrays["pos"])


def test_npy_members_of_an_unknown_format_version_are_refused(tmp_path, episode):
    data = _npz(episode.arrays)
    buf = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as src, zipfile.ZipFile(buf, "w") as dst:
        for name in src.namelist():
            raw = src.read(name)
            if name == "vel.npy":
                raw = raw[:6] + b"\x03\x00" + raw[8:]  # magic \x93NUMPY then major, minor = 3.0
            dst.writestr(name, raw)
    path = _pair(tmp_path, buf.getvalue(), episode.meta)
    with pytest.raises(ValueError, match=r"game_00000.npz: corrupt or truncated episode \(.*version"):
        check_episode(path)


def test_check_episode_reads_the_npy_headers_of_every_array(tmp_path, episode):
    for name, bad in (("saw", np.zeros((T + 1, 22), bool)), ("score", np.zeros((T, 2), np.int16)),
                      ("play_mode", np.zeros((T + 1, 1), np.int8))):
        arrays = {**episode.arrays, name: bad}
        path = _pair(tmp_path, _npz(arrays), episode.meta)
        msg = f"array '{name}' has shape {tuple(bad.shape)}, expected ({T + 1},"
        with pytest.raises(ValueError, match=re.escape(msg)):
            check_episode(path)
    arrays = {k: v for k, v in episode.arrays.items() if k != "focus"}
    path = _pair(tmp_path, _npz(arrays), episode.meta)
    with pytest.raises(ValueError, match=r"game_00000.npz: episode lacks the array 'focus'$"):
        check_episode(path)


def test_shape_message_names_the_sidecar_cycles(tmp_path, episode):
    arrays = {**episode.arrays, "neck": np.zeros((T + 1, 23, 1))}
    path = _pair(tmp_path, _npz(arrays), episode.meta)
    with pytest.raises(ValueError, match=rf"game_00000.npz: array 'neck' has shape \({T + 1}, 23, 1\), expected "
                                         rf"\({T + 1}, 23\) \(the sidecar says {T} cycles\)$"):
        read_episode(path)


def test_old_sidecar_without_hash_is_read_in_full_by_check_episode(tmp_path, episode):
    arrays = {k: v.copy() for k, v in episode.arrays.items()}
    arrays["neck"][3, 5] = np.nan
    path = _pair(tmp_path, _npz(arrays), episode.meta, hashed=False)
    with pytest.raises(ValueError, match=r"game_00000.npz: array 'neck' holds NaN or inf \(first at cycle 3\)$"):
        check_episode(path)
    path = _pair(tmp_path, _npz(arrays), episode.meta, hashed=True)  # with the hash: headers only (documented)
    assert check_episode(path)["cycles"] == T


def test_first_bad_cycle_is_the_earliest(tmp_path, episode):
    arrays = {k: v.copy() for k, v in episode.arrays.items()}
    arrays["vel"][9, 0, 1] = np.inf
    arrays["vel"][2, 22, 0] = -np.inf
    path = _pair(tmp_path, _npz(arrays), episode.meta)
    with pytest.raises(ValueError, match=r"'vel' holds NaN or inf \(first at cycle 2\)"):
        read_episode(path)


def _not_npy_members(tmp_path, episode):
    """An npz whose ``.npy`` members are plain text (a foreign or damaged file)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name in episode.arrays:
            zf.writestr(f"{name}.npy", b"not an npy file at all")
    return _pair(tmp_path, buf.getvalue(), episode.meta)


def test_check_episode_refuses_members_that_are_not_npy(tmp_path, episode):
    path = _not_npy_members(tmp_path, episode)
    with pytest.raises(ValueError, match=r"game_00000.npz: corrupt or truncated episode \("):
        check_episode(path)


def test_read_episode_refuses_members_that_are_not_npy(tmp_path, episode):
    path = _not_npy_members(tmp_path, episode)
    with pytest.raises(ValueError, match=r"game_00000.npz: corrupt or truncated episode \("):
        read_episode(path)


# ------------------------------------------------------------------------------------- folders
def test_episode_paths_lists_complete_games_sorted(tmp_path, episode):
    for i in (3, 1, 2):
        write_episode(tmp_path / f"game_{i:05d}.npz", episode)
    (tmp_path / "game_00002.json").unlink()  # unfinished
    (tmp_path / "other_00009.npz").write_bytes(b"x")
    (tmp_path / "other_00009.json").write_text("{}")
    assert episode_paths(str(tmp_path)) == [tmp_path / "game_00001.npz", tmp_path / "game_00003.npz"]
    with pytest.raises(FileNotFoundError, match="data folder not found: .*nope"):
        episode_paths(tmp_path / "nope")
    with pytest.raises(FileNotFoundError, match="data folder not found"):
        episode_paths(tmp_path / "game_00001.npz")  # a file is not a folder


# ------------------------------------------------------------------------------------- replay
@pytest.mark.parametrize("bad", [[0], [23], [], [[1, 2]], [5, 0], [-1]])
def test_replay_refuses_observers_outside_1_to_22(episode, bad):
    with pytest.raises(ValueError, match=r"observers must be object indices 1\.\.22, got "):
        replay_observations(episode, bad)


def _live_slots(config, seed, observers, match_class=Match):
    """The live match's tracker rows of ``observers`` per cycle (the reference for the replay)."""
    live = match_class(config, seed=seed)
    rows = np.asarray(observers) - 1
    keys = ("pos", "vel", "body", "counts", "seen", "ident", "dist_error")

    def take():
        tr = live.tracker
        return {"pos": tr.pos[rows].copy(), "vel": tr.vel[rows].copy(), "body": tr.body[rows].copy(),
                "counts": tr.counts[:, rows].copy(), "seen": tr.seen[rows].copy(), "ident": tr.ident[rows].copy(),
                "dist_error": tr.dist_error[rows].copy()}

    out = [take()]
    for _ in range(config.max_cycles):
        live.step()
        out.append(take())
    return {k: np.stack([o[k] for o in out]) for k in keys}


@pytest.mark.parametrize("overrides", [{}, {"sensor_mode": "gaussian"},
                                       {"landmarks": True, "self_localization": True}])
def test_replay_of_a_subset_equals_the_live_trackers(overrides):
    config = MatchConfig(max_cycles=16, **overrides)
    e = record_game(config, seed=7)
    observers = [9, 2, 20]
    rep = replay_observations(e, np.array(observers))
    live = _live_slots(config, 7, observers)
    assert rep["counts"].dtype == np.int32 and rep["seen"].dtype == bool and rep["ident"].dtype == bool
    for k, v in live.items():
        assert rep[k].shape == v.shape, k
        np.testing.assert_array_equal(rep[k], v, err_msg=k)
    assert rep["seen"][1:].any()  # the check is not vacuous: players were seen


class _Focusing(Match):
    """A match whose players all ask for the focus point (7 m, -15 deg) from cycle 3 on."""

    def step(self, *a, **k):
        focus = np.full((23, 2), np.nan)
        if self.cycle >= 2:
            focus[1:] = [7.0, -15.0]
        super().step(focus=focus)


def test_replay_uses_the_recorded_focus_distance_and_direction(monkeypatch):
    config = MatchConfig(max_cycles=12)
    monkeypatch.setattr(ep_mod, "Match", _Focusing)
    e = record_game(config, seed=8)
    monkeypatch.undo()
    assert (e.arrays["focus"][-1, 1:, 0] == 7.0).all()
    assert np.allclose(e.arrays["focus"][-1, 1:, 1], np.deg2rad(-15.0))
    observers = [3, 14]
    rep = replay_observations(e, observers)
    for k, v in _live_slots(config, 8, observers, _Focusing).items():
        np.testing.assert_array_equal(rep[k], v, err_msg=k)


def test_replay_of_an_episode_without_the_sensor_keys_uses_the_defaults():
    """An older episode (or one made from an rcg log) may lack these keys: quantize, no landmarks."""
    config = MatchConfig(max_cycles=12)
    e = record_game(config, seed=9)
    meta = {k: v for k, v in e.meta.items() if k not in ("landmarks", "self_localization", "sensor_mode")}
    rep = replay_observations(Episode(e.arrays, meta), [4, 17])
    for k, v in _live_slots(config, 9, [4, 17]).items():
        np.testing.assert_array_equal(rep[k], v, err_msg=k)
