"""Known answers for the estimators and their registry, written to kill mutmut's mutants.

Every expected number is worked out by hand from the rule the module's docstring states
(ESTIMATION_NOTES.md for helios, the Kalman equations for kalman), never from running the code
under test. Frames: global, metres, metres/cycle, radians. Object 0 = ball, 1..11 left, 12..22 right.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import estimators.base as base
from estimators.base import COUNT_MAX, Observation
from estimators.helios import Helios
from estimators.kalman import Kalman
from estimators.last_seen import LastSeen
from ss2d_env.core.params import ServerParams

P = ServerParams()


def obs(cycle, seen=(), pos=None, vel=None, pos_count=None, vel_count=None, dist_error=None, saw=False, me=9,
        me_pos=(0.0, 0.0), me_vel=(0.0, 0.0), view_width=1, face=0.0):
    """An observation of observer ``me`` at ``me_pos``; ``pos``/``vel``/counts: {object: value}."""
    p = np.full((23, 2), np.nan)
    v = np.full((23, 2), np.nan)
    p[me], v[me] = me_pos, me_vel
    for j, xy in (pos or {}).items():
        p[j] = xy
    for j, xy in (vel or {}).items():
        v[j] = xy
    pc = np.full(23, COUNT_MAX)
    vc = np.full(23, COUNT_MAX)
    pc[me] = vc[me] = 0
    for j, c in (pos_count or {}).items():
        pc[j] = c
    for j, c in (vel_count or {}).items():
        vc[j] = c
    s = np.zeros(23, bool)
    s[list(seen)] = True
    de = None if dist_error is None else np.array([dist_error.get(j, 0.0) for j in range(23)])
    return Observation(cycle, me, p, v, np.zeros(23), pc, vc, pc.copy(), s, s.copy(), saw=saw,
                       view_width=view_width, face=face, dist_error=de)


def polar(r, deg):
    """(x, y) [m] at distance ``r`` [m] and direction ``deg`` [deg] from the origin."""
    return (r * math.cos(math.radians(deg)), r * math.sin(math.radians(deg)))


# ================================================================ base: Observation
def test_from_arrays_masks_by_the_right_count_rows_and_copies():
    pos = np.arange(46, dtype=float).reshape(23, 2)
    vel = pos / 10
    counts = np.zeros((4, 23), int)
    counts[0] = 1
    counts[1] = 2
    counts[2] = 3
    counts[3] = 4
    counts[0, 3] = COUNT_MAX  # never seen: position missing (the velocity follows its own count)
    counts[0, 4] = COUNT_MAX - 1  # seen long ago: kept
    counts[1, 6] = COUNT_MAX  # the seen_pos row does not mask anything
    counts[2, 7] = COUNT_MAX  # velocity never seen: missing, position kept
    seen = np.zeros(23, int)
    seen[5] = 1
    de = np.full(23, 0.25)
    o = Observation.from_arrays(12, 9, pos, vel, np.arange(23), counts, seen, seen, saw=1, view_width=2.0,
                                face=1, dist_error=de)
    assert o.body.dtype == np.float64 and o.body[3] == 3.0
    assert np.isnan(o.pos[3]).all() and o.vel[3].tolist() == [0.6, 0.7]
    assert o.pos[4].tolist() == [8.0, 9.0] and o.pos[6].tolist() == [12.0, 13.0]
    assert o.vel[6].tolist() == [1.2, 1.3]
    assert np.isnan(o.vel[7]).all() and o.pos[7].tolist() == [14.0, 15.0]
    assert o.pos_count[0] == 1 and o.vel_count[0] == 3 and o.body_count[0] == 4
    assert o.cycle == 12 and o.observer == 9 and o.dist_error is de
    assert o.saw is True and o.view_width == 2 and type(o.view_width) is int
    assert o.face == 1.0 and type(o.face) is float
    assert o.seen.dtype == bool and o.ident.dtype == bool and o.seen[5] and not o.seen[4]
    assert o.self_pos.tolist() == [18.0, 19.0]
    counts[0, 0] = 99  # the observation owns its counts
    counts[2, 0] = 99
    counts[3, 0] = 99
    assert o.pos_count[0] == 1 and o.vel_count[0] == 3 and o.body_count[0] == 4


def test_from_arrays_defaults():
    counts = np.zeros((4, 23), int)
    o = Observation.from_arrays(0, 1, np.zeros((23, 2)), np.zeros((23, 2)), np.zeros(23), counts,
                                np.zeros(23, bool), np.zeros(23, bool))
    assert o.saw is False and o.view_width == 1 and o.face == 0.0 and o.dist_error is None
    assert o.heard_pos is None and o.heard_vel is None and o.heard_count is None and o.heard_from is None
    assert o.heard_pass is False
    hp, hv, hc, hf = np.ones((23, 2)), np.zeros((23, 2)), np.full(23, 3), np.full(23, -1)
    o = Observation.from_arrays(0, 1, np.zeros((23, 2)), np.zeros((23, 2)), np.zeros(23), counts,
                                np.zeros(23, bool), np.zeros(23, bool), heard=(hp, hv, hc, hf, True))
    assert o.heard_pos is hp and o.heard_vel is hv and o.heard_count is hc and o.heard_from is hf
    assert o.heard_pass is True


def test_from_match_reads_the_agents_row():
    rows = 22
    pos = np.zeros((rows, 23, 2))
    pos[4, :, 0] = 7.0  # row of agent 5
    counts = np.zeros((4, rows, 23), int)
    counts[0, 4] = 2
    counts[2, 4] = 3
    counts[3, 4] = 5
    seen = np.zeros((rows, 23), bool)
    seen[4, 1] = True
    de = np.zeros((rows, 23))
    de[4] = 0.5
    tracker = SimpleNamespace(pos=pos, vel=pos * 0.5, body=np.full((rows, 23), 0.3), counts=counts, seen=seen,
                              ident=seen, dist_error=de)
    saw = np.zeros(23, bool)
    saw[5] = True
    width = np.zeros(23, int)
    width[5] = 2
    body = np.zeros(23)
    body[5] = 0.5
    neck = np.zeros(23)
    neck[5] = 0.25
    match = SimpleNamespace(tracker=tracker, cycle=17, saw=saw, view_width=width,
                            field=SimpleNamespace(body=body, neck=neck))
    o = Observation.from_match(match, 5)
    assert o.cycle == 17 and o.observer == 5
    assert (o.pos[:, 0] == 7.0).all() and (o.vel[:, 0] == 3.5).all()
    assert (o.pos_count == 2).all() and (o.vel_count == 3).all() and (o.body_count == 5).all()
    assert o.seen[1] and not o.seen[2] and o.ident[1]
    assert o.saw is True and o.view_width == 2 and o.face == 0.75
    assert (o.dist_error == 0.5).all()
    assert (o.body == 0.3).all()


# ================================================================ base: registry
@pytest.fixture
def registry(monkeypatch):
    """A private copy of the registry; entry points come from ``fake`` (group checked)."""
    monkeypatch.setattr(base, "REGISTRY", dict(base.REGISTRY))
    monkeypatch.setattr(base, "_entry_points_loaded", False)
    calls = []
    eps = []

    def fake(*, group):
        calls.append(group)
        return list(eps) if group == "ss2d_vision.estimators" else []

    monkeypatch.setattr("importlib.metadata.entry_points", fake)
    return SimpleNamespace(calls=calls, eps=eps)


class _Learned:
    """A stand-in learned estimator (keeps its keyword arguments)."""

    needs_checkpoint = True

    def __init__(self, **kw):
        self.kw = kw


def test_register_validates_the_name_and_is_idempotent(registry):
    for bad in ("", "a:b", 3, None):
        with pytest.raises(ValueError, match="non-empty string without ':'"):
            base.register(bad, "estimators.last_seen:LastSeen")
    base.register("mine", "estimators.last_seen:LastSeen")
    base.register("mine", "estimators.last_seen:LastSeen")  # same target: fine
    assert base.REGISTRY["mine"] == base.EstimatorEntry("estimators.last_seen:LastSeen", False)
    with pytest.raises(ValueError, match="'mine' is already registered as 'estimators.last_seen:LastSeen'"):
        base.register("mine", "estimators.helios:Helios")
    with pytest.raises(ValueError, match="already registered"):
        base.register("mine", "estimators.last_seen:LastSeen", needs_checkpoint=True)
    base.register("mine2", "x:Y", needs_checkpoint=1)
    assert base.REGISTRY["mine2"].needs_checkpoint is True
    assert base.EstimatorEntry("m:C").needs_checkpoint is False


def test_builtin_lists(registry):
    assert base.known_estimators() == ["cyrus2024", "dnn", "dnn_online", "helios", "joint", "kalman", "last_seen",
                                       "lstm"]
    assert base.learned_estimators() == ("dnn", "lstm", "joint", "dnn_online")
    assert base.trainable_estimators() == ("dnn", "lstm", "joint")
    assert base.online_estimators() == ("last_seen", "helios", "kalman", "cyrus2024")
    assert registry.calls == ["ss2d_vision.estimators"]  # once, cached afterwards


def test_entry_points_register_and_keep_builtins(registry):
    from importlib.metadata import EntryPoint

    registry.eps.extend([EntryPoint("ep_learned", "tests.test_mut_est:_Learned", "ss2d_vision.estimators"),
                         EntryPoint("ep_online", "estimators.last_seen:LastSeen", "ss2d_vision.estimators"),
                         EntryPoint("helios", "estimators.last_seen:LastSeen", "ss2d_vision.estimators")])
    assert "ep_learned" in base.learned_estimators() and "ep_online" in base.online_estimators()
    assert base.REGISTRY["ep_learned"] == base.EstimatorEntry("tests.test_mut_est:_Learned", True)
    assert base.REGISTRY["ep_online"] == base.EstimatorEntry("estimators.last_seen:LastSeen", False)
    assert base.REGISTRY["helios"].target == "estimators.helios:Helios"  # a built-in name is not taken over
    assert isinstance(base.make_estimator("helios"), Helios)


def test_entry_points_load_once(registry):
    base.known_estimators()
    base.learned_estimators()
    base.online_estimators()
    base.make_estimator("last_seen")
    assert registry.calls == ["ss2d_vision.estimators"]


def test_make_estimator_by_name_string_and_class(registry):
    assert isinstance(base.make_estimator("kalman", gate_sigma=2.0), Kalman)
    assert base.make_estimator("kalman", gate_sigma=2.0).gate_sigma == 2.0
    assert isinstance(base.make_estimator("estimators.helios:Helios"), Helios)
    est = base.make_estimator(_Learned, checkpoint="c")
    assert isinstance(est, _Learned) and est.kw == {"checkpoint": "c"}
    est = base.make_estimator("tests.test_mut_est:_Learned", a=1)
    assert est.kw == {"a": 1}
    with pytest.raises(ValueError, match=r"unknown estimator 'oracle'; known: cyrus2024, dnn, dnn_online, helios, "
                                         r"joint, kalman, last_seen, lstm or module:Class \(register\(\) is per "
                                         r"process: in subprocesses name a plug-in 'module:Class'\)$"):
        base.make_estimator("oracle")
    with pytest.raises(ValueError, match="^unknown estimator 3; known: "):
        base.make_estimator(3)
    with pytest.raises(ValueError, match=r"estimator target must look like 'module:Class', got 'estimators.helios'"):
        base.register("nocolon", "estimators.helios")
        base.make_estimator("nocolon")


def test_check_online_estimator_message(registry):
    base.check_online_estimator("kalman")
    with pytest.raises(ValueError, match=r"^policy must be one of last_seen, helios, kalman, cyrus2024 or "
                                         r"module:Class \(no checkpoint needed\), got 'dnn' \(it needs a trained "
                                         r"checkpoint\)$"):
        base.check_online_estimator("dnn", "policy")
    with pytest.raises(ValueError, match=r"^estimator must be one of"):
        base.check_online_estimator("nope")


def test_estimator_with_checkpoints_joins_the_folder(registry):
    base.register("learned_x", "tests.test_mut_est:_Learned", needs_checkpoint=True)
    est = base.estimator_with_checkpoints("learned_x", "/ck")
    assert est.kw == {"checkpoint": "/ck/learned_x"}
    for empty in (None, ""):
        with pytest.raises(ValueError, match=r"^estimator 'learned_x' needs --checkpoint-dir with "
                                             r"learned_x\.safetensors \(or --checkpoint-dir pretrained: the "
                                             r"shipped ones\)$"):
            base.estimator_with_checkpoints("learned_x", empty)
    # "pretrained" is the shipped set: the estimator gets checkpoint="pretrained" (it resolves it)
    assert base.estimator_with_checkpoints("learned_x", "pretrained").kw == {"checkpoint": "pretrained"}
    assert isinstance(base.estimator_with_checkpoints("last_seen", "/ck"), LastSeen)


# ================================================================ last_seen
def test_last_seen_fresh_and_after_reset_is_missing_with_the_right_shapes():
    w = LastSeen().predict()
    assert w.pos.shape == (23, 2) and w.vel.shape == (23, 2) and w.error.shape == (23,)
    assert np.isnan(w.pos).all() and np.isnan(w.vel).all() and np.isinf(w.error).all()
    est = LastSeen()
    est.update(obs(1, seen=[5], pos={5: (1.0, 2.0)}, pos_count={5: 0}))
    est.reset(params=P)
    w = est.predict()
    assert np.isnan(w.pos).all() and np.isnan(w.vel).all() and np.isinf(w.error).all()


def test_last_seen_error_edges_and_copies():
    est = LastSeen()
    o = obs(3, pos={5: (1.0, 2.0), 6: (3.0, 4.0)}, vel={5: (0.1, 0.2)}, pos_count={5: COUNT_MAX - 1, 6: 0})
    est.update(o)
    w = est.predict()
    assert w.error[5] == pytest.approx(0.6 * (COUNT_MAX - 1)) and w.error[6] == 0.0 and w.error[7] == np.inf
    assert w.vel[5].tolist() == [0.1, 0.2]
    w.pos[5] = 99.0
    w.vel[5] = 99.0
    assert o.pos[5].tolist() == [1.0, 2.0] and o.vel[5].tolist() == [0.1, 0.2]


# ================================================================ helios
def _helios(params=P):
    est = Helios()
    est.reset(params=params)
    return est


def test_helios_fresh_and_reset_know_nothing():
    for est in (Helios(), _helios()):
        w = est.predict()
        assert w.pos.shape == (23, 2) and w.vel.shape == (23, 2) and w.error.shape == (23,)
        assert np.isnan(w.pos).all() and np.isnan(w.vel).all() and np.isinf(w.error).all()
    est = _helios()
    est.update(obs(1, seen=[5], pos={5: (1.0, 2.0)}, pos_count={5: 0}))
    est.reset(params=P)
    assert np.isnan(est.predict().pos).all()


def test_helios_reset_uses_the_given_params():
    est = _helios(ServerParams(ball_decay=0.5))
    est.update(obs(1, seen=[0], pos={0: (0.0, 5.0)}, vel={0: (2.0, 0.0)}, pos_count={0: 0}, vel_count={0: 0}))
    est.update(obs(2, pos={0: (0.0, 5.0)}, pos_count={0: 1}))
    w = est.predict()
    assert w.pos[0].tolist() == [2.0, 5.0] and w.vel[0].tolist() == [1.0, 0.0]


def test_helios_self_slot_is_the_observation():
    est = _helios()
    est.update(obs(1, me_pos=(-3.0, 4.0), me_vel=(0.2, 0.1)))
    w = est.predict()
    assert w.pos[9].tolist() == [-3.0, 4.0] and w.vel[9].tolist() == [0.2, 0.1] and w.error[9] == 0.0
    o = obs(2, me_pos=(-3.0, 4.0))
    o.vel[9] = np.nan  # unknown own velocity -> 0
    est.update(o)
    assert est.predict().vel[9].tolist() == [0.0, 0.0]


def test_helios_error_is_distance_error_plus_reach():
    est = _helios()
    est.update(obs(1, seen=[0, 5], pos={0: (3.0, 0.0), 5: (10.0, 0.0)}, pos_count={0: 0, 5: 0},
                   dist_error={0: 0.2, 5: 0.4}))
    w = est.predict()
    assert w.error[0] == pytest.approx(0.2) and w.error[5] == pytest.approx(0.4)
    est.update(obs(2, pos={0: (3.0, 0.0), 5: (10.0, 0.0)}, pos_count={0: 2, 5: 29}, dist_error={0: 0.2, 5: 0.4}))
    w = est.predict()
    assert w.error[0] == pytest.approx(0.2 + 2 * 0.9)  # ball: ball_speed_max 3 * 0.3 per cycle
    assert w.error[5] == pytest.approx(0.4 + 29 * 1.05)  # player_speed_max per cycle, not yet forgotten
    est.update(obs(3, pos={0: (3.0, 0.0), 5: (10.0, 0.0)}, pos_count={0: 30, 5: 30}))
    w = est.predict()
    assert w.error[0] == 50.0 and w.error[5] == 50.0


def test_helios_forgotten_player_stops_moving():
    for pc, x in ((29, 10.5), (30, 10.0)):
        est = _helios()
        est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (0.5, 0.0)}, pos_count={5: 0},
                       vel_count={5: 0}))
        est.update(obs(2, pos={5: (10.0, 0.0)}, pos_count={5: pc}))
        assert est.predict().pos[5][0] == pytest.approx(x), pc


def test_helios_ball_keeps_moving_past_five_cycles():
    est = _helios()
    est.update(obs(1, seen=[0], pos={0: (0.0, 0.5)}, vel={0: (1.0, 0.0)}, pos_count={0: 0}, vel_count={0: 0}))
    for k in range(1, 8):
        est.update(obs(1 + k, pos={0: (0.0, 0.5)}, pos_count={0: k}))
    # x = sum_{i<7} 0.94^i = (1 - 0.94^7) / 0.06
    assert est.predict().pos[0][0] == pytest.approx((1 - 0.94 ** 7) / 0.06, rel=1e-12)


def test_helios_one_cycle_player_velocity_moves_four_times():
    est = _helios()
    est.update(obs(10, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}))
    est.update(obs(11, seen=[5], pos={5: (10.5, 0.0)}, pos_count={5: 0}))
    # (0.5, 0) / 1 cycle * player_decay 0.4 = (0.2, 0); vel_count 1 -> moves at 1, 2, 3, 4
    assert est.predict().vel[5].tolist() == pytest.approx([0.2, 0.0])
    for k, x in ((1, 10.7), (2, 10.9), (3, 11.1), (4, 11.3), (5, 11.3)):
        est.update(obs(11 + k, pos={5: (10.5, 0.0)}, pos_count={5: k}))
        assert est.predict().pos[5][0] == pytest.approx(x), k


def test_helios_left_1_gets_a_displacement_velocity_too():
    est = _helios()
    est.update(obs(10, seen=[1], pos={1: (10.0, 0.0)}, pos_count={1: 0}))
    est.update(obs(11, seen=[1], pos={1: (10.5, 0.0)}, pos_count={1: 0}))
    assert est.predict().vel[1].tolist() == pytest.approx([0.2, 0.0])  # 0.5 m in 1 cycle, times 0.4


def test_helios_player_gap_of_three_cycles_gives_no_velocity():
    est = _helios()
    est.update(obs(10, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}))
    est.update(obs(13, seen=[5], pos={5: (11.5, 0.0)}, pos_count={5: 0}))
    est.update(obs(14, pos={5: (11.5, 0.0)}, pos_count={5: 1}))
    assert est.predict().pos[5].tolist() == [11.5, 0.0]
    assert est.predict().vel[5].tolist() == [0.0, 0.0]


def test_helios_displacement_velocity_needs_distance_under_40_m():
    for x, vx in ((39.9, 0.2), (40.0, 0.0)):
        est = _helios()
        est.update(obs(10, seen=[5], pos={5: (x - 0.5, 0.0)}, pos_count={5: 0}))
        est.update(obs(11, seen=[5], pos={5: (x, 0.0)}, pos_count={5: 0}))
        assert est.predict().vel[5][0] == pytest.approx(vx), x
    # measured from the observer, not the origin: observer at (30, 0), player at (50, 0) is 20 m away
    est = _helios()
    est.update(obs(10, seen=[5], pos={5: (49.5, 0.0)}, pos_count={5: 0}, me_pos=(30.0, 0.0)))
    est.update(obs(11, seen=[5], pos={5: (50.0, 0.0)}, pos_count={5: 0}, me_pos=(30.0, 0.0)))
    assert est.predict().vel[5][0] == pytest.approx(0.2)


def test_helios_cap_applies_to_the_speed_not_each_axis():
    est = _helios()
    est.update(obs(10, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}))
    est.update(obs(11, seen=[5], pos={5: (13.0, 4.0)}, pos_count={5: 0}))
    # (3, 4) has speed 5 -> scaled to 1.155 along (0.6, 0.8), then times 0.4
    np.testing.assert_allclose(est.predict().vel[5], (1.155 * 0.6 * 0.4, 1.155 * 0.8 * 0.4), rtol=1e-12)


@pytest.mark.parametrize("gap", [1, 3])
def test_helios_ball_velocity_from_displacement(gap):
    est = _helios()
    est.update(obs(10, seen=[0], pos={0: (3.0, 0.0)}, pos_count={0: 0}))
    est.update(obs(10 + gap, seen=[0], pos={0: (4.0, 1.0)}, pos_count={0: 0}))
    # v = displacement * d^k / (1 + d + ... + d^(k-1)), d = 0.94
    scale = {1: 0.94, 3: 0.94 ** 3 / (1 + 0.94 + 0.94 ** 2)}[gap]
    np.testing.assert_allclose(est.predict().vel[0], (scale, scale), rtol=1e-12)


def test_helios_ball_gap_of_four_gives_no_velocity():
    est = _helios()
    est.update(obs(10, seen=[0], pos={0: (3.0, 0.0)}, pos_count={0: 0}))
    est.update(obs(14, seen=[0], pos={0: (4.0, 0.0)}, pos_count={0: 0}))
    assert est.predict().vel[0].tolist() == [0.0, 0.0]


def test_helios_sent_velocity_needs_a_fresh_vel_count():
    est = _helios()
    est.update(obs(10, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (0.5, 0.0)}, pos_count={5: 0}, vel_count={5: 1}))
    assert est.predict().vel[5].tolist() == [0.0, 0.0]  # first sighting, stale velocity: unknown (0)
    est = _helios()
    o = obs(10, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}, vel_count={5: 0})
    o.vel[5] = (0.5, np.nan)  # half a velocity is none
    est.update(o)
    assert est.predict().vel[5].tolist() == [0.0, 0.0]


def test_helios_first_sighting_without_velocity_does_not_move():
    est = _helios()
    est.update(obs(10, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}))
    est.update(obs(11, pos={5: (10.0, 0.0)}, pos_count={5: 1}))
    assert est.predict().pos[5].tolist() == [10.0, 0.0]


def _ghost_run(target, at, *, me=9, view_width=1, face=0.0, counts=(9, 10), reseen=False):
    """Seen once at ``at``, then unseen in two sees with ``counts``; returns the target's error."""
    est = _helios()
    est.update(obs(1, seen=[target], pos={target: at}, pos_count={target: 0}, me=me, view_width=view_width,
                   face=face))
    errs = []
    for i, c in enumerate(counts):
        est.update(obs(2 + i, pos={target: at}, pos_count={target: c}, saw=True, me=me, view_width=view_width,
                       face=face))
        errs.append(est.predict().error[target])
    if reseen:
        est.update(obs(10, seen=[target], pos={target: at}, pos_count={target: 0}, me=me, view_width=view_width,
                       face=face))
        est.update(obs(11, pos={target: at}, pos_count={target: 10}, saw=True, me=me, view_width=view_width,
                       face=face))
        errs.append(est.predict().error[target])
    return errs


