"""Say message formats: known answers, round trips, bad inputs, and real HELIOS says against the truth."""

from __future__ import annotations

import csv
import gzip
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ss2d_env.core import audio_codec as ac
from ss2d_env.core.say_messages import (
    SAY_FORMATS,
    Ball,
    BallGoalie,
    BallPlayer,
    Dribble,
    Goalie,
    GoalieAndPlayer,
    Intercept,
    Opponent,
    Pass,
    PassRequest,
    Players,
    Recovery,
    SayDecodeError,
    Self,
    Stamina,
    Teammate,
    WaitRequest,
    decode_say,
    encode_say,
    to_global,
)
from ss2d_env.realgames.says import decode_says, says_in_game_dir

from .conftest import DATA, shared_file

RCL = DATA / "game0_first200.rcl.gz"
TRUTH = DATA / "game0_truth_first200.npz"

# header -> length (header included), from librcsc's say_message_parser.h slength()
LIBRCSC_LENGTHS = {"b": 6, "p": 10, "i": 3, "g": 5, "e": 8, "o": 2, "d": 2, "w": 1, "F": 2, "h": 4, "s": 2,
                   "r": 2, "c": 2, "D": 4, "G": 10, "P": 4, "Q": 7, "R": 10, "S": 5, "T": 5, "O": 5, "B": 10}


def test_registry_has_librcscs_headers_and_lengths():
    assert {h: SAY_FORMATS[h].length for h in LIBRCSC_LENGTHS} == LIBRCSC_LENGTHS
    assert all(f.length <= 10 and f.header == h for h, f in SAY_FORMATS.items())
    assert len({f.name for f in SAY_FORMATS.values()}) == len(SAY_FORMATS)


def test_real_messages_decoded_by_hand():
    # "P" "ajQ": 0*74^2 + 9*74 + 42 = 708 -> y 708 % 109 = 54 (0.02 m), x 6 (-48.72 m), unum 1; "s9": 73/73
    assert decode_say("PajQs9", sender=1) == [Players(((1, pytest.approx((-48.72, 0.02))),)), Stamina(1.0, 8000.0)]
    # "B" "J-l4 " = the ball on the centre spot, "enFZ" = 4*74^3 + 13*74^2 + 31*74 + 51 = 1_694_429:
    # body 89 -> -2 deg, y 29 -> -5 m, x 30 -> -22.5 m, unum 1 + 1 = 2
    (item,) = decode_say("BJ-l4 enFZ", sender=5)
    assert isinstance(item, BallPlayer) and item.unum == 2 and item.body == -2.0
    assert item.player_pos == pytest.approx((-22.5, -5.0)) and item.ball_vel == (0.0, 0.0)
    assert item.ball_pos == pytest.approx((511 * 105 / 1023 - 52.5, 256 * 68 / 511 - 34.0))


def test_encode_known_answers():
    assert encode_say([Players(((1, (-48.72, 0.02)),)), Stamina(1.0, 8000.0)]) == "PajQs9"
    assert encode_say([BallPlayer((0.0, 0.0), (0.0, 0.0), 2, (-22.5, -5.0), -2.0)]) == "BJ-l4 enFZ"
    assert encode_say([WaitRequest(), Recovery(1.0, 1.0)]) == "wr9"
    assert encode_say([Intercept(12, 5)]) == "imf"  # unum 12 -> "m", 5 cycles -> "f"
    with pytest.raises(ValueError, match="longer than 10"):
        encode_say([Ball((0.0, 0.0), (0.0, 0.0)), Ball((0.0, 0.0), (0.0, 0.0))])
    with pytest.raises(ValueError, match="1..22"):
        encode_say([Intercept(23, 0)])
    with pytest.raises(ValueError, match="goalie position"):
        encode_say([Goalie((0.0, 0.0), 0.0)])


