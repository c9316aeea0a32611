"""The interaction controller of Section 4: impedance model, computed torque, adaptive law, reference filter.

- :class:`ImpedanceModel`: eq. (13), M_d(ẍ_d − ẍ_0) + C_d(ẋ_d − ẋ_0) + G_d(x_d − x_0) = −f, gives x_d in training.
- :func:`computed_torque`: eqs. (14)-(15), u = M_R ẍ_r + C_R ẋ_r + G_R + K r + f, τ = Jᵀ u.
- :class:`AdaptiveController`: eqs. (17)-(18), u = Y θ̂ + K r + f with θ̂̇ = Γ Yᵀ r.
- :class:`ReferenceFilter`: a critically damped second-order filter that turns a reference given sample by sample
  (the estimate x̂_Hd) into x_d, ẋ_d, ẍ_d, which eq. (14) needs and the network does not give.

The continuous-time parts (impedance model, filter) are linear; they are advanced over a step by their exact
zero-order-hold discretisation, so the result does not depend on an integrator's accuracy. The gains are isotropic:
M_d, C_d, G_d and K act as scalar multiples of the identity (the FMUs' parameters), Γ as a scalar or a diagonal.
Plain floats throughout (:mod:`components.linalg`): the FMUs run this code with the standard library only.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from .arm import PAPER_ARM, ArmParameters, OperationalTerms, check_nonsingular, jacobian, regressor
from .linalg import Vector, expm, mat_vec, transpose


def _finite(value: float, name: str) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


class _SecondOrder:
    """n identical decoupled systems p̈ = −a p − b ṗ + w, advanced per component by the exact zero-order hold.

    Over a step h with w held: (p, ṗ)⁺ = Φ (p, ṗ) + Γ w, with Φ (2×2) and Γ (2×1) from one 3×3 matrix exponential,
    cached per step size.
    """

    def __init__(self, a: float, b: float, p0: Sequence[float], v0: Sequence[float] | None = None) -> None:
        self._a, self._b = float(a), float(b)
        self._discretisations: dict[float, tuple[float, float, float, float, float, float]] = {}
        self.position = [float(v) for v in p0]
        self.velocity = [0.0] * len(self.position) if v0 is None else [float(v) for v in v0]

    def _discretisation(self, h: float) -> tuple[float, float, float, float, float, float]:
        zoh = self._discretisations.get(h)
        if zoh is None:
            if not (h > 0.0 and math.isfinite(h)):
                raise ValueError(f"step must be a positive number, got {h!r}")
            E = expm(((0.0, h, 0.0), (-self._a * h, -self._b * h, h), (0.0, 0.0, 0.0)))
            zoh = self._discretisations[h] = (E[0][0], E[0][1], E[1][0], E[1][1], E[0][2], E[1][2])
        return zoh

    def _advance(self, h: float, w: Sequence[float]) -> None:
        if h == 0.0:
            return
        p00, p01, p10, p11, g0, g1 = self._discretisation(h)
        p, v = self.position, self.velocity
        for i, wi in enumerate(w):
            p[i], v[i] = p00 * p[i] + p01 * v[i] + g0 * wi, p10 * p[i] + p11 * v[i] + g1 * wi


class ImpedanceModel(_SecondOrder):
    """The target impedance of eq. (13); its state is the virtual desired trajectory (x_d, ẋ_d).

    Sign: f is the force of eq. (8), and eq. (13) has −f, so a human pulling (f < 0 along the axis when x_Hd > x)
    drives x_d toward the human. Section 5.2 writes "= f"; that is read as a sign slip (design notes §1).
    """

    def __init__(
        self, M_d: float, C_d: float, G_d: float, x_d0: Sequence[float], x_d0_dot: Sequence[float] | None = None
    ) -> None:
        self.M_d, self.C_d, self.G_d = _finite(M_d, "M_d"), _finite(C_d, "C_d"), _finite(G_d, "G_d")
        if self.M_d == 0.0:
            raise ValueError("M_d must be invertible: eq. (13) is solved for ẍ_d")
        super().__init__(self.G_d / self.M_d, self.C_d / self.M_d, x_d0, x_d0_dot)

    def _forcing(
        self,
        f: Sequence[float],
        x_0: Sequence[float],
        x_0_dot: Sequence[float] | None,
        x_0_ddot: Sequence[float] | None,
    ) -> list[float]:
        # ẍ_d = −M⁻¹C ẋ_d − M⁻¹G x_d + w with w = M⁻¹(M ẍ_0 + C ẋ_0 + G x_0 − f)
        n = len(self.position)
        v0 = (0.0,) * n if x_0_dot is None else x_0_dot
        a0 = (0.0,) * n if x_0_ddot is None else x_0_ddot
        M, C, G = self.M_d, self.C_d, self.G_d
        return [(M * a0[i] + C * v0[i] + G * x_0[i] - f[i]) / M for i in range(n)]

    def acceleration(
        self,
        f: Sequence[float],
        x_0: Sequence[float],
        x_0_dot: Sequence[float] | None = None,
        x_0_ddot: Sequence[float] | None = None,
    ) -> list[float]:
        """ẍ_d of eq. (13) at the current state for the force f and rest trajectory x_0."""
        w = self._forcing(f, x_0, x_0_dot, x_0_ddot)
        return [wi - self._b * v - self._a * p for wi, p, v in zip(w, self.position, self.velocity)]

    def advance(
        self,
        h: float,
        f: Sequence[float],
        x_0: Sequence[float],
        x_0_dot: Sequence[float] | None = None,
        x_0_ddot: Sequence[float] | None = None,
    ) -> None:
        """Advance (x_d, ẋ_d) by h seconds with f and the rest trajectory held (exact for a held input)."""
        self._advance(h, self._forcing(f, x_0, x_0_dot, x_0_ddot))


class ReferenceFilter(_SecondOrder):
    """A critically damped (by default) second-order filter: ẍ_f = ω²(r − x_f) − 2ζω ẋ_f, per component, with the
    reference's speed and acceleration limited.

    It gives x_d, ẋ_d, ẍ_d from a reference r that arrives sample by sample. Its phase lag at frequency w is about
    2ζ w/ω rad (0.76° at 2 rad/s for ω = 300 rad/s): the price of smooth derivatives.

    ``max_speed`` and ``max_acceleration`` bound |ẋ_d| and |ẍ_d| (Euclidean norms, so the limits do not depend on
    the axes): whatever the estimate does, the arm is never asked to move faster than a person guiding it would.
    While neither binds, the step is the exact zero-order hold of the linear filter; a step where one binds holds
    the limited acceleration instead, and moves relative to the reference (its motion from sample to sample) no
    faster than it can still stop at it: clamped alone, a saturated filter overshoots and rings.
    """

    def __init__(
        self,
        omega: float,
        x0: Sequence[float],
        zeta: float = 1.0,
        max_speed: float = math.inf,
        max_acceleration: float = math.inf,
    ) -> None:
        if not (omega > 0.0 and math.isfinite(omega)):
            raise ValueError(f"reference filter omega must be positive, got {omega!r}")
        if not (zeta > 0.0 and math.isfinite(zeta)):
            raise ValueError(f"reference filter zeta must be positive, got {zeta!r}")
        for name, value in (("max_speed", max_speed), ("max_acceleration", max_acceleration)):
            if not value > 0.0:  # also refuses NaN; math.inf means no limit
                raise ValueError(f"reference filter {name} must be positive, got {value!r}")
        self.omega, self.zeta = float(omega), float(zeta)
        self.max_speed, self.max_acceleration = float(max_speed), float(max_acceleration)
        self.limited = False  # whether the last step (or acceleration) was limited
        self._last_step: tuple | None = None  # (key, result) of the last _step: the controller asks twice per step
        self.reference_before: list[float] | None = None  # r of the last step advanced: how fast r moves
        super().__init__(self.omega**2, 2.0 * self.zeta * self.omega, x0)

    def acceleration(self, r: Sequence[float]) -> list[float]:
        """ẍ_f at the current state for the reference r (limited to ``max_acceleration``)."""
        a = [self._a * (ri - p) - self._b * v for ri, p, v in zip(r, self.position, self.velocity)]
        self.limited = False
        return self._limit(a, self.max_acceleration)

    def step_acceleration(self, r: Sequence[float], h: float) -> list[float]:
        """The constant acceleration that takes ẋ_f to its value at t + h with r held: (ẋ_f(t + h) − ẋ_f(t)) / h.

        A sampled controller holds its feedforward over the step. The instantaneous ẍ_f peaks right after each new
        sample of r (by ω²·Δr) and decays within the step; holding that peak makes the arm run ahead of x_d (2.7° of
        lead at 2 rad/s with ω = 300 rad/s and h = 1 ms). The step average is what the filter really does.
        """
        return self._step(r, h)[2]

    def advance(self, h: float, r: Sequence[float]) -> None:
        """Advance the filter by h seconds with r held."""
        if h == 0.0:
            return
        position, velocity, _ = self._step(r, h)
        self.position, self.velocity = list(position), list(velocity)  # the cached step's lists stay as they were
        self.reference_before = [float(ri) for ri in r]

    def _step(self, r: Sequence[float], h: float) -> tuple[list[float], list[float], list[float]]:
        """Position, velocity and held acceleration of the step from t to t + h with r held, limits applied."""
        before = None if self.reference_before is None else tuple(self.reference_before)
        key = (tuple(r), h, tuple(self.position), tuple(self.velocity), before)
        if self._last_step is not None and self._last_step[0] == key:
            self.limited = self._last_step[2]
            return self._last_step[1]
        result = self._compute_step(r, h)
        self._last_step = (key, result, self.limited)
        return result

    def _compute_step(self, r: Sequence[float], h: float) -> tuple[list[float], list[float], list[float]]:
        p00, p01, p10, p11, g0, g1 = self._discretisation(h)
        a_r = self._a
        p_new, v_new, a = [], [], []
        for pi, vi, ri in zip(self.position, self.velocity, r):  # one loop, not five comprehensions: per step
            w = a_r * ri
            vn = p10 * pi + p11 * vi + g1 * w
            p_new.append(p00 * pi + p01 * vi + g0 * w)
            v_new.append(vn)
            a.append((vn - vi) / h)
        p, v = self.position, self.velocity
        self.limited = False
        if _norm(a) <= self.max_acceleration and _norm(v_new) <= self.max_speed:
            return p_new, v_new, a
        # Relative to the reference's own motion, never faster than can still stop at it within the acceleration
        # limit: a filter whose acceleration is only clamped overshoots (a 50 mm step at 1 m/s and 20 m/s²: 21 mm,
        # ringing for 0.4 s; tests). The reference's motion is its change over the last sample, believed only while
        # slower than the filter itself: a reference that jumps faster (noise, chatter) is not braked for, as before.
        # The acceleration limit is applied last, so it holds whatever the direction.
        moving = None if self.reference_before is None else [(ri - bi) / h for ri, bi in zip(r, self.reference_before)]
        if moving is not None and _norm(moving) <= _norm(v):
            brake = math.sqrt(2.0 * self.max_acceleration * _norm([ri - pi for ri, pi in zip(r, p)]))
            v_new = [m + c for m, c in zip(moving, self._limit([vn - m for vn, m in zip(v_new, moving)], brake))]
        a = self._limit([(vn - vi) / h for vn, vi in zip(v_new, v)], self.max_acceleration)
        v_new = self._limit([vi + h * ai for vi, ai in zip(v, a)], self.max_speed)
        self.limited = True
        a = [(vn - vi) / h for vn, vi in zip(v_new, v)]
        p_new = [pi + 0.5 * h * (vi + vn) for pi, vi, vn in zip(p, v, v_new)]
        return p_new, v_new, a

    def _limit(self, vector: list[float], bound: float) -> list[float]:
        norm = _norm(vector)
        if norm <= bound:
            return vector
        self.limited = True
        return [c * (bound / norm) for c in vector]


def _norm(vector: Sequence[float]) -> float:
    return math.hypot(*vector)


class ControlOutput(NamedTuple):
    """One evaluation of the tracking law: the command and the signals of eq. (15) (a named tuple: made every step,
    at a third of a frozen dataclass's cost)."""

    u: Vector  # operational-space force command of eq. (14) / (17)
    tau: Vector  # joint torques τ = Jᵀ u (eq. 6)
    e: Vector  # tracking error e = x_d − x
    r: Vector  # filtered error r = ė + γ e
    x_r_dot: Vector  # ẋ_r = ẋ_d + γ e
    x_r_ddot: Vector  # ẍ_r = ẍ_d + γ ė


def reference_signals(
    x: Sequence[float],
    x_dot: Sequence[float],
    x_d: Sequence[float],
    x_d_dot: Sequence[float],
    x_d_ddot: Sequence[float],
    gamma: float,
) -> tuple[Vector, Vector, Vector, Vector]:
    """e, r, ẋ_r, ẍ_r of eq. (15)."""
    e = tuple(float(a) - float(b) for a, b in zip(x_d, x))
    e_dot = tuple(float(a) - float(b) for a, b in zip(x_d_dot, x_dot))
    r = tuple(ed + gamma * ei for ed, ei in zip(e_dot, e))
    x_r_dot = tuple(float(v) + gamma * ei for v, ei in zip(x_d_dot, e))
    x_r_ddot = tuple(float(a) + gamma * ed for a, ed in zip(x_d_ddot, e_dot))
    return e, r, x_r_dot, x_r_ddot


def computed_torque(
    terms: OperationalTerms,
    x: Sequence[float],
    x_dot: Sequence[float],
    x_d: Sequence[float],
    x_d_dot: Sequence[float],
    x_d_ddot: Sequence[float],
    f: Sequence[float],
    K: float,
    gamma: float,
) -> ControlOutput:
    """The computed-torque law of eqs. (14)-(15) in its matrix form, with the arm's model terms (from
    :func:`components.arm.operational_space_terms`).

    The closed loop is M_R ṙ + (C_R + K) r = 0 (eq. 16), so r, e and ė go to zero.
    """
    e, r, x_r_dot, x_r_ddot = reference_signals(x, x_dot, x_d, x_d_dot, x_d_ddot, gamma)
    inertial, coriolis = mat_vec(terms.M_R, x_r_ddot), mat_vec(terms.C_R, x_r_dot)
    u = tuple(m + c + g + K * ri + float(fi) for m, c, g, ri, fi in zip(inertial, coriolis, terms.G_R, r, f))
    return ControlOutput(u=u, tau=mat_vec(transpose(terms.J), u), e=e, r=r, x_r_dot=x_r_dot, x_r_ddot=x_r_ddot)


class AdaptiveController:
    """The adaptive law of eqs. (17)-(18): the arm's inertial parameters θ are estimated online.

    Only the link lengths of ``kinematics`` are used (in J and Y); masses and inertias come from θ̂. K is K·I; Γ is
    Γ·I for a scalar, or the diagonal matrix of a sequence of three.
    """

    def __init__(
        self,
        theta_hat0: Sequence[float],
        Gamma: float | Sequence[float],
        K: float,
        gamma: float,
        kinematics: ArmParameters = PAPER_ARM,
    ) -> None:
        self.theta_hat = [float(v) for v in theta_hat0]
        n = len(self.theta_hat)
        diagonal = [Gamma] * n if isinstance(Gamma, (int, float)) else list(Gamma)
        if len(diagonal) != n or not all(math.isfinite(float(g)) for g in diagonal):
            raise ValueError(f"Gamma must be a finite scalar or {n} finite numbers (its diagonal), got {Gamma!r}")
        self.Gamma = [float(g) for g in diagonal]
        if not isinstance(K, (int, float)) or not math.isfinite(K):
            raise ValueError(f"K must be a finite scalar (K·I), got {K!r}")
        self.K = float(K)
        if not (gamma > 0.0 and math.isfinite(gamma)):
            raise ValueError(f"gamma must be positive, got {gamma!r}")
        self.gamma = float(gamma)
        self.kinematics = kinematics
        self._Y: tuple | None = None
        self._r: Vector | None = None

    def control(
        self,
        q: Sequence[float],
        q_dot: Sequence[float],
        x: Sequence[float],
        x_dot: Sequence[float],
        x_d: Sequence[float],
        x_d_dot: Sequence[float],
        x_d_ddot: Sequence[float],
        f: Sequence[float],
    ) -> ControlOutput:
        """u = Y(ẍ_r, ẋ_r, ẋ, x) θ̂ + K r + f (eq. 17); remembers Y and r for the next :meth:`advance`."""
        e, r, x_r_dot, x_r_ddot = reference_signals(x, x_dot, x_d, x_d_dot, x_d_ddot, self.gamma)
        Y = regressor(x_r_ddot, x_r_dot, q, q_dot, self.kinematics)
        Y_theta = mat_vec(Y, self.theta_hat)
        u = tuple(yt + self.K * ri + float(fi) for yt, ri, fi in zip(Y_theta, r, f))
        self._Y, self._r = Y, r
        tau = mat_vec(transpose(jacobian(q, self.kinematics)), u)
        return ControlOutput(u=u, tau=tau, e=e, r=r, x_r_dot=x_r_dot, x_r_ddot=x_r_ddot)

    def advance(self, h: float) -> None:
        """θ̂ += h Γ Yᵀ r (eq. 18), exact while Y and r are held over the step."""
        if self._Y is None or self._r is None:
            return
        Y_T_r = mat_vec(transpose(self._Y), self._r)
        self.theta_hat = [t + h * g * y for t, g, y in zip(self.theta_hat, self.Gamma, Y_T_r)]


def model_based_control(
    q: Sequence[float],
    q_dot: Sequence[float],
    x: Sequence[float],
    x_dot: Sequence[float],
    x_d: Sequence[float],
    x_d_dot: Sequence[float],
    x_d_ddot: Sequence[float],
    f: Sequence[float],
    K: float,
    gamma: float,
    model: ArmParameters = PAPER_ARM,
) -> ControlOutput:
    """Eqs. (14)-(15) with the operational-space terms of ``model`` evaluated at (q, q̇), written out in joint space.

    With q̇_r = J⁻¹ẋ_r and a_r = J⁻¹(ẍ_r − J̇q̇_r), eq. (14) is τ = Jᵀu = M a_r + C q̇_r + G + Jᵀ(K r + f) (the
    derivation of :func:`components.arm.regressor`): no 2×2 matrix products, and it equals :func:`computed_torque` to
    rounding (the FMU's per-step call).
    """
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
    th1, th2, th3 = model.theta()
    c2, s2 = math.cos(q2), math.sin(q2)
    m11, m12, m22 = th1 + 2.0 * th3 * c2, th2 + th3 * c2, th2
    h = th3 * s2
    p1 = m11 * a1 + m12 * a2 - h * w2 * qr1 - h * w12 * qr2  # M a_r + C q̇_r (G = 0)
    p2 = m12 * a1 + m22 * a2 + h * w1 * qr1
    v1, v2 = k * r1 + float(f[0]), k * r2 + float(f[1])  # K r + f
    tau = (p1 + j11 * v1 + j21 * v2, p2 + j12 * v1 + j22 * v2)
    u = ((j22 * p1 - j21 * p2) / det + v1, (-j12 * p1 + j11 * p2) / det + v2)  # J⁻ᵀ(M a_r + C q̇_r) + K r + f
    return ControlOutput(u=u, tau=tau, e=(e1, e2), r=(r1, r2), x_r_dot=(vr1, vr2), x_r_ddot=(ar1, ar2))