def test_helios_ghost_erased_after_two_sees_at_pos_count_10():
    # opponent right_3 (object 14) straight ahead at 10 m, normal cone (+-60 deg)
    assert _ghost_run(14, (10.0, 0.0)) == [pytest.approx(9 * 1.05), 50.0]
    assert _ghost_run(14, (10.0, 0.0), counts=(9, 9)) == [pytest.approx(9 * 1.05), pytest.approx(9 * 1.05)]
    assert _ghost_run(14, (10.0, 0.0), counts=(10,)) == [pytest.approx(10 * 1.05)]  # one see is not enough
    # seen again: the ghost count starts over
    assert _ghost_run(14, (10.0, 0.0), reseen=True)[-1] == pytest.approx(10 * 1.05)


def test_helios_ghost_only_when_not_sent_by_a_see():
    est = _helios()
    est.update(obs(1, seen=[14], pos={14: (10.0, 0.0)}, pos_count={14: 0}))
    for c in (9, 10):
        est.update(obs(c - 7, pos={14: (10.0, 0.0)}, pos_count={14: c}, saw=False))
    assert est.predict().error[14] == pytest.approx(10 * 1.05)


def test_helios_ghost_margins_teammate_5_deg_opponent_1_deg():
    # at 57 deg in a +-60 deg cone: inside for an opponent (60 - 1), outside for a teammate (60 - 5)
    assert _ghost_run(14, polar(10.0, 58.5))[-1] == 50.0
    assert _ghost_run(5, polar(10.0, 55.5))[-1] == pytest.approx(10 * 1.05)
    assert _ghost_run(5, polar(10.0, -54.0))[-1] == 50.0
    assert _ghost_run(14, polar(10.0, -59.5))[-1] == pytest.approx(10 * 1.05)
    # observer 11 is a left player: left_5 is its teammate; observer 12 (right_1): left_5 is an opponent
    assert _ghost_run(5, polar(10.0, 57.0), me=11)[-1] == pytest.approx(10 * 1.05)
    assert _ghost_run(5, polar(10.0, 57.0), me=12)[-1] == 50.0
    assert _ghost_run(14, polar(10.0, 57.0), me=12)[-1] == pytest.approx(10 * 1.05)


