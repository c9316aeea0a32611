"""The arm against eqs. (1)-(7), (19)-(21) and Properties 1-3."""

import math

import numpy as np
import pytest

from components import arm, arm_motion

P = arm.PAPER_ARM


def _terms(q, q_dot, p=arm.PAPER_ARM):
    """The operational-space terms as numpy arrays, for the checks' algebra."""
    terms = arm.operational_space_terms(q, q_dot, p)
    return arm.OperationalTerms(*(np.array(m) for m in (terms.M_R, terms.C_R, terms.G_R, terms.J)))


RNG = np.random.default_rng(20261214)
# configurations away from the singular q2 = kπ, on both elbow branches
CONFIGS = [np.array(q) for q in [(math.pi / 6, math.pi / 6), (0.3, 1.2), (-1.0, 2.5), (2.0, -0.7), (0.0, -1.9)]]


def test_forward_kinematics_at_paper_q0():
    np.testing.assert_allclose(np.array(arm.forward_kinematics(np.array(arm.PAPER_Q0))), [0.2732, 0.2732], atol=5e-5)


def test_forward_kinematics_hand_values():
    np.testing.assert_allclose(np.array(arm.forward_kinematics(np.array([0.0, 0.0]))), [0.4, 0.0], atol=1e-15)
    np.testing.assert_allclose(
        np.array(arm.forward_kinematics(np.array([math.pi / 2, -math.pi / 2]))), [0.2, 0.2], atol=1e-15
    )


@pytest.mark.parametrize("q", CONFIGS)
def test_mass_and_coriolis_match_eq_21(q):
    q_dot = RNG.normal(size=2)
    m1, m2, l1, lc1, lc2, I1, I2 = P.m1, P.m2, P.l1, P.lc1, P.lc2, P.I1, P.I2
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    M11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    M12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    M22 = m2 * lc2**2 + I2
    np.testing.assert_allclose(np.array(arm.mass_matrix(q)), [[M11, M12], [M12, M22]], rtol=1e-14)
    h = m2 * l1 * lc2 * s2
    C = [[-h * q_dot[1], -h * (q_dot[0] + q_dot[1])], [h * q_dot[0], 0.0]]
    np.testing.assert_allclose(np.array(arm.coriolis_matrix(q, q_dot)), C, rtol=1e-14, atol=1e-16)
    np.testing.assert_array_equal(np.array(arm.gravity(q)), [0.0, 0.0])


@pytest.mark.parametrize("q", CONFIGS)
def test_jacobian_and_its_derivative_match_finite_differences(q):
    q_dot = RNG.normal(size=2)
    eps = 1e-6
    J_fd = np.column_stack(
        [
            (np.array(arm.forward_kinematics(q + eps * e)) - np.array(arm.forward_kinematics(q - eps * e))) / (2 * eps)
            for e in np.eye(2)
        ]
    )
    np.testing.assert_allclose(np.array(arm.jacobian(q)), J_fd, atol=1e-9)
    J_dot_fd = (np.array(arm.jacobian(q + eps * q_dot)) - np.array(arm.jacobian(q - eps * q_dot))) / (2 * eps)
    np.testing.assert_allclose(np.array(arm.jacobian_dot(q, q_dot)), J_dot_fd, atol=1e-8)


@pytest.mark.parametrize("q", CONFIGS)
def test_property_1_operational_inertia_symmetric_positive_definite(q):
    M_R = _terms(q, RNG.normal(size=2)).M_R
    np.testing.assert_allclose(M_R, M_R.T, rtol=1e-12, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(M_R) > 0.0)


def test_property_2_skew_symmetry_along_a_trajectory():
    """ξᵀ(Ṁ_R − 2C_R)ξ = 0 with Ṁ_R from a central difference of M_R along a trajectory of the arm."""
    h = 1e-5
    states = [arm_motion.ArmState(0.4, 1.1, 1.5, -2.0)]
    for _ in range(2000):  # 20 ms under constant torque and force, sampled every 10 µs
        states.append(arm_motion.integrate(states[-1], (0.05, -0.02), (0.3, 0.1), h))
    for k in range(100, 2000, 200):
        M_dot = (
            _terms(states[k + 1].q, states[k + 1].q_dot).M_R - _terms(states[k - 1].q, states[k - 1].q_dot).M_R
        ) / (2 * h)
        C_R = _terms(states[k].q, states[k].q_dot).C_R
        N = M_dot - 2.0 * C_R
        scale = np.abs(M_dot).max() + np.abs(C_R).max()
        for xi in RNG.normal(size=(5, 2)):
            assert abs(xi @ N @ xi) <= 1e-6 * scale * (xi @ xi)
        # and the property is not vacuous: N itself is far from zero
        assert np.abs(N).max() > 1e-2 * scale


