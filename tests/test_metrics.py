"""The metrics against signals with known lag, RMS and work."""

import math

import numpy as np
import pytest

from orchestrator.report import metrics

T = np.arange(0.0, 20.0 + 1e-9, 1e-3)


@pytest.mark.parametrize("lag", [15.0, 0.5, -3.0, 170.0])
def test_lag_of_a_delayed_sinusoid(lag):
    w = 2.0
    reference = 0.05 * np.sin(w * T)
    follower = 0.04 * np.sin(w * T - math.radians(lag)) + 0.003
    assert metrics.lag_degrees(T, reference, follower, w) == pytest.approx(lag, abs=1e-9)


def test_rms_and_peak_of_a_sine():
    out = metrics.phase_metrics(
        T,
        0.2 * np.sin(2 * T),
        0.05 * np.sin(2 * T - 0.1),
        np.zeros_like(T),
        0.05 * np.sin(2 * T),
        (5.0, 5.0 + 4 * math.pi),
        omega=2.0,
    )  # whole periods
    assert out["rms_force"] == pytest.approx(0.2 / math.sqrt(2), rel=1e-3)
    assert out["peak_force"] == pytest.approx(0.2, rel=1e-6)
    assert out["lag_deg"] == pytest.approx(math.degrees(0.1), abs=1e-9)
    # |x − x_Hd| for a pure phase shift: amplitude 2·0.05·sin(0.05)
    assert out["tracking_rmse"] == pytest.approx(2 * 0.05 * math.sin(0.05) / math.sqrt(2), rel=1e-3)


def test_human_work_is_the_integral_of_absolute_power():
    w = 2.0
    force, velocity = np.sin(w * T), np.cos(w * T)
    # ∫ |sin cos| over whole periods: (1/π) per unit time, here 20 s minus the window start
    out = metrics.phase_metrics(T, force, np.zeros_like(T), velocity, np.sin(w * T), (0.0, 10 * math.pi / w), omega=w)
    assert out["human_work"] == pytest.approx(10 * math.pi / w / math.pi, rel=1e-6)


def test_estimation_rmse_and_force_reduction():
    out = metrics.phase_metrics(
        T,
        np.ones_like(T),
        np.zeros_like(T),
        np.zeros_like(T),
        np.sin(T),
        (5.0, 20.0),
        omega=1.0,
        estimate=np.sin(T) + 0.001,
    )
    assert out["estimation_rmse"] == pytest.approx(0.001, rel=1e-9)
    assert metrics.force_reduction(0.1, 0.005) == pytest.approx(0.95)


def test_dominant_frequency_is_found_without_being_told():
    signal = 0.04 * np.sin(1.37 * T + 0.4) + 0.002 * np.sin(9.0 * T)
    # the small 9 rad/s component biases a single-sinusoid fit by a few 1e-4 rad/s
    assert metrics.dominant_frequency(T[5000:], signal[5000:]) == pytest.approx(1.37, abs=1e-3)
    out = metrics.phase_metrics(T, signal, signal, signal, signal, (5.0, 20.0))
    assert out["omega"] == pytest.approx(1.37, abs=1e-3) and out["lag_deg"] == pytest.approx(0.0, abs=1e-9)


def test_a_window_outside_the_run_is_an_error():
    with pytest.raises(ValueError, match="fewer than 3 samples"):
        metrics.window_mask(T, (30.0, 40.0))
