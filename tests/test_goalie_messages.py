"""helios-base's opponent-goalie messages (``G``, ``e``, ``g``) and recovery message (``r``) in the talk.

Known answers worked by hand from ``SampleCommunication`` (``shouldSayOpponentGoalie``,
``sayBallAndPlayers``' goalie branches, ``execute``'s ``sayRecovery``) and librcsc's builders
(``BallGoalieMessage``, ``GoalieAndPlayerMessage``, ``GoalieMessage``, ``RecoveryMessage``), on
hand-built world models; every say is checked on the compiled kernels and on the numpy reference,
for a left and a right speaker (whose texts, written in the team's frame, are the same).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core import audio_codec as ac
from ss2d_env.core import say_messages as sm
from ss2d_env.core.audio import AudioChannel
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.params import ServerParams
from ss2d_env.core.teams.talk import Talk
from ss2d_env.core.tracker import Tracker

P = ServerParams()
HALF_P = 0.63 / 2 + 1e-9  # [m] P/Q/R grid
HALF_E = 0.555 / 2 + 1e-9  # [m] e's player grid
HALF_G = 0.05 + 1e-9  # [m] the goalie's (and G's ball) 0.1 m grid




def obj(side: int, k: int) -> int:
    """Object index of a speaker of ``side``'s number ``k``: 1..11 its teammates, 12..22 its opponents."""
    return 1 + 11 * side + (k - 1) if k <= 11 else 1 + 11 * (1 - side) + (k - 12)


class World:
    """True state and the 22 world models, written in one team's frame (it attacks +x)."""

    def __init__(self, side: int) -> None:
        self.side, self.s = side, (1.0 if side == 0 else -1.0)
        self.pos = np.array([(-50.0 + 4.5 * i, 30.0) for i in range(23)])  # far from the scenes below
        self.pos[0] = 0.0  # the true ball: beyond x = -10 of both teams (the sender rotation skips the goalie)
        self.vel = np.zeros((23, 2))
        self.body = np.where(np.arange(23) > 11, math.pi, 0.0)
        self.stamina = np.full(23, P.stamina_max)
        self.tr = None

    def me(self, k, xy, v=(0.0, 0.0)):
        """Put the speaker's teammate ``k`` (own number) at ``xy`` [m] moving ``v`` [m/cycle] (team frame)."""
        self.pos[obj(self.side, k)] = np.multiply(xy, self.s)
        self.vel[obj(self.side, k)] = np.multiply(v, self.s)

    def tracker(self):
        """The world models with each player's own slot set from the true state."""
        self.tr = Tracker(P, np.arange(1, 23))
        self.tr.set_self(self.pos, self.vel, self.body)
        return self.tr

    def seen(self, k_obs, k, xy, v=(0.0, 0.0), body_deg=0.0, count=0, body_count=None):
        """Observer ``k_obs`` (its own number) believes its ``k`` (0 ball, 1..22) at ``xy``, team frame."""
        r = obj(self.side, k_obs) - 1
        j = 0 if k == 0 else obj(self.side, k)
        self.tr.pos[r, j] = np.multiply(xy, self.s)
        self.tr.vel[r, j] = np.multiply(v, self.s)
        self.tr.body[r, j] = math.radians(body_deg) + (0.0 if self.side == 0 else math.pi)
        self.tr.counts[:, r, j] = count
        if body_count is not None:
            self.tr.counts[3, r, j] = body_count
        self.tr.ident[r, j] = True

    def say(self, talk, cycle, play_on, k, **kw):
        """The text number ``k`` of the team says this cycle (None: it does not speak)."""
        says, _ = talk.decide(cycle, play_on, self.tr, self.pos, self.vel, self.body, False, self.stamina, **kw)
        return dict(says).get(obj(self.side, k))


def _types(items):
    return [type(i).__name__ for i in items]


def _flags(side, *ks):
    w = np.zeros(23, dtype=bool)
    w[[obj(side, k) for k in ks]] = True
    return w


# ----------------------------------------------------------------------------- G: the ball and the goalie