@pytest.mark.parametrize("seed", range(5))
def test_property_3_regressor_times_theta(seed):
    rng = np.random.default_rng(seed)
    q = CONFIGS[seed]
    q_dot, x_r_dot, x_r_ddot = rng.normal(size=(3, 2))
    terms = _terms(q, q_dot)
    expected = terms.M_R @ x_r_ddot + terms.C_R @ x_r_dot + terms.G_R
    Y = np.array(arm.regressor(x_r_ddot, x_r_dot, q, q_dot))
    assert Y.shape == (2, 3)
    np.testing.assert_allclose(Y @ np.array(P.theta()), expected, rtol=1e-10, atol=1e-12)


def test_regressor_uses_only_kinematics():
    """Y must not depend on the masses it is meant to estimate."""
    heavy = arm.ArmParameters(m1=3.0, m2=0.5, I1=0.01, I2=0.001, lc1=0.07, lc2=0.15)
    args = (np.array([0.1, 0.2]), np.array([-0.3, 0.4]), np.array([0.5, 1.0]), np.array([0.2, -0.1]))
    np.testing.assert_array_equal(np.array(arm.regressor(*args, P)), np.array(arm.regressor(*args, heavy)))
    terms = _terms(args[2], args[3], heavy)
    np.testing.assert_allclose(
        np.array(arm.regressor(*args, heavy)) @ np.array(heavy.theta()),
        terms.M_R @ args[0] + terms.C_R @ args[1],
        rtol=1e-10,
    )


def test_free_arm_conserves_kinetic_energy():
    state = arm_motion.ArmState(math.pi / 6, math.pi / 6, 2.0, -3.0)
    E0 = arm.kinetic_energy(state.q, state.q_dot)
    worst = 0.0
    for _ in range(10_000):  # 10 s at 1 ms
        state = arm_motion.integrate(state, (0.0, 0.0), (0.0, 0.0), 1e-3)
        worst = max(worst, abs(arm.kinetic_energy(state.q, state.q_dot) - E0))
    assert worst / E0 < 1e-9


def test_forward_dynamics_solves_eq_4():
    q, q_dot, tau, f = np.array([0.3, 0.9]), np.array([0.4, -0.6]), np.array([0.2, -0.1]), np.array([1.0, -0.5])
    q_ddot = np.array(arm.joint_acceleration(q, q_dot, tau, f))
    lhs = (
        np.array(arm.mass_matrix(q)) @ q_ddot
        + np.array(arm.coriolis_matrix(q, q_dot)) @ q_dot
        + np.array(arm.gravity(q))
    )
    np.testing.assert_allclose(lhs, tau - np.array(arm.jacobian(q)).T @ f, rtol=1e-12)


def test_operational_space_dynamics_eq_5():
    """M_R ẍ + C_R ẋ + G_R = u − f with u = J⁻ᵀ τ, for the ẍ the joint dynamics produce."""
    q, q_dot, tau, f = np.array([0.7, 1.3]), np.array([-0.2, 0.5]), np.array([0.1, 0.05]), np.array([0.3, 0.2])
    q_ddot = np.array(arm.joint_acceleration(q, q_dot, tau, f))
    terms = _terms(q, q_dot)
    x_dot = np.array(arm.end_effector_velocity(q, q_dot))
    x_ddot = np.array(arm.end_effector_acceleration(q, q_dot, q_ddot))
    u = np.linalg.solve(terms.J.T, tau)
    np.testing.assert_allclose(terms.M_R @ x_ddot + terms.C_R @ x_dot + terms.G_R, u - f, rtol=1e-10)


def test_singular_configuration_is_a_clear_error():
    with pytest.raises(arm.SingularConfigurationError, match="singular"):
        _terms(np.array([0.3, 0.0]), np.zeros(2))
    with pytest.raises(arm.SingularConfigurationError):
        np.array(arm.regressor(np.zeros(2), np.zeros(2), np.array([0.3, math.pi]), np.zeros(2)))