xs, ys = st.floats(-52.4, 52.4), st.floats(-33.9, 33.9)
pos = st.tuples(xs, ys)
vel = st.tuples(st.floats(-2.8, 2.8), st.floats(-2.8, 2.8))
angle = st.floats(-179.0, 179.0)
unum22 = st.integers(1, 22)
goalie_pos = st.tuples(st.floats(37.0, 52.9), st.floats(-19.9, 19.9))


def _close(a, b, tol):
    return all(abs(x - y) <= tol + 1e-9 for x, y in zip(a, b, strict=True))


@settings(max_examples=40, deadline=None)
@given(pos, vel, unum22, pos, angle, goalie_pos, st.lists(st.tuples(unum22, pos), min_size=1, max_size=3))
def test_round_trips_within_each_quantisation(bp, bv, u, pp, body, gp, players):
    sx, sy, sv = ac.POS_VEL5_STEP
    (b,) = decode_say(encode_say([BallPlayer(bp, bv, u, pp, body)]))
    assert _close(b.ball_pos, bp, sy / 2) and _close(b.ball_vel, bv, sv / 2)
    assert b.unum == u and _close(b.player_pos, pp, 0.5) and abs(b.body - body) <= 1.0
    (p,) = decode_say(encode_say([Players(tuple(players))]))
    assert [q[0] for q in p.players] == [q[0] for q in players]
    assert all(_close(q[1], r[1], 0.315) for q, r in zip(p.players, players, strict=True))
    (e,) = decode_say(encode_say([GoalieAndPlayer(gp, body, u, pp)]))
    assert _close(e.goalie_pos, gp, 0.05) and abs(e.goalie_body - body) <= 0.5
    assert e.unum == u and _close(e.player_pos, pp, 0.2775)
    (g,) = decode_say(encode_say([BallGoalie(bp, bv, gp, body)]))
    # librcsc encodes G's velocity on +-ball_speed_max*ball_decay and decodes it on +-ball_speed_max
    # and its goalie x index stops at 159: x <= 36.5 + 15.9 = 52.4
    assert _close(g.ball_pos, bp, 0.05) and _close(g.goalie_pos, (min(gp[0], 52.4), gp[1]), 0.05)
    # the velocity index stops at 62 of 0..63: the top half-bin decodes to 62 * 6/63 - 3
    assert _close(g.ball_vel, tuple(min(v / 0.94, 3.0 - 6.0 / 63) for v in bv), 3.0 / 63 + 1e-6)
    s, t = decode_say(encode_say([Self(3, pp, body, 4000.0), Teammate(u % 11 + 1, pp, body)]), sender=3)
    (o,) = decode_say(encode_say([Opponent(u % 11 + 1, pp, body)]))
    # S's body index stops at 59 (174 deg): librcsc does not wrap (174, 180] to -180
    assert s.unum == 3 and _close(s.pos, pp, 0.2) and abs(s.body - body) <= (6.0 if body > 177 else 3.0)
    assert s.stamina == 4000.0
    assert t.unum == o.unum == u % 11 + 1 and _close(t.pos, pp, 0.35) and _close(o.pos, pp, 0.35)
    (ps,) = decode_say(encode_say([Pass(u % 11 + 1, pp, bp, bv)]))
    assert ps.receiver == u % 11 + 1 and _close(ps.target, pp, sy / 2) and _close(ps.ball_vel, bv, sv / 2)
    (d, h) = decode_say(encode_say([Dribble(pp, u % 10 + 1), PassRequest(pp)]))
    # the dribble's y index stops at 135 of radix 136: y above 33.5 is heard as 33.5
    assert _close(d.target, (pp[0], min(pp[1], 33.5)), 0.25) and d.count == u % 10 + 1
    assert _close(h.target, (min(max(pp[0], -52.0), 52.0), pp[1]), 0.11)  # h clips x to [-52, 52]


