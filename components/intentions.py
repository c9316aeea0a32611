"""The intention trajectories x_Hd(t) of the human limb (components.human, eq. 8): each gives x_Hd, its velocity and
its acceleration exactly (analytically, or of its interpolant), and the intention a set of FMU parameters makes,
with the switches a run made (:func:`from_parameters`, :func:`switched`)."""

from __future__ import annotations

import bisect
import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Protocol, Sequence


class Trajectory(Protocol):
    """A desired trajectory of the human: position, velocity and acceleration at time t."""

    def evaluate(self, t: float) -> tuple[float, float, float]: ...


@dataclass(frozen=True)
class Sine:
    """offset + amplitude · sin(ω t + phase)."""

    offset: float = 0.0
    amplitude: float = 0.05
    omega: float = 2.0  # rad/s
    phase: float = 0.0  # rad

    def evaluate(self, t: float) -> tuple[float, float, float]:
        arg = self.omega * t + self.phase
        s, c = math.sin(arg), math.cos(arg)
        a = self.amplitude
        return self.offset + a * s, a * self.omega * c, -a * self.omega * self.omega * s


@dataclass(frozen=True)
class SumOfSines:
    """offset + Σ amplitude_k · sin(ω_k t + phase_k); the offsets of the terms are ignored."""

    terms: tuple[Sine, ...]
    offset: float = 0.0

    def evaluate(self, t: float) -> tuple[float, float, float]:
        x, v, a = self.offset, 0.0, 0.0
        for term in self.terms:
            xk, vk, ak = term.evaluate(t)
            x += xk - term.offset
            v += vk
            a += ak
        return x, v, a


@dataclass(frozen=True)
class Constant:
    """A fixed intention: the human holds one position."""

    value: float = 0.0

    def evaluate(self, t: float) -> tuple[float, float, float]:
        return self.value, 0.0, 0.0


@dataclass(frozen=True)
class MinimumJerkReaches:
    """Point-to-point reaches, as people make them: a pause at rest, then a minimum-jerk move to the next target
    (Flash and Hogan 1985), x = x₀ + (x₁ − x₀)(10τ³ − 15τ⁴ + 6τ⁵), τ = (t − t_move)/duration, zero velocity and
    acceleration at both ends. Segment k goes from ``targets[k % n]`` to ``targets[(k + 1) % n]`` and lasts
    ``pauses[k % len(pauses)] + durations[k % len(durations)]``; the pattern repeats."""

    targets: tuple[float, ...]
    durations: tuple[float, ...] = (1.0,)  # s, each move
    pauses: tuple[float, ...] = (0.5,)  # s, at rest before each move

    def __post_init__(self) -> None:
        if len(self.targets) < 2:
            raise ValueError("minimum-jerk reaches need at least two targets")
        for name in ("targets", "durations", "pauses"):
            values = getattr(self, name)
            if not values or not all(math.isfinite(v) for v in values):
                raise ValueError(f"reach {name} must be finite numbers (at least one)")
        if min(self.durations) <= 0.0 or min(self.pauses) < 0.0:
            raise ValueError("reach durations must be positive and pauses not negative")
        n = len(self.targets)
        count = math.lcm(n, len(self.durations), len(self.pauses))  # segments before the pattern repeats
        starts, t = [], 0.0
        for k in range(count):
            starts.append(t)
            t += self.pauses[k % len(self.pauses)] + self.durations[k % len(self.durations)]
        object.__setattr__(self, "_starts", tuple(starts))
        object.__setattr__(self, "_period", t)

    def evaluate(self, t: float) -> tuple[float, float, float]:
        if t < 0.0:
            return self.targets[0], 0.0, 0.0
        t = math.fmod(t, self._period)
        k = bisect.bisect_right(self._starts, t) - 1
        n = len(self.targets)
        x0, x1 = self.targets[k % n], self.targets[(k + 1) % n]
        moving = t - self._starts[k] - self.pauses[k % len(self.pauses)]
        if moving <= 0.0:
            return x0, 0.0, 0.0
        d = self.durations[k % len(self.durations)]
        tau, span = min(moving / d, 1.0), x1 - x0
        shape = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
        slope = 30.0 * tau * tau * (1.0 - tau) ** 2
        bend = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
        return x0 + span * shape, span * slope / d, span * bend / (d * d)


