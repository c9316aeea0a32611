"""The interaction controller of Section 4: impedance model, computed torque, adaptive law, reference filter.

- :class:`ImpedanceModel`: eq. (13), M_d(ẍ_d − ẍ_0) + C_d(ẋ_d − ẋ_0) + G_d(x_d − x_0) = −f, gives x_d in training.
- :func:`computed_torque`: eqs. (14)-(15), u = M_R ẍ_r + C_R ẋ_r + G_R + K r + f, τ = Jᵀ u.
- :class:`AdaptiveController`: eqs. (17)-(18), u = Y θ̂ + K r + f with θ̂̇ = Γ Yᵀ r.
- :class:`ReferenceFilter`: a critically damped second-order filter that turns a reference given sample by sample
  (the estimate x̂_Hd) into x_d, ẋ_d, ẍ_d, which eq. (14) needs and the network does not give.

The continuous-time parts (impedance model, filter) are linear; they are advanced over a step by their exact
zero-order-hold discretisation, so the result does not depend on an integrator's accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .arm import (
    PAPER_ARM,
    ArmParameters,
    OperationalTerms,
    check_nonsingular,
    jacobian,
    operational_space_terms,
    regressor,
)
from .axis import InteractionAxis


def as_matrix(value: float | np.ndarray, n: int = 2, name: str = "matrix") -> np.ndarray:
    """A scalar as value·I, or an (n, n) array checked for shape and finiteness."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = float(arr) * np.eye(n)
    if arr.shape != (n, n) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite scalar or a {n}×{n} matrix, got {value!r}")
    return arr


def axis_matrix(axis: InteractionAxis, along: float, across: float) -> np.ndarray:
    """The 2×2 matrix with eigenvalue ``along`` on the axis direction and ``across`` on its normal."""
    d = np.array(axis.direction)
    n = np.array(axis.normal)
    return along * np.outer(d, d) + across * np.outer(n, n)


class _ZeroOrderHold:
    """ẏ = A y + B w with w held over a step of length h: y⁺ = Φ y + Γ w, Φ and Γ from one matrix exponential."""

    def __init__(self, A: np.ndarray, B: np.ndarray, h: float) -> None:
        n, m = B.shape
        block = np.zeros((n + m, n + m))
        block[:n, :n] = A
        block[:n, n:] = B
        E = scipy.linalg.expm(block * h)
        self.step = h
        self.Phi = E[:n, :n]
        self.Gamma = E[:n, n:]

    def __call__(self, y: np.ndarray, w: np.ndarray) -> np.ndarray:
        return self.Phi @ y + self.Gamma @ w


class _LinearSecondOrder:
    """Shared state handling of the two linear second-order systems: position p, velocity v, cached discretisations."""

    def __init__(self, A: np.ndarray, B: np.ndarray, p0: np.ndarray, v0: np.ndarray) -> None:
        self._A, self._B = A, B
        self._discretisations: dict[float, _ZeroOrderHold] = {}
        self.position = np.array(p0, dtype=float)
        self.velocity = np.array(v0, dtype=float)

    def _discretisation(self, h: float) -> _ZeroOrderHold:
        if not (h > 0.0 and math.isfinite(h)):
            raise ValueError(f"step must be a positive number, got {h!r}")
        zoh = self._discretisations.get(h)
        if zoh is None:
            zoh = self._discretisations[h] = _ZeroOrderHold(self._A, self._B, h)
        return zoh

    def _advance(self, h: float, w: np.ndarray) -> None:
        if h == 0.0:
            return
        y = self._discretisation(h)(np.concatenate([self.position, self.velocity]), w)
        n = self.position.shape[0]
        self.position, self.velocity = y[:n], y[n:]