def test_inverse_kinematics_round_trip_and_reach():
    q0 = np.array(arm.PAPER_Q0)
    np.testing.assert_allclose(np.array(arm.inverse_kinematics(np.array(arm.forward_kinematics(q0)))), q0, atol=1e-12)
    with pytest.raises(arm.OutOfReachError, match="outside the reach"):
        np.array(arm.inverse_kinematics(np.array([0.5, 0.1])))
    with pytest.raises(arm.SingularConfigurationError):
        np.array(arm.inverse_kinematics(np.array([0.4, 0.0])))


def test_non_finite_inputs_are_refused_not_propagated():
    with pytest.raises(arm.NonFiniteStateError, match="non-finite"):
        arm_motion.integrate(arm_motion.ArmState(0.5, 0.5), (math.nan, 0.0), (0.0, 0.0), 1e-3)
    with pytest.raises(arm.NonFiniteStateError):
        np.array(arm.inverse_kinematics(np.array([math.inf, 0.0])))


def test_end_effector_motion_matches_the_array_functions():
    rng = np.random.default_rng(5)
    for q in CONFIGS:
        q_dot, tau, f = rng.normal(size=(3, 2))
        state = arm_motion.ArmState(q[0], q[1], q_dot[0], q_dot[1])
        x1, x2, v1, v2, a1, a2 = arm_motion.end_effector_motion(state, tau, f)
        q_ddot = np.array(arm.joint_acceleration(q, q_dot, tau, f))
        np.testing.assert_allclose([x1, x2], np.array(arm.forward_kinematics(q)), rtol=1e-14, atol=1e-16)
        np.testing.assert_allclose([v1, v2], np.array(arm.end_effector_velocity(q, q_dot)), rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(
            [a1, a2], np.array(arm.end_effector_acceleration(q, q_dot, q_ddot)), rtol=1e-12, atol=1e-14
        )


def test_a_carried_mass_is_the_same_dynamics_as_its_inertial_force_applied_with_the_current_acceleration():
    """(M + m Jᵀd dᵀJ) q̈ = τ − Jᵀ f − C q̇ − m Jᵀd dᵀJ̇ q̇ is eq. (4) with f + m (dᵀẍ) d for the ẍ it produces; with
    no mass it is eq. (4)."""
    import math

    from components import arm

    d = (-0.7071067811865475, 0.7071067811865476)
    carried = arm_motion.CarriedMass(1.5, d)
    for q, w, tau, f in [
        ((0.5, 0.7), (0.3, -0.2), (0.1, 0.05), (0.2, -0.1)),
        ((0.52, 0.52), (0.0, 0.0), (0.0, 0.0), (1.0, 0.3)),
        ((1.1, 1.4), (-1.0, 2.0), (0.3, -0.2), (-0.4, 0.8)),
    ]:
        qdd = arm_motion.joint_acceleration_carrying(q, w, tau, f, carried)
        x_ddot = arm.end_effector_acceleration(q, w, qdd)
        along = d[0] * x_ddot[0] + d[1] * x_ddot[1]
        explicit = arm.joint_acceleration(q, w, tau, (f[0] + 1.5 * along * d[0], f[1] + 1.5 * along * d[1]))
        assert qdd == pytest.approx(explicit, rel=1e-12, abs=1e-12)
        none = arm_motion.joint_acceleration_carrying(q, w, tau, f, arm_motion.CarriedMass(0.0, (1.0, 0.0)))
        assert none == pytest.approx(arm.joint_acceleration(q, w, tau, f), rel=1e-13, abs=1e-13)
    state = arm_motion.integrate_carrying(
        arm_motion.ArmState(0.5, 0.7, 0.1, 0.0), (0.1, 0.0), (0.0, 0.0), 1e-3, arm_motion.CarriedMass(0.0, (1.0, 0.0))
    )
    plain = arm_motion.integrate(arm_motion.ArmState(0.5, 0.7, 0.1, 0.0), (0.1, 0.0), (0.0, 0.0), 1e-3)
    assert (state.q1, state.q2, state.q1_dot, state.q2_dot) == pytest.approx(
        (plain.q1, plain.q2, plain.q1_dot, plain.q2_dot), rel=1e-12
    )
    assert math.isfinite(state.q1)
