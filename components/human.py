"""The human limb of eq. (8) along the interaction axis, and the intention trajectories x_Hd(t).

    M_H (s̈ − s̈_Hd) + C_H (ṡ − ṡ_Hd) + K_H(s) (s − s_Hd) = f              (eq. 8, 1-D along the axis)

The paper's simulation keeps only the spring, with a position-dependent stiffness "sin x (x − x_Hd) = f"
(Section 5.1). Its numbers are in a length unit that cannot be metres on this arm; :class:`PaperSineStiffness` maps
them (design notes §1): the paper coordinate is ξ = offset + s/L, so f = sin(offset + s/L) (s − s_Hd) / L.
Sign: f is the force of eq. (8); the robot feels −f (eq. 5), so the human pulls the robot toward s_Hd.
"""

from __future__ import annotations

import bisect
import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol, Sequence

# ---------------------------------------------------------------------------------------------------------------
# Intention trajectories: each gives x_Hd, ẋ_Hd, ẍ_Hd exactly (analytically, or of its interpolant)
# ---------------------------------------------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------------------------------------------
# Stiffness laws G_H(x) of eq. (8)
# ---------------------------------------------------------------------------------------------------------------


class Stiffness(Protocol):
    """A position-dependent stiffness K_H(s) in N/m."""

    def __call__(self, s: float) -> float: ...


@dataclass(frozen=True)
class PaperSineStiffness:
    """K_H(s) = scale · sin(offset + s/L) / L: the paper's "sin x" law (Section 5.1) in metres (design notes §1).

    The law is a stiffness only while sin(offset + s/L) > 0, that is for −offset·L < s < (π − offset)·L
    (−0.1 m to 0.214 m with the defaults); :meth:`__call__` raises outside, where the paper's human would push away
    from its own intention.
    """

    length_unit: float = 0.1  # m per paper length unit (L)
    offset: float = 1.0  # paper coordinate at s = 0
    scale: float = 1.0  # multiplies the whole law: a stiffer (>1) or softer (<1) person

    def __post_init__(self) -> None:
        if not (self.length_unit > 0.0 and math.isfinite(self.length_unit)):
            raise ValueError(f"stiffness length_unit must be a positive number of metres, got {self.length_unit!r}")
        if not (self.scale > 0.0 and math.isfinite(self.scale)):
            raise ValueError(f"stiffness scale must be positive, got {self.scale!r}")

    @staticmethod
    def scale_for(stiffness_at_rest: float, length_unit: float, offset: float = 1.0) -> float:
        """The scale that makes K_H(0) = scale · sin(offset)/L equal ``stiffness_at_rest`` (N/m)."""
        at_rest = math.sin(offset) / length_unit
        if not (stiffness_at_rest > 0.0 and math.isfinite(stiffness_at_rest)):
            raise ValueError(f"the stiffness at rest must be a positive number of N/m, got {stiffness_at_rest!r}")
        if not at_rest > 0.0:
            raise ValueError(f"the law sin({offset} + s/L)/L is no spring at s = 0: no scale gives it a stiffness")
        return stiffness_at_rest / at_rest

    def __call__(self, s: float) -> float:
        k = self.scale * math.sin(self.offset + s / self.length_unit) / self.length_unit
        if not k > 0.0:
            raise ValueError(
                f"human stiffness sin({self.offset} + s/L)/L is not positive at s = {s:.6g} m: the arm has left the "
                f"range ({-self.offset * self.length_unit:.4g}, {(math.pi - self.offset) * self.length_unit:.4g}) m "
                "where the paper's law is a spring"
            )
        return k


@dataclass(frozen=True)
class ConstantStiffness:
    """K_H(s) = k, a linear spring."""

    k: float = 8.0  # N/m

    def __post_init__(self) -> None:
        if not (self.k > 0.0 and math.isfinite(self.k)):
            raise ValueError(f"constant stiffness must be positive, got {self.k!r}")

    def __call__(self, s: float) -> float:
        return self.k


# ---------------------------------------------------------------------------------------------------------------
# The limb (eq. 8)
# ---------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HumanLimb:
    """The human limb along the interaction axis: M_H, C_H constant, K_H(s) position-dependent (eq. 8).

    The defaults are the paper's simulation: spring only (M_H = C_H = 0), "sin x" stiffness, x_Hd = 1 + 0.5 sin 2t
    (case 1) mapped to metres.
    """

    stiffness: Stiffness = field(default_factory=PaperSineStiffness)
    M_H: float = 0.0  # kg
    C_H: float = 0.0  # N s/m
    trajectory: Trajectory = field(default_factory=lambda: Sine(0.0, 0.05, 2.0, 0.0))

    def __post_init__(self) -> None:
        for name in ("M_H", "C_H"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"human {name} must be finite and non-negative, got {value!r}")

    def force(self, t: float, s: float, s_dot: float, s_ddot: float = 0.0) -> float:
        """The interaction force f of eq. (8) at time t for the axis position, velocity and acceleration."""
        s_Hd, s_Hd_dot, s_Hd_ddot = self.trajectory.evaluate(t)
        return interaction_force(s, s_dot, s_ddot, s_Hd, s_Hd_dot, s_Hd_ddot, self.stiffness(s), self.M_H, self.C_H)


def interaction_force(
    s: float,
    s_dot: float,
    s_ddot: float,
    s_Hd: float,
    s_Hd_dot: float,
    s_Hd_ddot: float,
    K_H: float,
    M_H: float = 0.0,
    C_H: float = 0.0,
) -> float:
    """f = M_H (s̈ − s̈_Hd) + C_H (ṡ − ṡ_Hd) + K_H (s − s_Hd), eq. (8)."""
    return M_H * (s_ddot - s_Hd_ddot) + C_H * (s_dot - s_Hd_dot) + K_H * (s - s_Hd)


def static_intention(f: float, s: float, stiffness: Stiffness) -> float:
    """s_Hd = s − f / K_H(s): eq. (8) solved for the intention when M_H = C_H = 0 (the paper's simulation).

    This is the function the estimator has to learn (design notes §2): it depends on f and s only.
    """
    return s - f / stiffness(s)
