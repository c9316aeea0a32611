"""The 2-DOF planar robot arm of the paper (eqs. 1-7, 19-21), in SI units.

Joint space:        M(q) q̈ + C(q, q̇) q̇ + G(q) = τ − Jᵀ(q) f          (eq. 4)
Operational space:  M_R ẍ + C_R ẋ + G_R = u − f,  u = J⁻ᵀ τ             (eqs. 5, 6)

Everything is plain floats (vectors and matrices as tuples, :mod:`components.linalg`): the FMUs run this code in any
Python host with the standard library only, and for 2×2 algebra plain floats are several times faster than numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from .linalg import Matrix, Vector, inverse2, mat_mul, mat_vec, transpose

#: |det J| below this (m²) is treated as a singular configuration: J⁻¹ would amplify errors by more than 1e8.
SINGULARITY_TOLERANCE = 1e-8


class ArmError(ValueError):
    """Base class of the arm's configuration errors."""


class SingularConfigurationError(ArmError):
    """The Jacobian is singular (the elbow is straight or folded): operational-space terms are undefined."""


class OutOfReachError(ArmError):
    """A Cartesian target lies outside the annulus the arm can reach."""


class NonFiniteStateError(ArmError):
    """A NaN or infinite value reached the arm's state or inputs."""


def inertia_parameters(p: "ArmParameters") -> tuple[float, float, float]:
    return p.inertia_parameters  # computed once, by ArmParameters


def _theta_of(p: "ArmParameters") -> tuple[float, float, float]:
    return (
        p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2) + p.I1 + p.I2,
        p.m2 * p.lc2**2 + p.I2,
        p.m2 * p.l1 * p.lc2,
    )


@dataclass(frozen=True)
class ArmParameters:
    """Physical parameters of the arm; the defaults are the paper's Section 5.1 values."""

    m1: float = 1.0  # kg, mass of link 1
    m2: float = 1.0  # kg, mass of link 2
    l1: float = 0.2  # m, length of link 1
    l2: float = 0.2  # m, length of link 2
    I1: float = 0.003  # kg m², inertia of link 1 about its centre of mass
    I2: float = 0.003  # kg m², inertia of link 2 about its centre of mass
    lc1: float = 0.1  # m, joint 1 to centre of mass of link 1
    lc2: float = 0.1  # m, joint 2 to centre of mass of link 2

    def __post_init__(self) -> None:
        for name in ("m1", "m2", "l1", "l2", "I1", "I2", "lc1", "lc2"):
            value = getattr(self, name)
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"arm parameter {name} must be finite and non-negative, got {value!r}")
        if self.l1 <= 0.0 or self.l2 <= 0.0:
            raise ValueError("arm link lengths l1 and l2 must be positive")
        object.__setattr__(self, "inertia_parameters", _theta_of(self))  # the dynamics use θ every evaluation

    def theta(self) -> tuple[float, float, float]:
        """The parameter vector θ of Property 3 (eq. 7) for this arm, see :func:`regressor`.

        θ1 = m1 lc1² + m2 (l1² + lc2²) + I1 + I2,  θ2 = m2 lc2² + I2,  θ3 = m2 l1 lc2.
        With G(q) = 0 (horizontal plane) no gravity parameters appear.
        """
        return inertia_parameters(self)


#: RK4 substeps per step of :func:`integrate` (and the arm FMU's default). One: at a 1 ms step the local error
#: is at most 1.3e-11 rad (against 64 substeps, over 2,000 random states with |q̇| ≤ 1 rad/s, |τ| ≤ 2 N m,
#: |f| ≤ 1 N; 8.8e-13 rad with 2 substeps), some 18 nm at the hand after 20,000 steps if every error added up, four
#: orders below the estimate's 0.15 mm. Case 1's metrics moved by at most 6e-13 of their value from 2 substeps to
#: one (and 4 to 2 changed none in any printed digit); each substep costs about 3.5 µs a step.
DEFAULT_SUBSTEPS = 1

#: The paper's arm (Section 5.1).
PAPER_ARM = ArmParameters()
#: The paper's initial configuration q1 = q2 = π/6 (Section 5.1).
PAPER_Q0 = (math.pi / 6.0, math.pi / 6.0)


# ---------------------------------------------------------------------------------------------------------------
# Kinematics (eqs. 1-3)
# ---------------------------------------------------------------------------------------------------------------


