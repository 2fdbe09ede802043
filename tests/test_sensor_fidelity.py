"""Golden comparisons of the sensor against the real rcssserver 19.0.0 recordings."""

from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

from ss2d_env.core.sensor import advance_see_counter
from ss2d_env.realgames.sensor_fidelity import read_records, score_records

from .conftest import DATA, shared_file


def _exact_checks(rep, *, full: bool = True):
    """Bit-exact truth: every object list and every token identical to the real server's."""
    ex = rep.as_dict()["truth_exact"]
    assert ex["messages"] > 0
    assert ex["object_lists"] == 1.0
    for cls in ("dist", "dir", "chg", "bodyhead"):
        m, t = ex["counts"][cls]
        assert t > 0 and m == t, f"{cls}: {t - m} exact-frame mismatches"
    assert not [x for x in rep.mismatches if x["exact"]]
    assert rep.violations == 0


def _other_checks(rep, floor=0.999):
    other = rep.as_dict()["other"]
    assert other["object_lists"] >= floor
    for cls in ("dist", "dir", "chg", "bodyhead"):
        assert other[cls] >= floor, (cls, other[cls])


def test_main_slice_bit_exact():
    rep = score_records(read_records(DATA / "see_main_slice.jsonl.gz"))
    _exact_checks(rep, full=False)
    _other_checks(rep, floor=0.997)  # 200 log-truth messages: a handful of rounding cases


def test_focus_slice():
    rep = score_records(read_records(DATA / "see_focus_slice.jsonl.gz"))
    _exact_checks(rep, full=False)


def test_gaussian_slice_noise_size():
    rep = score_records(read_records(DATA / "see_gauss_slice.jsonl.gz"))
    g = rep.as_dict()["gauss"]
    assert g["dir_exact"] >= 0.999
    assert 0.9 < g["z_sd"] < 1.1 and abs(g["z_mean"]) < 0.1


def test_unum_omission_rate_matches_rule():
    rep = score_records(read_records(DATA / "see_main_slice.jsonl.gz"))
    n, got, exp = rep.band_players, rep.band_omitted, rep.band_expected
    assert n > 300
    # binomial spread: within 4 sigma of the expected count
    assert abs(got - exp) < 4 * np.sqrt(exp * (1 - exp / n))


@pytest.mark.parametrize("name", ["see_public.jsonl.gz", "see_focus_public.jsonl.gz"])
def test_full_public_recordings(name):
    rep = score_records(read_records(shared_file("rcssserver", name)))
    _exact_checks(rep, full=True)
    _other_checks(rep)
    got, exp = rep.band_omitted, rep.band_expected
    assert abs(got - exp) < 4 * np.sqrt(exp)


def test_full_gaussian_recording():
    rep = score_records(read_records(shared_file("rcssserver", "see_gaussian_public.jsonl.gz")))
    g = rep.as_dict()["gauss"]
    assert g["dir_exact"] >= 0.999 and abs(g["z_sd"] - 1.0) < 0.02


def test_see_schedule_matches_recording():
    with gzip.open(DATA / "see_schedule.json.gz", "rt") as fh:
        sched = json.load(fh)
    widths = {60: 0, 120: 1, 180: 2}
    total = 0
    for pl in sched["players"]:
        w = np.array([widths[int(a)] for a in pl["view_angle_deg"]])
        seen = np.array(pl["see"], dtype=bool)
        ok_phase = False
        for phase in range(3):  # one initial phase per player must explain every cycle
            counter = np.array([phase])
            pred = np.array([advance_see_counter(counter, w[t:t + 1])[0] for t in range(len(w))])
            if (pred == seen).all():
                ok_phase = True
                break
        assert ok_phase, f"{pl['team']} {pl['unum']}: no counter phase reproduces the schedule"
        total += len(w)
    assert total > 50_000


def test_main_slice_numpy_reference_path(monkeypatch):
    from ss2d_env.core import kernels

    monkeypatch.setattr(kernels, "AVAILABLE", False)
    rep = score_records(read_records(DATA / "see_main_slice.jsonl.gz"))
    _exact_checks(rep, full=False)
    _other_checks(rep, floor=0.997)