def test_helios_ghost_uses_the_view_width_and_face():
    # narrow cone +-30 deg: an opponent at 35 deg is outside; wide +-90: at 85 deg inside
    assert _ghost_run(14, polar(10.0, 35.0), view_width=0)[-1] == pytest.approx(10 * 1.05)
    assert _ghost_run(14, polar(10.0, 25.0), view_width=0)[-1] == 50.0
    assert _ghost_run(14, polar(10.0, 85.0), view_width=2)[-1] == 50.0
    # facing +y (90 deg): a player at 150 deg is 60 deg off (outside a normal cone less 1 deg), at 140 inside
    assert _ghost_run(14, polar(10.0, 150.0), face=math.pi / 2)[-1] == pytest.approx(10 * 1.05)
    assert _ghost_run(14, polar(10.0, 140.0), face=math.pi / 2)[-1] == 50.0
    # behind: facing 170 deg, a player at -170 deg is 20 deg off (the angle wraps)
    assert _ghost_run(14, polar(10.0, -170.0), face=math.radians(170.0))[-1] == 50.0


def test_helios_ghost_cone_follows_visible_angle():
    # visible_angle 60 deg: the normal cone is 80 deg wide (+-40); an opponent at 45 deg is outside
    for params, err in ((ServerParams(visible_angle=60.0), pytest.approx(10 * 1.05)), (P, 50.0)):
        est = _helios(params)
        est.update(obs(1, seen=[14], pos={14: polar(10.0, 45.0)}, pos_count={14: 0}))
        for c in (9, 10):
            est.update(obs(c - 7, pos={14: polar(10.0, 45.0)}, pos_count={14: c}, saw=True))
        assert est.predict().error[14] == err