def forward_kinematics(q: Sequence[float], p: ArmParameters = PAPER_ARM) -> Vector:
    """End-effector position x = φ(q) (eq. 1), in metres."""
    q1, q2 = float(q[0]), float(q[1])
    return (p.l1 * math.cos(q1) + p.l2 * math.cos(q1 + q2), p.l1 * math.sin(q1) + p.l2 * math.sin(q1 + q2))


def jacobian(q: Sequence[float], p: ArmParameters = PAPER_ARM) -> Matrix:
    """J(q) = ∂φ/∂q of eq. (2)."""
    j11, j12, j21, j22 = _jacobian(float(q[0]), float(q[1]), p)
    return ((j11, j12), (j21, j22))


def _jacobian(q1: float, q2: float, p: ArmParameters) -> tuple[float, float, float, float]:
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    return (-p.l1 * s1 - p.l2 * s12, -p.l2 * s12, p.l1 * c1 + p.l2 * c12, p.l2 * c12)


def jacobian_dot(q: Sequence[float], q_dot: Sequence[float], p: ArmParameters = PAPER_ARM) -> Matrix:
    """J̇(q, q̇), the time derivative of the Jacobian used in eq. (3)."""
    q1, q2 = float(q[0]), float(q[1])
    w1, w12 = float(q_dot[0]), float(q_dot[0]) + float(q_dot[1])
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    return (
        (-p.l1 * c1 * w1 - p.l2 * c12 * w12, -p.l2 * c12 * w12),
        (-p.l1 * s1 * w1 - p.l2 * s12 * w12, -p.l2 * s12 * w12),
    )


def end_effector_velocity(q: Sequence[float], q_dot: Sequence[float], p: ArmParameters = PAPER_ARM) -> Vector:
    """ẋ = J(q) q̇ (eq. 2)."""
    return mat_vec(jacobian(q, p), q_dot)


def end_effector_acceleration(
    q: Sequence[float], q_dot: Sequence[float], q_ddot: Sequence[float], p: ArmParameters = PAPER_ARM
) -> Vector:
    """ẍ = J̇(q) q̇ + J(q) q̈ (eq. 3)."""
    a, b = mat_vec(jacobian_dot(q, q_dot, p), q_dot), mat_vec(jacobian(q, p), q_ddot)
    return (a[0] + b[0], a[1] + b[1])


def check_nonsingular(q: Sequence[float], p: ArmParameters = PAPER_ARM) -> float:
    """Return det J(q); raise :class:`SingularConfigurationError` when the arm is (nearly) singular."""
    det = p.l1 * p.l2 * math.sin(float(q[1]))
    if not math.isfinite(det):
        raise NonFiniteStateError(f"joint angles are not finite: q = ({q[0]}, {q[1]})")
    if abs(det) < SINGULARITY_TOLERANCE:
        raise SingularConfigurationError(
            f"Jacobian is singular at q = ({float(q[0]):.6g}, {float(q[1]):.6g}) rad: |det J| = {abs(det):.3g} m² "
            f"< {SINGULARITY_TOLERANCE:g} (elbow straight or folded, q2 = k·π)"
        )
    return det


def inverse_kinematics(x: Sequence[float], p: ArmParameters = PAPER_ARM, elbow_up: bool = True) -> Vector:
    """Joint angles that place the end effector at x (the inverse of eq. 1).

    ``elbow_up=True`` picks q2 > 0, the branch of the paper's q0 = (π/6, π/6). Raises :class:`OutOfReachError`
    when x lies outside the reachable annulus |l1 − l2| ≤ |x| ≤ l1 + l2, and :class:`SingularConfigurationError` on
    its boundary, where the solution is not unique in its derivatives.
    """
    px, py = float(x[0]), float(x[1])
    if not (math.isfinite(px) and math.isfinite(py)):
        raise NonFiniteStateError(f"target position is not finite: x = ({px}, {py})")
    r2 = px * px + py * py
    c2 = (r2 - p.l1**2 - p.l2**2) / (2.0 * p.l1 * p.l2)
    if c2 > 1.0 or c2 < -1.0:
        raise OutOfReachError(
            f"target x = ({px:.6g}, {py:.6g}) m is {math.sqrt(r2):.6g} m from the base, outside the reach "
            f"[{abs(p.l1 - p.l2):.6g}, {p.l1 + p.l2:.6g}] m"
        )
    s2 = math.sqrt(max(0.0, 1.0 - c2 * c2)) * (1.0 if elbow_up else -1.0)
    q2 = math.atan2(s2, c2)
    q1 = math.atan2(py, px) - math.atan2(p.l2 * s2, p.l1 + p.l2 * c2)
    check_nonsingular((q1, q2), p)
    return (q1, q2)


