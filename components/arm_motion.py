"""The motion of the paper's arm (components.arm, eq. 4) over a step: its state, the RK4 integration with the
human's force held (:func:`integrate`), with a carried mass (:func:`integrate_carrying`), and the end effector's
position, velocity and acceleration along it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from .arm import (
    DEFAULT_SUBSTEPS,
    PAPER_ARM,
    ArmParameters,
    NonFiniteStateError,
    inertia_parameters,
    jacobian,
    jacobian_dot,
    joint_acceleration,
    joint_acceleration_from_trig,
    mass_matrix,
)
from .linalg import Vector


@dataclass
class ArmState:
    """Joint positions (rad) and velocities (rad/s) of the arm."""

    q1: float
    q2: float
    q1_dot: float = 0.0
    q2_dot: float = 0.0

    @property
    def q(self) -> Vector:
        return (self.q1, self.q2)

    @property
    def q_dot(self) -> Vector:
        return (self.q1_dot, self.q2_dot)


def integrate(
    state: ArmState,
    tau: Sequence[float],
    f: Sequence[float],
    step: float,
    p: ArmParameters = PAPER_ARM,
    substeps: int = DEFAULT_SUBSTEPS,
) -> ArmState:
    """Advance eq. (4) by ``step`` seconds with τ and f held constant (zero-order hold, as a co-simulation step does).

    Classical fourth-order Runge-Kutta on ``substeps`` equal sub-intervals (see :data:`DEFAULT_SUBSTEPS` for the
    error at a 1 ms step).
    Raises :class:`NonFiniteStateError` if the state becomes NaN or infinite (the inputs blew up).
    """
    if step < 0.0 or substeps < 1:
        raise ValueError(f"integrate needs step >= 0 and substeps >= 1, got step={step}, substeps={substeps}")
    tau1, tau2 = float(tau[0]), float(tau[1])
    f1, f2 = float(f[0]), float(f[1])
    th0, th1, th2 = inertia_parameters(p)
    l1, l2 = p.l1, p.l2
    sin, cos = math.sin, math.cos

    def qdd(q1: float, q2: float, w1: float, w2: float) -> tuple[float, float]:
        # joint_acceleration_of with the held inputs and the parameters bound: the same operations in the same order
        s1, c1 = sin(q1), cos(q1)
        s12, c12 = sin(q1 + q2), cos(q1 + q2)
        s2, c2 = sin(q2), cos(q2)
        j11, j12, j21, j22 = -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12
        hh = th2 * s2
        b1 = tau1 - (j11 * f1 + j21 * f2) + hh * w2 * w1 + hh * (w1 + w2) * w2
        b2 = tau2 - (j12 * f1 + j22 * f2) - hh * w1 * w1
        m11, m12, m22 = th0 + 2.0 * th2 * c2, th1 + th2 * c2, th1
        det = m11 * m22 - m12 * m12
        return (m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det

    q1, q2, w1, w2 = state.q1, state.q2, state.q1_dot, state.q2_dot
    h = step / substeps
    for _ in range(substeps):
        a1, a2 = qdd(q1, q2, w1, w2)
        b1, b2 = qdd(q1 + 0.5 * h * w1, q2 + 0.5 * h * w2, w1 + 0.5 * h * a1, w2 + 0.5 * h * a2)
        kw1, kw2 = w1 + 0.5 * h * a1, w2 + 0.5 * h * a2
        c1, c2 = qdd(q1 + 0.5 * h * kw1, q2 + 0.5 * h * kw2, w1 + 0.5 * h * b1, w2 + 0.5 * h * b2)
        lw1, lw2 = w1 + 0.5 * h * b1, w2 + 0.5 * h * b2
        d1, d2 = qdd(q1 + h * lw1, q2 + h * lw2, w1 + h * c1, w2 + h * c2)
        mw1, mw2 = w1 + h * c1, w2 + h * c2
        q1 += h / 6.0 * (w1 + 2.0 * kw1 + 2.0 * lw1 + mw1)
        q2 += h / 6.0 * (w2 + 2.0 * kw2 + 2.0 * lw2 + mw2)
        w1 += h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        w2 += h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
    isfinite = math.isfinite
    if not (isfinite(q1) and isfinite(q2) and isfinite(w1) and isfinite(w2)):
        raise NonFiniteStateError(
            f"arm state became non-finite (q = ({q1}, {q2}), q_dot = ({w1}, {w2})) under tau = ({tau1}, {tau2}), "
            f"f = ({f1}, {f2})"
        )
    return ArmState(q1, q2, w1, w2)


@dataclass(frozen=True)
class CarriedMass:
    """A mass the end effector carries along one direction: a hand that holds the handle, whose inertial force
    M_H d dᵀ ẍ of eq. (8) the arm then integrates with its own (implicitly), instead of receiving it as an input
    computed from the acceleration of the step before."""

    mass: float  # kg
    direction: Vector  # unit vector

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mass) and self.mass >= 0.0):
            raise ValueError(f"a carried mass must be finite and not negative, not {self.mass!r}")
        norm = math.hypot(*self.direction)
        if self.mass > 0.0 and not abs(norm - 1.0) < 1e-9:
            raise ValueError(f"the carried mass's direction must be a unit vector, not {self.direction!r}")


def joint_acceleration_carrying(
    q: Sequence[float],
    q_dot: Sequence[float],
    tau: Sequence[float],
    f: Sequence[float],
    carried: CarriedMass,
    p: ArmParameters = PAPER_ARM,
) -> Vector:
    """Eq. (4) with the carried mass: (M + m Jᵀd dᵀJ) q̈ = τ − Jᵀ f − C q̇ − G − m Jᵀd dᵀJ̇ q̇, so that the end
    effector's acceleration along d is the arm's and the mass's together."""
    J = jacobian(q, p)
    Jd = jacobian_dot(q, q_dot, p)
    d1, d2 = carried.direction
    m = carried.mass
    g1, g2 = d1 * J[0][0] + d2 * J[1][0], d1 * J[0][1] + d2 * J[1][1]  # dᵀJ
    bias = d1 * (Jd[0][0] * q_dot[0] + Jd[0][1] * q_dot[1]) + d2 * (Jd[1][0] * q_dot[0] + Jd[1][1] * q_dot[1])
    M = mass_matrix(q, p)
    a11, a12, a22 = M[0][0] + m * g1 * g1, M[0][1] + m * g1 * g2, M[1][1] + m * g2 * g2
    b1, b2 = joint_acceleration(q, q_dot, tau, f, p)  # M⁻¹(τ − Jᵀ f − C q̇ − G): back to the right-hand side
    r1 = M[0][0] * b1 + M[0][1] * b2 - m * g1 * bias
    r2 = M[1][0] * b1 + M[1][1] * b2 - m * g2 * bias
    det = a11 * a22 - a12 * a12
    return (a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det


def integrate_carrying(
    state: ArmState,
    tau: Sequence[float],
    f: Sequence[float],
    step: float,
    carried: CarriedMass,
    p: ArmParameters = PAPER_ARM,
    substeps: int = DEFAULT_SUBSTEPS,
) -> ArmState:
    """:func:`integrate` (RK4, τ and f held) of :func:`joint_acceleration_carrying`."""
    if step < 0.0 or substeps < 1:
        raise ValueError(f"integrate needs step >= 0 and substeps >= 1, got step={step}, substeps={substeps}")

    def qdd(q1: float, q2: float, w1: float, w2: float) -> Vector:
        return joint_acceleration_carrying((q1, q2), (w1, w2), tau, f, carried, p)

    q1, q2, w1, w2 = state.q1, state.q2, state.q1_dot, state.q2_dot
    h = step / substeps
    for _ in range(substeps):
        a1, a2 = qdd(q1, q2, w1, w2)
        b1, b2 = qdd(q1 + 0.5 * h * w1, q2 + 0.5 * h * w2, w1 + 0.5 * h * a1, w2 + 0.5 * h * a2)
        c1, c2 = qdd(
            q1 + 0.5 * h * (w1 + 0.5 * h * a1), q2 + 0.5 * h * (w2 + 0.5 * h * a2), w1 + 0.5 * h * b1, w2 + 0.5 * h * b2
        )
        d1, d2 = qdd(q1 + h * (w1 + 0.5 * h * b1), q2 + h * (w2 + 0.5 * h * b2), w1 + h * c1, w2 + h * c2)
        q1 += h / 6.0 * (w1 + 2.0 * (w1 + 0.5 * h * a1) + 2.0 * (w1 + 0.5 * h * b1) + (w1 + h * c1))
        q2 += h / 6.0 * (w2 + 2.0 * (w2 + 0.5 * h * a2) + 2.0 * (w2 + 0.5 * h * b2) + (w2 + h * c2))
        w1 += h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        w2 += h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
    if not all(math.isfinite(v) for v in (q1, q2, w1, w2)):
        raise NonFiniteStateError(
            f"arm state became non-finite (q = ({q1}, {q2}), q_dot = ({w1}, {w2})) carrying "
            f"{carried.mass} kg under tau = {tuple(tau)}, f = {tuple(f)}"
        )
    return ArmState(q1, q2, w1, w2)


def end_effector_motion(
    state: ArmState, tau: Sequence[float], f: Sequence[float], p: ArmParameters = PAPER_ARM
) -> tuple[float, float, float, float, float, float]:
    """x, ẋ, ẍ of the end effector (eqs. 1-3) for the state and the held inputs, as six plain floats.

    The same numbers as :func:`forward_kinematics`, :func:`end_effector_velocity` and
    :func:`end_effector_acceleration` with :func:`joint_acceleration`, in one call (the arm FMU's per-step call).
    """
    q1, q2, w1, w2 = state.q1, state.q2, state.q1_dot, state.q2_dot
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    a1, a2 = joint_acceleration_from_trig(
        s1,
        c1,
        s12,
        c12,
        math.sin(q2),
        math.cos(q2),
        w1,
        w2,
        float(tau[0]),
        float(tau[1]),
        float(f[0]),
        float(f[1]),
        p,
        inertia_parameters(p),
    )
    w12, a12 = w1 + w2, a1 + a2
    x1, x2 = p.l1 * c1 + p.l2 * c12, p.l1 * s1 + p.l2 * s12
    v1, v2 = -p.l1 * s1 * w1 - p.l2 * s12 * w12, p.l1 * c1 * w1 + p.l2 * c12 * w12
    # ẍ = J̇ q̇ + J q̈, written out
    acc1 = -p.l1 * (c1 * w1 * w1 + s1 * a1) - p.l2 * (c12 * w12 * w12 + s12 * a12)
    acc2 = -p.l1 * (s1 * w1 * w1 - c1 * a1) - p.l2 * (s12 * w12 * w12 - c12 * a12)
    return x1, x2, v1, v2, acc1, acc2