def test_helios_ghost_cone_is_centred_on_the_observer():
    # observer at (20, 20) facing +x: a player at (30, 20) is straight ahead, at (10, 20) behind
    for at, err in (((30.0, 20.0), 50.0), ((10.0, 20.0), pytest.approx(10 * 1.05))):
        est = _helios()
        est.update(obs(1, seen=[14], pos={14: at}, pos_count={14: 0}, me_pos=(20.0, 20.0)))
        for c in (9, 10):
            est.update(obs(c - 7, pos={14: at}, pos_count={14: c}, saw=True, me_pos=(20.0, 20.0)))
        assert est.predict().error[14] == err, at


def test_helios_ball_is_never_a_ghost():
    errs = _ghost_run(0, (10.0, 0.0))
    assert errs == [pytest.approx(9 * 0.9), pytest.approx(10 * 0.9)]


def test_helios_seen_again_clears_the_erased_flag():
    est = _helios()
    est.update(obs(1, seen=[14], pos={14: (10.0, 0.0)}, pos_count={14: 0}))
    for c in (9, 10):
        est.update(obs(c - 7, pos={14: (10.0, 0.0)}, pos_count={14: c}, saw=True))
    assert est.predict().error[14] == 50.0
    est.update(obs(5, seen=[14], pos={14: (11.0, 0.0)}, pos_count={14: 0}))
    w = est.predict()
    assert w.error[14] == 0.0 and w.pos[14].tolist() == [11.0, 0.0]


