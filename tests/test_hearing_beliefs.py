"""The world model hears: helios's hear rules by hand, the heard feed on the game0 slice, compare-beliefs."""

from __future__ import annotations

import gzip
import json
import shutil

import numpy as np
import pytest

from estimators.base import COUNT_MAX, Observation
from estimators.helios import Helios
from ss2d_env.core.params import ServerParams
from ss2d_env.io.rcg import PLAYER_FIELDS, read_rcg
from ss2d_env.realgames.compare_beliefs import agreement_table, compare_beliefs
from ss2d_env.realgames.heard_feed import HeardInput, heard_feed

from .conftest import DATA, shared_file

SLICE = DATA / "hear_game0"
ME = 9  # observer l_9
P = ServerParams()


def _obs(cycle, seen=(), pos=None, pos_count=None, heard=None, heard_from=None, heard_vel=None, heard_pass=False):
    """A hand-made observation: the observer at (0, 0), objects in ``seen`` seen at ``pos``."""
    p = np.full((23, 2), np.nan)
    p[ME] = 0.0
    pc = np.full(23, COUNT_MAX) if pos_count is None else np.asarray(pos_count)
    s = np.zeros(23, bool)
    for j in seen:
        p[j] = pos[j]
        s[j] = True
    s[ME] = True
    pc = pc.copy()
    pc[ME] = 0
    hp = None
    hv = hf = None
    if heard is not None:
        hp = np.full((23, 2), np.nan)
        hv = np.full((23, 2), np.nan)
        hf = np.full(23, -1)
        for j, xy in heard.items():
            hp[j] = xy
            hf[j] = (heard_from or {}).get(j, 5)
        for j, v in (heard_vel or {}).items():
            hv[j] = v
    v = np.where(s[:, None], 0.0, np.nan)
    return Observation(cycle, ME, p, v, np.zeros(23), pc, np.where(s, 0, COUNT_MAX), pc.copy(), s, s.copy(),
                       saw=False, heard_pos=hp, heard_vel=hv, heard_count=None, heard_from=hf, heard_pass=heard_pass)


def _counts(seen_at, cycle):
    pc = np.full(23, COUNT_MAX)
    for j, c in seen_at.items():
        pc[j] = cycle - c
    return pc


def _seen_then_heard(target, seen_xy, heard_cycle, heard_xy):
    """Object ``target`` seen at cycle 0 at ``seen_xy`` (still), heard at ``heard_cycle``."""
    h = Helios()
    h.reset(params=P)
    pos = {target: np.array(seen_xy, float)}
    h.update(_obs(0, seen=[target], pos=pos, pos_count=_counts({target: 0}, 0)))
    for c in range(1, heard_cycle):
        h.update(_obs(c, pos_count=_counts({target: 0}, c)))
    h.update(_obs(heard_cycle, pos_count=_counts({target: 0}, heard_cycle), heard={target: heard_xy}))
    return h


def test_heard_player_overwrites_after_two_unseen_cycles():
    # teammate 5 seen at (10, 0), 10 m away: heard after 1 cycle -> kept; after 2 -> replaced
    h1 = _seen_then_heard(5, (10.0, 0.0), 1, (12.0, 3.0))
    assert h1.predict().pos[5] == pytest.approx([10.0, 0.0])
    h2 = _seen_then_heard(5, (10.0, 0.0), 2, (12.0, 3.0))
    assert h2.predict().pos[5] == pytest.approx([12.0, 3.0])


def test_heard_player_overwrites_after_one_cycle_beyond_20m():
    h = _seen_then_heard(5, (25.0, 0.0), 1, (27.0, 1.0))
    assert h.predict().pos[5] == pytest.approx([27.0, 1.0])
    h = _seen_then_heard(5, (19.0, 0.0), 1, (21.0, 1.0))  # within 20 m: kept
    assert h.predict().pos[5] == pytest.approx([19.0, 0.0])


