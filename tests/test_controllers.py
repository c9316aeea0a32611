"""Impedance model (eq. 13), computed torque (eqs. 14-16), adaptive law (eqs. 17-18), reference filter."""

import math

import numpy as np
import pytest

from components import arm, arm_motion, human
from components import controllers as ctl
from components.axis import InteractionAxis

Q0 = np.array(arm.PAPER_Q0)
X0 = np.array(arm.forward_kinematics(Q0))
H = 1e-3


def _circle(t, radius=0.03, omega=2.0):
    """A reachable reference: a circle through x0 (position, velocity, acceleration)."""
    c, s = math.cos(omega * t), math.sin(omega * t)
    x = X0 + radius * np.array([c - 1.0, s])
    v = radius * omega * np.array([-s, c])
    a = -radius * omega**2 * np.array([c, s])
    return x, v, a


def test_computed_torque_gives_closed_loop_eq_16():
    """With u from eq. (14) the arm's own dynamics give M_R ṙ + (C_R + K) r = 0 at any state."""
    rng = np.random.default_rng(3)
    K, gamma = 50.0, 20.0
    for _ in range(5):
        q, q_dot = np.array([0.4, 1.0]) + 0.2 * rng.normal(size=2), rng.normal(size=2)
        x_d, x_d_dot, x_d_ddot, f = rng.normal(scale=0.1, size=(4, 2))
        x, x_dot = np.array(arm.forward_kinematics(q)), np.array(arm.end_effector_velocity(q, q_dot))
        terms = arm.operational_space_terms(q, q_dot)
        out = ctl.computed_torque(terms, x, x_dot, x_d, x_d_dot, x_d_ddot, f, K, gamma)
        x_ddot = np.array(arm.end_effector_acceleration(q, q_dot, arm.joint_acceleration(q, q_dot, out.tau, f)))
        r_dot = (x_d_ddot - x_ddot) + gamma * (x_d_dot - x_dot)
        M_R, C_R = np.array(terms.M_R), np.array(terms.C_R)
        np.testing.assert_allclose(M_R @ r_dot + (C_R + K * np.eye(2)) @ np.array(out.r), 0.0, atol=1e-9)


def _track(controller, seconds, reference=_circle, start_offset=(0.01, -0.005)):
    state = arm_motion.ArmState(*arm.inverse_kinematics(X0 + np.array(start_offset)))
    errors, energies = [], []
    for k in range(int(round(seconds / H))):
        t = k * H
        x, x_dot = np.array(arm.forward_kinematics(state.q)), np.array(arm.end_effector_velocity(state.q, state.q_dot))
        x_d, x_d_dot, x_d_ddot = reference(t)
        out = controller(state, x, x_dot, x_d, x_d_dot, x_d_ddot)
        terms = arm.operational_space_terms(state.q, state.q_dot)
        errors.append((np.linalg.norm(out.e), np.linalg.norm(x_d_dot - x_dot)))
        r = np.array(out.r)
        energies.append(0.5 * r @ np.array(terms.M_R) @ r)
        state = arm_motion.integrate(state, out.tau, (0.0, 0.0), H)
    return np.array(errors), np.array(energies)


def test_computed_torque_drives_the_error_to_zero():
    def law(state, x, x_dot, x_d, x_d_dot, x_d_ddot):
        return ctl.model_based_control(state.q, state.q_dot, x, x_dot, x_d, x_d_dot, x_d_ddot, np.zeros(2), 50.0, 20.0)

    errors, V = _track(law, 3.0)
    assert errors[0, 0] > 1e-2
    assert errors[-500:, 0].max() < 1e-6 and errors[-500:, 1].max() < 1e-5
    # V = ½ rᵀ M_R r decreases (V̇ = −rᵀ K r by Property 2) until it meets the floor set by the held torque
    decaying = V > 1e-8 * V[0]
    assert decaying[:100].all()
    assert np.all(np.diff(V)[decaying[:-1]] < 0.0)