@dataclass(frozen=True)
class Engaging:
    """A task the person moves into from rest at ``start`` (the hand's position when they take the handle):
    x = start + b(τ) (x_task − start), b(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (the minimum-jerk blend), τ = t/duration up to 1.

    b, ḃ and b̈ are zero at t = 0, so the intention starts where the hand is, at rest and unaccelerated, whatever the
    task does there; from t = duration on it is the task. Without it a trial can begin with the intention far from
    the hand (a sum of sines at its phase: 116 mm for training.yaml's mix_b), and a person of 600 N/m then pulls
    70 N on a handle that has not moved yet, before any controller acts (docs/real-robot.md, "People as they
    vary"). The derivatives are exact: ẋ = ḃ Δ + b ẋ_task, ẍ = b̈ Δ + 2 ḃ ẋ_task + b ẍ_task, Δ = x_task − start."""

    task: Trajectory
    duration: float  # s
    start: float = 0.0  # m along the axis

    def __post_init__(self) -> None:
        if not (self.duration > 0.0 and math.isfinite(self.duration)):
            raise ValueError(f"the engagement's duration must be a positive number of seconds, got {self.duration!r}")
        if not math.isfinite(self.start):
            raise ValueError(f"the engagement's start must be a finite position, got {self.start!r}")

    def evaluate(self, t: float) -> tuple[float, float, float]:
        x, v, a = self.task.evaluate(t)
        if t >= self.duration:
            return x, v, a
        b, b_dot, b_ddot = minimum_jerk_blend(max(t, 0.0), self.duration)
        span = x - self.start
        return self.start + b * span, b_dot * span + b * v, b_ddot * span + 2.0 * b_dot * v + b * a


def minimum_jerk_blend(elapsed: float, duration: float) -> tuple[float, float, float]:
    """b(τ) = 10τ³ − 15τ⁴ + 6τ⁵ at τ = elapsed/duration, and its time derivatives ḃ, b̈ (per second): 0 to 1 with
    zero first and second derivatives at both ends (Flash and Hogan 1985)."""
    tau, d = elapsed / duration, duration
    b = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
    b_dot = 30.0 * tau * tau * (1.0 - tau) ** 2 / d
    b_ddot = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (d * d)
    return b, b_dot, b_ddot


@dataclass(frozen=True)
class Switched:
    """The person changes what they intend at ``at``: ``before`` until then, then ``after`` begun afresh (its own
    clock starts at the switch: a reach begins with its pause where it is switched on), moved into over ``blend``
    seconds by the minimum-jerk blend x = x_b + b(τ)(x_a − x_b), τ = (t − at)/blend.

    b, ḃ, b̈ are 0 at the switch and b = 1, ḃ = b̈ = 0 at its end, so x_Hd, ẋ_Hd and ẍ_Hd are continuous across
    both (the force of eq. 8 has no step for M_H, C_H ≠ 0); ``blend`` 0 jumps to ``after`` at once. The derivatives
    are exact: ẋ = ẋ_b + ḃ Δ + b (ẋ_a − ẋ_b), ẍ = ẍ_b + b̈ Δ + 2 ḃ (ẋ_a − ẋ_b) + b (ẍ_a − ẍ_b), Δ = x_a − x_b."""

    before: Trajectory
    after: Trajectory
    at: float  # s, the time of the switch
    blend: float = 0.5  # s

    def __post_init__(self) -> None:
        if not (self.blend >= 0.0 and math.isfinite(self.blend)):
            raise ValueError(f"the switch's blend must be a number of seconds, at least 0, got {self.blend!r}")
        if not math.isfinite(self.at):
            raise ValueError(f"the switch's time must be finite, got {self.at!r}")

    def evaluate(self, t: float) -> tuple[float, float, float]:
        if t < self.at:
            return self.before.evaluate(t)
        elapsed = t - self.at
        xa, va, aa = self.after.evaluate(elapsed)
        if elapsed >= self.blend:
            return xa, va, aa
        xb, vb, ab = self.before.evaluate(t)
        b, b_dot, b_ddot = minimum_jerk_blend(elapsed, self.blend)
        span, dv = xa - xb, va - vb
        return xb + b * span, vb + b_dot * span + b * dv, ab + b_ddot * span + 2.0 * b_dot * dv + b * (aa - ab)


