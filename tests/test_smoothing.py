"""The One Euro filter on known signals: constant, first-order low-pass, sine gain, speed, gaps."""

from __future__ import annotations

import numpy as np
import pytest

from armcap.smoothing import OneEuroFilter, SmoothingError

DT = 1.0 / 30.0


def _x(values: np.ndarray) -> np.ndarray:
    """(n,) -> (n, 1, 3) along X."""
    return np.asarray(values, float)[:, None, None] * np.array([1.0, 0.0, 0.0])


def test_constant_and_first_sample_pass_unchanged() -> None:
    t = np.arange(50) * DT
    x = np.broadcast_to(np.array([[3.0, -2.0, 7.0], [1.0, 1.0, 1.0]]), (50, 2, 3))
    np.testing.assert_allclose(OneEuroFilter(1.0, 0.05).filter(t, x), x, atol=1e-12)


def test_beta_zero_is_a_first_order_low_pass() -> None:
    # With beta = 0 the cutoff is fixed: y_i = a x_i + (1 - a) y_(i-1), a = 1 / (1 + tau / dt).
    t = np.arange(60) * DT
    step = np.where(np.arange(60) >= 10, 1.0, 0.0)
    y = OneEuroFilter(2.0, 0.0).filter(t, _x(step))[:, 0, 0]
    a = 1.0 / (1.0 + 1.0 / (2 * np.pi * 2.0) / DT)
    k = np.arange(60) - 9
    np.testing.assert_allclose(y, np.where(k >= 1, 1.0 - (1.0 - a) ** np.maximum(k, 0), 0.0), atol=1e-12)


def test_sine_gain_at_beta_zero() -> None:
    # The discrete filter's gain at frequency f: |a / (1 - (1 - a) e^(-i w dt))|.
    fc, f = 1.0, 3.0
    t = np.arange(3000) * DT
    y = OneEuroFilter(fc, 0.0).filter(t, _x(np.sin(2 * np.pi * f * t)))[1000:, 0, 0]
    a = 1.0 / (1.0 + 1.0 / (2 * np.pi * fc) / DT)
    gain = abs(a / (1 - (1 - a) * np.exp(-1j * 2 * np.pi * f * DT)))
    assert np.sqrt(2) * y.std() == pytest.approx(gain, rel=2e-3)
    assert gain < 0.4


def test_speed_raises_the_cutoff() -> None:
    # A ramp lags less with beta > 0, and the lag at speed v for beta = 0 is tau (steady state).
    t = np.arange(120) * DT
    ramp = 100.0 * t
    lag0 = (ramp - OneEuroFilter(1.0, 0.0).filter(t, _x(ramp))[:, 0, 0])[-1] / 100.0
    lag1 = (ramp - OneEuroFilter(1.0, 0.05).filter(t, _x(ramp))[:, 0, 0])[-1] / 100.0
    # Steady-state lag of the discrete first-order filter: dt (1 - a) / a = tau.
    assert lag0 == pytest.approx(1.0 / (2 * np.pi), rel=1e-3)
    assert lag1 < 0.25 * lag0
    # The speed is the vector's length: a turned trajectory is filtered the same, turned.
    c, s = np.cos(0.7), np.sin(0.7)
    r = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    wiggle = np.column_stack([np.sin(3 * t), np.cos(5 * t), t])[:, None, :] * 20
    f = OneEuroFilter(1.0, 0.05)
    np.testing.assert_allclose(OneEuroFilter(1.0, 0.05).filter(t, wiggle @ r.T), f.filter(t, wiggle) @ r.T, atol=1e-9)


def test_missing_points_restart_their_filter() -> None:
    t = np.arange(20) * DT
    x = np.zeros((20, 2, 3))
    x[10:, :, 0] = 50.0
    x[8:12, 0] = np.nan  # marker 0 lost across the jump
    y = OneEuroFilter(1.0, 0.0).filter(t, x)
    assert np.isnan(y[8:12, 0]).all()
    np.testing.assert_allclose(y[12, 0], [50, 0, 0])  # restarts unfiltered
    assert 0 < y[10, 1, 0] < 50  # marker 1 was filtered through the jump


def test_chunks_equal_one_call_and_errors() -> None:
    t = np.arange(90) * DT
    x = np.random.default_rng(0).normal(size=(90, 6, 3)).cumsum(axis=0)
    whole = OneEuroFilter().filter(t, x)
    f = OneEuroFilter()
    np.testing.assert_allclose(np.concatenate([f.filter(t[i:i + 32], x[i:i + 32]) for i in range(0, 90, 32)]), whole)
    with pytest.raises(ValueError):
        f.filter(t[:2], x[:2])  # time went back
    f.reset()
    np.testing.assert_allclose(f.filter(t, x), whole)
    with pytest.raises(ValueError):
        f.filter(np.zeros(3), x[:3])
    with pytest.raises(ValueError):
        OneEuroFilter().filter(t[:3], x[:3, 0])
    for bad in ({"min_cutoff": 0.0}, {"beta": -1.0}, {"d_cutoff": float("inf")}):
        with pytest.raises(SmoothingError):
            OneEuroFilter(**bad)
