"""``ss2d generate --from-rcg``: episodes of real games carry the real game's hearing.

Slices of real games (tests/data): ``game1_first200.rcg.gz`` with its ``.rcl.gz`` (200 frames)
and ``hear_game0`` (300 frames of game0, with what l_9 and r_1 really heard).
"""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.io.episodes import Episode, check_episode, read_episode, replay_observations, write_episode
from ss2d_env.io.rcg import rcg_episodes as _rcg_episodes
from ss2d_env.io.rcg import rcl_beside, read_rcg
from ss2d_env.io.rcl import RclCommand, read_rcl
from ss2d_env.realgames.check_hear import model_heard, model_heard_logs, read_heard

DATA = Path(__file__).parent / "data"
GAME1 = DATA / "game1_first200.rcg.gz"
GAME1_RCL = DATA / "game1_first200.rcl.gz"
HEAR0 = DATA / "hear_game0"
ALL = np.arange(1, 23)
# sha256 of replay_observations(rcg_episodes(<game1 slice without its rcl>)[0], 1..22), every
# output array in name order, computed with the code before episodes carried hearing
DEAF_REPLAY_SHA256 = "838eb874baeb544ceb87707259418cf517917f200f29b7fde5642e4279fff1dd"


def rcg_episodes(path, **kw):
    """The episodes with the hearing rules, as the commands pass them (io does not import realgames)."""
    return _rcg_episodes(path, hearing=model_heard_logs, **kw)


@pytest.fixture(scope="module")
def game1():
    return rcg_episodes(GAME1)[0]


def _digest(rep: dict) -> str:
    h = hashlib.sha256()
    for k in sorted(rep):
        h.update(k.encode())
        h.update(np.ascontiguousarray(rep[k]).tobytes())
    return h.hexdigest()


def _heard_until(ep: Episode, t: int) -> Episode:
    """``ep`` with its hearing kept on frames < ``t`` only."""
    arr = dict(ep.arrays)
    spk = arr["heard_rcl_speaker"].copy()
    spk[t:] = -1
    arr["heard_rcl_speaker"] = spk
    return Episode(arr, ep.meta)


def test_rcl_beside():
    assert rcl_beside(GAME1) == GAME1_RCL
    assert rcl_beside(HEAR0 / "raw" / "game.rcg.gz") == HEAR0 / "raw" / "game.rcl.gz"
    assert rcl_beside(DATA / "game0_first200.rcl.gz") is None  # not a game log


