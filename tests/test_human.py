"""The human limb of eq. (8), its stiffness law, and the intention trajectories."""

import math

import numpy as np
import pytest

from components import human


def _numeric_derivatives(trajectory, t, eps=1e-5):
    xm, x0, xp = (trajectory.evaluate(t + d)[0] for d in (-eps, 0.0, eps))
    return (xp - xm) / (2 * eps), (xp - 2 * x0 + xm) / eps**2


@pytest.mark.parametrize(
    "trajectory",
    [
        human.Sine(1.0, 0.5, 2.0, 0.0),
        human.Sine(0.01, 0.04, 1.0, 0.3),
        human.SumOfSines((human.Sine(0.0, 0.03, 1.3), human.Sine(0.0, 0.02, 3.1, 1.0)), offset=0.005),
    ],
)
def test_analytic_trajectories_have_exact_derivatives(trajectory):
    for t in (0.0, 0.37, 2.5, 7.9):
        x, v, a = trajectory.evaluate(t)
        v_fd, a_fd = _numeric_derivatives(trajectory, t)
        assert v == pytest.approx(v_fd, abs=1e-8)
        assert a == pytest.approx(a_fd, abs=1e-4)


def test_paper_case_1_trajectory_values():
    x, v, a = human.Sine(1.0, 0.5, 2.0).evaluate(math.pi / 4)
    assert (x, v, a) == pytest.approx((1.5, 0.0, -2.0), abs=1e-12)


def test_table_trajectory_from_csv(tmp_path):
    t = np.linspace(0.0, 4.0, 401)
    path = tmp_path / "intention.csv"
    path.write_text("time,x_Hd\n" + "".join(f"{float(ti)!r},{0.03 * math.sin(1.5 * ti)!r}\n" for ti in t))
    table = human.TableTrajectory.from_csv(path)
    for ti in (0.5, 1.234, 3.3):
        x, v, a = table.evaluate(ti)
        assert x == pytest.approx(0.03 * math.sin(1.5 * ti), abs=1e-8)
        assert v == pytest.approx(0.045 * math.cos(1.5 * ti), abs=1e-5)
        assert a == pytest.approx(-0.0675 * math.sin(1.5 * ti), abs=1e-3)
        # the derivatives are those of the interpolant itself, exactly
        v_fd, a_fd = _numeric_derivatives(table, ti, 1e-6)
        assert v == pytest.approx(v_fd, abs=1e-8)
    assert table.evaluate(10.0) == (pytest.approx(0.03 * math.sin(6.0), abs=1e-12), 0.0, 0.0)


