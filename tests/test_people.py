"""People as they vary (issue 34): the person's engagement, the stiffness at rest, the estimate led by the robot's
lags, and the limb identified online for a robot another person takes over."""

from __future__ import annotations

import math

import numpy as np
import pytest

from components import human
from components.estimation import Estimator
from components.limb_adaptation import KAPPA_FLOOR, BandPass, OnlineLimbIdentification
from components.limb_model import IntentionObserver, LimbModel
from components.rbf_training import fit_least_squares, grid_for_data

H = 1e-3


def constant_limb_model(M_H: float, C_H: float, K: float) -> LimbModel:
    """A limb model whose stiffness network is K over ±0.2 m."""
    x = np.linspace(-0.2, 0.2, 200)
    network = fit_least_squares(
        grid_for_data(("x",), x.reshape(-1, 1), 9, 0.8, 0.05), x.reshape(-1, 1), np.full_like(x, K), 1e-12
    )
    return LimbModel(M_H, C_H, network, 0.5 * K, (-0.15, 0.15))


@pytest.mark.parametrize("duration, start", [(1.0, 0.0), (0.6, 0.02), (1.7, -0.03)])
def test_an_engaging_intention_starts_at_the_hand_at_rest_and_is_the_task_after_its_time(duration, start):
    """Durations other than 1 s (where τ = t and d = d² = 1 would hide a missing 1/d) and a start off the origin."""
    task = human.SumOfSines((human.Sine(0.0, 0.09, 3.3, 0.5), human.Sine(0.0, 0.08, 1.6, 2.0)))  # mix_b: 116 mm at 0
    engaging = human.Engaging(task, duration, start)
    assert engaging.evaluate(0.0) == (start, 0.0, 0.0)
    for t in (duration, 1.3 * duration, 7.0):
        assert engaging.evaluate(t) == task.evaluate(t)
    # the derivatives are the blend's exact ones: central differences of x and v agree to O(h²)
    for fraction in (0.1, 0.37, 0.5, 0.81, 0.99):
        t, d = fraction * duration, 1e-5
        (x0, v0, _), (x1, v1, _), (_, v, a) = engaging.evaluate(t - d), engaging.evaluate(t + d), engaging.evaluate(t)
        assert (x1 - x0) / (2 * d) == pytest.approx(v, abs=1e-7)
        assert (v1 - v0) / (2 * d) == pytest.approx(a, abs=1e-5)
    x_half = engaging.evaluate(0.5 * duration)[0]  # b(1/2) = 1/2: halfway between the start and the task
    assert x_half == pytest.approx(start + 0.5 * (task.evaluate(0.5 * duration)[0] - start), abs=1e-15)
    with pytest.raises(ValueError, match="duration"):
        human.Engaging(task, 0.0)


def test_the_stiffness_at_rest_sets_the_laws_scale():
    law = human.PaperSineStiffness(0.3, 1.0, human.PaperSineStiffness.scale_for(450.0, 0.3))
    assert law(0.0) == pytest.approx(450.0, rel=1e-15)
    assert human.PaperSineStiffness.scale_for(300.0, 0.3) == 106.9555595200309  # human_scale/system.yaml's
    with pytest.raises(ValueError, match="positive"):
        human.PaperSineStiffness.scale_for(0.0, 0.3)


def test_the_led_estimate_is_the_estimate_ahead_along_its_velocity_and_none_without_a_lead():
    """The observer of a limb moving with its intention (y = 0: the force is zero) gives x̂ = x; led by τ it is
    x + τ ẋ, the intention τ later for a motion at constant speed; bounded like the estimate; lead 0 is x̂ itself."""
    estimator = Estimator(constant_limb_model(1.5, 10.0, 300.0), margin=0.02)
    speed, tau = 0.2, 0.0057
    for k in range(50):
        x = -0.1 + speed * k * H
        x_hat = estimator.estimate(k * H, (0.0, x))
        assert estimator.led(x_hat, speed, 0.0) == x_hat
        assert estimator.led(x_hat, speed, tau) == pytest.approx(x + tau * speed, abs=1e-12)
        estimator.commit(H)
    low, high = estimator.current_bounds
    assert estimator.led(high - 1e-4, 1.0, 0.01) == high  # a lead past the bound is held at it
    with pytest.raises(ValueError, match="lead time"):
        estimator.led(0.0, 0.0, -1.0)


