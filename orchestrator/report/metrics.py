"""The numbers a run is judged by: interaction force, phase lag, tracking and estimation errors, the human's work.

All are computed over a time window (default t ≥ 5 s of a 20 s run, after the start-up transient) from recorded
signals; nothing here knows which FMU produced them.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar


def window_mask(time: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    """Samples with t0 ≤ t ≤ t1 (with a tolerance of a millionth of a step for float times)."""
    t0, t1 = window
    slack = 1e-9 * max(1.0, abs(t1))
    mask = (time >= t0 - slack) & (time <= t1 + slack)
    if mask.sum() < 3:
        raise ValueError(f"the metrics window [{t0:g}, {t1:g}] s holds fewer than 3 samples of the run")
    return mask


def rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def sinusoid_phase(time: np.ndarray, values: np.ndarray, omega: float) -> tuple[float, float]:
    """Least-squares fit values ≈ a sin ωt + b cos ωt + c: the phase atan2(b, a) (rad) and the amplitude."""
    design = np.column_stack([np.sin(omega * time), np.cos(omega * time), np.ones_like(time)])
    (a, b, _), *_ = np.linalg.lstsq(design, values, rcond=None)
    return math.atan2(b, a), math.hypot(a, b)


def dominant_frequency(time: np.ndarray, values: np.ndarray) -> float:
    """The angular frequency of the best single-sinusoid fit, searched around the periodogram's peak."""
    centred = values - values.mean()
    dt = float(np.median(np.diff(time)))
    spectrum = np.abs(np.fft.rfft(centred * np.hanning(len(centred))))
    frequencies = 2 * math.pi * np.fft.rfftfreq(len(centred), dt)
    peak = int(np.argmax(spectrum[1:]) + 1)
    resolution = frequencies[1]

    def residual(omega: float) -> float:
        design = np.column_stack([np.sin(omega * time), np.cos(omega * time), np.ones_like(time)])
        coefficients, *_ = np.linalg.lstsq(design, values, rcond=None)
        return float(np.sum((design @ coefficients - values) ** 2))

    low, high = max(frequencies[peak] - resolution, resolution / 10), frequencies[peak] + resolution
    return float(minimize_scalar(residual, bounds=(low, high), method="bounded", options={"xatol": 1e-9}).x)


def lag_degrees(time: np.ndarray, reference: np.ndarray, follower: np.ndarray, omega: float) -> float:
    """Phase lag of ``follower`` behind ``reference`` at ω, in degrees within (−180, 180]; > 0 means behind."""
    lag = sinusoid_phase(time, reference, omega)[0] - sinusoid_phase(time, follower, omega)[0]
    lag = (lag + math.pi) % (2 * math.pi) - math.pi
    return math.degrees(lag if lag != -math.pi else math.pi)


def human_work(time: np.ndarray, force: np.ndarray, velocity: np.ndarray) -> float:
    """∫ |f ẋ| dt by the trapezoid rule: the mechanical work the human spends against the robot (J)."""
    return float(np.trapezoid(np.abs(force * velocity), time))


def phase_metrics(
    time: np.ndarray,
    force: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    intention: np.ndarray,
    window: tuple[float, float],
    omega: float | None = None,
    estimate: np.ndarray | None = None,
    outside: np.ndarray | None = None,
) -> dict[str, float]:
    """rms_force, peak_force, peak_power, lag_deg, tracking_rmse, human_work (and estimation_rmse given an estimate,
    outside_fraction given the estimator's outside flag)."""
    mask = window_mask(time, window)
    t = time[mask]
    omega = dominant_frequency(t, intention[mask]) if omega is None else omega
    result = {
        "rms_force": rms(force[mask]),
        "peak_force": float(np.max(np.abs(force[mask]))),
        "peak_power": float(np.max(np.abs(force[mask] * velocity[mask]))),
        "lag_deg": lag_degrees(t, intention[mask], position[mask], omega),
        "tracking_rmse": rms(position[mask] - intention[mask]),
        "human_work": human_work(t, force[mask], velocity[mask]),
        "omega": omega,
    }
    if estimate is not None:
        result["estimation_rmse"] = rms(estimate[mask] - intention[mask])
    if outside is not None:
        result["outside_fraction"] = float(np.mean(outside[mask] > 0.5))
    return result


def safety(
    time: np.ndarray, force: np.ndarray, velocity: np.ndarray, max_force: float, max_power: float
) -> dict[str, float | bool]:
    """The power-and-force-limiting check of a whole run (after ISO/TS 15066): the peak |f| and the peak |f ẋ|
    (the power exchanged with the human), when they happen, and whether both stay within the limits."""
    if len(time) == 0:
        return {"peak_force": 0.0, "peak_power": 0.0, "within_limits": True}
    power = np.abs(force * velocity)
    i_f, i_p = int(np.argmax(np.abs(force))), int(np.argmax(power))
    peak_force, peak_power = float(abs(force[i_f])), float(power[i_p])
    return {
        "peak_force": peak_force,
        "peak_force_time": float(time[i_f]),
        "peak_power": peak_power,
        "peak_power_time": float(time[i_p]),
        "within_limits": bool(peak_force <= max_force and peak_power <= max_power),
    }