class ImpedanceModel(_LinearSecondOrder):
    """The target impedance of eq. (13); its state is the virtual desired trajectory (x_d, ẋ_d).

    Sign: f is the force of eq. (8), and eq. (13) has −f, so a human pulling (f < 0 along the axis when x_Hd > x)
    drives x_d toward the human. Section 5.2 writes "= f"; that is read as a sign slip (design notes §1).
    """

    def __init__(
        self,
        M_d: float | np.ndarray,
        C_d: float | np.ndarray,
        G_d: float | np.ndarray,
        x_d0: np.ndarray,
        x_d0_dot: np.ndarray | None = None,
    ) -> None:
        n = len(x_d0)
        self.M_d = as_matrix(M_d, n, "M_d")
        self.C_d = as_matrix(C_d, n, "C_d")
        self.G_d = as_matrix(G_d, n, "G_d")
        try:
            M_inv = np.linalg.inv(self.M_d)
        except np.linalg.LinAlgError:
            raise ValueError("M_d must be invertible: eq. (13) is solved for ẍ_d") from None
        self._M_inv = M_inv
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-M_inv @ self.G_d, -M_inv @ self.C_d]])
        B = np.vstack([np.zeros((n, n)), np.eye(n)])
        super().__init__(A, B, x_d0, np.zeros(n) if x_d0_dot is None else x_d0_dot)

    def _forcing(self, f: np.ndarray, x_0: np.ndarray, x_0_dot: np.ndarray, x_0_ddot: np.ndarray) -> np.ndarray:
        # ẍ_d = −M⁻¹C ẋ_d − M⁻¹G x_d + w with w = M⁻¹(M ẍ_0 + C ẋ_0 + G x_0 − f)
        return self._M_inv @ (self.M_d @ x_0_ddot + self.C_d @ x_0_dot + self.G_d @ x_0 - np.asarray(f, float))

    def acceleration(
        self, f: np.ndarray, x_0: np.ndarray, x_0_dot: np.ndarray | None = None, x_0_ddot: np.ndarray | None = None
    ) -> np.ndarray:
        """ẍ_d of eq. (13) at the current state for the force f and rest trajectory x_0."""
        zero = np.zeros_like(self.position)
        w = self._forcing(f, x_0, zero if x_0_dot is None else x_0_dot, zero if x_0_ddot is None else x_0_ddot)
        return w - self._M_inv @ (self.C_d @ self.velocity + self.G_d @ self.position)

    def advance(
        self, h: float, f: np.ndarray, x_0: np.ndarray,
        x_0_dot: np.ndarray | None = None, x_0_ddot: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        """Advance (x_d, ẋ_d) by h seconds with f and the rest trajectory held (exact for a held input)."""
        zero = np.zeros_like(self.position)
        self._advance(h, self._forcing(f, x_0, zero if x_0_dot is None else x_0_dot,
                                       zero if x_0_ddot is None else x_0_ddot))  # fmt: skip


class ReferenceFilter(_LinearSecondOrder):
    """A critically damped (by default) second-order filter: ẍ_f = ω²(r − x_f) − 2ζω ẋ_f, per component.

    It gives x_d, ẋ_d, ẍ_d from a reference r that arrives sample by sample. Its phase lag at frequency w is about
    2ζ w/ω rad (0.76° at 2 rad/s for ω = 300 rad/s): the price of smooth derivatives.
    """

    def __init__(self, omega: float, x0: np.ndarray, zeta: float = 1.0) -> None:
        if not (omega > 0.0 and math.isfinite(omega)):
            raise ValueError(f"reference filter omega must be positive, got {omega!r}")
        if not (zeta > 0.0 and math.isfinite(zeta)):
            raise ValueError(f"reference filter zeta must be positive, got {zeta!r}")
        n = len(x0)
        self.omega, self.zeta = float(omega), float(zeta)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-omega**2 * np.eye(n), -2.0 * zeta * omega * np.eye(n)]])
        B = np.vstack([np.zeros((n, n)), omega**2 * np.eye(n)])
        super().__init__(A, B, x0, np.zeros(n))

    def acceleration(self, r: np.ndarray) -> np.ndarray:
        """ẍ_f at the current state for the reference r."""
        return self.omega**2 * (np.asarray(r, float) - self.position) - 2.0 * self.zeta * self.omega * self.velocity

    def step_acceleration(self, r: np.ndarray, h: float) -> np.ndarray:
        """The constant acceleration that takes ẋ_f to its value at t + h with r held: (ẋ_f(t + h) − ẋ_f(t)) / h.

        A sampled controller holds its feedforward over the step. The instantaneous ẍ_f peaks right after each new
        sample of r (by ω²·Δr) and decays within the step; holding that peak makes the arm run ahead of x_d (2.7° of
        lead at 2 rad/s with ω = 300 rad/s and h = 1 ms). The step average is what the filter really does.
        """
        zoh = self._discretisation(h)
        n = self.position.shape[0]
        y = zoh(np.concatenate([self.position, self.velocity]), np.asarray(r, dtype=float))
        return (y[n:] - self.velocity) / h

    def advance(self, h: float, r: np.ndarray) -> None:
        """Advance the filter by h seconds with r held."""
        self._advance(h, np.asarray(r, dtype=float))


