"""core/stamina.py: rcssserver 19's ``Player::updateStamina`` and ``recoverAll``, answers worked out by hand.

Defaults (ServerParams, v19): stamina_max 8000, stamina_inc_max 45, stamina_capacity 130600,
recover_dec_thr 0.3 and effort_dec_thr 0.3 (stamina <= 2400 makes them fall), effort_inc_thr 0.6
(stamina >= 4800 makes effort rise), recover_dec 0.002, recover_min 0.5, effort_dec 0.005,
effort_inc 0.01, effort_min 0.6, effort_max (type 0) 1.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ss2d_env.core.params import ServerParams
from ss2d_env.core.stamina import StaminaState, recover_all, update_stamina

P = ServerParams()


def _one(stamina, effort=1.0, recovery=1.0, capacity=130600.0, *, inc=45.0, emin=0.6, emax=1.0, params=P):
    """One update of a single player; returns the state after it."""
    s = StaminaState(np.array([float(stamina)]), np.array([float(effort)]), np.array([float(recovery)]),
                     np.array([float(capacity)]))
    update_stamina(params, s, np.array([inc]), np.array([emin]), np.array([emax]))
    return s


def test_full_stamina_stays_full_and_keeps_the_capacity():
    s = _one(8000.0)
    assert (s.stamina[0], s.effort[0], s.recovery[0], s.capacity[0]) == (8000.0, 1.0, 1.0, 130600.0)


def test_recovery_and_effort_fall_at_the_threshold_inclusive():
    s = _one(2400.0)  # = 0.3 * 8000: both fall
    assert s.recovery[0] == pytest.approx(0.998)
    assert s.effort[0] == pytest.approx(0.995)
    assert s.stamina[0] == pytest.approx(2400.0 + 0.998 * 45.0)  # the gain uses the new recovery
    assert s.capacity[0] == pytest.approx(130600.0 - 0.998 * 45.0)
    s = _one(2400.01, effort=0.9)  # just above: nothing falls, effort does not rise below 4800
    assert (s.recovery[0], s.effort[0]) == (1.0, 0.9)
    assert s.stamina[0] == pytest.approx(2445.01)


def test_effort_rises_at_the_upper_threshold_inclusive_and_clamps_at_effort_max():
    assert _one(4800.0, effort=0.9).effort[0] == pytest.approx(0.91)
    assert _one(4799.99, effort=0.9).effort[0] == 0.9
    assert _one(6000.0, effort=0.995).effort[0] == 1.0  # 1.005 clamped
    assert _one(6000.0, effort=0.88, emax=0.884).effort[0] == pytest.approx(0.884)  # the type's effort_max
    assert _one(6000.0, effort=1.0, emax=0.9).effort[0] == 1.0  # above the max: not lowered (server's if)


def test_effort_clamps_at_the_types_effort_min_and_recovery_at_recover_min():
    assert _one(100.0, effort=0.602).effort[0] == pytest.approx(0.6)  # 0.597 -> effort_min 0.6
    assert _one(100.0, effort=0.6).effort[0] == 0.6
    assert _one(100.0, effort=0.55).effort[0] == pytest.approx(0.6)  # below the min: raised to it
    assert _one(100.0, effort=0.6, emin=0.56).effort[0] == pytest.approx(0.595)  # the type's effort_min
    assert _one(100.0, recovery=0.501).recovery[0] == pytest.approx(0.5)  # 0.499 -> recover_min
    assert _one(100.0, recovery=0.5).recovery[0] == 0.5


def test_capacity_caps_the_gain_and_is_consumed():
    s = _one(5000.0, capacity=10.0)
    assert s.stamina[0] == pytest.approx(5010.0) and s.capacity[0] == 0.0
    s = _one(5000.0, capacity=0.0)
    assert s.stamina[0] == 5000.0 and s.capacity[0] == 0.0


def test_negative_stamina_capacity_means_unlimited():
    unlimited = ServerParams(stamina_capacity=-1.0)
    s = _one(5000.0, capacity=0.0, params=unlimited)
    assert s.stamina[0] == pytest.approx(5045.0)  # not capped by the (unused) capacity
    assert s.capacity[0] == 0.0  # and not consumed


def test_gain_capped_at_stamina_max_and_per_type_stamina_inc_max():
    s = _one(7990.0)
    assert s.stamina[0] == 8000.0 and s.capacity[0] == pytest.approx(130590.0)  # only 10 taken
    s = _one(5000.0, recovery=0.8, inc=50.0)
    assert s.stamina[0] == pytest.approx(5040.0)  # recovery * the type's stamina_inc_max


def test_update_works_per_player():
    s = StaminaState(np.array([8000.0, 2000.0]), np.array([1.0, 1.0]), np.array([1.0, 1.0]),
                     np.array([130600.0, 130600.0]))
    update_stamina(P, s, np.array([45.0, 60.0]), np.array([0.6, 0.6]), np.array([1.0, 1.0]))
    np.testing.assert_allclose(s.stamina, [8000.0, 2000.0 + 0.998 * 60.0])
    np.testing.assert_allclose(s.effort, [1.0, 0.995])


def test_recover_all():
    s = recover_all(P, np.array([1.0, 0.9, 0.84]))
    np.testing.assert_array_equal(s.stamina, [8000.0] * 3)
    np.testing.assert_array_equal(s.recovery, [1.0] * 3)
    np.testing.assert_array_equal(s.effort, [1.0, 0.9, 0.84])  # the type's effort_max
    np.testing.assert_array_equal(s.capacity, [130600.0] * 3)
    c = s.copy()
    c.stamina[0] = 1.0
    assert s.stamina[0] == 8000.0  # copy is independent


@settings(max_examples=300, deadline=None)
@given(st.floats(0.0, 8000.0), st.floats(0.5, 1.0), st.floats(0.0, 200000.0), st.floats(0.5, 0.7),
       st.floats(0.0, 0.4), st.floats(20.0, 80.0), st.integers(1, 30), st.floats(0.0, 200.0))
def test_property_state_stays_in_range(stamina, recovery, capacity, emin, span, inc, cycles, dash):
    emax = min(emin + span, 1.0)
    effort = (emin + emax) / 2.0
    s = StaminaState(np.array([stamina]), np.array([effort]), np.array([recovery]), np.array([capacity]))
    for _ in range(cycles):
        before = s.capacity[0]
        s.stamina = np.maximum(0.0, s.stamina - dash)  # a dash's consumption each cycle
        update_stamina(P, s, np.array([inc]), np.array([emin]), np.array([emax]))
        assert emin <= s.effort[0] <= emax
        assert P.recover_min <= s.recovery[0] <= 1.0
        assert 0.0 <= s.stamina[0] <= P.stamina_max
        assert s.capacity[0] <= before


def test_between_the_thresholds_recovery_and_effort_stay():
    # 4000 is above recover_dec_thr / effort_dec_thr (2400) and below effort_inc_thr (4800): neither
    # recovery nor effort changes (a falling rule that ignored the threshold would lower them)
    s = _one(4000.0, effort=0.9, recovery=0.8)
    assert s.recovery[0] == 0.8 and s.effort[0] == 0.9
    assert s.stamina[0] == pytest.approx(4000.0 + 0.8 * 45.0)


def test_above_the_upper_threshold_effort_rises_by_exactly_effort_inc():
    s = _one(6000.0, effort=0.9, recovery=0.8)  # stamina high: no fall, a rise of 0.01
    assert s.effort[0] == pytest.approx(0.91) and s.recovery[0] == 0.8


def test_zero_stamina_capacity_means_no_recovery_left():
    # stamina_capacity 0 (>= 0: limited) and the player's capacity 0: nothing is recovered
    s = _one(5000.0, capacity=0.0, params=ServerParams(stamina_capacity=0.0))
    assert s.stamina[0] == 5000.0 and s.capacity[0] == 0.0
    # a capacity of 0.5 left: the gain is 0.5 and the capacity is used up
    s = _one(5000.0, capacity=0.5, params=ServerParams(stamina_capacity=0.5))
    assert s.stamina[0] == pytest.approx(5000.5) and s.capacity[0] == 0.0