def after_event(
    time: np.ndarray,
    proposed: np.ndarray,
    impedance: np.ndarray,
    velocity: np.ndarray,
    event: float,
    window: float = 2.0,
    every: float = 0.25,
    threshold: float = 0.90,
) -> dict[str, float | None]:
    """What an event (a stiffer person, a sensor's dropout) costs a run, from the event on (issue 38): the proposed
    run's peak |f| and peak |f ẋ| from ``event``, and how long after the event its force reduction against the
    impedance run meeting the same event (1 − rms over ``window`` s, windows starting every ``every`` s) stays at
    or above ``threshold``: the start of the window after the last one below it, less the event; 0 when none is
    below, None when the last window is (it never recovers in the run); and the lowest reduction of those windows.
    The two runs share the time grid."""
    after = time >= event - 1e-9 * max(1.0, abs(event))
    power = np.abs(proposed[after] * velocity[after])
    starts = np.arange(event, time[-1] - window + 1e-9, every)
    reductions = [
        force_reduction(
            rms(impedance[(time >= s) & (time < s + window)]), rms(proposed[(time >= s) & (time < s + window)])
        )
        for s in starts
    ]
    below = [s for s, r in zip(starts, reductions) if r < threshold]
    recovered = None if below and below[-1] == starts[-1] else (below[-1] + every - event if below else 0.0)
    return {
        "peak_force": float(np.max(np.abs(proposed[after]))),
        "peak_power": float(np.max(power)),
        "recovered_after": recovered,
        "lowest_reduction": float(min(reductions)),
    }


#: the unit each metric is reported in (metrics.json, the console, sweep.csv) and its factor from the SI value
#: :func:`phase_metrics` computes
REPORTED_UNITS: dict[str, tuple[str, float]] = {
    "rms_force": ("N", 1.0),
    "peak_force": ("N", 1.0),
    "peak_power": ("W", 1.0),
    "lag_deg": ("deg", 1.0),
    "tracking_rmse": ("mm", 1e3),
    "outside_fraction": ("1", 1.0),
    "peak_force_time": ("s", 1.0),
    "peak_power_time": ("s", 1.0),
    "max_force": ("N", 1.0),
    "max_power": ("W", 1.0),
    "estimation_rmse": ("mm", 1e3),
    "human_work": ("mJ", 1e3),
    "omega": ("rad/s", 1.0),
    "force_reduction": ("1", 1.0),
    "force_reduction_adaptive": ("1", 1.0),
}


def column_unit(column: str) -> str | None:
    """The unit of a metric's column in sweep.csv (``proposed.rms_force``: N, ``cases.case2.force_reduction``: 1),
    or None for a column that is no metric."""
    unit = REPORTED_UNITS.get(column.rsplit(".", 1)[-1])
    return None if unit is None else unit[0]


def reported(values: dict[str, float]) -> dict[str, float]:
    """The metrics of :func:`phase_metrics` in their reported units (mm, mJ)."""
    return {
        name: value * REPORTED_UNITS[name][1] if name in REPORTED_UNITS else value for name, value in values.items()
    }


def force_reduction(impedance_rms: float, proposed_rms: float) -> float:
    """1 − rms_force(proposed) / rms_force(impedance)."""
    return 1.0 - proposed_rms / impedance_rms


#: the rows of the metrics tables (console, index.html), in order
TABLE_ROWS = (
    "rms_force",
    "peak_force",
    "peak_power",
    "lag_deg",
    "tracking_rmse",
    "estimation_rmse",
    "outside_fraction",
    "human_work",
)


def table_columns(content: dict) -> list[tuple[str, dict]]:
    """The columns of a metrics table from metrics.json's content: (heading, that phase's metrics), the report's
    phases first, then each further case's impedance and proposed phases."""
    columns = [(key, content[key]) for key in ("impedance", "proposed", "proposed_adaptive") if key in content]
    for case, pair in content.get("cases", {}).items():
        columns += [(f"{case}: {key}", pair[key]) for key in ("impedance", "proposed") if key in pair]
    return columns


def reductions(content: dict) -> list[tuple[str, float]]:
    """(label, value) of every force reduction in metrics.json's content."""
    found = [(label, content[label]) for label in ("force_reduction", "force_reduction_adaptive") if label in content]
    found += [
        (f"force_reduction ({case})", pair["force_reduction"])
        for case, pair in content.get("cases", {}).items()
        if "force_reduction" in pair
    ]
    return found


def safety_line(content: dict) -> str | None:
    """One line on the safety check of every run, or None without one."""
    check = content.get("safety")
    if not check or not check["runs"]:
        return None
    peak_force = max(check["runs"].items(), key=lambda item: item[1]["peak_force"])
    peak_power = max(check["runs"].items(), key=lambda item: item[1]["peak_power"])
    verdict = "within the limits" if check["within_limits"] else "OVER THE LIMITS"
    return (
        f"safety, every run from its start: peak force {peak_force[1]['peak_force']:.4g} N ({peak_force[0]}) of "
        f"{check['max_force']:g} N, peak power {peak_power[1]['peak_power']:.4g} W ({peak_power[0]}) of "
        f"{check['max_power']:g} W: {verdict}"
    )
