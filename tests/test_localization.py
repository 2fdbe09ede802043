"""Self-localisation from flags, checked on the real server's see messages."""

from __future__ import annotations

import math

import numpy as np

from ss2d_env.core.localization import localize_batch, localize_objects
from ss2d_env.core.match import Match, MatchConfig
from ss2d_env.realgames.sensor_fidelity import read_records

from .conftest import DATA


def test_localize_real_server_messages():
    errs, face_errs = [], []
    for rec in read_records(DATA / "see_main_slice.jsonl.gz"):
        pose = localize_objects(rec["objects"])
        if pose is None:
            continue
        st = rec["observer_state"]
        errs.append(math.hypot(pose.x - st["x"], pose.y - st["y"]))
        head = math.radians(st["body_deg"]) + st["neck_rad"]
        face_errs.append(abs(math.degrees(math.atan2(math.sin(pose.face - head), math.cos(pose.face - head)))))
    assert len(errs) > 300
    assert np.median(errs) < 0.3 and np.percentile(errs, 90) < 1.0
    assert np.median(face_errs) < 0.6 and max(face_errs) <= 1.0 + 1e-9  # a line gives +-0.5 deg


def test_match_with_self_localization_localises_the_seeing_observers():
    m = Match(MatchConfig(max_cycles=40, landmarks=True, self_localization=True), seed=0)
    errs, sees = [], 0
    while not m.done:
        m.step()
        b = m.last_see
        if b is None:
            continue
        sees += 1
        est, _, ok = localize_batch(b)
        assert ok.mean() > 0.9  # flags are almost always in view
        obs = b.observer_index[ok]
        # the match keeps what the observers localised, not the true pose
        np.testing.assert_array_equal(m.self_estimate[obs], est[ok])
        errs.extend(np.hypot(*(est[ok] - m.field.pos[obs]).T))
    assert sees >= 30 and len(errs) > 300
    assert np.median(errs) < 0.3 and np.percentile(errs, 90) < 1.0
