"""What a robot measures of the interaction, as its sensors give it: a force/torque sensor's bandwidth, noise and
resolution, joint encoders' counts, and the latency between the sensors and the controller.

The paper measures nothing: its estimator and controller read the force of eq. (8) and the arm's x, ẋ exactly. A
real force sensor is a first-order low-pass of some hundreds of hertz, white noise of a few hundredths of a newton,
an ADC of finite resolution; encoders give q in counts per revolution; and the values reach the controller some
steps late. :class:`Sensor` applies those, in that order, once per communication step:

    force:     f  → first-order low-pass (bandwidth; see low_pass_gain) → + white noise (σ per component)
                  → quantised (resolution)
    joints:    q  → quantised to 2π / counts;  x = x(q_quantised) (eq. 1);  ẋ = J(q_quantised) q̇ (eq. 2)
    all:       → delayed by whole steps

Every effect is off by default (σ 0, bandwidth 0, resolution 0, counts 0, delay 0), and then the measurement is the
input itself, bit for bit. The noise comes from a seeded ``random.Random`` (standard library only, as every module
the FMUs run): its state is part of :meth:`Sensor.state`, so a run restored from a saved state repeats bit for bit.

Joint velocities are taken as measured (a tachometer's or a velocity observer's), not differenced from the counts:
at 2^16 counts per revolution and 1 ms steps a differenced velocity moves in steps of 0.096 rad/s, which a real
controller filters first; that filter is the controller's design, not the sensor's.
"""

from __future__ import annotations

import math
import random
from collections import deque
from dataclasses import dataclass
from typing import Any, Sequence

from . import arm

Vector = tuple[float, float]