# ---------------------------------------------------------------------------------------------------------------
# Joint-space dynamics (eqs. 4, 20, 21)
# ---------------------------------------------------------------------------------------------------------------


def mass_matrix(q: Sequence[float], p: ArmParameters = PAPER_ARM) -> Matrix:
    """M(q) of eq. (21)."""
    m11, m12, m22 = _mass(float(q[1]), inertia_parameters(p))
    return ((m11, m12), (m12, m22))


def _mass(q2: float, th: tuple[float, float, float]) -> tuple[float, float, float]:
    # eq. (21) written with θ of Property 3: M11 = θ1 + 2θ3 c2, M12 = M21 = θ2 + θ3 c2, M22 = θ2
    c2 = math.cos(q2)
    return th[0] + 2.0 * th[2] * c2, th[1] + th[2] * c2, th[1]


def coriolis_matrix(q: Sequence[float], q_dot: Sequence[float], p: ArmParameters = PAPER_ARM) -> Matrix:
    """C(q, q̇) of eq. (21), in the Christoffel form that makes Ṁ − 2C skew-symmetric."""
    h = p.m2 * p.l1 * p.lc2 * math.sin(float(q[1]))
    qd1, qd2 = float(q_dot[0]), float(q_dot[1])
    return ((-h * qd2, -h * (qd1 + qd2)), (h * qd1, 0.0))


def gravity(q: Sequence[float], p: ArmParameters = PAPER_ARM) -> Vector:
    """G(q) = 0: the arm moves in a horizontal plane (Section 5.1)."""
    return (0.0, 0.0)


def joint_acceleration(
    q: Sequence[float], q_dot: Sequence[float], tau: Sequence[float], f: Sequence[float], p: ArmParameters = PAPER_ARM
) -> Vector:
    """Forward dynamics q̈ = M⁻¹(τ − Jᵀ f − C q̇ − G) of eq. (4)."""
    a1, a2 = joint_acceleration_of(
        float(q[0]),
        float(q[1]),
        float(q_dot[0]),
        float(q_dot[1]),
        float(tau[0]),
        float(tau[1]),
        float(f[0]),
        float(f[1]),
        p,
        inertia_parameters(p),
    )
    return (a1, a2)


def joint_acceleration_of(
    q1: float,
    q2: float,
    w1: float,
    w2: float,
    tau1: float,
    tau2: float,
    f1: float,
    f2: float,
    p: ArmParameters,
    th: tuple[float, float, float],
) -> tuple[float, float]:
    return joint_acceleration_from_trig(
        math.sin(q1),
        math.cos(q1),
        math.sin(q1 + q2),
        math.cos(q1 + q2),
        math.sin(q2),
        math.cos(q2),
        w1,
        w2,
        tau1,
        tau2,
        f1,
        f2,
        p,
        th,
    )