def test_episode_holds_hearing(game1, tmp_path):
    a, n = game1.arrays, game1.cycles + 1
    spk, text = a["heard_rcl_speaker"], a["heard_rcl_text"]
    assert spk.shape == text.shape == (n, 23) and spk.dtype == np.int8 and text.dtype.kind == "S"
    assert game1.meta["hearing"]["source"] == "rcl" and game1.meta["hearing"]["rcl"] == str(GAME1_RCL)
    assert "hearing_note" not in game1.meta
    assert (spk[:, 0] == -1).all()  # the ball hears nothing
    heard = spk >= 0
    li = np.nonzero(heard)[1]
    assert ((spk[heard] - 1) // 11 == (li - 1) // 11).all()  # teammates only (hear_opponent_audio off)
    assert (spk[heard] != li).all()
    assert (text[heard] != b"").all() and (text[~heard] == b"").all()
    assert heard[:, 2:12].mean() > 0.8 and heard[:, 13:].mean() > 0.8  # about one message per cycle
    assert game1.meta["hearing"]["messages"] == int(heard.sum())
    # what compare-beliefs --hear model gives the same listener (the same rules, seed 0)
    got = {(int(f), int(spk[f, 9]), bytes(text[f, 9]).decode()) for f in np.flatnonzero(heard[:, 9])}  # l_: unum
    want = {(h.frame, h.unum, h.text) for h in model_heard(_game_dir(tmp_path), "l_9") if h.frame < n}
    assert got == want
    # written and read back, checked; small
    path = tmp_path / "ep" / "game_00000.npz"
    path.parent.mkdir()
    write_episode(path, game1)
    back = read_episode(path)
    np.testing.assert_array_equal(back.arrays["heard_rcl_speaker"], spk)
    np.testing.assert_array_equal(back.arrays["heard_rcl_text"], text)
    assert check_episode(path)["hearing"]["source"] == "rcl"
    deaf = tmp_path / "deaf.npz"
    write_episode(deaf, Episode({k: v for k, v in a.items() if not k.startswith("heard_rcl")}, game1.meta))
    assert path.stat().st_size - deaf.stat().st_size < 40_000  # < 200 B a frame for 22 listeners


def _game_dir(tmp_path: Path) -> Path:
    """A game folder (raw/game.rcg.gz, raw/game.rcl.gz) of the game1 slice."""
    d = tmp_path / "game1"
    if not d.exists():
        (d / "raw").mkdir(parents=True)
        shutil.copy(GAME1, d / "raw" / "game.rcg.gz")
        shutil.copy(GAME1_RCL, d / "raw" / "game.rcl.gz")
    return d


@pytest.mark.parametrize("name,listener", [("l_9", 9), ("r_1", 12)])
def test_hearing_is_what_the_real_players_heard(name, listener):
    """hear_game0: a message in exactly the frames the real player heard one; the same one but on random picks."""
    a = rcg_episodes(HEAR0 / "raw" / "game.rcg.gz")[0].arrays
    real = {h.frame: (h.unum, h.text) for h in read_heard(HEAR0 / f"heard_{name}.txt.gz")
            if h.kind == "our" and h.frame >= 0}
    spk, text = a["heard_rcl_speaker"][:, listener], a["heard_rcl_text"][:, listener]
    ours = {f: ((int(spk[f]) - 1) % 11 + 1, bytes(text[f]).decode()) for f in np.flatnonzero(spk >= 0)}
    assert set(ours) == set(real)
    same = sum(ours[f] == real[f] for f in real) / len(real)
    assert same > 0.85  # the rest: the server's random pick among several teammates (not in the logs)


def test_hand_case_heard_players_rows(game1):
    """Frame 60 (cycle 61): l_9 hears l_2's say of cycle 60, ``RZ*hXe+zoE`` (rcl: ``60,0 Recv HELIOS_L_2: ...``).

    librcsc decodes it (l_2's team frame = the global frame for the left side) into l_7 at
    (3.57, -18.25), r_5 at (18.06, -22.03) and r_7 at (7.98, 5.06), no velocities. Before the
    message (after its see of that cycle) l_9 last saw l_7 6 cycles ago and r_7 5 cycles ago:
    seen_pos_count >= 2, so both slots take the heard position with pos_count 1, seen_pos_count
    and vel unchanged. It saw r_5 1 cycle ago, 6.1 m from the heard position (< 20 m): kept.
    Frame 140: l_9 hears l_6's ``B1<Uo)sV)X``: the ball (the tracker ignores it) and l_6 at
    (25.5, -12.0), seen 1 cycle ago but 25 m from l_9's position (> 20 m): replaced.
    """
    say = [c for c in read_rcl(GAME1_RCL) if isinstance(c, RclCommand) and c.name == "say" and c.team == "HELIOS_L"
           and c.unum == 2 and c.cycle == 60]
    assert [c.args for c in say] == ["RZ*hXe+zoE"]
    frames = list(read_rcg(GAME1)[1])
    assert frames[60].cycle == 61
    a = game1.arrays
    assert (a["heard_rcl_speaker"][60, 9], a["heard_rcl_text"][60, 9]) == (2, b"RZ*hXe+zoE")
    assert (a["heard_rcl_speaker"][140, 9], a["heard_rcl_text"][140, 9]) == (6, b"B1<Uo)sV)X")
    before = replay_observations(_heard_until(game1, 60), [9])
    after = replay_observations(_heard_until(game1, 61), [9])
    for k in ("pos", "vel", "counts"):
        np.testing.assert_array_equal(before[k][:60], after[k][:60])
    spc, pc = before["counts"][60, 1, 0], before["counts"][60, 0, 0]
    assert (spc[7], spc[18], spc[16]) == (6, 5, 1)
    np.testing.assert_allclose(after["heard_pos"][60, 0, [7, 16, 18]], [[3.57, -18.25], [18.06, -22.03], [7.98, 5.06]])
    assert np.isnan(after["heard_vel"][60, 0, [7, 16, 18]]).all()
    np.testing.assert_allclose(after["pos"][60, 0, 7], [3.57, -18.25])
    np.testing.assert_allclose(after["pos"][60, 0, 18], [7.98, 5.06])
    assert after["counts"][60, 0, 0, 7] == after["counts"][60, 0, 0, 18] == 1
    np.testing.assert_array_equal(after["counts"][60, 1:, 0], before["counts"][60, 1:, 0])
    np.testing.assert_array_equal(after["vel"][60], before["vel"][60])
    np.testing.assert_array_equal(after["pos"][60, 0, 16], before["pos"][60, 0, 16])  # seen 1 cycle ago, near
    assert pc[7] == 6 and after["heard_from"][60, 0, 7] == 2 and after["heard_count"][60, 0, 7] == 0
    others = np.setdiff1d(np.arange(23), [7, 18])
    np.testing.assert_array_equal(after["pos"][60, 0, others], before["pos"][60, 0, others])
    np.testing.assert_array_equal(after["counts"][60, 0, 0, others], before["counts"][60, 0, 0, others])
    b140 = replay_observations(_heard_until(game1, 140), [9])
    a140 = replay_observations(_heard_until(game1, 141), [9])
    assert b140["counts"][140, 1, 0, 6] == 1
    assert np.hypot(*(a140["heard_pos"][140, 0, 6] - b140["pos"][140, 0, 9])) > 20
    np.testing.assert_allclose(a140["pos"][140, 0, 6], [25.5, -12.0])
    np.testing.assert_array_equal(a140["pos"][140, 0, 0], b140["pos"][140, 0, 0])  # the ball: not the tracker's
    assert np.isfinite(a140["heard_pos"][140, 0, 0]).all()  # (but in the heard arrays)


@pytest.mark.parametrize("t", [60, 140])
def test_every_listener_follows_the_hear_rule(game1, t):
    """At frame t, for all 22 listeners: with that frame's messages = the rule applied to the slots without them."""
    before = replay_observations(_heard_until(game1, t), ALL)
    after = replay_observations(_heard_until(game1, t + 1), ALL)
    hp, hv = after["heard_pos"][t], after["heard_vel"][t]  # (22, 23, 2)
    pos, vel, counts = before["pos"][t].copy(), before["vel"][t].copy(), before["counts"][t].copy()
    spc = counts[1]
    me = pos[np.arange(22), ALL]  # the listeners' own positions
    heard = np.isfinite(hp).all(axis=2)
    heard[:, 0] = False
    heard[np.arange(22), ALL] = False
    far = np.hypot(*(hp - me[:, None]).transpose(2, 0, 1)) > 20.0
    ok = heard & ((spc >= 2) | ((spc > 0) & far))
    assert ok.sum() > 10 and (heard & ~ok).any()  # both outcomes occur
    pos[ok] = hp[ok]
    counts[0][ok] = 1
    v_ok = ok & np.isfinite(hv).all(axis=2)
    vel[v_ok] = hv[v_ok]
    counts[2][v_ok] = 1
    np.testing.assert_array_equal(after["pos"][t], pos)
    np.testing.assert_array_equal(after["vel"][t], vel)
    np.testing.assert_array_equal(after["counts"][t], counts)
    np.testing.assert_array_equal(after["body"][t], before["body"][t])


def test_replay_with_hearing_changes_rows(game1):
    rep = replay_observations(game1, [9])
    deaf = replay_observations(Episode({k: v for k, v in game1.arrays.items() if not k.startswith("heard_rcl")},
                                       game1.meta), [9])
    c = rep["counts"][:, :, 0]
    known = c[:, 0] < COUNT_MAX
    assert (known & (c[:, 0] < c[:, 1]))[:, 1:].mean() > 0.05  # rows last updated by hearing
    assert "heard_pos" not in deaf and not (deaf["counts"][:, 0] < deaf["counts"][:, 1]).any()
    assert (rep["pos"] != deaf["pos"]).any()


def test_without_rcl_replays_as_before(tmp_path, game1):
    alone = tmp_path / GAME1.name
    shutil.copy(GAME1, alone)  # no .rcl beside it
    ep = rcg_episodes(alone)[0]
    assert not any(k.startswith("heard") for k in ep.arrays)
    assert "hearing" not in ep.meta and "no text log" in ep.meta["hearing_note"]
    assert str(alone) in ep.meta["hearing_note"]
    for k, v in ep.arrays.items():
        np.testing.assert_array_equal(v, game1.arrays[k])
    rep = replay_observations(ep, ALL)
    assert _digest(rep) == DEAF_REPLAY_SHA256
    none = rcg_episodes(GAME1, rcl=None)[0]
    assert "heard_rcl_speaker" not in none.arrays and "no text log given" in none.meta["hearing_note"]


def test_truncated_rcl_is_one_line_error(tmp_path):
    shutil.copy(GAME1, tmp_path / "g.rcg.gz")
    raw = GAME1_RCL.read_bytes()
    bad = tmp_path / "g.rcl.gz"
    bad.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ValueError) as exc:
        rcg_episodes(tmp_path / "g.rcg.gz")
    msg = str(exc.value)
    assert str(bad) in msg and "\n" not in msg and "truncated" in msg
    with pytest.raises(FileNotFoundError, match="nope.rcl"):
        rcg_episodes(GAME1, rcl=tmp_path / "nope.rcl")