class TableTrajectory:
    """A trajectory sampled in a table, interpolated by a natural cubic spline (C², zero curvature at both ends)
    whose derivatives are exact.

    Outside the table the end values are held (velocity and acceleration zero), so that a run longer than the
    recording sees a human who stops rather than an extrapolated polynomial.
    """

    def __init__(self, times: Sequence[float], values: Sequence[float], source: str = "table") -> None:
        t = [float(v) for v in times]
        x = [float(v) for v in values]
        if len(t) != len(x) or len(t) < 2:
            raise ValueError(f"{source}: a trajectory table needs at least two rows of (time, value)")
        if not all(math.isfinite(v) for v in (*t, *x)):
            raise ValueError(f"{source}: the trajectory table holds NaN or infinite values")
        for row in range(1, len(t)):
            if not t[row] > t[row - 1]:
                raise ValueError(f"{source}: time must increase strictly (row {row + 1})")
        self.source = source
        self._t, self._x = t, x
        self._t0, self._t1 = t[0], t[-1]
        self._curvature = _natural_spline_curvatures(t, x)

    @classmethod
    def from_csv(cls, path: str | Path, time_column: str = "time", value_column: str = "x_Hd") -> "TableTrajectory":
        """Read a CSV file with a header row naming ``time_column`` and ``value_column``."""
        path = Path(path)
        try:
            with path.open(newline="") as stream:
                reader = csv.DictReader(stream)
                header = reader.fieldnames or []
                for column in (time_column, value_column):
                    if column not in header:
                        raise ValueError(f"{path}: no column {column!r} in the header {header}")
                times, values = [], []
                for line, row in enumerate(reader, start=2):
                    try:
                        times.append(float(row[time_column]))
                        values.append(float(row[value_column]))
                    except (TypeError, ValueError):
                        raise ValueError(f"{path}: line {line} is not a pair of numbers") from None
        except OSError as error:
            raise ValueError(f"{path}: cannot read the trajectory table ({error.strerror})") from None
        return cls(times, values, source=str(path))

    def evaluate(self, t: float) -> tuple[float, float, float]:
        if t <= self._t0:
            return self._x[0], 0.0, 0.0
        if t >= self._t1:
            return self._x[-1], 0.0, 0.0
        i = bisect.bisect_right(self._t, t) - 1
        t_a, t_b, x_a, x_b = self._t[i], self._t[i + 1], self._x[i], self._x[i + 1]
        m_a, m_b = self._curvature[i], self._curvature[i + 1]
        h, u, w = t_b - t_a, t_b - t, t - t_a
        x = (
            (m_a * u**3 + m_b * w**3) / (6.0 * h)
            + (x_a - m_a * h * h / 6.0) * u / h
            + (x_b - m_b * h * h / 6.0) * w / h
        )
        v = (m_b * w * w - m_a * u * u) / (2.0 * h) + (x_b - x_a) / h - (m_b - m_a) * h / 6.0
        a = (m_a * u + m_b * w) / h
        return x, v, a


