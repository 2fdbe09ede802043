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


def test_match_with_self_localization_runs():
    m = Match(MatchConfig(max_cycles=40, landmarks=True, self_localization=True), seed=0)
    while not m.done:
        m.step()
    assert m.last_see is not None or m.cycle == 40
    est, _, ok = localize_batch(m.last_see) if m.last_see is not None else (None, None, np.zeros(0, bool))
    if ok.any():
        true = m.field.pos[m.last_see.observer_index[ok]]
        assert np.median(np.hypot(*(est[ok] - true).T)) < 1.0