def _g_scene(side, goalie_body_count=0, ball=(44.0, 2.0)):
    """Number 7 (not the sender: cycle 8, play_on -> number 10) sees the ball moving (0.5, 0.2) and the goalie.

    Priorities at cycle 8 (never said: 1008): the goalie 1008 * exp(-(6^2 + 0.5^2) / 1800) = 987.9, the
    ball 504 (its velocity did not change), itself 0.99 (said last cycle): goalie then ball, a pair.
    """
    w = World(side)
    w.me(7, (40.0, 5.0), (0.2, 0.1))
    w.tracker()
    w.seen(7, 0, ball, (0.5, 0.2))
    w.seen(7, 12, (50.0, 1.0), (0.1, -0.2), 90.0, body_count=goalie_body_count)
    talk = Talk(P)
    talk.last_said[side, obj(side, 7)] = 7
    return w, talk


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_the_goalie_seen_near_its_goal_makes_a_non_sender_say_ball_and_goalie(side):
    """shouldSayOpponentGoalie: seen now (number, body), 10.8 m away, x = 50 in (37, 52.5), the ball expected at
    (44.5, 2.2), 8.3 m from the goal (< 18): number 7 speaks, and the ball + player pair is ``G``.

    G's ball (0.1 m), the ball's velocity 0.94 x (0.5, 0.2) = (0.47, 0.188) sent on the 63-level grid of
    +-2.82 m/cycle (indices 37, 34) and read on librcsc's +-3 one: 37 * 6/63 - 3 = 0.5238, 34 * 6/63 - 3 =
    0.2381; the goalie expected at (50.1, 0.8), body 90 deg; 10 characters, no stamina.
    """
    w, talk = _g_scene(side)
    text = w.say(talk, 8, True, 7)
    assert text is not None and text[0] == "G" and len(text) == 10
    (g,) = sm.decode_say(text, sender=7)
    np.testing.assert_allclose(g.ball_pos, (44.5, 2.2), atol=HALF_G)
    np.testing.assert_allclose(g.ball_vel, (37 * 6 / 63 - 3, 34 * 6 / 63 - 3), atol=1e-9)
    np.testing.assert_allclose(g.goalie_pos, (50.1, 0.8), atol=HALF_G)
    assert g.goalie_body == pytest.approx(90.0)
    told = np.full(23, -COUNT_MAX)
    told[[0, obj(side, 12)]] = 8
    told[obj(side, 7)] = 7
    told[obj(side, 10)] = 8  # the sender, number 10, said itself
    np.testing.assert_array_equal(talk.last_said[side], told)


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.parametrize("change", ["body not seen now", "ball far from the goal"])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_no_goalie_situation_no_say_from_a_non_sender(side, change):
    """The goalie's body seen last cycle (bodyCount 1), or the ball at x = 20 (34 m from the goal): 7 is quiet."""
    w, talk = _g_scene(side, **({"goalie_body_count": 1} if change == "body not seen now" else {"ball": (20.0, 2.0)}))
    assert w.say(talk, 8, True, 7) is None


# ----------------------------------------------------------------------------- e and g: players near their goal