# ================================================================ kalman
def _kalman(**kw):
    est = Kalman(**kw)
    est.reset(params=P)
    return est


@pytest.mark.parametrize("field", ["player_accel_sigma", "ball_accel_sigma", "gate_sigma"])
def test_kalman_rejects_non_positive_sigmas(field):
    for bad in (0.0, -1.0):
        with pytest.raises(ValueError, match="^Kalman: sigmas must be > 0$"):
            Kalman(**{field: bad})
    est = Kalman(**{field: 1e-9})
    assert getattr(est, field) == 1e-9


def test_kalman_defaults():
    est = Kalman()
    assert (est.player_accel_sigma, est.ball_accel_sigma, est.gate_sigma, est.coast, est.coast_decay) == (
        0.35, 0.6, 4.0, 5, 0.8)
    assert np.isnan(est.predict().pos).all() and np.isinf(est.predict().error).all()


def test_kalman_reset_forgets_and_uses_the_params():
    est = _kalman()
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}))
    est.reset(params=ServerParams(ball_decay=0.5))
    w = est.predict()
    assert np.isnan(w.pos).all() and np.isinf(w.error).all()
    est.update(obs(1, seen=[0], pos={0: (0.0, 5.0)}, vel={0: (2.0, 0.0)}, pos_count={0: 0}, vel_count={0: 0}))
    est.update(obs(2, pos={0: (0.0, 5.0)}, pos_count={0: 1}))
    w = est.predict()
    assert w.pos[0].tolist() == pytest.approx([2.0, 5.0]) and w.vel[0].tolist() == pytest.approx([1.0, 0.0])
    # the players' velocity does not decay (F's diagonal is 1 for them)
    est.update(obs(3, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (0.5, 0.0)}, pos_count={5: 0}, vel_count={5: 0}))
    est.update(obs(4, pos={5: (10.0, 0.0)}, pos_count={5: 1}))
    assert est.predict().vel[5].tolist() == pytest.approx([0.5, 0.0])