def test_heard_update_sets_pos_count_one():
    # seen 8 cycles ago (0.8 m/cycle reach * 8), heard now: error as for pos_count 1, then 2
    h = _seen_then_heard(20, (10.0, 0.0), 8, (11.0, 0.0))
    assert h.predict().error[20] == pytest.approx(P.player_speed_max * 1)
    h.update(_obs(9, pos_count=_counts({20: 0}, 9)))
    assert h.predict().error[20] == pytest.approx(P.player_speed_max * 2)
    # the heard position is not forgotten at the sight count 30 (librcsc's count restarted at 1)
    for c in range(10, 32):
        h.update(_obs(c, pos_count=_counts({20: 0}, c)))
    assert h.predict().error[20] == pytest.approx(P.player_speed_max * 24)  # cycle 31: 31 - 8 + 1


def test_never_seen_player_is_created_where_heard_and_self_is_ignored():
    h = Helios()
    h.reset(params=P)
    assert np.isnan(h.predict().pos[14]).all()
    h.update(_obs(0, heard={14: (-30.0, 5.0), ME: (40.0, 40.0)}))
    est = h.predict()
    assert est.pos[14] == pytest.approx([-30.0, 5.0])
    assert est.pos[ME] == pytest.approx([0.0, 0.0])


def test_seen_this_cycle_is_not_overwritten():
    h = Helios()
    h.reset(params=P)
    pos = {3: np.array([30.0, 0.0])}
    h.update(_obs(0, seen=[3], pos=pos, pos_count=_counts({3: 0}, 0), heard={3: (35.0, 0.0)}))
    assert h.predict().pos[3] == pytest.approx([30.0, 0.0])


def _ball(heard_cycle, heard_xy, *, seen_xy=(10.0, 0.0), sender_xy=None, vel=None):
    """Ball seen at cycle 0 (still), heard at ``heard_cycle`` from l_5 (seen at ``sender_xy``)."""
    h = Helios()
    h.reset(params=P)
    pos = {0: np.array(seen_xy, float)}
    seen = [0]
    at = {0: 0}
    if sender_xy is not None:
        pos[5] = np.array(sender_xy, float)
        seen.append(5)
        at[5] = 0
    h.update(_obs(0, seen=seen, pos=pos, pos_count=_counts(at, 0)))
    for c in range(1, heard_cycle):
        h.update(_obs(c, pos_count=_counts(at, c)))
    h.update(_obs(heard_cycle, pos_count=_counts(at, heard_cycle), heard={0: heard_xy}, heard_from={0: 5},
                  heard_vel=None if vel is None else {0: vel}))
    return h


def test_ball_heard_rules():
    # pos_count 5: replaced, with the heard velocity
    h = _ball(5, (11.0, 0.0), sender_xy=(40.0, 0.0), vel=(1.0, 0.0))
    assert h.predict().pos[0] == pytest.approx([11.0, 0.0])
    assert h.predict().vel[0] == pytest.approx([1.0, 0.0])
    # pos_count 2, sender 30 m from the ball (farther than the listener, 10 m): kept when the
    # heard position is within 0.05 * 30 + 1 = 2.5 m, replaced beyond
    assert _ball(2, (12.4, 0.0), sender_xy=(40.0, 0.0)).predict().pos[0] == pytest.approx([10.0, 0.0])
    assert _ball(2, (12.6, 0.0), sender_xy=(40.0, 0.0)).predict().pos[0] == pytest.approx([12.6, 0.0])
    # pos_count 2, sender nearer the ball than 0.95 x the listener: replaced even if close
    assert _ball(2, (10.5, 0.0), sender_xy=(12.0, 0.0)).predict().pos[0] == pytest.approx([10.5, 0.0])
    # pos_count 1, ball within the visible distance: kept
    assert _ball(1, (10.5, 0.0), sender_xy=(12.0, 0.0)).predict().pos[0] == pytest.approx([10.0, 0.0])


def test_ball_pass_sets_velocity_while_unseen():
    h = Helios()
    h.reset(params=P)
    pos = {0: np.array([10.0, 0.0])}
    h.update(_obs(0, seen=[0], pos=pos, pos_count=_counts({0: 0}, 0)))
    h.update(_obs(1, pos_count=_counts({0: 0}, 1), heard={0: (10.2, 0.0)}, heard_vel={0: (2.0, 0.5)},
                  heard_pass=True))
    est = h.predict()
    assert est.pos[0] == pytest.approx([10.2, 0.0])
    assert est.vel[0] == pytest.approx([2.0, 0.5])