def _e_scene(side, goalie_body_count=0, mate=True):
    """Number 8 (the sender: cycle 6, play_on) at (38, 8); the ball last seen 1 cycle ago at (40, 10) (not sayable).

    Priorities (1006 each, by distance to the ball, y halved): opponent 4 (number 15) at (41, 9) 1005.3, itself
    1003.2, teammate 10 at (42, 6) 1001.5, the goalie at (48, 3) 964.3: the players 15, 8, 10.
    """
    w = World(side)
    w.me(8, (38.0, 8.0), (0.2, -0.1))
    w.tracker()
    w.seen(8, 0, (40.0, 10.0), count=1)
    w.seen(8, 15, (41.0, 9.0))
    if mate:
        w.seen(8, 10, (42.0, 6.0), (0.3, 0.0))
    w.seen(8, 12, (48.0, 3.0), (0.0, 0.1), -30.0, body_count=goalie_body_count)
    talk = Talk(P)
    if not mate:
        talk.last_said[side, obj(side, 8)] = 6  # it said itself this cycle: priority 0
    return w, talk


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_ball_near_their_goal_and_goalie_seen_gives_goalie_and_first_teammate(side):
    """Ball x = 40 > 34, |y| < 20, the goalie seen now 11.2 m away: ``e`` with the first *teammate* of 15, 8, 10 (8).

    The goalie expected at (48, 3.1), body -30; number 8 expected at (38.2, 7.9) on e's 0.555 m grid; then the
    stamina (8 + 2 = 10 characters). The team's memory: the goalie and 8.
    """
    w, talk = _e_scene(side)
    text = w.say(talk, 6, True, 8)
    assert len(text) == 10
    items = sm.decode_say(text, sender=8)
    assert _types(items) == ["GoalieAndPlayer", "Stamina"]
    e = items[0]
    np.testing.assert_allclose(e.goalie_pos, (48.0, 3.1), atol=HALF_G)
    assert e.goalie_body == pytest.approx(-30.0) and e.unum == 8
    np.testing.assert_allclose(e.player_pos, (38.2, 7.9), atol=HALF_E)
    told = np.full(23, -COUNT_MAX)
    told[[obj(side, 12), obj(side, 8)]] = 6
    np.testing.assert_array_equal(talk.last_said[side], told)


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_without_the_goalies_body_seen_now_the_three_players_are_said(side):
    w, talk = _e_scene(side, goalie_body_count=1)
    (r,) = sm.decode_say(w.say(talk, 6, True, 8), sender=8)
    assert [u for u, _ in r.players] == [15, 8, 10]


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_no_teammate_among_the_best_gives_the_goalie_alone(side):
    """Best objects 15 (1005.3) then the goalie (964.3), no teammate: ``g`` (goalie at (48, 3.1), -30) + stamina."""
    w, talk = _e_scene(side, mate=False)
    items = sm.decode_say(w.say(talk, 6, True, 8), sender=8)
    assert _types(items) == ["Goalie", "Stamina"]
    np.testing.assert_allclose(items[0].pos, (48.0, 3.1), atol=HALF_G)
    assert items[0].body == pytest.approx(-30.0)
    told = np.full(23, -COUNT_MAX)
    told[obj(side, 12)] = 6
    told[obj(side, 8)] = 6  # said before the call (the scene's setting)
    np.testing.assert_array_equal(talk.last_said[side], told)
    w2, talk2 = _e_scene(side, goalie_body_count=1, mate=False)
    (q,) = sm.decode_say(w2.say(talk2, 6, True, 8), sender=8)[:1]
    assert [u for u, _ in q.players] == [15, 12]  # the goalie's body not seen now: two players


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_a_wait_request_then_the_goalie_alone_then_stamina():
    """``w`` + ``g`` (5) + ``s`` = 8 characters, as real helios-base's ``wg....s.``."""
    w, talk = _e_scene(0, mate=False)
    text = w.say(talk, 6, False, 8, wait=_flags(0, 8))
    assert len(text) == 8 and _types(sm.decode_say(text, sender=8)) == ["WaitRequest", "Goalie", "Stamina"]


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_e_is_bounded_to_its_range():
    """The goalie at (50, 12) expected at (53, 20.5) is said at (52.9, 19.9), helios-base's bound (e / g never fail)."""
    w, talk = _e_scene(0)
    w.seen(8, 12, (50.0, 12.0), (3.0, 8.5), -30.0)
    items = sm.decode_say(w.say(talk, 6, True, 8), sender=8)
    np.testing.assert_allclose(items[0].goalie_pos, (52.9, 19.9), atol=HALF_G)