@dataclass(frozen=True)
class ControlOutput:
    """One evaluation of the tracking law: the command and the signals of eq. (15)."""

    u: np.ndarray  # operational-space force command of eq. (14) / (17)
    tau: np.ndarray  # joint torques τ = Jᵀ u (eq. 6)
    e: np.ndarray  # tracking error e = x_d − x
    r: np.ndarray  # filtered error r = ė + γ e
    x_r_dot: np.ndarray  # ẋ_r = ẋ_d + γ e
    x_r_ddot: np.ndarray  # ẍ_r = ẍ_d + γ ė


def reference_signals(
    x: np.ndarray, x_dot: np.ndarray, x_d: np.ndarray, x_d_dot: np.ndarray, x_d_ddot: np.ndarray, gamma: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """e, r, ẋ_r, ẍ_r of eq. (15)."""
    e = np.asarray(x_d, float) - np.asarray(x, float)
    e_dot = np.asarray(x_d_dot, float) - np.asarray(x_dot, float)
    return e, e_dot + gamma * e, np.asarray(x_d_dot, float) + gamma * e, np.asarray(x_d_ddot, float) + gamma * e_dot


def computed_torque(
    terms: OperationalTerms,
    x: np.ndarray, x_dot: np.ndarray,
    x_d: np.ndarray, x_d_dot: np.ndarray, x_d_ddot: np.ndarray,
    f: np.ndarray, K: float | np.ndarray, gamma: float,
) -> ControlOutput:  # fmt: skip
    """The computed-torque law of eqs. (14)-(15) with the arm's model terms (from :func:`operational_space_terms`).

    The closed loop is M_R ṙ + (C_R + K) r = 0 (eq. 16), so r, e and ė go to zero.
    """
    e, r, x_r_dot, x_r_ddot = reference_signals(x, x_dot, x_d, x_d_dot, x_d_ddot, gamma)
    u = terms.M_R @ x_r_ddot + terms.C_R @ x_r_dot + terms.G_R + as_matrix(K, len(e), "K") @ r + np.asarray(f, float)
    return ControlOutput(u=u, tau=terms.J.T @ u, e=e, r=r, x_r_dot=x_r_dot, x_r_ddot=x_r_ddot)


class AdaptiveController:
    """The adaptive law of eqs. (17)-(18): the arm's inertial parameters θ are estimated online.

    Only the link lengths of ``kinematics`` are used (in J and Y); masses and inertias come from θ̂.
    """

    def __init__(
        self,
        theta_hat0: np.ndarray,
        Gamma: float | np.ndarray,
        K: float | np.ndarray,
        gamma: float,
        kinematics: ArmParameters = PAPER_ARM,
    ) -> None:
        self.theta_hat = np.array(theta_hat0, dtype=float)
        self.Gamma = as_matrix(Gamma, len(self.theta_hat), "Gamma")
        self.K = as_matrix(K, 2, "K")
        if not (gamma > 0.0 and math.isfinite(gamma)):
            raise ValueError(f"gamma must be positive, got {gamma!r}")
        self.gamma = float(gamma)
        self.kinematics = kinematics
        self._Y: np.ndarray | None = None
        self._r: np.ndarray | None = None

    def control(
        self, q: np.ndarray, q_dot: np.ndarray, x: np.ndarray, x_dot: np.ndarray,
        x_d: np.ndarray, x_d_dot: np.ndarray, x_d_ddot: np.ndarray, f: np.ndarray,
    ) -> ControlOutput:  # fmt: skip
        """u = Y(ẍ_r, ẋ_r, ẋ, x) θ̂ + K r + f (eq. 17); remembers Y and r for the next :meth:`advance`."""
        e, r, x_r_dot, x_r_ddot = reference_signals(x, x_dot, x_d, x_d_dot, x_d_ddot, self.gamma)
        Y = regressor(x_r_ddot, x_r_dot, q, q_dot, self.kinematics)
        u = Y @ self.theta_hat + self.K @ r + np.asarray(f, float)
        self._Y, self._r = Y, r
        return ControlOutput(u=u, tau=jacobian(q, self.kinematics).T @ u, e=e, r=r, x_r_dot=x_r_dot, x_r_ddot=x_r_ddot)

    def advance(self, h: float) -> None:
        """θ̂ += h Γ Yᵀ r (eq. 18), exact while Y and r are held over the step."""
        if self._Y is None or self._r is None:
            return
        self.theta_hat = self.theta_hat + h * (self.Gamma @ (self._Y.T @ self._r))


def model_based_control(
    q: np.ndarray, q_dot: np.ndarray, x: np.ndarray, x_dot: np.ndarray,
    x_d: np.ndarray, x_d_dot: np.ndarray, x_d_ddot: np.ndarray, f: np.ndarray,
    K: float | np.ndarray, gamma: float, model: ArmParameters = PAPER_ARM,
) -> ControlOutput:  # fmt: skip
    """Eqs. (14)-(15) with the operational-space terms of ``model`` evaluated at (q, q̇).

    For a scalar K (K·I) this takes a plain-float path for the 2×2 algebra, ten times faster than the matrices:
    with q̇_r = J⁻¹ẋ_r and a_r = J⁻¹(ẍ_r − J̇q̇_r), eq. (14) is τ = Jᵀu = M a_r + C q̇_r + G + Jᵀ(K r + f)
    (the derivation of :func:`components.arm.regressor`); it equals :func:`computed_torque` to rounding.
    """
    if np.ndim(K) != 0:
        return computed_torque(operational_space_terms(q, q_dot, model), x, x_dot, x_d, x_d_dot, x_d_ddot, f, K,
                               gamma)  # fmt: skip
    check_nonsingular(q, model)
    k, g = float(K), float(gamma)
    q1, q2, w1, w2 = float(q[0]), float(q[1]), float(q_dot[0]), float(q_dot[1])
    e1, e2 = float(x_d[0]) - float(x[0]), float(x_d[1]) - float(x[1])
    ed1, ed2 = float(x_d_dot[0]) - float(x_dot[0]), float(x_d_dot[1]) - float(x_dot[1])
    r1, r2 = ed1 + g * e1, ed2 + g * e2  # eq. (15)
    vr1, vr2 = float(x_d_dot[0]) + g * e1, float(x_d_dot[1]) + g * e2  # ẋ_r
    ar1, ar2 = float(x_d_ddot[0]) + g * ed1, float(x_d_ddot[1]) + g * ed2  # ẍ_r
    s1, c1, s12, c12 = math.sin(q1), math.cos(q1), math.sin(q1 + q2), math.cos(q1 + q2)
    l1, l2 = model.l1, model.l2
    j11, j12, j21, j22 = -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12
    det = j11 * j22 - j12 * j21
    w12 = w1 + w2
    jd11, jd12 = -l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12
    jd21, jd22 = -l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12
    qr1, qr2 = (j22 * vr1 - j12 * vr2) / det, (-j21 * vr1 + j11 * vr2) / det  # q̇_r = J⁻¹ ẋ_r
    b1, b2 = ar1 - (jd11 * qr1 + jd12 * qr2), ar2 - (jd21 * qr1 + jd22 * qr2)
    a1, a2 = (j22 * b1 - j12 * b2) / det, (-j21 * b1 + j11 * b2) / det  # a_r
    th1, th2, th3 = model.theta_values()
    c2, s2 = math.cos(q2), math.sin(q2)
    m11, m12, m22 = th1 + 2.0 * th3 * c2, th2 + th3 * c2, th2
    h = th3 * s2
    p1 = m11 * a1 + m12 * a2 - h * w2 * qr1 - h * w12 * qr2  # M a_r + C q̇_r (G = 0)
    p2 = m12 * a1 + m22 * a2 + h * w1 * qr1
    v1, v2 = k * r1 + float(f[0]), k * r2 + float(f[1])  # K r + f
    tau = np.array([p1 + j11 * v1 + j21 * v2, p2 + j12 * v1 + j22 * v2])
    u = np.array([(j22 * p1 - j21 * p2) / det + v1, (-j12 * p1 + j11 * p2) / det + v2])  # J⁻ᵀ(M a_r + C q̇_r) + K r + f
    return ControlOutput(u=u, tau=tau, e=np.array([e1, e2]), r=np.array([r1, r2]), x_r_dot=np.array([vr1, vr2]),
                         x_r_ddot=np.array([ar1, ar2]))  # fmt: skip