def test_empty_heard_input_changes_nothing():
    """All-NaN heard arrays give exactly the sight-only estimate over a run with moves and gaps."""
    rng = np.random.default_rng(3)
    a, b = Helios(), Helios()
    a.reset(params=P)
    b.reset(params=P)
    seen_at = {}
    truth = rng.uniform(-30, 30, (23, 2))
    for c in range(60):
        truth += rng.normal(0, 0.3, truth.shape)
        seen = [j for j in range(23) if j != ME and rng.random() < 0.3]
        seen_at.update(dict.fromkeys(seen, c))
        pos = {j: truth[j] for j in seen}
        o1 = _obs(c, seen=seen, pos=pos, pos_count=_counts(seen_at, c))
        o2 = _obs(c, seen=seen, pos=pos, pos_count=_counts(seen_at, c), heard={})
        a.update(o1)
        b.update(o2)
        ea, eb = a.predict(), b.predict()
        np.testing.assert_array_equal(ea.pos, eb.pos)
        np.testing.assert_array_equal(ea.vel, eb.vel)
        np.testing.assert_array_equal(ea.error, eb.error)


# ---------------------------------------------------------------- the feed on the game0 slice

def _our_lines(path):
    """Teammate hear lines on frames >= 0 and own lines, counted from the text."""
    our = own = 0
    with gzip.open(path, "rt", encoding="latin-1") as fh:
        for line in fh:
            frame, _, _, msg = line.rstrip("\n").split("\t", 3)
            if int(frame) < 0:
                continue
            our += " our " in msg
            own += msg.split(" ")[2] == "self"
    return our, own


def _truth():
    _, frames = read_rcg(SLICE / "raw" / "game.rcg.gz")
    x, y = PLAYER_FIELDS.index("x"), PLAYER_FIELDS.index("y")
    out = []
    for fr in frames:
        pos = np.zeros((23, 2))
        pos[0] = fr.ball[:2]
        pos[1:] = fr.players[:, [x, y]]
        out.append(pos)
    return np.array(out)


@pytest.mark.parametrize("listener,me", [("l_9", 9), ("r_1", 12)])
def test_feed_counts_frames_and_positions_near_truth(listener, me):
    path = SLICE / f"heard_{listener}.txt.gz"
    feed = heard_feed(path, listener)
    our, own = _our_lines(path)
    assert feed.counts["messages"] == our > 100
    assert feed.counts["self_ignored"] == own > 10
    assert feed.counts["decoded"] + feed.counts["partial"] + feed.counts["failed"] == our
    assert feed.counts["decode_rate"] > 0.99
    truth = _truth()
    err = {"player": [], "ball": []}
    for f, objs in feed.frames.items():
        for o in objs:
            assert o.index != me and 1 <= o.sender <= 22 and o.sender != me
            assert (o.sender <= 11) == (me <= 11)  # only teammates speak
            # heard in frame f: the speaker's view of the previous cycle
            err["ball" if o.index == 0 else "player"].append(np.hypot(*(np.array(o.pos) - truth[f - 1, o.index])))
    # in the global frame (a right-side listener's items rotated back): near the truth
    assert np.median(err["player"]) < 1.0
    assert np.median(err["ball"]) < 1.0


def test_heard_input_counts():
    feed = heard_feed(SLICE / "heard_l_9.txt.gz", "l_9")
    hi = HeardInput()
    first = min(feed.frames)
    for _ in range(first):
        pos, vel, count, sender = hi.step([])
        assert np.isnan(pos).all() and (sender == -1).all()
    pos, vel, count, sender = hi.step(feed.frames[first])
    got = {o.index for o in feed.frames[first]}
    assert set(np.nonzero(count == 0)[0]) == got
    assert all(np.isfinite(pos[j]).all() for j in got)
    pos, vel, count, sender = hi.step([])
    assert (count[list(got)] == 1).all() and np.isnan(pos).all()