@dataclass(frozen=True)
class SensorSettings:
    """What the sensors do; every effect off (0) by default."""

    force_noise_std: float = 0.0  # N, white noise added to each force component
    force_bandwidth: float = 0.0  # Hz, the force sensor's first-order low-pass (-3 dB) frequency; 0: none
    force_resolution: float = 0.0  # N, the force's quantisation step; 0: none
    encoder_counts: int = 0  # counts per revolution of each joint's encoder; 0: exact angles
    delay_steps: int = 0  # whole communication steps between sensing and the values' use
    seed: int = 0  # of the noise's generator

    def __post_init__(self) -> None:
        for name in ("force_noise_std", "force_bandwidth", "force_resolution"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and not negative, not {value!r}")
        if self.encoder_counts < 0 or self.delay_steps < 0:
            raise ValueError("encoder_counts and delay_steps must not be negative")


@dataclass(frozen=True)
class Measurement:
    """What the controller and the estimator read: the force, the joints and the end effector's x, ẋ."""

    f: Vector
    q: Vector
    q_dot: Vector
    x: Vector
    x_dot: Vector

    def values(self) -> list[float]:
        return [*self.f, *self.q, *self.q_dot, *self.x, *self.x_dot]

    @staticmethod
    def of(values: Sequence[float]) -> "Measurement":
        v = [float(x) for x in values]
        return Measurement((v[0], v[1]), (v[2], v[3]), (v[4], v[5]), (v[6], v[7]), (v[8], v[9]))


def low_pass_gain(bandwidth: float, h: float) -> float:
    """The weight α of the new sample in y_k = y_{k−1} + α (u_k − y_{k−1}), α = 1 − e^{−2π f h}: a first-order low-pass
    of bandwidth ``bandwidth`` Hz whose step response at the samples is the continuous filter's, its input taken as
    held at u_k over the step that ends at sample k (so its phase leads the zero-order-hold filter's by half a sample:
    -0.32° at 20 Hz for 500 Hz and 1 ms, against -2.29° for the continuous filter); its gain at the bandwidth is 1/√2
    to second order in 2π f h. 1 (no filter) for a bandwidth of 0."""
    return 1.0 if bandwidth <= 0.0 else 1.0 - math.exp(-2.0 * math.pi * bandwidth * h)


def quantised(value: float, resolution: float) -> float:
    """``value`` rounded to a whole multiple of ``resolution`` (half to even); itself for a resolution of 0, or one
    too fine to count the value in (the quotient beyond a float's range)."""
    if resolution <= 0.0:
        return value
    steps = value / resolution
    return resolution * round(steps) if math.isfinite(steps) else value


class Sensor:
    """The sensors of one robot, stepped once per communication step.

    :meth:`measure` gives the measurement of the current inputs (the same for repeated calls); :meth:`advance`
    commits it: the filter's state, the next noise sample and the delay line move on."""

    def __init__(
        self, settings: SensorSettings = SensorSettings(), h: float = 1e-3, params: arm.ArmParameters = arm.PAPER_ARM
    ) -> None:
        if not (math.isfinite(h) and h > 0.0):
            raise ValueError(f"the sample period must be positive and finite, not {h!r}")
        self.settings, self.h, self.params = settings, float(h), params
        self.alpha = low_pass_gain(settings.force_bandwidth, self.h)
        self.random = random.Random(settings.seed)
        self.filtered: Vector | None = None  # the low-pass's output; None until the first sample
        self.unit: Vector = (0.0, 0.0)  # the current step's draws of a unit normal (none drawn without noise)
        self.noise = self._draw()  # the noise of the current step
        self.line: deque[list[float]] = deque(maxlen=settings.delay_steps + 1)  # newest last

    def _draw(self) -> Vector:
        if self.settings.force_noise_std <= 0.0:
            return (0.0, 0.0)
        self.unit = (self.random.gauss(0.0, 1.0), self.random.gauss(0.0, 1.0))
        return self._scaled()

    def _scaled(self) -> Vector:
        # random.gauss(0, σ) is 0.0 + z·σ: the same bits as the unit draw z scaled, so a noise retuned in a run is
        # the noise a run started with it draws
        sigma = self.settings.force_noise_std
        return (0.0 + self.unit[0] * sigma, 0.0 + self.unit[1] * sigma)

    def retune(self, settings: SensorSettings) -> None:
        """Change the noise's standard deviation and the delay during a run, the rest of the state kept: from the
        current step on, the sensor is the one a run started with these settings has, where its state allows it
        (noise on before and after: the same draws scaled; a delay no longer than the samples kept). Noise switched
        on mid-run draws from the generator as it is, which a run with noise from the start would have moved on;
        a longer delay reads the oldest sample kept until the line is full again."""
        unchanged = ("force_bandwidth", "force_resolution", "encoder_counts", "seed")
        if any(getattr(settings, name) != getattr(self.settings, name) for name in unchanged):
            raise ValueError(f"only the noise and the delay change during a run, not {', '.join(unchanged)}")
        had_noise = self.settings.force_noise_std > 0.0
        self.settings = settings
        if settings.force_noise_std <= 0.0:
            self.noise = (0.0, 0.0)
        else:
            self.noise = self._scaled() if had_noise else self._draw()
        self.line = deque(self.line, maxlen=settings.delay_steps + 1)  # the newest samples kept

    def _filtered(self, f: Sequence[float]) -> Vector:
        if self.filtered is None or self.alpha >= 1.0:
            return (float(f[0]), float(f[1]))  # a sensor at rest reads its first sample
        a, (y1, y2) = self.alpha, self.filtered
        return (y1 + a * (f[0] - y1), y2 + a * (f[1] - y2))

    def sensed(
        self, f: Sequence[float], q: Sequence[float], q_dot: Sequence[float], x: Sequence[float], x_dot: Sequence[float]
    ) -> Measurement:
        """The current inputs as the sensors give them, before the delay."""
        s = self.settings
        filtered = self._filtered(f)
        force = tuple(
            quantised(v + n, s.force_resolution) if (n or s.force_resolution) else v
            for v, n in zip(filtered, self.noise)
        )
        if s.encoder_counts:
            count = 2.0 * math.pi / s.encoder_counts
            q_read = (quantised(q[0], count), quantised(q[1], count))
            x_read = arm.forward_kinematics(q_read, self.params)  # eq. (1)
            x_dot_read = arm.end_effector_velocity(q_read, q_dot, self.params)  # eq. (2)
        else:
            q_read, x_read, x_dot_read = (
                (float(q[0]), float(q[1])),
                (float(x[0]), float(x[1])),
                (float(x_dot[0]), float(x_dot[1])),
            )
        return Measurement(force, q_read, (float(q_dot[0]), float(q_dot[1])), tuple(x_read), tuple(x_dot_read))

    def measure(
        self, f: Sequence[float], q: Sequence[float], q_dot: Sequence[float], x: Sequence[float], x_dot: Sequence[float]
    ) -> Measurement:
        """What the controller reads now: the sample of ``delay_steps`` steps ago (the oldest kept, while fewer
        have been taken: a sensor's first sample stands for the time before it)."""
        now = self.sensed(f, q, q_dot, x, x_dot)
        if not self.settings.delay_steps:
            return now
        held = list(self.line)
        if len(held) < self.settings.delay_steps:  # the line is not full yet: the oldest sample, or now
            return Measurement.of(held[0]) if held else now
        return Measurement.of(held[-self.settings.delay_steps])

    def advance(
        self,
        f: Sequence[float],
        q: Sequence[float],
        q_dot: Sequence[float],
        x: Sequence[float],
        x_dot: Sequence[float],
        h: float | None = None,
    ) -> None:
        """Commit the step with these inputs: the filter keeps its output, the sample enters the delay line, the
        next step's noise is drawn. ``h``: the step taken now, if not the sample period (the filter's next output
        moves by the gain of that step)."""
        now = self.sensed(f, q, q_dot, x, x_dot)
        self.filtered = self._filtered(f)
        if h is not None and h != self.h:
            self.alpha = low_pass_gain(self.settings.force_bandwidth, h)
            self.h = float(h)
        if self.settings.delay_steps:
            self.line.append(now.values())
        self.noise = self._draw()

    def state(self) -> dict[str, Any]:
        """Everything that changes as it runs, JSON-safe (for an FMU's saved state)."""
        version, internal, gauss_next = self.random.getstate()
        return {
            "filtered": None if self.filtered is None else list(self.filtered),
            "noise": list(self.noise),
            "unit": list(self.unit),
            "line": [list(v) for v in self.line],
            "random": [version, list(internal), gauss_next],
            "h": self.h,
        }

    def restore(self, state: dict[str, Any]) -> None:
        self.h = float(state["h"])
        self.alpha = low_pass_gain(self.settings.force_bandwidth, self.h)
        self.filtered = None if state["filtered"] is None else tuple(state["filtered"])
        self.noise = tuple(state["noise"])
        self.unit = tuple(state.get("unit", (0.0, 0.0)))
        self.line.clear()
        self.line.extend(list(v) for v in state["line"])
        version, internal, gauss_next = state["random"]
        self.random.setstate((version, tuple(internal), gauss_next))