def _lone_scene(side, me_x):
    """Number 8 at (me_x, -5) knows only the goalie, seen last cycle at (45, -5) moving (0.1, 0); the ball far."""
    w = World(side)
    w.me(8, (me_x, -5.0))
    w.tracker()
    w.seen(8, 0, (20.0, 0.0), count=1)
    w.seen(8, 12, (45.0, -5.0), (0.1, 0.0), 10.0, count=1)
    talk = Talk(P)
    talk.last_said[side, obj(side, 8)] = 6
    return w, talk


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_a_one_player_message_of_the_goalie_is_g_within_25_m(side):
    """The goalie alone (priority 1006 * exp(-631.25/1800) * 0.3 = 212.5): 15 m away -> ``g``; 26 m away -> ``P``."""
    w, talk = _lone_scene(side, 30.0)
    items = sm.decode_say(w.say(talk, 6, True, 8), sender=8)
    assert _types(items) == ["Goalie", "Stamina"]
    np.testing.assert_allclose(items[0].pos, (45.1, -5.0), atol=HALF_G)
    w, talk = _lone_scene(side, 19.0)
    (p,) = sm.decode_say(w.say(talk, 6, True, 8), sender=8)[:1]
    assert p.players[0][0] == 12
    np.testing.assert_allclose(p.players[0][1], (45.1, -5.0), atol=HALF_P)


# ----------------------------------------------------------------------------- r: the recovery

def _rec(side, k, value):
    rec = np.ones(23)
    rec[obj(side, k)] = value
    return rec


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_the_current_sender_says_its_low_recovery_outside_play_on(side):
    """Cycle 8, not play_on: number 9 is the sender; recovery 0.8 -> rate 0.6 -> index rint(43.8) = 44, heard as
    0.5 + 0.5 * 44/73 = 0.8014; then itself (P) and the stamina: ``r`` (2) + 4 + 2 = 8 characters."""
    w = World(side)
    w.tracker()
    text = w.say(Talk(P), 8, False, 9, recovery=_rec(side, 9, 0.8))
    assert text[:2] == "r" + ac.CHARSET[44] and len(text) == 8
    items = sm.decode_say(text, sender=9)
    assert _types(items) == ["Recovery", "Players", "Stamina"]
    assert items[0].recovery == pytest.approx(0.5 + 0.5 * 44 / 73)


@pytest.mark.parametrize("value, play_on, said", [
    (0.998, False, False),  # recover_init - 0.002: not below
    (0.9979, False, True),
    (0.5, False, True),  # recover_min: rate 0, the first character
    (0.8, True, False),  # play_on: never
    (float("nan"), False, False),  # not known
])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_recovery_threshold_and_play_mode(value, play_on, said):
    w = World(0)
    w.tracker()
    k = 9 if not play_on else 10  # the sender at cycle 8
    text = w.say(Talk(P), 8, play_on, k, recovery=_rec(0, k, value))
    assert text.startswith("r") == said
    if said:
        assert text[1] == ac.CHARSET[min(round((value - 0.5) / 0.5 * 73), 73)]


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_a_low_recovery_does_not_make_a_non_sender_speak():
    w = World(0)
    w.tracker()
    assert w.say(Talk(P), 8, False, 5, recovery=_rec(0, 5, 0.6)) is None


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_a_wait_request_then_recovery_then_two_of_three_players():
    """A player with a wait request is its own current sender: ``w``, ``r``, then 7 characters: Q (R does not fit).

    Number 5 sees 7 (2 m from the ball), 10 (5 m), opponent 3 (10 m): as test_wait_requests' Q case; 1 + 2 + 7 =
    10 characters, no stamina.
    """
    w = World(0)
    w.tracker()
    w.seen(5, 0, (10.0, 5.0), (1.0, -0.5))
    w.seen(5, 7, (12.0, 5.0), (0.2, 0.1))
    w.seen(5, 10, (15.0, 5.0), (-0.3, 0.0))
    w.seen(5, 14, (20.0, 5.0), (0.0, 0.4))
    text = w.say(Talk(P), 8, False, 5, wait=_flags(0, 5), recovery=_rec(0, 5, 0.7))
    items = sm.decode_say(text, sender=5)
    assert len(text) == 10 and _types(items) == ["WaitRequest", "Recovery", "Players"]
    assert [u for u, _ in items[2].players] == [7, 10]