def test_adaptive_law_drives_the_error_to_zero_with_unknown_parameters():
    theta = np.array(arm.PAPER_ARM.theta())
    adaptive = ctl.AdaptiveController(0.5 * theta, Gamma=0.5, K=50.0, gamma=20.0)
    thetas = []

    def law(state, x, x_dot, x_d, x_d_dot, x_d_ddot):
        out = adaptive.control(state.q, state.q_dot, x, x_dot, x_d, x_d_dot, x_d_ddot, np.zeros(2))
        adaptive.advance(H)
        thetas.append(adaptive.theta_hat.copy())
        return out

    errors, _ = _track(law, 10.0)
    assert errors[-1000:, 0].max() < 1e-4  # 0.1 mm after 10 s, from a 11 mm start with θ̂ half wrong
    assert errors[-1000:, 0].max() < 1e-2 * errors[:1000, 0].max()
    # the estimate moved, and θ̂ stays bounded
    assert np.linalg.norm(thetas[-1] - 0.5 * theta) > 1e-4
    assert np.all(np.isfinite(thetas[-1]))


def test_adaptive_update_is_eq_18():
    adaptive = ctl.AdaptiveController(np.zeros(3), Gamma=[1.0, 2.0, 3.0], K=10.0, gamma=5.0)  # Γ = diag(1, 2, 3)
    q, q_dot = np.array([0.5, 0.8]), np.array([0.1, -0.2])
    x, x_dot = np.array(arm.forward_kinematics(q)), np.array(arm.end_effector_velocity(q, q_dot))
    x_d, x_d_dot, x_d_ddot = x + 0.01, x_dot + 0.02, np.array([0.1, 0.0])
    out = adaptive.control(q, q_dot, x, x_dot, x_d, x_d_dot, x_d_ddot, np.zeros(2))
    Y = np.array(arm.regressor(out.x_r_ddot, out.x_r_dot, q, q_dot))
    adaptive.advance(0.01)
    r = np.array(out.r)
    np.testing.assert_allclose(adaptive.theta_hat, 0.01 * np.diag([1.0, 2.0, 3.0]) @ Y.T @ r, rtol=1e-12)
    np.testing.assert_allclose(out.u, Y @ np.zeros(3) + 10.0 * r, rtol=1e-12)


def test_impedance_model_is_exact_for_a_held_force():
    """M_d ẍ_d + C_d ẋ_d = −f from rest: ẋ_d(t) = −f/C_d (1 − e^{−C_d t / M_d})."""
    M_d, C_d, f = 0.1, 1.0, np.array([0.2, -0.1])
    model = ctl.ImpedanceModel(M_d, C_d, 0.0, np.zeros(2))
    for _ in range(250):
        model.advance(H, f, np.zeros(2))
    t = 0.25
    tau = M_d / C_d
    np.testing.assert_allclose(model.velocity, -f / C_d * (1 - math.exp(-t / tau)), rtol=1e-10)
    np.testing.assert_allclose(model.position, -f / C_d * (t - tau * (1 - math.exp(-t / tau))), rtol=1e-10)
    np.testing.assert_allclose(model.acceleration(f, np.zeros(2)), -f / M_d * math.exp(-t / tau), rtol=1e-9)


def test_impedance_with_stiffness_settles_at_the_force_balance():
    model = ctl.ImpedanceModel(0.1, 2.0, 50.0, np.zeros(2))
    rest = np.array([0.1, 0.2])
    for _ in range(5000):
        model.advance(H, np.array([1.0, 0.0]), rest)
    np.testing.assert_allclose(model.position, rest - np.array([1.0, 0.0]) / 50.0, atol=1e-9)


def test_human_with_a_constant_offset_pulls_the_arm_toward_it():
    """Signs of eqs. (5), (8), (13): under the training impedance the arm goes where the human wants."""
    axis = InteractionAxis.tangent_at(X0)
    target = 0.02  # 2 cm along the axis
    limb = human.HumanLimb(trajectory=human.Constant(target))
    impedance = ctl.ImpedanceModel(0.1, 1.0, 0.0, X0)
    state = arm_motion.ArmState(*Q0)
    for k in range(10_000):
        x, x_dot = np.array(arm.forward_kinematics(state.q)), np.array(arm.end_effector_velocity(state.q, state.q_dot))
        f = axis.vector(limb.force(k * H, axis.coordinate(x), axis.component(x_dot)))
        out = ctl.model_based_control(
            state.q,
            state.q_dot,
            x,
            x_dot,
            impedance.position,
            impedance.velocity,
            impedance.acceleration(f, X0),
            f,
            50.0,
            20.0,
        )
        state = arm_motion.integrate(state, out.tau, f, H)
        impedance.advance(H, f, X0)
        if k == 100:
            early = axis.coordinate(x)
    x = np.array(arm.forward_kinematics(state.q))
    assert 0.0 < early < target  # moving toward it, not away
    assert axis.coordinate(x) == pytest.approx(target, abs=1e-4)
    # across the axis the arm holds its initial line
    assert abs(np.dot(x - X0, axis.normal)) < 1e-6


