"""Known answers for ss2d_env/core/localization.py, worked out by hand from librcsc's rules.

The distance table is ESTIMATION_NOTES.md's (``min = exp((rint(ln(D - 0.05) / q) - 0.5) q)``,
``max = exp((rint(ln(D + 0.049999) / q) + 0.49999) q)``), written again here from the notes;
the rows it gives are checked against the notes' own printed rows first.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ss2d_env.core.localization import face_from_line, localize_batch, localize_objects
from ss2d_env.core.params import ServerParams
from ss2d_env.core.see_message import see_full

DIR_ERR = math.radians(0.5)


def table(seen: float, q: float) -> tuple[float, float]:
    """Librcsc's (midpoint, half-width) of the true distances printed as ``seen`` (the notes' formula)."""
    lo = 0.0 if seen - 0.05 <= 0 else math.exp((round(math.log(seen - 0.05) / q) - 0.5) * q)
    hi = math.exp((round(math.log(seen + 0.049999) / q) + 0.49999) * q)
    return (lo + hi) / 2, (hi - lo) / 2


def test_the_table_written_here_gives_the_notes_rows():
    for seen, mid, half in ((10.0, 9.9867, 0.4989), (20.1, 20.1106, 1.0047), (30.0, 30.0016, 1.4988),
                            (49.4, 49.4642, 2.4712)):
        m, h = table(seen, 0.1)
        assert m == pytest.approx(mid, abs=1e-4) and h == pytest.approx(half, abs=1e-4)


@pytest.mark.parametrize(("name", "tok", "outside", "face_deg"), [
    ("l r", 30, False, 60.0),     # alpha = 30 - 90 = -60 deg, face = 0 - (-60)
    ("l r", -30, False, -60.0),   # alpha = -30 + 90 = 60 deg
    ("l r", 90, False, 0.0),      # looking straight at the right line
    ("l l", 30, False, -120.0),   # 180 + 60 = 240 -> -120
    ("l l", -40, False, 130.0),   # 180 - 50
    ("l t", 20, False, -20.0),    # -90 + 70
    ("l b", -20, False, 20.0),    # 90 - 70
    ("l b", 10, False, 170.0),    # 90 + 80
    ("l r", 30, True, -120.0),    # outside: the normal is turned by 180 deg
    ("l l", 90, True, 0.0),       # beyond the left line, looking at it (+x)
])
def test_face_from_line_by_hand(name, tok, outside, face_deg):
    face = face_from_line(name, tok, outside=outside)
    assert math.degrees(face) == pytest.approx(face_deg, abs=1e-9)
    assert -math.pi < face <= math.pi


def test_face_from_line_wraps_into_minus_pi_pi():
    # "l l" normal pi, token 90 -> alpha 0 -> face pi; outside -> 2 pi -> 0
    assert face_from_line("l l", 90) == pytest.approx(math.pi)
    assert face_from_line("l l", 90, outside=True) == pytest.approx(0.0, abs=1e-12)
    assert abs(face_from_line("l t", 80, outside=True)) <= math.pi  # -90 + 180 + 10 = 100 deg
    assert math.degrees(face_from_line("l t", 80, outside=True)) == pytest.approx(100.0)


def _line(name, d, a):
    return {"name": name, "kind": "line", "dist": d, "dir": a}


def _flag(name, d, a, kind="flag"):
    return {"name": name, "kind": kind, "dist": d, "dir": a}


def test_one_flag_position_and_error_by_hand():
    # face 0 (right line straight ahead: token 90); "f c" (0, 0) seen 10.0 m straight ahead
    pose = localize_objects([_line("l r", 42.5, 90), _flag("f c", 10.0, 0)])
    # landmark step 0.01: [exp(2.295), exp(2.3149999)] = [9.92444, 10.12492]
    mid, half = table(10.0, 0.01)
    assert (mid, half) == pytest.approx((10.02468, 0.10024), abs=1e-4)
    assert pose.x == pytest.approx(-mid, abs=1e-9) and pose.y == pytest.approx(0.0, abs=1e-12)
    assert pose.face == pytest.approx(0.0, abs=1e-12)
    sigma = math.sqrt(half ** 2 + (mid * DIR_ERR) ** 2 + 1e-6)  # 0.13305 m
    assert pose.pos_error == pytest.approx(sigma, abs=1e-9)
    assert pose.n_flags == 1


def test_direction_is_added_to_the_face():
    # face 60 deg ("l r" token 30); "g r" (52.5, 0) seen 20.1 m at -20 deg: global 40 deg
    pose = localize_objects([_line("l r", 50.0, 30), _flag("g r", 20.1, -20, kind="goal")])
    mid, _ = table(20.1, 0.01)
    g = math.radians(40.0)
    assert pose.face == pytest.approx(math.radians(60.0))
    assert pose.x == pytest.approx(52.5 - mid * math.cos(g), abs=1e-3)
    assert pose.y == pytest.approx(0.0 - mid * math.sin(g), abs=1e-3)
    assert pose.n_flags == 1


def test_two_flags_error_weighted_mean_by_hand():
    flags = [("f c", (0.0, 0.0), 10.0, 5), ("f c t", (0.0, -34.0), 30.0, -70)]
    objs = [_line("l r", 60.0, 90)] + [_flag(n, d, a) for n, _, d, a in flags]
    pose = localize_objects(objs)
    est, w = [], []
    for _, (fx, fy), d, a in flags:
        mid, half = table(d, 0.01)  # landmarks: quantize_step_l 0.01
        g = math.radians(a)
        est.append((fx - mid * math.cos(g), fy - mid * math.sin(g)))
        w.append(1.0 / (half ** 2 + (mid * DIR_ERR) ** 2 + 1e-6))
    x = (est[0][0] * w[0] + est[1][0] * w[1]) / (w[0] + w[1])
    y = (est[0][1] * w[0] + est[1][1] * w[1]) / (w[0] + w[1])
    assert pose.x == pytest.approx(x, abs=1e-9) and pose.y == pytest.approx(y, abs=1e-9)
    assert pose.pos_error == pytest.approx(math.sqrt(1.0 / (w[0] + w[1])), abs=1e-9)
    assert pose.n_flags == 2
    # the nearer flag weighs more: the mean is nearer its estimate than the midpoint
    assert math.dist((pose.x, pose.y), est[0]) < math.dist((pose.x, pose.y), est[1])


def test_qstep_is_the_landmark_step_by_default_and_can_be_changed():
    objs = [_line("l r", 42.5, 90), _flag("f c", 10.0, 0)]
    m01, _ = table(10.0, 0.01)
    m1, _ = table(10.0, 0.1)
    assert localize_objects(objs).x == pytest.approx(-m01, abs=1e-9)
    assert localize_objects(objs, qstep=0.1).x == pytest.approx(-m1, abs=1e-9)
    assert abs(m01 - m1) > 1e-3


def test_no_line_or_no_usable_flag_gives_none():
    assert localize_objects([_flag("f c", 10.0, 0)]) is None
    assert localize_objects([_line("l r", 10.0, 90)]) is None
    assert localize_objects([]) is None
    # a close flag (F) or an unknown name is not a usable flag
    close = {"name": "F", "kind": "close_flag", "dist": 1.0, "dir": 0}
    assert localize_objects([_line("l r", 10.0, 90), close]) is None
    assert localize_objects([_line("l r", 10.0, 90), _flag("f nowhere", 5.0, 0)]) is None
    ball = {"name": "b", "kind": "ball", "dist": 5.0, "dir": 0}
    assert localize_objects([_line("l r", 10.0, 90), ball]) is None


def test_other_objects_and_later_lines_are_ignored():
    base = [_line("l r", 42.5, 90), _flag("f c", 10.0, 0)]
    noisy = base[:1] + [{"name": "b", "kind": "ball", "dist": 3.0, "dir": 40}] + base[1:]
    assert localize_objects(noisy).x == localize_objects(base).x
    # inside the pitch only one line: the first one gives the face
    pose = localize_objects([_line("l t", 10.0, 20), _flag("f c", 10.0, 0)])
    assert pose.face == pytest.approx(math.radians(-20.0))


def test_off_the_pitch_two_lines_the_flipped_normal_wins():
    # observer at (-56, 0) facing +x: beyond the left line, "l l" token 90 read inside would
    # give face pi; flipped it gives 0, which the flags confirm
    objs = [_line("l l", 3.5, 90), _line("l r", 108.9, 90),
            _flag("f c", 56.0, 0), _flag("f c t", 65.3, -31), _flag("f c b", 65.3, 31)]
    pose = localize_objects(objs)
    assert pose.face == pytest.approx(0.0, abs=1e-12)
    assert pose.x == pytest.approx(-56.0, abs=0.5) and pose.y == pytest.approx(0.0, abs=0.5)
    # the same line tokens with flags as seen facing pi from (56, 0): not flipped
    objs2 = [_line("l l", 108.9, 90), _line("l r", 3.5, 90),
             _flag("f c", 56.0, 0), _flag("f c t", 65.3, 31), _flag("f c b", 65.3, -31)]
    pose2 = localize_objects(objs2)
    assert abs(pose2.face) == pytest.approx(math.pi)
    assert pose2.x == pytest.approx(56.0, abs=0.5) and pose2.y == pytest.approx(0.0, abs=0.5)


def test_one_line_off_the_pitch_is_not_flipped():
    # one line only: the inside reading is kept even where the flags would prefer the flip
    objs = [_line("l l", 3.5, 90), _flag("f c", 56.0, 0), _flag("f c t", 65.3, -31)]
    assert localize_objects(objs).face == pytest.approx(math.pi)


def _batch(pos_obs, body, neck=0.0, width=2):
    pos = np.zeros((23, 2))
    pos[1:12, 0] = np.linspace(-40, -5, 11)
    pos[12:, 0] = np.linspace(5, 40, 11)
    pos[:, 1] = 30.0
    pos[0] = (0.0, 25.0)
    pos[1] = pos_obs
    b = np.zeros(23)
    b[1] = body
    nk = np.zeros(23)
    nk[1] = neck
    return see_full(ServerParams(), np.random.default_rng(0), observer_index=np.array([1]), pos=pos,
                    vel=np.zeros((23, 2)), body=b, neck=nk, view_width=np.array([width]))


@pytest.mark.parametrize(("where", "body"), [((-20.0, 5.0), 0.3), ((-56.0, 2.0), 0.1), ((10.0, -10.0), -2.0)])
def test_batch_matches_the_truth_and_the_message_path(where, body):
    from ss2d_env.core.see_message import message_objects

    b = _batch(where, body)
    pos, face, ok = localize_batch(b)
    assert ok.tolist() == [True]
    assert np.hypot(*(pos[0] - where)) < 0.5
    assert abs(math.remainder(face[0] - body, 2 * math.pi)) <= math.radians(0.5) + 1e-9
    pose = localize_objects(message_objects(b, 0))
    assert (pose.x, pose.y, pose.face) == pytest.approx((pos[0, 0], pos[0, 1], face[0]), abs=1e-9)
    # qstep reaches the solver: the movables' step moves the answer
    pos1, _, _ = localize_batch(b, qstep=0.1)
    assert np.hypot(*(pos1[0] - pos[0])) > 1e-3


def test_batch_rows_without_lines_or_flags_are_missing():
    b = _batch((-20.0, 5.0), 0.3)
    b.lines.seen[:] = False
    pos, face, ok = localize_batch(b)
    assert ok.tolist() == [False] and np.isnan(pos).all() and np.isnan(face).all()
    b = _batch((-20.0, 5.0), 0.3)
    b.landmarks.kind[:] = 0
    pos, face, ok = localize_batch(b)
    assert ok.tolist() == [False] and np.isnan(pos).all() and np.isnan(face).all()


def test_batch_without_landmarks_is_a_clear_error():
    b = _batch((-20.0, 5.0), 0.3)
    b.landmarks = None
    with pytest.raises(ValueError, match="landmark"):
        localize_batch(b)
    b = _batch((-20.0, 5.0), 0.3)
    b.lines = None
    with pytest.raises(ValueError, match="landmark"):
        localize_batch(b)


def test_batch_row_without_lines_does_not_stop_the_next_rows():
    pos = np.zeros((23, 2))
    pos[:, 0] = np.linspace(-40, 40, 23)
    pos[:, 1] = 20.0
    pos[1], pos[2] = (-20.0, 5.0), (10.0, -3.0)
    b = see_full(ServerParams(), np.random.default_rng(0), observer_index=np.array([1, 2]), pos=pos,
                 vel=np.zeros((23, 2)), body=np.r_[0.0, 0.3, -0.5, np.zeros(20)], neck=np.zeros(23),
                 view_width=np.array([2, 2]))
    b.lines.seen[0] = False  # the first observer sees no line
    p, f, ok = localize_batch(b)
    assert ok.tolist() == [False, True] and np.isnan(p[0]).all()
    assert np.hypot(*(p[1] - pos[2])) < 0.5 and abs(f[1] + 0.5) <= math.radians(0.5) + 1e-9


def test_batch_error_names_the_config():
    b = _batch((-20.0, 5.0), 0.3)
    b.lines = None
    with pytest.raises(ValueError, match=r"MatchConfig\(landmarks=True\)"):
        localize_batch(b)


def _near_right_line(body_deg):
    """An observer 0.1 m inside the right line looking almost along it (|alpha| = 89.6 deg)."""
    b = _batch((52.4, 0.0), math.radians(body_deg), width=0)
    j = 1  # "l r"
    assert b.lines.seen[0].tolist() == [False, True, False, False] and b.lines.dir[0, j] == 0.0
    return localize_batch(b)


def test_line_token_zero_from_alpha_minus_89_6():
    # alpha = -89.6 deg prints rint(-89.6 + 90) = 0: the face is normal + 90 deg, i.e. +90
    _, face, ok = _near_right_line(89.6)
    assert ok[0] and math.degrees(face[0]) == pytest.approx(90.0)


@pytest.mark.xfail(strict=True, reason="bug: a line token 0 is ambiguous (alpha = +-89.5..90 deg); "
                   "face_from_line always takes alpha = -90 and the face can come out 180 deg off "
                   "(ss2d_env/core/localization.py:42, no flag check with one line)")
def test_line_token_zero_from_alpha_plus_89_6():
    # alpha = +89.6 deg prints rint(89.6 - 90) = -0 -> "0": the true face is -89.6 deg
    _, face, ok = _near_right_line(-89.6)
    assert ok[0] and abs(math.degrees(face[0]) + 89.6) < 1.0