@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_recovery_then_the_ball_alone_is_b_then_stamina(side):
    """Order teammate 7 (1005.8), itself (999), the ball (504): ball only; after ``r`` B does not fit: ``b`` + ``s``."""
    w = World(side)
    w.me(9, (14.0, 5.0), (0.3, 0.1))
    w.tracker()
    w.seen(9, 0, (10.0, 5.0), (1.0, -0.5))
    w.seen(9, 7, (12.0, 5.0), (0.2, 0.1))
    text = w.say(Talk(P), 8, False, 9, recovery=_rec(side, 9, 0.6))
    assert len(text) == 10 and _types(sm.decode_say(text, sender=9)) == ["Recovery", "Ball", "Stamina"]


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_recovery_of_another_shape_is_refused():
    w = World(0)
    w.tracker()
    with pytest.raises(ValueError, match=r"recovery must be \(23,\)"):
        w.say(Talk(P), 8, False, 9, recovery=np.ones(22))


@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_the_channel_passes_the_recovery_to_the_talk():
    w = World(0)
    tr = w.tracker()
    args = (tr, 8, False, w.pos, w.vel, w.body, w.stamina, False)
    ch = AudioChannel(P, np.random.default_rng(0))
    ch.step(*args, recovery=_rec(0, 9, 0.7))
    assert dict(ch.pending)[9].startswith("r")
    ch = AudioChannel(P, np.random.default_rng(0))
    ch.step(*args)
    assert not dict(ch.pending)[9].startswith("r")


# ----------------------------------------------------------------------------- the goalie heard

@pytest.mark.parametrize("side", [0, 1])
@pytest.mark.parametrize("item, heard", [
    (sm.BallGoalie((44.5, 2.2), (0.47, 0.188), (50.1, 0.8), 90.0), {0: (44.5, 2.2), 12: (50.1, 0.8)}),
    (sm.GoalieAndPlayer((48.0, 3.1), -30.0, 8, (38.2, 7.9)), {12: (48.0, 3.1), 8: (38.2, 7.9)}),
    (sm.Goalie((45.3, -5.2), 10.0), {12: (45.3, -5.2)}),
])
@pytest.mark.usefixtures("talk_path")  # the compiled kernels and the numpy reference
def test_the_heard_goalie_is_the_opponents_number_1_in_the_world_model(side, item, heard):
    """Number 9 says it, number 2 hears it: the goalie's slot (the opponents' unum 1) takes the heard position
    (global frame) with pos_count 1, as any heard player's; the recovery item before it carries no position."""
    ch = AudioChannel(P, np.random.default_rng(0))
    head = [] if isinstance(item, sm.BallGoalie) else [sm.Recovery(0.8, 0.8)]  # r + G would be 12 characters
    ch.pending = [(obj(side, 9), sm.encode_say(head + [item]))]
    ch.pending_pos = np.zeros((23, 2))
    tr = Tracker(P, np.arange(1, 23))
    ch.step(tr, 10, False, np.zeros((23, 2)), np.zeros((23, 2)), np.zeros(23), np.full(23, P.stamina_max), False)
    lis, s = obj(side, 2), (1.0 if side == 0 else -1.0)
    assert ch.heard_speaker[lis] == obj(side, 9)
    want = {(0 if k == 0 else obj(side, k)): np.multiply(xy, s) for k, xy in heard.items()}
    assert {j for j in range(23) if np.isfinite(ch.heard_pos[lis, j]).all()} == set(want)
    for j, xy in want.items():
        tol = HALF_E if isinstance(item, sm.GoalieAndPlayer) and j != obj(side, 12) else HALF_G
        np.testing.assert_allclose(ch.heard_pos[lis, j], xy, atol=tol)
        if j:
            np.testing.assert_array_equal(tr.pos[lis - 1, j], ch.heard_pos[lis, j])
            assert tr.counts[0, lis - 1, j] == 1