def test_table_trajectory_refuses_bad_files(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,x_Hd\n0,0\n1,abc\n")
    with pytest.raises(ValueError, match="line 3"):
        human.TableTrajectory.from_csv(bad)
    bad.write_text("t,x\n0,0\n1,1\n")
    with pytest.raises(ValueError, match="no column 'time'"):
        human.TableTrajectory.from_csv(bad)
    bad.write_text("time,x_Hd\n0,0\n0,1\n")
    with pytest.raises(ValueError, match="increase strictly"):
        human.TableTrajectory.from_csv(bad)
    with pytest.raises(ValueError, match="cannot read"):
        human.TableTrajectory.from_csv(tmp_path / "missing.csv")


def test_paper_stiffness_law_in_metres():
    K = human.PaperSineStiffness()
    assert K(0.0) == pytest.approx(math.sin(1.0) / 0.1)  # ≈ 8.41 N/m
    # the paper's law in its own units: f = sin ξ (ξ − ξ_Hd), ξ = 1 + s/L
    s, s_Hd = 0.03, -0.01
    xi, xi_Hd = 1 + s / 0.1, 1 + s_Hd / 0.1
    assert human.interaction_force(s, 0, 0, s_Hd, 0, 0, K(s)) == pytest.approx(math.sin(xi) * (xi - xi_Hd))
    with pytest.raises(ValueError, match="not positive"):
        K(-0.15)


def test_full_limb_model_eq_8():
    limb = human.HumanLimb(human.ConstantStiffness(10.0), M_H=0.5, C_H=2.0, trajectory=human.Sine(0.0, 0.02, 2.0))
    t, s, s_dot, s_ddot = 0.4, 0.01, 0.03, -0.2
    x, v, a = limb.trajectory.evaluate(t)
    expected = 0.5 * (s_ddot - a) + 2.0 * (s_dot - v) + 10.0 * (s - x)
    assert limb.force(t, s, s_dot, s_ddot) == pytest.approx(expected)


def test_no_force_at_the_intention():
    limb = human.HumanLimb()
    for t in (0.0, 1.0, 2.2):
        x, v, a = limb.trajectory.evaluate(t)
        assert limb.force(t, x, v, a) == 0.0


def test_static_intention_inverts_the_spring():
    K = human.PaperSineStiffness()
    for s, s_Hd in [(0.01, 0.04), (-0.03, 0.02), (0.05, 0.05)]:
        f = human.interaction_force(s, 0, 0, s_Hd, 0, 0, K(s))
        assert human.static_intention(f, s, K) == pytest.approx(s_Hd, abs=1e-15)


def test_minimum_jerk_reaches_rest_move_smoothly_and_repeat():
    """Flash and Hogan's profile: at rest at both ends of each move, peak speed 1.875 Δ/D at mid-move, the
    derivatives those of the position (central differences), continuous across segments, the pattern periodic."""
    from components.human import MinimumJerkReaches

    reaches = MinimumJerkReaches((0.0, 0.15, -0.05), durations=(1.0, 1.2), pauses=(0.5, 0.8))
    assert reaches.evaluate(0.3) == (0.0, 0.0, 0.0)  # the first pause
    x, v, a = reaches.evaluate(0.5 + 0.5)  # mid-move of the first reach
    assert x == pytest.approx(0.075) and v == pytest.approx(1.875 * 0.15 / 1.0) and a == pytest.approx(0.0, abs=1e-12)
    assert reaches.evaluate(1.5) == pytest.approx((0.15, 0.0, 0.0), abs=1e-12)
    h = 1e-5
    for t in [0.7, 1.2, 1.9, 2.6, 3.3, 5.0, 7.7]:
        (xm, vm, _), (x, v, a), (xp, vp, _) = (reaches.evaluate(t + d) for d in (-h, 0.0, h))
        assert v == pytest.approx((xp - xm) / (2 * h), abs=1e-6) and a == pytest.approx((vp - vm) / (2 * h), abs=1e-4)
    period = reaches._period
    assert period == pytest.approx(sum([0.5 + 1.0, 0.8 + 1.2] * 3))  # lcm(3 targets, 2 durations, 2 pauses) = 6 moves
    for t in [0.2, 1.1, 3.7]:
        assert reaches.evaluate(t + period) == pytest.approx(reaches.evaluate(t), abs=1e-12)
    with pytest.raises(ValueError):
        MinimumJerkReaches((0.1,))


@pytest.mark.parametrize("blend", [0.5, 1.3])
def test_a_switched_intention_leaves_one_trajectory_for_another_begun_afresh_without_a_step(blend):
    """Sines until 8 s, then reaches begun at the switch (their own clock from 0: the first pause at the first
    target), moved into by the minimum-jerk blend: x, ẋ and ẍ continuous at both ends, exact derivatives between."""
    sines = human.SumOfSines((human.Sine(0.0, 0.12, 2.6, 0.0), human.Sine(0.0, 0.04, 5.1, 0.7)))
    reaches = human.MinimumJerkReaches((-0.05, 0.1), (0.8,), (0.5,))
    switched, at = human.Switched(sines, reaches, 8.0, blend), 8.0
    for t in (0.0, 3.1, at - 1e-9):
        assert switched.evaluate(t) == sines.evaluate(t)
    assert switched.evaluate(at) == pytest.approx(sines.evaluate(at), abs=1e-15)
    for t in (at + blend, at + blend + 0.37, at + 20.0):
        assert switched.evaluate(t) == reaches.evaluate(t - at)
    eps = 1e-7  # across the blend's ends: no step in x, ẋ or ẍ
    for t in (at, at + blend):
        left, right = np.array(switched.evaluate(t - eps)), np.array(switched.evaluate(t + eps))
        assert np.allclose(left, right, atol=1e-4)
    for fraction in (0.1, 0.37, 0.5, 0.81, 0.99):
        t, d = at + fraction * blend, 1e-5
        (x0, v0, _), (x1, v1, _), (_, v, a) = switched.evaluate(t - d), switched.evaluate(t + d), switched.evaluate(t)
        assert (x1 - x0) / (2 * d) == pytest.approx(v, abs=1e-6)
        assert (v1 - v0) / (2 * d) == pytest.approx(a, abs=1e-4)
    jump = human.Switched(sines, reaches, at, 0.0)  # no blend: the reaches from the switch on
    assert jump.evaluate(at) == reaches.evaluate(0.0)
    with pytest.raises(ValueError, match="blend"):
        human.Switched(sines, reaches, at, -0.1)
