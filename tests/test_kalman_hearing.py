"""The Kalman estimator hears: heard positions are measurements of known noise (known answers by hand)."""

from __future__ import annotations

import numpy as np
import pytest

from estimators.base import Observation
from estimators.kalman import Kalman
from ss2d_env.core.constants import COUNT_MAX
from ss2d_env.core.params import ServerParams


def _obs(cycle, *, seen_pos=None, heard_pos=None, heard_vel=None):
    """Observer left_9 at the origin; object 3 seen at ``seen_pos`` and/or heard at ``heard_pos``."""
    pos, vel = np.zeros((23, 2)), np.zeros((23, 2))
    counts = np.full((4, 23), COUNT_MAX)
    counts[:, 9] = 0
    seen = np.zeros(23, bool)
    seen[9] = True
    if seen_pos is not None:
        pos[3], counts[0, 3], counts[1, 3], seen[3] = seen_pos, 0, 0, True
    hp, hv = np.full((23, 2), np.nan), np.full((23, 2), np.nan)
    if heard_pos is not None:
        hp[3] = heard_pos
    if heard_vel is not None:
        hv[3] = heard_vel
    return Observation.from_arrays(cycle, 9, pos, vel, np.zeros(23), counts, seen, seen, saw=seen_pos is not None,
                                   dist_error=np.full(23, 0.1),
                                   heard=(hp, hv, np.zeros(23, int), np.full(23, 5), False))


def test_a_never_seen_object_heard_starts_at_the_heard_position():
    k = Kalman(heard_sigma=0.6)
    k.reset(params=ServerParams())
    k.update(_obs(0, heard_pos=(10.0, 5.0), heard_vel=(0.2, 0.0)))
    est = k.predict()
    np.testing.assert_allclose(est.pos[3], (10.0, 5.0))
    np.testing.assert_allclose(est.vel[3], (0.2, 0.0))
    assert est.error[3] == pytest.approx(np.sqrt(2 * 0.36))  # sqrt(P_xx + P_yy) = sqrt(2 sigma^2)


def test_a_heard_position_pulls_the_track_with_the_kalman_gain():
    k = Kalman(heard_sigma=0.6)
    k.reset(params=ServerParams())
    k.update(_obs(0, heard_pos=(10.0, 5.0)))  # P = diag(0.36, 0.36, 1, 1), v = 0
    P_pred = k.P[3].copy()
    F = k.F[3]
    P_pred = F @ P_pred @ F.T + k._process_noise()[3]  # the next cycle's prediction, by the filter's own F, Q
    k.update(_obs(1, heard_pos=(11.0, 5.0)))
    # position-only update: gain on x = P_pred[0, 0] / (P_pred[0, 0] + 0.36) (x and y decoupled here)
    gain = P_pred[0, 0] / (P_pred[0, 0] + 0.36)
    assert k.x[3, 0] == pytest.approx(10.0 + gain * 1.0, rel=1e-9)
    assert k.x[3, 1] == pytest.approx(5.0)


def test_a_sighting_wins_over_a_heard_position_the_same_cycle():
    k = Kalman()
    k.reset(params=ServerParams())
    k.update(_obs(0, seen_pos=(3.0, 4.0), heard_pos=(30.0, 4.0)))
    np.testing.assert_allclose(k.predict().pos[3], (3.0, 4.0))


def test_without_heard_fields_nothing_changes():
    a, b = Kalman(), Kalman()
    a.reset(params=ServerParams())
    b.reset(params=ServerParams())
    a.update(_obs(0, seen_pos=(3.0, 4.0)))
    o = _obs(0, seen_pos=(3.0, 4.0))
    o.heard_pos = None
    b.update(o)
    np.testing.assert_array_equal(a.x, b.x)