def test_reference_filter_tracks_a_sine():
    filt = ctl.ReferenceFilter(omega=300.0, x0=np.zeros(1))
    w = 2.0
    positions = []
    for k in range(5000):
        positions.append(filt.position[0])
        filt.advance(H, np.array([0.05 * math.sin(w * k * H)]))
    t = np.arange(5000) * H
    late = t > 1.0
    # lag ≈ 2ζw/ω = 0.0133 rad of the filter plus w·h = 0.002 rad of holding and sampling each step
    assert np.abs(np.array(positions)[late] - 0.05 * np.sin(w * t[late])).max() < 0.05 * (2 * w / 300.0 + w * H)


def test_reference_filter_derivatives_are_consistent():
    """ẋ_f and ẍ_f are the derivatives of x_f (checked at a step fine enough for finite differences)."""
    h = 1e-5
    filt = ctl.ReferenceFilter(omega=300.0, x0=np.zeros(1))
    positions, velocities, accelerations = [], [], []
    for k in range(3000):
        r = np.array([0.05 * math.sin(2.0 * k * h) + 0.01])
        positions.append(filt.position[0])
        velocities.append(filt.velocity[0])
        accelerations.append(filt.acceleration(r)[0])
        filt.advance(h, r)
    inner = slice(1, -1)
    np.testing.assert_allclose(np.gradient(positions, h)[inner], np.array(velocities)[inner], rtol=1e-3, atol=1e-7)
    # the difference quotient averages two held inputs: it differs from ẍ_f(r_k) by about ω²·Δr/2
    accelerations = np.array(accelerations)
    slack = 300.0**2 * 0.05 * 2.0 * h / 2 * 1.01
    np.testing.assert_allclose(np.gradient(velocities, h)[inner], accelerations[inner], rtol=1e-3, atol=slack)
    assert slack < 1e-4 * np.abs(accelerations).max()


def test_reference_filter_step_is_critically_damped():
    filt = ctl.ReferenceFilter(omega=100.0, x0=np.zeros(1))
    trace = []
    for _ in range(200):
        filt.advance(H, np.array([1.0]))
        trace.append(filt.position[0])
    t = np.arange(1, 201) * H
    np.testing.assert_allclose(trace, 1 - (1 + 100 * t) * np.exp(-100 * t), atol=1e-12)
    assert max(trace) <= 1.0


def test_bad_controller_parameters_are_refused():
    with pytest.raises(ValueError, match="M_d must be invertible"):
        ctl.ImpedanceModel(0.0, 1.0, 0.0, np.zeros(2))
    with pytest.raises(ValueError, match="omega"):
        ctl.ReferenceFilter(omega=-1.0, x0=np.zeros(2))
    with pytest.raises(ValueError, match="K must be"):
        ctl.AdaptiveController(np.zeros(3), 1.0, np.ones((3, 3)), 1.0)
    with pytest.raises(ValueError, match="gamma"):
        ctl.AdaptiveController(np.zeros(3), 1.0, 1.0, 0.0)