def test_one_hearing_array_without_the_other_is_refused(tmp_path, game1):
    path = tmp_path / "game_00000.npz"
    write_episode(path, Episode({k: v for k, v in game1.arrays.items() if k != "heard_rcl_text"}, game1.meta))
    with pytest.raises(ValueError, match="heard_rcl_text"):
        read_episode(path)
    with pytest.raises(ValueError, match="heard_rcl_text"):
        check_episode(path)
    arr = dict(game1.arrays)
    arr["heard_rcl_speaker"] = arr["heard_rcl_speaker"].copy()
    arr["heard_rcl_speaker"][3, 4] = 40
    write_episode(path, Episode(arr, game1.meta))
    with pytest.raises(ValueError, match="object indices"):
        read_episode(path)


def test_generate_from_rcg_notes_logs_without_rcl(tmp_path, capsys):
    from ss2d_env.study.generate import generate_from_rcg

    src = tmp_path / "logs"
    (src / "a").mkdir(parents=True)
    (src / "b").mkdir()
    shutil.copy(GAME1, src / "a" / "game.rcg.gz")
    shutil.copy(GAME1_RCL, src / "a" / "game.rcl.gz")
    shutil.copy(GAME1, src / "b" / "game.rcg.gz")
    res = generate_from_rcg(src, tmp_path / "out", hearing=model_heard_logs)
    err = capsys.readouterr().err
    notes = [line for line in err.splitlines() if line.startswith("note:")]
    assert notes == [f"note: no text log (.rcl) beside {src / 'b' / 'game.rcg.gz'}: its episodes have no hearing"]
    assert res["no_hearing"] == [str(src / "b" / "game.rcg.gz")]
    assert json.loads((tmp_path / "out" / "dataset.json").read_text())["no_hearing"] == res["no_hearing"]
    assert "heard_rcl_speaker" in read_episode(tmp_path / "out" / "game_00000.npz").arrays
    assert "heard_rcl_speaker" not in read_episode(tmp_path / "out" / "game_00001.npz").arrays


def test_without_the_rules_an_episode_has_no_hearing_and_says_why():
    ep = _rcg_episodes(GAME1)[0]
    assert "heard_rcl_speaker" not in ep.arrays and "no hearing rules given" in ep.meta["hearing_note"]