def joint_acceleration_from_trig(
    s1: float,
    c1: float,
    s12: float,
    c12: float,
    s2: float,
    c2: float,
    w1: float,
    w2: float,
    tau1: float,
    tau2: float,
    f1: float,
    f2: float,
    p: ArmParameters,
    th: tuple[float, float, float],
) -> tuple[float, float]:
    """:func:`joint_acceleration_of` from the sines and cosines of q1, q1 + q2 and q2 (shared with the kinematics that need them)."""
    # Jᵀ f with J from _jacobian
    j11, j12, j21, j22 = -p.l1 * s1 - p.l2 * s12, -p.l2 * s12, p.l1 * c1 + p.l2 * c12, p.l2 * c12
    h = th[2] * s2
    # right-hand side τ − Jᵀ f − C q̇ (G = 0)
    b1 = tau1 - (j11 * f1 + j21 * f2) + h * w2 * w1 + h * (w1 + w2) * w2
    b2 = tau2 - (j12 * f1 + j22 * f2) - h * w1 * w1
    m11, m12, m22 = th[0] + 2.0 * th[2] * c2, th[1] + th[2] * c2, th[1]
    det = m11 * m22 - m12 * m12  # M is positive definite: det > 0 for any q
    return (m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det


def kinetic_energy(q: Sequence[float], q_dot: Sequence[float], p: ArmParameters = PAPER_ARM) -> float:
    """½ q̇ᵀ M(q) q̇, in joules."""
    Mq = mat_vec(mass_matrix(q, p), q_dot)
    return 0.5 * (float(q_dot[0]) * Mq[0] + float(q_dot[1]) * Mq[1])


# ---------------------------------------------------------------------------------------------------------------
# Operational-space dynamics (eqs. 5-7)
# ---------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OperationalTerms:
    """M_R, C_R, G_R of eq. (6) and the Jacobian they were built from."""

    M_R: Matrix
    C_R: Matrix
    G_R: Vector
    J: Matrix


def operational_space_terms(
    q: Sequence[float], q_dot: Sequence[float], p: ArmParameters = PAPER_ARM
) -> OperationalTerms:
    """M_R = J⁻ᵀ M J⁻¹, C_R = J⁻ᵀ (C − M J⁻¹ J̇) J⁻¹, G_R = J⁻ᵀ G (eq. 6).

    Raises :class:`SingularConfigurationError` where J is singular.
    """
    check_nonsingular(q, p)
    J = jacobian(q, p)
    J_inv = inverse2(J)
    J_inv_T = transpose(J_inv)
    M = mass_matrix(q, p)
    M_R = mat_mul(mat_mul(J_inv_T, M), J_inv)
    MJJ = mat_mul(mat_mul(M, J_inv), jacobian_dot(q, q_dot, p))
    C = coriolis_matrix(q, q_dot, p)
    C_R = mat_mul(mat_mul(J_inv_T, tuple(tuple(c - m for c, m in zip(rc, rm)) for rc, rm in zip(C, MJJ))), J_inv)
    G_R = mat_vec(J_inv_T, gravity(q, p))
    return OperationalTerms(M_R=M_R, C_R=C_R, G_R=G_R, J=J)


def regressor(
    x_r_ddot: Sequence[float],
    x_r_dot: Sequence[float],
    q: Sequence[float],
    q_dot: Sequence[float],
    p: ArmParameters = PAPER_ARM,
) -> Matrix:
    """The regression matrix Y of Property 3 (eq. 7): Y θ = M_R ẍ_r + C_R ẋ_r + G_R, θ from :meth:`ArmParameters.theta`.

    The paper writes Y(ẍ_r, ẋ_r, ẋ, x); the arm's (q, q̇) carry the same information as (x, ẋ) on one elbow branch
    and avoid an inverse-kinematics solve per step. Only the kinematic lengths l1, l2 of ``p`` enter Y: the
    parameters θ it multiplies may be unknown (the adaptive law of eqs. 17-18 estimates them).

    Derivation: with q̇_r = J⁻¹ ẋ_r and a_r = J⁻¹(ẍ_r − J̇ q̇_r), M_R ẍ_r + C_R ẋ_r = J⁻ᵀ (M a_r + C q̇_r), and the
    joint-space bracket is linear in θ (the standard two-link regressor).
    """
    check_nonsingular(q, p)
    J_inv = inverse2(jacobian(q, p))
    q_r_dot = mat_vec(J_inv, x_r_dot)
    J_dot_q_r = mat_vec(jacobian_dot(q, q_dot, p), q_r_dot)
    a_r = mat_vec(J_inv, (float(x_r_ddot[0]) - J_dot_q_r[0], float(x_r_ddot[1]) - J_dot_q_r[1]))
    s2, c2 = math.sin(float(q[1])), math.cos(float(q[1]))
    qd1, qd2 = float(q_dot[0]), float(q_dot[1])
    Y_joint = (
        (a_r[0], a_r[1], c2 * (2.0 * a_r[0] + a_r[1]) - s2 * (qd2 * q_r_dot[0] + (qd1 + qd2) * q_r_dot[1])),
        (0.0, a_r[0] + a_r[1], c2 * a_r[0] + s2 * qd1 * q_r_dot[0]),
    )
    return mat_mul(transpose(J_inv), Y_joint)