def test_kalman_process_noise_by_hand():
    est = _kalman()
    est.x[5, 2:] = (3.0, 4.0)  # speed 5: sigma 0.35 + 0.1 * 5 = 0.85
    est.x[0, 2:] = (0.6, 0.8)  # ball speed 1: sigma 0.6 * 0.2 + 0.05 * 1 = 0.17
    Q = est._process_noise()
    for j, sa in ((5, 0.85), (0, 0.17), (7, 0.35)):
        q = sa ** 2
        expect = np.array([[q / 4, 0, q / 2, 0], [0, q / 4, 0, q / 2], [q / 2, 0, q, 0], [0, q / 2, 0, q]])
        np.testing.assert_allclose(Q[j], expect, rtol=1e-12, atol=0, err_msg=str(j))
    assert Q.shape == (23, 4, 4)


def test_kalman_custom_sigmas_enter_the_noise():
    est = _kalman(player_accel_sigma=1.0, ball_accel_sigma=2.0)
    Q = est._process_noise()
    assert Q[5, 2, 2] == pytest.approx(1.0) and Q[0, 2, 2] == pytest.approx(0.4 ** 2)


def test_kalman_self_slot():
    est = _kalman()
    o = obs(1, me_pos=(-3.0, 4.0), me_vel=(0.2, 0.1))
    o.seen[9] = True  # the own slot is never "corrected"
    est.update(o)
    w = est.predict()
    assert w.pos[9].tolist() == [-3.0, 4.0] and w.vel[9].tolist() == [0.2, 0.1]
    assert w.error[9] == pytest.approx(math.sqrt(2e-6), rel=1e-12)
    np.testing.assert_array_equal(est.P[9], np.diag([1e-6, 1e-6, 1e-4, 1e-4]))
    o = obs(2, me_pos=(-3.0, 4.0))
    o.vel[9] = np.nan
    est.update(o)
    assert est.predict().vel[9].tolist() == [0.0, 0.0]