def test_feed_bad_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        heard_feed(tmp_path / "heard_l_9.txt.gz", "l_9")
    bad = tmp_path / "heard_l_9.txt.gz"
    with gzip.open(bad, "wt") as fh:
        fh.write("0\t1\t0\t(hear 1 111 our 1 \"PajQs9\")\nnot a line\n")
    with pytest.raises(ValueError, match="heard_l_9.txt.gz:2"):
        heard_feed(bad, "l_9")


# ---------------------------------------------------------------- compare-beliefs hears

@pytest.fixture(scope="module")
def slice_runs(tmp_path_factory):
    out = {}
    for hear in ("recorded", "off"):
        d = tmp_path_factory.mktemp(f"cb_{hear}")
        out[hear] = compare_beliefs(SLICE, ["l_9", "r_1"], ["helios", "last_seen"], d, progress=False, hear=hear)
        out[hear + "_dir"] = d
    d = tmp_path_factory.mktemp("cb_sight_tracker")
    out["sight_tracker"] = compare_beliefs(SLICE, ["l_9", "r_1"], ["helios", "last_seen"], d, progress=False,
                                           hear="recorded", hear_tracker=False)
    return out


def test_compare_beliefs_hearing_closes_the_gap(slice_runs):
    rec, off = slice_runs["recorded"], slice_runs["off"]
    assert rec["hearing"]["l_9"]["mode"] == "recorded" and off["hearing"]["l_9"]["mode"] == "off"
    assert rec["hearing"]["r_1"]["counts"]["messages"] == _our_lines(SLICE / "heard_r_1.txt.gz")[0]
    for b in ("1", "2", "3", "6-10"):
        assert rec["players"]["pos_count"][b]["helios"]["mean"] < 0.9 * off["players"]["pos_count"][b]["helios"]["mean"]
        assert rec["agreement"]["helios"][b]["within_1m"] > off["agreement"]["helios"][b]["within_1m"] + 0.05
    # last_seen does not hear by itself: with a sight-only tracker it is the same either way ...
    sight = slice_runs["sight_tracker"]
    for b in rec["players"]["pos_count"]:
        assert sight["players"]["pos_count"][b]["last_seen"] == off["players"]["pos_count"][b]["last_seen"]
    # ... and the hearing tracker (heard positions in its slots, librcsc's rule) helps it where heard
    for b in ("1", "2", "3", "6-10"):
        assert rec["players"]["pos_count"][b]["last_seen"]["mean"] < off["players"]["pos_count"][b]["last_seen"]["mean"]


def test_the_hearing_tracker_beats_the_sight_only_one(slice_runs):
    rec, sight = slice_runs["recorded"], slice_runs["sight_tracker"]
    # the heard positions centre the association gates: numberless sightings keep their identity
    for b in ("0", "1", "2"):
        assert rec["players"]["pos_count"][b]["helios"]["mean"] < sight["players"]["pos_count"][b]["helios"]["mean"]
        assert rec["agreement"]["helios"][b]["within_1m"] >= sight["agreement"]["helios"][b]["within_1m"]


def test_compare_beliefs_agreement_and_roles(slice_runs):
    s = slice_runs["recorded"]
    for b, cell in s["agreement"]["helios"].items():
        assert cell["n"] == s["players"]["pos_count"][b]["helios"]["n"]
    n_goalie = sum(c["helios"]["n"] for c in s["observers"]["r_1"]["players"].values())
    n_field = sum(c["helios"]["n"] for c in s["observers"]["l_9"]["players"].values())
    assert s["goalie"]["rows"] == n_goalie > 0 and s["field"]["rows"] == n_field > 0
    assert s["field"]["players"] == s["observers"]["l_9"]["players"]
    written = json.loads((slice_runs["recorded_dir"] / "summary.json").read_text())
    assert written["agreement"] == s["agreement"]
    assert "agreement with the real belief" in (slice_runs["recorded_dir"] / "summary.md").read_text()


def test_agreement_table_by_hand():
    t = agreement_table(np.array([0, 0, 0, 1, 7]), {"x": np.array([0.5, 2.0, np.nan, 0.9, 3.0])})
    assert t["x"]["0"] == {"median": 2.0, "within_1m": pytest.approx(1 / 3), "n": 3}
    assert t["x"]["1"] == {"median": 0.9, "within_1m": 1.0, "n": 1}
    assert t["x"]["6-10"]["median"] == 3.0 and t["x"]["2"] == {"median": None, "within_1m": None, "n": 0}