@pytest.mark.parametrize(("text", "reason", "n_before"), [
    ("", "empty", 0),
    ("BJ-l4 enFZw", "too_long", 0),         # 11 characters: more than say_msg_size
    ("ZZZ", "unknown_header", 0),
    ("wZ", "unknown_header", 1),             # the wait request before it is kept, as librcsc does
    ("BJ-l4 en", "truncated", 0),            # a ball_player item needs 10 characters
    ("s9BJ-l4", "truncated", 1),
    ('BJ-l4"enFZ', "bad_char", 0),           # '"' is not in the alphabet
    ("bJ-l4,", "bad_char", 0),
    ("ia0", "bad_value", 0),                 # intercept player number 0
])
def test_bad_says_raise_their_reason(text, reason, n_before):
    with pytest.raises(SayDecodeError) as err:
        decode_say(text)
    assert err.value.reason == reason and len(err.value.items) == n_before
    assert isinstance(err.value, ValueError)


def test_to_global_rotates_a_right_speakers_items():
    item = BallPlayer((10.0, -5.0), (1.0, 0.5), 13, (-3.0, 2.0), 170.0)
    assert to_global(item, "l") is item
    g = to_global(item, "r")
    assert g.ball_pos == (-10.0, 5.0) and g.ball_vel == (-1.0, -0.5) and g.player_pos == (3.0, -2.0)
    assert g.body == pytest.approx(-10.0) and g.unum == 13
    assert to_global(Players(((1, (1.0, 2.0)),)), "r") == Players(((1, (-1.0, -2.0)),))
    with pytest.raises(ValueError, match="side"):
        to_global(item, "left")


def test_slice_decodes_fully_and_matches_the_truth():
    res = decode_says(RCL, truth=TRUTH)
    assert res["says"] > 1000 and res["decode_rate"] == 1.0 and set(res["teams"]) == {"HELIOS_L", "HELIOS_R"}
    assert sum(res["messages"].values()) == res["says"] and res["coach"] == {"freeform": 1}
    # said positions (next-cycle predictions of the speakers' world models) against the truth
    assert res["accuracy"]["ball"]["n"] > 300 and res["accuracy"]["ball"]["median_m"] < 0.6
    assert res["accuracy"]["player"]["n"] > 1000 and res["accuracy"]["player"]["median_m"] < 0.8


def test_right_speakers_are_in_the_rotated_frame():
    from ss2d_env.io.rcl import RclCommand, read_rcl

    with np.load(TRUTH) as z:
        frame = {(int(c), int(s)): i for i, (c, s) in enumerate(zip(z["cycle"], z["stopped"], strict=True))}
        ball = z["ball"]
    rotated, raw = [], []
    for cmd in read_rcl(RCL):
        if isinstance(cmd, RclCommand) and cmd.name == "say" and cmd.team == "HELIOS_R" and cmd.unum and cmd.cycle > 50:
            f = frame.get((cmd.cycle, cmd.stopped))
            for item in decode_say(cmd.args):
                if isinstance(item, BallPlayer) and f is not None:
                    t = ball[f + 1]
                    rotated.append(math.dist(to_global(item, "r").ball_pos, t[:2]))
                    raw.append(math.dist(item.ball_pos, t[:2]))
    assert len(rotated) > 50
    assert np.median(rotated) < 0.6 < 5.0 < np.median(raw)


def _write_rcl(path, lines):
    with gzip.open(path, "wt", encoding="latin-1") as fh:
        fh.write("\n".join(lines) + "\n")