def test_kalman_seen_flag_with_nan_position_is_ignored():
    est = _kalman()
    est.update(obs(1, seen=[5], pos_count={5: 0}))  # seen but no position
    assert np.isnan(est.predict().pos[5]).all()
    assert est.unseen[5] == 1


def _s_t(d):
    return d * math.radians(0.5) / math.sqrt(3) + 0.02


def test_kalman_first_sighting_covariance_along_and_across_the_ray():
    est = _kalman()
    est.update(obs(1, seen=[5, 6, 7], pos={5: (0.0, 10.0), 6: (6.0, 8.0), 7: (3.0, 0.0)},
                   pos_count={5: 0, 6: 0, 7: 0}, dist_error={5: 0.3, 6: 0.3, 7: 0.01}))
    sr2, st2 = 0.03, _s_t(10.0) ** 2
    np.testing.assert_allclose(est.P[5, :2, :2], [[st2, 0], [0, sr2]], rtol=1e-12, atol=1e-15)
    # along (0.6, 0.8), across (-0.8, 0.6)
    np.testing.assert_allclose(est.P[6, :2, :2], [[0.36 * sr2 + 0.64 * st2, 0.48 * (sr2 - st2)],
                                                  [0.48 * (sr2 - st2), 0.64 * sr2 + 0.36 * st2]], rtol=1e-12)
    # distance error below 5 cm is floored at 5 cm
    np.testing.assert_allclose(est.P[7, :2, :2], [[0.05 ** 2 / 3, 0], [0, _s_t(3.0) ** 2]], rtol=1e-12, atol=1e-15)
    for j in (5, 6, 7):
        np.testing.assert_array_equal(est.P[j, 2:, 2:], np.eye(2))
        np.testing.assert_array_equal(est.P[j, :2, 2:], np.zeros((2, 2)))
        assert est.x[j, 2:].tolist() == [0.0, 0.0]
    assert est.predict().error[5] == pytest.approx(math.sqrt(sr2 + st2), rel=1e-12)


def test_kalman_ray_starts_at_the_observer():
    est = _kalman()
    # observer at (20, 0), left_5 at (20, 10): 10 m along +y from the observer
    est.update(obs(1, seen=[5], pos={5: (20.0, 10.0)}, pos_count={5: 0}, dist_error={5: 0.3}, me_pos=(20.0, 0.0)))
    np.testing.assert_allclose(est.P[5, :2, :2], [[_s_t(10.0) ** 2, 0], [0, 0.03]], rtol=1e-12, atol=1e-15)


def test_kalman_distance_error_defaults_to_5_percent():
    est = _kalman()
    est.update(obs(1, seen=[5], pos={5: (20.0, 0.0)}, pos_count={5: 0}))  # dist_error None
    assert est.P[5, 0, 0] == pytest.approx(1.0 / 3, rel=1e-12)  # (0.05 * 20)^2 / 3
    assert est.P[5, 1, 1] == pytest.approx(_s_t(20.0) ** 2, rel=1e-12)


def test_kalman_ray_length_floor_of_10_cm():
    est = _kalman()
    # 5 cm from the observer: d = 0.1, so u = (0.5, 0) and w = (0, 0.5)
    est.update(obs(1, seen=[5], pos={5: (0.05, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    np.testing.assert_allclose(est.P[5, :2, :2], [[0.03 * 0.25, 0], [0, _s_t(0.1) ** 2 * 0.25]], rtol=1e-12,
                               atol=1e-15)


def test_kalman_first_sighting_with_velocity():
    est = _kalman()
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (0.5, -0.1)}, pos_count={5: 0}, vel_count={5: 0},
                   dist_error={5: 0.3}))
    assert est.x[5].tolist() == [10.0, 0.0, 0.5, -0.1]
    np.testing.assert_array_equal(est.P[5, 2:, 2:], np.eye(2) * 0.05)
    est = _kalman()
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (0.5, -0.1)}, pos_count={5: 0}, vel_count={5: 1},
                   dist_error={5: 0.3}))
    assert est.x[5].tolist() == [10.0, 0.0, 0.0, 0.0]  # a stale velocity is not measured


def test_kalman_velocity_with_a_missing_component_is_not_measured():
    est = _kalman()
    o = obs(1, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}, vel_count={5: 0}, dist_error={5: 0.3})
    o.vel[5] = (np.nan, 0.3)
    est.update(o)
    assert est.x[5].tolist() == [10.0, 0.0, 0.0, 0.0]
    assert est.P[5, 2, 2] == 1.0


def test_kalman_ball_prediction_in_both_axes():
    est = _kalman()
    est.update(obs(1, seen=[0], pos={0: (5.0, 2.0)}, vel={0: (1.0, 0.5)}, pos_count={0: 0}, vel_count={0: 0}))
    est.update(obs(2, pos={0: (5.0, 2.0)}, pos_count={0: 1}))
    w = est.predict()
    np.testing.assert_allclose(w.pos[0], (6.0, 2.5), rtol=1e-12)
    np.testing.assert_allclose(w.vel[0], (0.94, 0.47), rtol=1e-12)