def _natural_spline_curvatures(t: list[float], x: list[float]) -> list[float]:
    """The second derivatives at the knots of the natural cubic spline through (t, x): a tridiagonal solve."""
    n = len(t)
    curvature = [0.0] * n
    if n < 3:
        return curvature
    # rows 1..n-2 of  h_{i-1} m_{i-1} + 2(h_{i-1} + h_i) m_i + h_i m_{i+1} = 6 (slope_i − slope_{i-1}),  m_0 = m_{n-1} = 0
    h = [t[i + 1] - t[i] for i in range(n - 1)]
    slope = [(x[i + 1] - x[i]) / h[i] for i in range(n - 1)]
    diagonal = [2.0 * (h[i - 1] + h[i]) for i in range(1, n - 1)]
    rhs = [6.0 * (slope[i] - slope[i - 1]) for i in range(1, n - 1)]
    for k in range(1, n - 2):  # forward elimination (Thomas algorithm; the matrix is diagonally dominant)
        factor = h[k] / diagonal[k - 1]
        diagonal[k] -= factor * h[k]
        rhs[k] -= factor * rhs[k - 1]
    inner = [0.0] * (n - 2)
    inner[-1] = rhs[-1] / diagonal[-1]
    for k in range(n - 4, -1, -1):
        inner[k] = (rhs[k] - h[k + 1] * inner[k + 1]) / diagonal[k]
    curvature[1:-1] = inner
    return curvature


#: the kinds of intention a ``trajectory`` parameter names
TRAJECTORIES = ("sines", "reaches", "table")

#: the FMU parameters an intention is made from (the human FMU's; a saved switch keeps their values)
PARAMETERS = (
    "trajectory",
    "x_Hd_offset",
    "x_Hd_amplitude",
    "x_Hd_omega",
    "x_Hd_phase",
    "trajectory_file",
    "reach_count",
    "reach_targets",
    "reach_durations",
    "reach_pauses",
)


def from_parameters(p: dict[str, Any], table: Callable[[str], Path] = Path) -> Trajectory:
    """The intention the parameters name: ``trajectory`` 'sines' (offset + Σ a_k sin(ω_k t + φ_k), the terms of
    amplitude 0 left out), 'reaches' (minimum-jerk moves between the first ``reach_count`` targets) or 'table' (the
    CSV file ``trajectory_file``, found by ``table``)."""
    if p["trajectory"] == "sines":
        terms = tuple(
            Sine(0.0, a, w, phase)
            for a, w, phase in zip(p["x_Hd_amplitude"], p["x_Hd_omega"], p["x_Hd_phase"])
            if a != 0.0
        )
        return SumOfSines(terms, offset=p["x_Hd_offset"])
    if p["trajectory"] == "reaches":
        count = p["reach_count"]
        return MinimumJerkReaches(
            tuple(p["reach_targets"][:count]), tuple(p["reach_durations"][:count]), tuple(p["reach_pauses"][:count])
        )
    if p["trajectory"] == "table":
        if not p["trajectory_file"]:
            raise ValueError("trajectory 'table' needs a trajectory_file")
        return TableTrajectory.from_csv(table(p["trajectory_file"]))
    raise ValueError(f"trajectory must be one of {', '.join(map(repr, TRAJECTORIES))}, got {p['trajectory']!r}")


def switched(
    first: dict[str, Any],
    switches: Sequence[tuple[float, float, dict[str, Any]]],
    engage_time: float = 0.0,
    table: Callable[[str], Path] = Path,
) -> Trajectory:
    """The intention of a run from t = 0: ``first``'s (moved into over ``engage_time`` when above 0), left at each
    switch (time, blend, the parameters from then on) for the next one, begun afresh (:class:`Switched`)."""
    intention = from_parameters(first, table)
    if engage_time > 0.0:
        intention = Engaging(intention, engage_time)
    for at, blend, parameters in switches:
        intention = Switched(intention, from_parameters(parameters, table), at, blend)
    return intention