def test_bad_says_and_lines_are_counted_and_skipped(tmp_path):
    lines = [
        '1,0\tRecv T_L_1: (dash 10)(say "PajQs9")',
        '1,0\tRecv T_L_2: (say "ZZZ")',
        '1,0\tRecv T_L_3: (say "BJ-l4 enFZwww")',
        '1,0\tRecv T_L_4: (say "BJ-l4 en")',
        '2,0\tRecv T_R_4: (say "bJ-l4,")',
        '2,0\tRecv T_R_5: (say "BJ-l4 en',                       # the line cut short
        '2,0\tRecv T_Coach: (say (freeform "(pt 1 2 3)"))',
        '3,0\tRecv T_R_6: (say "w")',
    ]
    _write_rcl(tmp_path / "g.rcl.gz", lines)
    res = decode_says(tmp_path / "g.rcl.gz")
    assert (res["says"], res["decoded"]) == (6, 2) and res["decode_rate"] == pytest.approx(2 / 6, abs=1e-6)
    assert res["undecoded"] == {"unknown_header": 1, "too_long": 1, "truncated": 1, "bad_char": 1}
    assert res["teams"]["T_L"]["says"] == 4 and res["teams"]["T_R"]["decoded"] == 1
    assert res["rcl"]["bad_lines"] == 1 and res["rcl"]["error"] is None and res["coach"] == {"freeform": 1}
    assert res["items"] == {"P": 1, "s": 1, "w": 1} and res["examples"]["bad_char"][0]["line"] == 5
    # a gzip file cut in the middle: the says before the break are counted, the break reported
    big = tmp_path / "big.rcl.gz"
    _write_rcl(big, [f'{c},0\tRecv T_L_1: (turn {c})(say "PajQs9")' for c in range(1, 3001)])
    data = big.read_bytes()
    (tmp_path / "cut.rcl.gz").write_bytes(data[: len(data) // 2])
    cut = decode_says(tmp_path / "cut.rcl.gz")
    assert cut["rcl"]["error"] and 0 < cut["says"] < 3000 and cut["decode_rate"] == 1.0
    with pytest.raises(FileNotFoundError):
        decode_says(tmp_path / "missing.rcl.gz")


def test_cli_rcg_says_json(tmp_path, capsys):
    from ss2d_env.cli import main

    (tmp_path / "raw").mkdir()
    (tmp_path / "raw" / "game.rcl.gz").write_bytes(RCL.read_bytes())
    assert main(["rcg", "says", str(tmp_path), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["decode_rate"] == 1.0 and "accuracy" not in res
    assert main(["rcg", "says", str(tmp_path / "nothing")]) == 2
    assert "no such game folder" in capsys.readouterr().err


def test_full_game0_decodes_and_matches_the_speakers_belief():
    game = shared_file("helios_games", "game0")
    res = says_in_game_dir(game)
    for team in ("HELIOS_L", "HELIOS_R"):
        assert res["teams"][team]["decode_rate"] >= 0.99
    # the header counts the Hearing issue read from the same rcl (HELIOS_R)
    assert res["teams"]["HELIOS_R"]["messages"] == {"B": 5567, "R": 4320, "w": 1786, "P": 718, "Q": 231,
                                                    "e": 159, "G": 141, "r": 127, "p": 72, "g": 46}
    # l_9 says its world model's next ball position (belief pos + vel when it does not kick)
    belief = {}
    with gzip.open(game / "belief_l_9.csv.gz", "rt") as fh:
        for row in csv.DictReader(fh):
            if row["kind"] == "ball":
                key = (int(row["cycle"]), int(row["stopped"]))
                belief[key] = [float(row[k] or "nan") for k in ("x", "y", "vx", "vy")]
    from ss2d_env.io.rcl import RclCommand, read_rcl

    err = []
    for cmd in read_rcl(game / "raw" / "game.rcl.gz"):
        if isinstance(cmd, RclCommand) and cmd.name == "say" and cmd.team == "HELIOS_L" and cmd.unum == 9:
            b = belief.get((cmd.cycle, cmd.stopped))
            for item in decode_say(cmd.args, sender=9):
                if isinstance(item, BallPlayer) and b is not None:
                    err.append(math.hypot(item.ball_pos[0] - b[0] - b[2], item.ball_pos[1] - b[1] - b[3]))
    err = np.asarray(err)
    half_step = math.hypot(ac.POS_VEL5_STEP[0], ac.POS_VEL5_STEP[1]) / 2  # 0.084 m
    assert len(err) > 200 and (err <= half_step + 1e-3).mean() > 0.9