def test_default_hears_where_a_file_exists(tmp_path):
    game = tmp_path / "game"
    shutil.copytree(SLICE, game)
    (game / "heard_r_1.txt.gz").unlink()
    s = compare_beliefs(game, ["l_9", "r_1"], ["helios"], tmp_path / "out", progress=False, score_frames=(0, 50))
    assert s["hearing"]["l_9"]["mode"] == "recorded"
    # no heard file for r_1: the hearing model from the rcl's says (the folder has the rcl)
    assert s["hearing"]["r_1"]["mode"] == "model" and "heard_r_1" in s["hearing"]["r_1"]["note"]
    assert s["hearing"]["r_1"]["counts"]["messages"] > 0
    with pytest.raises(ValueError, match="hear must be one of"):
        compare_beliefs(game, ["l_9"], ["helios"], tmp_path / "out2", progress=False, hear="bogus")
    # without the rcl the default cannot model hearing: off, with a note
    for f in (game / "raw").glob("game.rcl*"):
        f.unlink()
    s = compare_beliefs(game, ["r_1"], ["helios"], tmp_path / "out3", progress=False, score_frames=(0, 50))
    assert s["hearing"]["r_1"]["mode"] == "off" and "not hearing" in s["hearing"]["r_1"]["note"]


def test_the_hearing_model_delivers_what_the_real_player_heard():
    from ss2d_env.realgames.check_hear import model_heard, read_heard

    model = model_heard(SLICE, "l_9", seed=0)
    real = {(h.frame, h.unum, h.text) for h in read_heard(SLICE / "heard_l_9.txt.gz") if h.kind == "our"}
    got = {(m.frame, m.unum, m.text) for m in model}
    assert all(m.kind == "our" and 1 <= m.unum <= 11 for m in model)
    # the rules decide most deliveries; the server's random picks among several speakers may differ
    assert len(got & real) >= 0.9 * len(real) and len(got & real) >= 0.9 * len(got)
    assert model == model_heard(SLICE, "l_9", seed=0)  # seeded


def test_compare_beliefs_with_the_hearing_model(slice_runs, tmp_path):
    s = compare_beliefs(SLICE, ["l_9", "r_1"], ["helios", "last_seen"], tmp_path / "m", progress=False, hear="model")
    off, rec = slice_runs["off"], slice_runs["recorded"]
    assert s["hearing"]["l_9"]["mode"] == "model" and s["hearing"]["l_9"]["counts"]["messages"] > 0
    for b in ("1", "2", "3"):
        m, o, r = (x["players"]["pos_count"][b]["helios"]["mean"] for x in (s, off, rec))
        assert m < 0.9 * o and abs(m - r) < 0.25 * r  # as good as the recorded hearing, far better than none


def test_cli_hear_option(tmp_path):
    from ss2d_env.cli import main

    out = tmp_path / "out"
    assert main(["rcg", "compare-beliefs", str(SLICE), "--observers", "l_9", "--estimators", "helios",
                 "--out", str(out), "--hear", "off", "--score-frames", "0:50"]) == 0
    assert json.loads((out / "summary.json").read_text())["hearing"]["l_9"]["mode"] == "off"


def test_full_game0_l9_hearing():
    """The full game0, observer l_9, its recorded hearing (about 25 s)."""
    game = shared_file("helios_games", "game0", "heard_l_9.txt.gz").parent
    s = compare_beliefs(game, ["l_9"], ["helios"], "/tmp/ss2d_test_full_game0_l9", progress=False)
    assert s["hearing"]["l_9"]["counts"]["decode_rate"] > 0.99
    real = s["players"]["pos_count"]
    ours = {b: real[b]["helios"]["mean"] / real[b]["real_belief"]["mean"] for b in real}
    # reached (see docs/hear.md): within 1.5x of the real belief at pos_count 1-5
    assert all(ours[b] < 1.5 for b in ("1", "2", "3", "4", "5")), ours
    assert s["agreement"]["helios"]["1"]["within_1m"] > 0.6