def test_kalman_position_and_velocity_update_by_hand():
    est = _kalman()
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (0.5, 0.0)}, pos_count={5: 0}, vel_count={5: 0},
                   dist_error={5: 0.3}))
    est.update(obs(2, seen=[5], pos={5: (10.6, 0.0)}, vel={5: (0.45, 0.0)}, pos_count={5: 0}, vel_count={5: 0},
                   dist_error={5: 0.3}))
    # x block after the reinit: P = diag(0.03, 0.05); predict with F = [[1, 1], [0, 1]] and
    # q = (0.35 + 0.1 * 0.5)^2 = 0.16 -> Pxx 0.03 + 0.05 + 0.04, Pxv 0.05 + 0.08, Pvv 0.05 + 0.16
    pxx, pxv, pvv = 0.12, 0.13, 0.21
    d = 10.6
    rv = (0.02 * d / math.sqrt(3) + 0.02) ** 2 + (d * math.radians(0.05)) ** 2
    a, b, c = pxx + 0.03, pxv, pvv + rv  # S = [[a, b], [b, c]]
    det = a * c - b * b
    si = np.array([[c, -b], [-b, a]]) / det
    Pm = np.array([[pxx, pxv], [pxv, pvv]])
    K = Pm @ si
    innov = np.array([10.6 - 10.5, 0.45 - 0.5])
    x = np.array([10.5, 0.5]) + K @ innov
    post = (np.eye(2) - K) @ Pm
    assert est.x[5, 0] == pytest.approx(x[0], rel=1e-12) and est.x[5, 2] == pytest.approx(x[1], rel=1e-12)
    assert est.P[5, 0, 0] == pytest.approx(post[0, 0], rel=1e-9)
    assert est.P[5, 2, 2] == pytest.approx(post[1, 1], rel=1e-9)
    assert est.x[5, 1] == pytest.approx(0.0, abs=1e-12) and est.x[5, 3] == pytest.approx(0.0, abs=1e-12)


def test_kalman_gate_at_four_sigma():
    # after a sighting at (10, 0) with a 0.3 m half-width: S_xx = 0.03 + 1 + 0.35^2 / 4 + 0.03 = 1.090625,
    # so 4 sigma = 4.177 m: a jump of 4.1 m is corrected, 4.4 m re-initialises
    sxx = 0.03 + 1 + 0.35 ** 2 / 4 + 0.03
    for dx, reinit in ((4.1, False), (4.4, True)):
        est = _kalman()
        est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
        est.update(obs(2, seen=[5], pos={5: (10.0 + dx, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
        pxx = sxx - 0.03
        expect = 10.0 + dx if reinit else 10.0 + pxx / sxx * dx
        assert est.predict().pos[5][0] == pytest.approx(expect, rel=1e-12), dx
    # a 2-sigma gate re-initialises at 2.5 m (m2 = 2.5^2 / 1.09 = 5.7 > 4)
    est = _kalman(gate_sigma=2.0)
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    est.update(obs(2, seen=[5], pos={5: (12.5, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    assert est.predict().pos[5][0] == 12.5


def test_kalman_gate_uses_the_velocity_prediction():
    # moving 1 m/cycle: the sighting 1 m ahead is on the prediction (innovation 0)
    est = _kalman()
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (1.0, 0.0)}, pos_count={5: 0}, vel_count={5: 0},
                   dist_error={5: 0.3}))
    est.update(obs(2, seen=[5], pos={5: (11.0, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    w = est.predict()
    assert w.pos[5][0] == pytest.approx(11.0, rel=1e-12) and w.vel[5][0] == pytest.approx(1.0, rel=1e-12)


def test_kalman_custom_coast():
    est = _kalman(coast=2, coast_decay=0.5)
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, vel={5: (1.0, 0.0)}, pos_count={5: 0}, vel_count={5: 0}))
    # unseen 1: moves 1.0; unseen 2: v * 0.5; then stale (unseen >= 2): stays
    for k, x in ((1, 11.0), (2, 11.5), (3, 11.5), (4, 11.5)):
        est.update(obs(1 + k, pos={5: (10.0, 0.0)}, pos_count={5: k}))
        assert est.predict().pos[5][0] == pytest.approx(x), k


def test_kalman_ball_never_coasts_to_a_stop():
    est = _kalman()
    est.update(obs(1, seen=[0], pos={0: (0.0, 0.5)}, vel={0: (1.0, 0.0)}, pos_count={0: 0}, vel_count={0: 0}))
    for k in range(1, 8):
        est.update(obs(1 + k, pos={0: (0.0, 0.5)}, pos_count={0: k}))
    w = est.predict()
    assert w.pos[0][0] == pytest.approx((1 - 0.94 ** 7) / 0.06, rel=1e-12)
    assert w.vel[0][0] == pytest.approx(0.94 ** 7, rel=1e-12)


def test_kalman_error_grows_by_the_predicted_covariance():
    est = _kalman()
    est.update(obs(1, seen=[5], pos={5: (10.0, 0.0)}, pos_count={5: 0}, dist_error={5: 0.3}))
    est.update(obs(2, pos={5: (10.0, 0.0)}, pos_count={5: 1}))
    # Pxx = 0.03 + 1 + q/4, Pyy = s_t(10)^2 + 1 + q/4, q = 0.35^2
    q = 0.35 ** 2
    expect = math.sqrt(0.03 + 1 + q / 4 + _s_t(10.0) ** 2 + 1 + q / 4)
    assert est.predict().error[5] == pytest.approx(expect, rel=1e-12)
    assert est.unseen[5] == 1


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(0, COUNT_MAX), min_size=23, max_size=23),
       st.lists(st.floats(-60.0, 60.0), min_size=46, max_size=46))
def test_last_seen_property(counts, xy):
    """Last seen = the observation's positions; error 0.6 m per cycle of pos_count, inf when never seen."""
    o = obs(1)
    o.pos = np.array(xy).reshape(23, 2)
    o.pos_count = np.array(counts)
    est = LastSeen()
    est.update(o)
    w = est.predict()
    np.testing.assert_array_equal(w.pos, o.pos)
    want = [math.inf if c == COUNT_MAX else 0.6 * c for c in counts]
    np.testing.assert_allclose(w.error, want, rtol=1e-12)