def test_step_acceleration_held_over_the_step_reaches_the_filters_velocity():
    filt = ctl.ReferenceFilter(omega=500.0, x0=np.zeros(2))
    for k in range(50):
        r = np.array([0.05 * math.sin(2.0 * k * H), 0.01])
        a = np.array(filt.step_acceleration(r, H))
        v = np.array(filt.velocity)
        filt.advance(H, r)
        np.testing.assert_allclose(v + a * H, filt.velocity, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("feedforward, low, high", [("step", 0.3, 1.0), ("instantaneous", -3.0, -2.0)])
def test_the_arm_lags_its_filtered_reference_only_with_the_step_mean_feedforward(feedforward, low, high):
    """A sampled controller that holds the filter's instantaneous ẍ_f runs ahead of the reference (design bug
    found while reproducing case 1); the step mean keeps the lag the filter's own, 2ζw/ω."""
    axis = InteractionAxis.tangent_at(X0)
    filt = ctl.ReferenceFilter(omega=300.0, x0=X0)
    state = arm_motion.ArmState(*Q0)
    t_rec, s_rec, ref_rec = [], [], []
    for k in range(8000):
        t = k * H
        s_ref = 0.05 * math.sin(2.0 * t)
        r = axis.point(s_ref)
        x, x_dot = arm.forward_kinematics(state.q), arm.end_effector_velocity(state.q, state.q_dot)
        a = filt.step_acceleration(r, H) if feedforward == "step" else filt.acceleration(r)
        out = ctl.model_based_control(
            state.q, state.q_dot, x, x_dot, filt.position, filt.velocity, a, np.zeros(2), 50.0, 20.0
        )
        t_rec.append(t), s_rec.append(axis.coordinate(x)), ref_rec.append(s_ref)
        state = arm_motion.integrate(state, out.tau, (0.0, 0.0), H)
        filt.advance(H, r)
    t, s, ref = np.array(t_rec), np.array(s_rec), np.array(ref_rec)
    late = t > 3.0
    design = np.column_stack([np.sin(2 * t[late]), np.cos(2 * t[late]), np.ones(late.sum())])
    phase = [math.atan2(*np.linalg.lstsq(design, y[late], rcond=None)[0][[1, 0]]) for y in (ref, s)]
    lag = math.degrees(phase[0] - phase[1])
    assert low < lag < high


def test_the_fast_computed_torque_equals_the_matrix_form():
    rng = np.random.default_rng(11)
    heavy = arm.ArmParameters(m1=1.3, m2=0.8, I1=0.004, I2=0.002, lc1=0.09, lc2=0.12)
    for model in (arm.PAPER_ARM, heavy):
        for _ in range(20):
            q, q_dot = np.array([0.5, 0.9]) + 0.3 * rng.normal(size=2), rng.normal(size=2)
            x, x_dot, x_d, x_d_dot, x_d_ddot, f = rng.normal(scale=0.1, size=(6, 2))
            fast = ctl.model_based_control(q, q_dot, x, x_dot, x_d, x_d_dot, x_d_ddot, f, 50.0, 20.0, model)
            matrix = ctl.computed_torque(
                arm.operational_space_terms(q, q_dot, model), x, x_dot, x_d, x_d_dot, x_d_ddot, f, 50.0, 20.0
            )
            for field in ("u", "tau", "e", "r", "x_r_dot", "x_r_ddot"):
                np.testing.assert_allclose(getattr(fast, field), getattr(matrix, field), rtol=1e-11, atol=1e-13)
    with pytest.raises(arm.SingularConfigurationError):
        ctl.model_based_control(
            np.array([0.3, 0.0]), np.zeros(2), X0, np.zeros(2), X0, np.zeros(2), np.zeros(2), np.zeros(2), 50.0, 20.0
        )


def test_the_reference_filter_limits_speed_and_acceleration():
    """A reference a metre away (what an unbounded network gave): the filter walks there at the limits."""
    h, v_max, a_max = 1e-3, 0.25, 20.0
    limited = ctl.ReferenceFilter(500.0, (0.0, 0.0), max_speed=v_max, max_acceleration=a_max)
    target = (0.6, -0.8)
    peak_speed = peak_acceleration = 0.0
    for _ in range(6000):
        a = limited.step_acceleration(target, h)
        limited.advance(h, target)
        peak_speed = max(peak_speed, math.hypot(*limited.velocity))
        peak_acceleration = max(peak_acceleration, math.hypot(*a))
    assert peak_speed <= v_max * (1 + 1e-12) and peak_acceleration <= a_max * (1 + 1e-12)
    assert peak_speed == pytest.approx(v_max)  # it went as fast as allowed
    assert math.dist(limited.position, target) < 1e-6  # and arrived (1 m at 0.25 m/s: 4 s of 6)


def test_a_limited_reference_brakes_in_time_instead_of_ringing():
    """A 50 mm step of the estimate (a person whose intention starts away from the robot) at 1 m/s and 20 m/s²: a
    filter whose acceleration is only clamped overshot by 21 mm and rang for 0.4 s; braking within the limit, it
    overshoots by under 2 mm, comes back once, and never exceeds the limits."""
    h, v_max, a_max, target = 1e-3, 1.0, 20.0, (-0.05, 0.0)
    limited = ctl.ReferenceFilter(500.0, (0.0, 0.0), max_speed=v_max, max_acceleration=a_max)
    positions, accelerations = [], []
    for _ in range(600):
        accelerations.append(math.hypot(*limited.step_acceleration(target, h)))
        limited.advance(h, target)
        positions.append(limited.position[0])
    overshoot = target[0] - min(positions)
    assert 0.0 <= overshoot < 2e-3
    assert max(accelerations) <= a_max * (1 + 1e-12)
    errors = np.abs(np.array(positions) - target[0])
    settled = int(np.argmax(errors < 1e-6))
    assert 0 < settled < 200 and errors[settled:].max() < 1e-6  # once, for good
    signed = np.array(positions) - target[0]
    crossings = np.flatnonzero(np.diff(np.sign(signed)) != 0)
    assert len(crossings) <= 2  # clamped only: 6
    assert np.abs(signed[crossings[-1] + 1 :]).max() < 0.1 * overshoot  # the way back ends within a tenth of it


def test_a_limited_reference_brakes_against_where_the_reference_goes_and_turns_within_the_limit():
    """Braking is relative to the reference's own motion: a ramp at 0.5 m/s started from rest is caught, then
    followed with the free filter's lag and no limit binding (braking as if the reference stood still held it
    6.25 mm behind, limited at every step). A filter moving across its reference turns within the acceleration
    limit, in any direction."""
    h = 1e-3
    limited = ctl.ReferenceFilter(300.0, (0.0, 0.0), max_speed=1.0, max_acceleration=20.0)
    free = ctl.ReferenceFilter(300.0, (0.0, 0.0))
    for k in range(3000):
        r = (0.5 * k * h, 0.0)
        for f in (limited, free):
            f.step_acceleration(r, h)
            f.advance(h, r)
        if k >= 2000:
            assert not limited.limited
    assert limited.position[0] == pytest.approx(free.position[0], abs=1e-9)
    worst = 0.0
    for angle in np.linspace(0.0, 2.0 * math.pi, 25):
        for distance in (1e-4, 1e-2, 1.0):
            turning = ctl.ReferenceFilter(2000.0, (0.0, 0.0), max_speed=1.0, max_acceleration=20.0)
            turning.velocity = [1.0, 0.0]
            worst = max(
                worst,
                math.hypot(*turning.step_acceleration((distance * math.cos(angle), distance * math.sin(angle)), h)),
            )
    assert worst <= 20.0 * (1 + 1e-12)


def test_limits_that_do_not_bind_leave_the_filter_exact():
    free = ctl.ReferenceFilter(500.0, (0.0, 0.0))
    limited = ctl.ReferenceFilter(500.0, (0.0, 0.0), max_speed=0.25, max_acceleration=20.0)
    for k in range(1, 3000):
        r = (0.03 * math.sin(2e-3 * k), 0.01 * math.sin(3e-3 * k))  # from rest at 0.063 m/s: no limit binds
        assert limited.step_acceleration(r, 1e-3) == free.step_acceleration(r, 1e-3)
        free.advance(1e-3, r)
        limited.advance(1e-3, r)
        assert not limited.limited
    assert limited.position == free.position and limited.velocity == free.velocity


@pytest.mark.parametrize("name, value", [("max_speed", 0.0), ("max_acceleration", -1.0), ("max_speed", math.nan)])
def test_the_reference_limits_must_be_positive(name, value):
    with pytest.raises(ValueError, match=name):
        ctl.ReferenceFilter(500.0, (0.0, 0.0), **{name: value})
