"""Known answers for ss2d_env/core/see_message.py: whole messages from hand-placed worlds.

Token values are worked out from SENSOR_NOTES.md (``Q(exp(Q(ln d, 0.1)), 0.1)``, ``rint`` of the
direction relative to the head) with :mod:`math`; the message text follows the notes' examples.
Both the numpy reference and the compiled kernel are run where numba is present.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core import kernels
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import fmt_num, format_see, message_objects, see_full, token_text
from ss2d_env.core.sensor import CLOSE, SEEN, default_landmarks

PATHS = [False] + ([True] if kernels.AVAILABLE else [])


@pytest.fixture(params=PATHS, ids=lambda c: "compiled" if c else "numpy")
def path(request, monkeypatch):
    monkeypatch.setattr(kernels, "AVAILABLE", request.param)
    return request.param


def qd(d, q=0.1):
    return round(math.exp(round(math.log(d + 1e-10) / q) * q) / 0.1) * 0.1


def world():
    """left_1 (index 1) at the origin facing +x; everything else far behind it unless placed."""
    pos = np.zeros((23, 2))
    pos[:, 0] = -45.0
    pos[:, 1] = np.linspace(-30, 30, 23)
    pos[1] = (0.0, 0.0)
    pos[0] = (10.0, 0.0)       # ball 10 m ahead
    pos[2] = (0.0, 2.0)        # left_2 beside, 2 m: (P)
    pos[12] = (15.0, 0.0)      # right_1 (goalie) 15 m ahead
    pos[16] = (8.0, -6.0)      # right_5 10 m at -36.87 deg
    return pos


def run(params=None, *, pos=None, vel=None, body=None, neck=None, width=1, seed=0, **kw):
    pos = world() if pos is None else pos
    vel = np.zeros_like(pos) if vel is None else vel
    body = np.zeros(pos.shape[:-1]) if body is None else body
    neck = np.zeros(pos.shape[:-1]) if neck is None else neck
    return see_full(params or ServerParams(), np.random.default_rng(seed), observer_index=np.array([1]), pos=pos,
                    vel=vel, body=body, neck=neck, view_width=np.array([width]), **kw)


def test_formatting_helpers():
    assert fmt_num(18.400000000000002) == "18.4" and fmt_num(-0.0) == "-0" and fmt_num(9.0) == "9"
    assert fmt_num(123456789.0) == "1.23457e+08" and fmt_num(-0.732) == "-0.732"
    assert token_text({"dir": -0.0}, "dir") == "0" and token_text({"dir": 35.0}, "dir") == "35"
    assert token_text({"dist_chg": -0.0}, "dist_chg") == "-0"
    assert token_text({"body_dir": -9.0}, "body_dir") == "-9" and token_text({"head_dir": 8.0}, "head_dir") == "8"


def test_format_see_of_the_notes_example():
    objs = [{"name": "f c t", "dist": 18.400000000000002, "dir": 35.0, "dist_chg": -0.0, "dir_chg": 0.0},
            {"name": 'p "TeamA" 3', "dist": 9.0, "dir": 48.0, "dist_chg": -0.0, "dir_chg": 0.0, "body_dir": 8.0,
             "head_dir": -9.0},
            {"name": "l r", "dist": 20.5, "dir": -3.0}]
    assert format_see(36, objs) == '(see 36 ((f c t) 18.4 35 -0 0) ((p "TeamA" 3) 9 48 -0 0 8 -9) ((l r) 20.5 -3))'
    assert format_see(0, []) == "(see 0)"


def test_message_by_hand(path):
    b = run()
    objs = message_objects(b, 0)
    names = [o["name"] for o in objs]
    movable = [o for o in objs if o["kind"] in ("ball", "close_ball", "player", "close_player")]
    assert [o["name"] for o in movable] == ["b", "P", 'p "TeamB" 1 goalie', 'p "TeamB" 5']
    ball, close, goalie, r5 = movable
    assert ball == {"name": "b", "kind": "ball", "dist": 10, "dir": 0, "dist_chg": 0, "dir_chg": 0}
    assert close == {"name": "P", "kind": "close_player", "dist": 2, "dir": 90}
    assert goalie["team"] == "TeamB" and goalie["unum"] == 1 and goalie["goalie"] is True
    assert goalie["dist"] == pytest.approx(qd(15.0)) and goalie["dir"] == 0
    assert goalie["body_dir"] == 0 and goalie["head_dir"] == 0 and goalie["dist_chg"] == 0
    assert r5["unum"] == 5 and "goalie" not in r5 and r5["dir"] == round(math.degrees(math.atan2(-6, 8)))
    assert r5["dist"] == pytest.approx(qd(10.0))
    # order: landmarks, then the ball, players, lines last
    kinds = [o["kind"] for o in objs]
    first_movable = kinds.index("ball")
    assert all(k in ("flag", "goal", "close_flag", "close_goal") for k in kinds[:first_movable])
    assert kinds[-1] == "line" and names[-1] == "l r" and objs[-1]["dist"] == 52.5 and objs[-1]["dir"] == 90
    assert "g r" in names
    fc = next(o for o in objs if o["name"] == "f c")  # under the observer: d = 0, direction 0, in the cone
    assert fc["kind"] == "flag" and fc["dist"] == 0 and fc["dir"] == 0
    lm = default_landmarks()
    flag_names = [o["name"] for o in objs[:first_movable] if o["kind"] == "flag"]
    assert flag_names == [n for n in lm.names if n in flag_names]  # server order


def test_close_flag_and_goal_and_ball(path):
    pos = world()
    pos[1] = (-51.0, 0.5)  # left_1 near its own goal, facing +x: the goal (-52.5, 0) is behind, 1.58 m
    pos[0] = (-52.0, 1.5)  # the ball behind, 1.5 m
    b = run(pos=pos)
    objs = message_objects(b, 0)
    kinds = [o["kind"] for o in objs]
    assert "close_goal" in kinds and "close_ball" in kinds
    g = next(o for o in objs if o["kind"] == "close_goal")
    assert g["name"] == "G" and g["dist"] == pytest.approx(qd(math.hypot(1.5, 0.5), 0.01))
    bb = next(o for o in objs if o["kind"] == "close_ball")
    assert bb["name"] == "B" and set(bb) == {"name", "kind", "dist", "dir"}
    pos[1] = (-50.0, -33.0)  # facing +x, the corner flag f l t (-52.5, -34) 2.69 m behind
    objs = message_objects(run(pos=pos), 0)
    f = [o for o in objs if o["kind"] == "close_flag"]
    assert f and f[0]["name"] == "F"


def test_team_names_goalies_and_numberless_players(path):
    b = run()
    objs = message_objects(b, 0, team_names=("Us", "Them"), goalies=(1, 5))
    players = [o for o in objs if o["kind"] == "player"]
    assert [o["name"] for o in players] == ['p "Them" 1', 'p "Them" 5 goalie']
    # team lengths at 5 m (v17-like): the team, and with it the unum, is dropped beyond
    p = ServerParams(team_far_length=4.0, team_too_far_length=5.0)
    objs = message_objects(run(p), 0)
    players = [o for o in objs if o["kind"] == "player"]
    assert [o["name"] for o in players] == ["p", "p"]
    assert all(set(o) == {"name", "kind", "dist", "dir"} for o in players)
    # unum lengths at 5 m: the team stays, the unum goes
    p = ServerParams(unum_far_length=4.0, unum_too_far_length=5.0)
    objs = message_objects(run(p), 0)
    players = [o for o in objs if o["kind"] == "player"]
    assert [o["name"] for o in players] == ['p "TeamB"', 'p "TeamB"']
    assert all(o["team"] == "TeamB" and "unum" not in o and "dist_chg" not in o for o in players)


def test_ball_lengths_are_the_balls(path):
    p = ServerParams(ball_max_observation_length=5.0)
    b = run(p)
    assert b.ball.kind[0, 0] == 0 and b.players.kind[0, 11] == SEEN  # ball 10 m: gone; right_1 15 m seen
    vel = np.zeros((23, 2))
    vel[0] = (0.0, 1.0)
    p = ServerParams(ball_vel_far_length=4.0, ball_vel_too_far_length=5.0)
    b = run(p, vel=vel)
    assert b.ball.kind[0, 0] == SEEN and not b.ball.chg[0, 0] and b.ball.ident[0, 0]
    b = run(vel=vel)
    w = 1.0 / 10.0 * 180 / math.pi  # 5.7296 deg/cycle
    assert b.ball.chg[0, 0] and b.ball.dir_chg[0, 0] == pytest.approx(round(w / 0.1) * 0.1)
    assert np.isnan(b.movables.body_dir[0, 0]) and np.isnan(b.movables.head_dir[0, 0])


def test_player_lengths_and_visible_distance(path):
    p = ServerParams(player_max_observation_length=12.0)
    b = run(p)
    assert b.players.kind[0, 11] == 0 and b.players.kind[0, 15] == SEEN  # 15 m gone, 10 m kept
    assert b.ball.kind[0, 0] == SEEN
    p = ServerParams(visible_distance=1.5)
    assert run(p).players.kind[0, 1] == 0  # left_2 at 2 m beside: no longer (P)
    assert run().players.kind[0, 1] == CLOSE


def test_landmark_rules_from_the_params():
    b = run(ServerParams(flag_max_observation_length=30.0))
    lm = default_landmarks()
    seen = np.nonzero(b.landmarks.kind[0] == SEEN)[0]
    assert len(seen) and all(np.hypot(*lm.pos[j]) < 30.0 for j in seen)
    assert run().landmarks.kind[0, lm.names.index("g r")] == SEEN  # 52.5 m with the default
    b = run(ServerParams(flag_chg_far_length=1.0, flag_chg_too_far_length=2.0))
    far = b.landmarks.dist[0] >= 2.0
    assert far.sum() > 5 and not b.landmarks.chg[0, far].any()
    assert b.landmarks.chg[0, lm.names.index("f c")]  # 0 m away: kept
    b = run()
    near = (b.landmarks.kind[0] == SEEN) & (b.landmarks.dist[0] <= 20.0)
    assert near.any() and b.landmarks.chg[0, near].all()
    # landmark distances use quantize_step_l
    j = lm.names.index("g r")
    assert b.landmarks.dist[0, j] == pytest.approx(qd(52.5, 0.01))
    assert run(ServerParams(quantize_step_l=0.1)).landmarks.dist[0, j] == pytest.approx(qd(52.5, 0.1))


def test_without_landmarks():
    b = run(with_landmarks=False)
    assert b.landmarks is None and b.lines is None
    assert [o["kind"] for o in message_objects(b, 0)] == ["ball", "close_player", "player", "player"]


def test_tokens_mode_keeps_doubles_and_slots(path):
    b = run()
    objs = message_objects(b, 0, tokens=True)
    movable = [o for o in objs if o.get("_slot") is not None]
    assert [o["_slot"] for o in movable] == [0, 12, 16]  # object indices: ball, right_1, right_5
    assert isinstance(movable[0]["dist"], float)
    text = format_see(5, objs)
    assert text.startswith("(see 5 ((") and "((b) 10 0 0 0)" in text and '((p "TeamB" 1 goalie) ' in text
    assert "((P) 2 90)" in text and text.endswith("((l r) 52.5 90))")


def test_per_observer_worlds_and_views(path):
    pos = np.stack([world(), world()])
    pos[1, 0] = (20.0, 0.0)  # in the second world the ball is 20 m away
    b = see_full(ServerParams(), np.random.default_rng(0), observer_index=np.array([1, 1]), pos=pos,
                 vel=np.zeros_like(pos), body=np.zeros((2, 23)), neck=np.zeros((2, 23)), view_width=np.array([1, 1]))
    assert b.ball.dist[:, 0] == pytest.approx([qd(10.0), qd(20.0)])
    assert b.observer_index.tolist() == [1, 1] and b.players.kind.shape == (2, 22)
    # the observer's body and neck are its own (index 1), the cone narrow vs wide
    body = np.zeros(23)
    body[1] = math.pi / 2
    nb = run(body=body)  # facing +y: the ball 10 m at -90 deg is out of the 120 deg cone
    assert nb.ball.kind[0, 0] == 0
    neck = np.zeros(23)
    neck[1] = -math.pi / 2
    assert run(body=body, neck=neck).ball.dir[0, 0] == 0.0  # head back to +x
    assert run(body=body, width=2).ball.kind[0, 0] == 0  # exactly -90 deg: outside even the wide cone
    body[1] = math.radians(80.0)
    assert run(body=body, width=2).ball.kind[0, 0] == SEEN and run(body=body, width=1).ball.kind[0, 0] == 0


def _qfocus(d, f, q=0.1):
    qd_, qf_ = math.exp(round(math.log(d + 1e-10) / q) * q), math.exp(round(math.log(f + 1e-10) / q) * q)
    return round(max(0.0, d - ((f - qf_) + (d - qd_)) / 2) / 0.1) * 0.1


def test_focus_point_moves_distances(path):
    pos = world()
    pos[0] = (10.45, 0.0)  # ln 10.45 = 2.3466 -> e^2.3 = 9.974: the plain token is 10.0
    b0 = run(pos=pos)
    assert b0.ball.dist[0, 0] == pytest.approx(10.0)
    b = run(pos=pos, focus_dist=np.array([10.45]), focus_dir=np.array([0.0]))  # the focus on the ball
    assert _qfocus(10.45, 0.0) == pytest.approx(10.2)  # 10.45 - (0 + 0.476) / 2 = 10.212
    assert b.ball.dist[0, 0] == pytest.approx(10.2)
    # right_1 at 15 m: f = 4.55
    assert b.players.dist[0, 11] == pytest.approx(_qfocus(15.0, 15.0 - 10.45))
    # the focus direction is relative to the head: 10.45 m behind, f = 20.9
    b2 = run(pos=pos, focus_dist=np.array([10.45]), focus_dir=np.array([math.pi]))
    assert b2.ball.dist[0, 0] == pytest.approx(_qfocus(10.45, 20.9))
    assert (run(pos=pos, focus_dist=np.array([0.0]), focus_dir=np.array([1.0])).ball.dist == b0.ball.dist).all()
    # body 0.4 + neck -0.4: the head still looks at +x, the focus is on the ball again
    body, neck = np.zeros(23), np.zeros(23)
    body[1], neck[1] = 0.4, -0.4
    b3 = run(pos=pos, body=body, neck=neck, focus_dist=np.array([10.45]), focus_dir=np.array([0.0]))
    assert b3.ball.dist[0, 0] == pytest.approx(10.2)
    # body 0.3, neck 0.2, focus_dir -0.5: again along +x
    body[1], neck[1] = 0.3, 0.2
    b4 = run(pos=pos, body=body, neck=neck, focus_dist=np.array([10.45]), focus_dir=np.array([-0.5]))
    assert b4.ball.dist[0, 0] == pytest.approx(10.2)


def test_gaussian_see_is_not_quantised(path):
    b = run(gaussian=True, seed=3)
    d = b.ball.dist[0, 0]
    assert d != pytest.approx(10.0, abs=1e-9) and abs(d - 10.0) < 10.0 * 0.025 * 5
    lm = default_landmarks()
    j = lm.names.index("g r")
    assert abs(b.landmarks.dist[0, j] - 52.5) < 52.5 * 0.0025 * 5
    b2 = run(gaussian=True, seed=3, params=ServerParams(dist_noise_rate=0.0, focus_dist_noise_rate=0.0))
    assert b2.ball.dist[0, 0] == 10.0  # no noise: the true distance to 6 digits
    b3 = run(gaussian=True, seed=3, params=ServerParams(land_dist_noise_rate=0.0, land_focus_dist_noise_rate=0.0))
    assert b3.landmarks.dist[0, j] == 52.5


def test_rules_are_cached_per_params_object():
    from ss2d_env.core import see_message as sm

    p = ServerParams()
    assert sm._movable_see_rules(p) is sm._movable_see_rules(p)
    q = ServerParams(unum_far_length=10.0)
    assert sm._movable_see_rules(q)[False].ident_far[0][1] == 10.0
    assert sm._movable_see_rules(p)[False].ident_far[0][1] == 20.0
    assert sm._movable_see_rules(p)[False].ident_far[0][0] == np.inf  # the ball has no unum
    assert sm._team_lengths(p)[0][0] == np.inf and sm._team_lengths(p)[1][1] == p.team_too_far_length
    assert sm._max_lengths(ServerParams(ball_max_observation_length=7.0))[0] == 7.0
    g = sm._movable_see_rules(p)[True].gaussian
    assert g == (p.dist_noise_rate, p.focus_dist_noise_rate)
    assert sm._landmark_rules(p)[True].gaussian == (p.land_dist_noise_rate, p.land_focus_dist_noise_rate)
    many = [ServerParams(unum_far_length=float(i)) for i in range(70)]
    for i, pp in enumerate(many):
        assert sm._ident_lengths(pp)[0][1] == float(i)
    assert sm._ident_lengths(many[0])[0][1] == 0.0  # evicted and rebuilt: still right


def test_parsed_numbers_are_what_a_reader_gets():
    from ss2d_env.core.see_message import _num

    for x, want, typ in ((9.0, 9, int), (-0.0, 0, int), (0.0, 0, int), (18.400000000000002, 18.4, float),
                         (1e6, 1e6, float), (-0.732, -0.732, float), (-3.0, -3, int), (1234567.0, 1.23457e6, float)):
        got = _num(x)
        assert got == want and type(got) is typ


def test_tokens_mode_slots_of_team_less_players(path):
    p = ServerParams(team_far_length=4.0, team_too_far_length=5.0)
    objs = message_objects(run(p), 0, tokens=True)
    players = [o for o in objs if o["kind"] == "player"]
    assert [o["name"] for o in players] == ["p", "p"] and [o["_slot"] for o in players] == [12, 16]
    close = next(o for o in objs if o["kind"] == "close_player")
    assert "_slot" not in close


def _numbers(o):
    return {k: v for k, v in o.items() if k in ("dist", "dir", "dist_chg", "dir_chg", "body_dir", "head_dir")}


def test_parsed_values_are_python_numbers_and_tokens_stay_doubles(path):
    pos = world()
    pos[1] = (-51.0, 0.5)  # near its own goal: (G), (F) and (B) in view too
    pos[0] = (-52.0, 1.5)
    pos[2] = (-51.0, 2.5)
    pos[13] = (-45.0, 3.0)
    b = run(pos=pos)
    objs = message_objects(b, 0)
    kinds = {o["kind"] for o in objs}
    assert {"close_goal", "close_ball", "close_player", "player", "line", "flag"} <= kinds
    for o in objs:  # a reader's numbers: int where the text is an integer, else float; never numpy
        for k, v in _numbers(o).items():
            assert type(v) in (int, float), (o["name"], k, type(v))
            assert (type(v) is int) == (fmt_num(v) == str(int(v))), (o["name"], k, v)
    for o in message_objects(b, 0, tokens=True):  # tokens mode: the doubles, unconverted
        for k, v in _numbers(o).items():
            assert isinstance(v, float), (o["name"], k, type(v))
    ball = next(o for o in message_objects(run(), 0, tokens=True) if o["kind"] == "ball")
    assert ball["_slot"] == 0


def test_params_reach_the_cone_and_the_lines(path):
    pos = world()
    pos[0] = (10.0 * math.cos(math.radians(50.0)), 10.0 * math.sin(math.radians(50.0)))  # the ball at 50 deg
    assert run(pos=pos).ball.kind[0, 0] == SEEN  # normal cone: +-60 deg
    assert run(ServerParams(visible_angle=60.0), pos=pos).ball.kind[0, 0] == 0  # +-40 deg
    b = run(ServerParams(pitch_length=100.0))
    assert b.lines.seen[0].tolist() == [False, True, False, False]
    assert b.lines.dist[0, 1] == pytest.approx(49.9)  # 50 m: e^3.91 = 49.899


def test_focus_of_one_metre_is_used():
    # d = 104.07 (ln / 0.1 = 46.45 -> e^4.6 = 99.48), f = 105.07 behind (46.55 -> e^4.7 = 109.95):
    # plain 99.5, with the focus 104.07 - (-4.88 + 4.58) / 2 = 104.2
    pos = world()
    pos[1] = (-52.0, 0.0)
    pos[0] = (52.07, 0.0)
    assert run(pos=pos).ball.dist[0, 0] == pytest.approx(qd(104.07))
    assert qd(104.07) == pytest.approx(99.5)
    b = run(pos=pos, focus_dist=np.array([1.0]), focus_dir=np.array([math.pi]))
    assert _qfocus(104.07, 105.07) == pytest.approx(104.2)
    assert b.ball.dist[0, 0] == pytest.approx(_qfocus(104.07, 105.07))