def test_the_paper_network_has_no_velocity_to_lead_or_limb_to_identify():
    data = np.array([[-1.0, -0.1], [1.0, 0.1], [0.0, 0.0]])
    network = fit_least_squares(grid_for_data(("f", "x"), data, 3, 1.0, 0.0), data, data[:, 1], 1e-9)
    estimator = Estimator(network)
    with pytest.raises(ValueError, match="observer"):
        estimator.led(0.0, 0.1, 0.005)
    with pytest.raises(ValueError, match="limb_memory"):
        Estimator(network, limb_memory=2.0)


def test_the_band_pass_passes_its_band_rejects_a_constant_and_a_slow_intention():
    """B(s) = (s/(s + ω_l))³ ω_h/(s + ω_h): a constant gives 0 from the first sample; a 15 Hz tone about its gain
    |B| (0.82 with 5 and 50 Hz; the sampled sections, each reading its input a step late, add 5 %: the same for
    every channel, so the regression does not see it); a 0.41 Hz one (the sines' 0.12 m) (0.41/5)³ of it."""

    def amplitude(hz: float, offset: float = 0.3) -> float:
        band = BandPass()
        out = [band.sample(offset + math.sin(2 * math.pi * hz * k * H), H)[0] for k in range(int(12 / hz / H))]
        return max(abs(v) for v in out[len(out) // 2 :])

    band = BandPass()
    assert all(band.sample(0.7, H) == (0.0, 0.0) for _ in range(10))
    w, wl, wh = 2 * math.pi * 15.0, 2 * math.pi * 5.0, 2 * math.pi * 50.0
    gain = (w / math.hypot(w, wl)) ** 3 * wh / math.hypot(w, wh)
    assert amplitude(15.0) == pytest.approx(gain, rel=0.07)
    assert amplitude(0.41) < 1.1 * (0.41 / 5.0) ** 3


def _oscillating_limb(M: float, C: float, K: float, seconds: float):
    """Samples (f, x, ẋ) of a limb of eq. (8) with a slow intention (0.1 m at 0.4 Hz) and the arm oscillating about
    it by 10 mm at 2.5 Hz and 1 mm at 7.5 Hz: the oscillation of a loop whose model is too soft for its person (at
    the model's own natural frequency; measured 2.1-2.5 Hz) and a harmonic."""
    t = np.arange(0.0, seconds, H)
    w0, w1, w2 = 2 * math.pi * 0.4, 2 * math.pi * 2.5, 2 * math.pi * 7.5
    x_Hd, x_Hd_dot = 0.1 * np.sin(w0 * t), 0.1 * w0 * np.cos(w0 * t)
    y = 0.01 * np.sin(w1 * t) + 0.001 * np.sin(w2 * t + 1.0)
    y_dot = 0.01 * w1 * np.cos(w1 * t) + 0.001 * w2 * np.cos(w2 * t + 1.0)
    y_ddot = -0.01 * w1**2 * np.sin(w1 * t) - 0.001 * w2**2 * np.sin(w2 * t + 1.0)
    f = M * y_ddot + C * y_dot + K * y  # eq. (8): the intention's own motion is in x and x_Hd alike
    return f, x_Hd + y, x_Hd_dot + y_dot


@pytest.mark.parametrize(
    "person, trained", [((2.5, 5.0, 600.0), (0.8, 30.0, 150.0)), ((0.8, 30.0, 600.0), (2.5, 5.0, 150.0))]
)
def test_the_online_identification_takes_a_too_soft_model_to_a_stable_one_from_its_oscillation(person, trained):
    """Trained on a 150 N/m person, taken over by a 600 N/m one: within 3 s of the oscillation the model is stiff
    enough for the loop (the person's stiffness under twice the model's: K_H < 2 κ K̂_H) and its mass within 25 % of
    the person's (it learns only past its dead zone, so it stops short of the person: κ 3.0 and 2.1 of 4)."""
    (M, C, K), (M0, C0, K0) = person, trained
    f, x, _ = _oscillating_limb(M, C, K, 3.0)
    identification = OnlineLimbIdentification(M0, C0, memory=20.0, dead_zone=0.25)
    for fk, xk in zip(f, x):
        identification.update(fk, xk, K0, H)
    M_hat, C_hat, kappa = identification.theta
    assert K < 2.0 * kappa * K0, identification.theta
    assert M_hat == pytest.approx(M, rel=0.25) and C_hat >= 0.0, identification.theta


def test_a_right_model_stays_where_it_is_inside_the_dead_zone():
    f, x, _ = _oscillating_limb(1.5, 10.0, 300.0, 2.0)
    identification = OnlineLimbIdentification(1.5, 10.0, memory=20.0, dead_zone=0.25)
    for fk, xk in zip(f, x):
        identification.update(fk, xk, 300.0, H)
    assert identification.theta == [1.5, 10.0, 1.0] and identification.updates == 0


def test_the_identified_limb_is_kept_physical():
    """Forces of a limb with a negative mass, damping and stiffness (what a regression on a mis-timed or disturbed
    band could read): unprojected, every estimate would go below zero; the projection holds each at its floor."""

    def identified(M: float, C: float, K: float) -> list[float]:
        f, x, _ = _oscillating_limb(M, C, K, 2.0)
        identification = OnlineLimbIdentification(1.0, 1.0, memory=0.1, dead_zone=0.01)
        for fk, xk in zip(f, x):
            identification.update(fk, xk, 300.0, H)
        assert identification.updates > 1000
        return identification.theta

    M_hat, C_hat, kappa = identified(-1.0, -5.0, -300.0)
    assert M_hat == 0.0 and C_hat == 0.0 and kappa >= KAPPA_FLOOR  # at their floors: 0 kg, 0 N s/m
    M_hat, C_hat, kappa = identified(1.0, 1.0, -300.0)  # the stiffness alone pushed below zero
    assert M_hat > 0.5 and C_hat >= 0.0 and KAPPA_FLOOR <= kappa < 1.2 * KAPPA_FLOOR
    with pytest.raises(ValueError, match="memory"):
        OnlineLimbIdentification(1.0, 1.0, memory=0.0, dead_zone=0.1)
    with pytest.raises(ValueError, match="dead_zone"):
        OnlineLimbIdentification(1.0, 1.0, memory=1.0, dead_zone=-0.1)
    OnlineLimbIdentification(1.0, 1.0, memory=1.0, dead_zone=0.0)  # no dead zone: it learns from every band force


def test_the_observer_inverts_the_limb_the_online_identification_gives():
    """An estimator identifying online hands its observer the identified M_H, C_H and stiffness scale; the observer
    then estimates as one built on that limb; its state round-trips."""
    estimator = Estimator(constant_limb_model(0.8, 30.0, 150.0), limb_memory=20.0, limb_dead_zone=0.25)
    f, x, _ = _oscillating_limb(2.5, 5.0, 600.0, 1.0)
    for k, (fk, xk) in enumerate(zip(f, x)):
        estimator.estimate(k * H, (fk, xk))
        estimator.commit(H)
        estimator.identify_online(fk, xk, H)
    observer = estimator.observer
    assert (observer.M_H, observer.C_H, observer.stiffness_scale) == tuple(estimator.limb_identification.theta)
    reference = IntentionObserver(constant_limb_model(observer.M_H, observer.C_H, 150.0 * observer.stiffness_scale))
    reference.restore(observer.state())
    t = len(f) * H
    assert observer.estimate(t, 1.0, 0.01) == pytest.approx(reference.estimate(t, 1.0, 0.01), abs=1e-9)
    assert estimator.limb_identification.updates > 0
    restored = Estimator(constant_limb_model(0.8, 30.0, 150.0), limb_memory=20.0, limb_dead_zone=0.25)
    restored.restore(estimator.state())
    assert restored.observer.stiffness_scale == observer.stiffness_scale
    assert restored.limb_identification.state() == estimator.limb_identification.state()


STIFF_HEAVY = (
    "fmus:\n  human: {parameters: {stiffness_at_rest: 600.0, M_H: 2.5, C_H: 5.0}}\n"
    "  arm: {parameters: {carried_mass: 2.5}}\n"
)  # the population's stiffest, heaviest, least damped


def test_the_stiff_heavy_person_is_met_gently_with_the_lead_and_roughly_without(tmp_path):
    """human_scale/person.yaml on the corner of 600 N/m, 2.5 kg, 5 N s/m, cut to 1 s, with a phase `today` on the
    reaches with the gains tuned for the 300 N/m person (no lead, the reference at 20 m/s²): its start is over half
    of ISO/TS 15066's limits (measured: 110 N, 88 W), every other run within (70 N, 40 W), and the lead leaves less
    than half of its residual force (measured on 20 s: 0.42 N and 0.079 N)."""
    from short_runs import SCENARIOS, metrics_of, run_shortened

    reaches = (
        "{trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], "
        "reach_durations: [0.8, 1.5, 1.1, 1.3], reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}"
    )
    today = (
        f"phases:\n  - name: today\n    network_from: fit\n    parameters:\n      human: {reaches}\n"
        "      estimator: {lead_time: 0.0}\n      controller: {mode: intention, max_reference_acceleration: 20.0}\n"
        "report:\n  cases:\n    today: {impedance: baseline, proposed: today}\n"
    )
    done = run_shortened(
        SCENARIOS / "human_scale" / "person.yaml",
        tmp_path / "person",
        1.0,
        (0.5, 1.0),
        STIFF_HEAVY + today,
        name="person",
    )
    assert done.returncode == 0, done.stderr
    metrics = metrics_of(tmp_path / "person")
    runs = metrics["safety"]["runs"]
    assert runs["today"]["peak_force"] > 70.0 and runs["today"]["peak_power"] > 40.0, runs["today"]
    assert all(
        run["peak_force"] <= 70.0 and run["peak_power"] <= 40.0 and run["complete"]
        for name, run in runs.items()
        if name != "today"
    ), runs
    assert metrics["proposed"]["rms_force"] < 0.5 * metrics["cases"]["today"]["proposed"]["rms_force"], metrics


def test_a_shared_robot_identifies_its_new_person_online(tmp_path):
    """human_scale/shared.yaml cut to 2 s: the robot trained with the 300 N/m person, taken over by a 600 N/m, 0.8 kg
    one, oscillates keeping the trained limb and is quiet from 1.5 s on identifying the new one (measured on 20 s, from
    10 s: force reductions 0.984 and -10.6)."""
    from short_runs import SCENARIOS, metrics_of, run_shortened

    done = run_shortened(SCENARIOS / "human_scale" / "shared.yaml", tmp_path / "shared", 2.0, (1.5, 2.0), name="shared")
    assert done.returncode == 0, done.stderr
    metrics = metrics_of(tmp_path / "shared")
    assert metrics["force_reduction"] >= 0.9 and metrics["cases"]["sines"]["force_reduction"] >= 0.9, metrics
    assert metrics["cases"]["unadapted"]["force_reduction"] < 0.5, metrics["cases"]["unadapted"]
    assert metrics["safety"]["within_limits"], metrics["safety"]
