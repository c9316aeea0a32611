"""The limb model of eq. (8), its identification, the intention observer, and the estimator's bounds and adaptation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from components.estimation import Estimator, estimate_bounds
from components.human import PaperSineStiffness
from components.limb_identification import identify_limb
from components.limb_model import IntentionObserver, LimbModel, load_estimator_model
from components.rbf import NetworkFileError, RBFNetwork
from components.rbf_training import fit_least_squares, grid_for_data

H = 1e-3
STIFFNESS = PaperSineStiffness()


def exact_limb_model(M_H: float, C_H: float) -> LimbModel:
    """A limb model whose stiffness network fits the paper's law over ±90 mm (to 1e-4 relative)."""
    x = np.linspace(-0.09, 0.09, 400)
    K = np.array([STIFFNESS(v) for v in x])
    network = fit_least_squares(grid_for_data(("x",), x.reshape(-1, 1), 21, 0.8, 0.05), x.reshape(-1, 1), K, 1e-12)
    return LimbModel(M_H, C_H, network, 0.5)


def limb_motion(t: np.ndarray, M_H: float, C_H: float, stiffness=STIFFNESS):
    """x(t) (the arm) and x_Hd(t) (the intention) starting together at rest, and the force of eq. (8) between them."""
    ramp = 1.0 - np.exp(-((t / 0.3) ** 2))  # both start at rest: y(0) = ẏ(0) = 0 and f(0) = 0
    x_Hd = 0.05 * np.sin(2.0 * t) * ramp
    x = 0.8 * x_Hd + 0.01 * np.sin(7.0 * t) * ramp  # the arm lags and wanders
    derivative = lambda v: np.gradient(v, t, edge_order=2)  # noqa: E731
    y = x - x_Hd
    f = M_H * derivative(derivative(y)) + C_H * derivative(y) + np.array([stiffness(v) for v in x]) * y
    return x, x_Hd, f


@pytest.mark.parametrize("M_H, C_H", [(0.0, 0.0), (0.0, 0.3), (0.05, 0.3), (0.1, 0.1)])
def test_the_observer_recovers_the_intention_from_force_and_position(M_H, C_H):
    t = np.arange(0.0, 10.0, H)
    model = exact_limb_model(M_H, C_H)
    x, x_Hd, f = limb_motion(t, M_H, C_H, model.K)  # the person is the model: what is left is the integration
    observer = IntentionObserver(model)
    estimate = np.empty_like(t)
    for k in range(len(t)):
        estimate[k] = observer.estimate(t[k], f[k], x[k])
        observer.commit()
    # implicit Euler is first order in h: its error is a small share of the limb's deviation y = x − x_Hd (about
    # 10 mm here; in the predicting loop y is the tracking error, well under 1 mm, and so is the error)
    assert np.max(np.abs(estimate - x_Hd)) < 0.02 * np.max(np.abs(x - x_Hd))


def test_without_inertia_and_damping_the_observer_is_the_static_map():
    model = exact_limb_model(0.0, 0.0)
    observer = IntentionObserver(model)
    for k, (f, x) in enumerate([(0.1, 0.01), (-0.2, 0.03), (0.05, -0.02)]):
        assert observer.estimate(k * H, f, x) == pytest.approx(x - f / model.K(x), rel=0, abs=1e-15)
        observer.commit()


def test_the_estimate_does_not_change_the_state_until_committed():
    observer = IntentionObserver(exact_limb_model(0.05, 0.3))
    observer.estimate(0.0, 0.02, 0.0)
    observer.commit()
    first = observer.estimate(H, 0.05, 0.001)
    assert observer.estimate(H, 0.05, 0.001) == first  # read twice: the same
    observer.estimate(H, 0.9, 0.002)  # a Jacobi master reads with other inputs, then sets the right ones
    assert observer.estimate(H, 0.05, 0.001) == first


def test_identification_recovers_mass_damping_and_stiffness():
    t = np.arange(0.0, 20.0, 5e-3)
    x_Hd = 0.05 * np.sin(2.0 * t) + 0.02 * np.sin(0.7 * t + 1.0)
    x = 0.7 * x_Hd + 0.015 * np.sin(5.3 * t)
    d = lambda v: np.gradient(v, t, edge_order=2)  # noqa: E731
    M_H, C_H = 0.05, 0.3
    y = x - x_Hd
    f = M_H * d(d(y)) + C_H * d(y) + np.array([STIFFNESS(v) for v in x]) * y
    model = identify_limb(f, x, d(x), d(d(x)), x_Hd, d(x_Hd), d(d(x_Hd)), nodes=11)
    assert model.M_H == pytest.approx(M_H, rel=1e-3)
    assert model.C_H == pytest.approx(C_H, rel=1e-3)
    for s in np.linspace(x.min(), x.max(), 9):
        assert model.K(s) == pytest.approx(STIFFNESS(s), rel=2e-2)
    assert model.report["relative_force_residual"] < 1e-2
    assert model.output_range == (pytest.approx(x_Hd.min()), pytest.approx(x_Hd.max()))


def test_identification_keeps_mass_and_damping_non_negative():
    t = np.arange(0.0, 10.0, 5e-3)
    x_Hd = 0.05 * np.sin(2.0 * t)
    x = 0.6 * x_Hd
    y = x - x_Hd
    f = np.array([STIFFNESS(v) for v in x]) * y  # a spring only
    d = lambda v: np.gradient(v, t, edge_order=2)  # noqa: E731
    model = identify_limb(f + 1e-4 * np.sin(40 * t), x, d(x), d(d(x)), x_Hd, d(x_Hd), d(d(x_Hd)))
    assert model.M_H >= 0.0 and model.C_H >= 0.0
    assert model.M_H < 1e-3 and model.C_H < 1e-2


def test_the_stiffness_is_held_beyond_the_identified_range_and_never_below_the_floor():
    model = exact_limb_model(0.05, 0.3)
    low, high = model.x_range
    assert model.K(high + 1.0) == model.K(high)
    assert model.K(low - 1.0) == model.K(low)
    assert all(model.K(s) >= model.stiffness_floor for s in np.linspace(low, high, 50))


def test_limb_model_file_round_trip_and_dispatch(tmp_path):
    model = exact_limb_model(0.05, 0.3)
    model = LimbModel(model.M_H, model.C_H, model.stiffness, model.stiffness_floor, (-0.06, 0.07), {"note": "test"})
    path = model.save(tmp_path / "limb.npz")
    loaded = load_estimator_model(path)
    assert isinstance(loaded, LimbModel)
    assert (loaded.M_H, loaded.C_H, loaded.stiffness_floor, loaded.output_range) == (0.05, 0.3, 0.5, (-0.06, 0.07))
    assert loaded.K(0.01) == model.K(0.01)
    network = fit_least_squares(RBFNetwork.grid(("f", "x"), (-1, -1), (1, 1), 3), np.zeros((4, 2)), np.zeros(4))
    assert isinstance(load_estimator_model(network.save(tmp_path / "net.npz")), RBFNetwork)
    with pytest.raises(NetworkFileError, match="not a phri-cosim.rbf-network file"):
        RBFNetwork.load(path)  # a limb model is not a network
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(path.read_bytes()[:200])
    with pytest.raises(NetworkFileError, match="corrupt or truncated"):
        load_estimator_model(truncated)


def wild_network() -> RBFNetwork:
    """A network of (f, x) trained on a small patch, with an output range recorded from its targets."""
    rng = np.random.default_rng(1)
    Z = np.column_stack([rng.uniform(-0.1, 0.1, 400), rng.uniform(-0.05, 0.05, 400)])
    y = Z[:, 1] - Z[:, 0] / 8.0
    return fit_least_squares(grid_for_data(("f", "x"), Z, 7, 0.8, 0.05), Z, y, 1e-12)


def test_the_estimate_never_leaves_the_trained_intentions_plus_the_margin():
    network = wild_network()
    low, high = network.output_range
    estimator = Estimator(network, margin=0.02)
    assert estimate_bounds(network, 0.02) == (low - 0.02, high + 0.02)
    rng = np.random.default_rng(2)
    for z in rng.uniform(-50.0, 50.0, (2000, 2)):
        x_hat = estimator.estimate(0.0, z)
        assert low - 0.02 <= x_hat <= high + 0.02
    huge = RBFNetwork(
        network.input_names,
        network.input_low,
        network.input_high,
        network.centres,
        network.widths,
        tuple(1e3 * w for w in network.weights),
        None,
        network.output_range,
    )  # extrapolates far off
    assert Estimator(huge, margin=0.0).estimate(0.0, (-0.05, 0.04)) == high  # 1000 × 46 mm, held at the bound


def test_an_adapting_estimate_is_bounded_by_where_the_person_has_taken_the_robot_too():
    network = wild_network()
    low, high = network.output_range
    huge = RBFNetwork(
        network.input_names,
        network.input_low,
        network.input_high,
        network.centres,
        network.widths,
        tuple(1e3 * w for w in network.weights),
        None,
        network.output_range,
    )  # gives metres
    estimator = Estimator(huge, margin=0.02, adapt_gain=1e-9)
    assert estimator.estimate(0.0, (-0.05, 0.04)) == high + 0.02  # at first the trained bound holds
    estimator.commit(H)
    for k, x in enumerate((0.1, 0.15, 0.12), 1):  # the person takes the robot to 0.15 m
        estimator.estimate(k * H, (0.0, x))
        estimator.commit(H)
    assert estimator.current_bounds == (low - 0.02, 0.15 + 0.02)
    assert estimator.estimate(1.0, (-0.05, 0.04)) == pytest.approx(0.17)  # no further than 0.02 beyond it
    restored = Estimator(huge, margin=0.02, adapt_gain=1e-9)
    restored.restore(estimator.state())
    assert restored.current_bounds == estimator.current_bounds
    fixed = Estimator(huge, margin=0.02)
    for k, x in enumerate((0.0, 0.15)):
        fixed.estimate(k * H, (0.0, x))
        fixed.commit(H)
    assert fixed.current_bounds == (low - 0.02, high + 0.02)  # the network as trained keeps its bound


def test_online_adaptation_follows_an_intention_past_the_trained_bound():
    """A network that learnt eq. (8) on intentions within ±50 mm (its estimate bounded to ±70 mm), a person 2 ×
    stiffer reaching to 100 mm, the robot following x̂ with a 20 ms lag: the network as trained stays 29 mm short at
    each crest, held at its bound; adapted, with the bound widening to where the person has led the robot, it
    follows to within 2 mm."""
    K = 8.0
    rng = np.random.default_rng(3)
    Z = np.column_stack([rng.uniform(-1.0, 1.0, 4000), rng.uniform(-0.12, 0.12, 4000)])
    y = Z[:, 1] - Z[:, 0] / K
    keep = np.abs(y) <= 0.05
    offline = fit_least_squares(grid_for_data(("f", "x"), Z[keep], 9, 0.8, 0.05), Z[keep], y[keep], 1e-12)

    def crest_error(adapt_gain: float) -> float:
        estimator = Estimator(offline, margin=0.02, adapt_gain=adapt_gain)
        position, errors = 0.0, []
        for k in range(int(20.0 / H)):
            x_Hd = 0.1 * math.sin(k * H)
            x_hat = estimator.estimate(k * H, (2.0 * K * (position - x_Hd), position))
            estimator.commit(H)
            position += 0.05 * (x_hat - position)
            if x_Hd > 0.095:
                errors.append(x_Hd - x_hat)
        return float(np.mean(errors[-500:]))

    assert crest_error(0.0) > 0.025
    assert abs(crest_error(300.0)) < 0.002


def test_outside_the_trained_region_is_flagged_and_its_share_of_time_counted():
    estimator = Estimator(wild_network())
    for k in range(100):
        estimator.estimate(k * H, (0.0, 0.0) if k < 75 else (5.0, 0.0))
        estimator.commit(H)
    assert estimator.outside
    assert estimator.outside_fraction == pytest.approx(0.25)


def test_online_adaptation_converges_where_the_offline_network_is_wrong():
    """A network that learnt eq. (8)'s static map 10 mm off; the robot follows x̂ one step late and the person's force
    is f = K (x − x_Hd): the adaptation, which never sees x_Hd, removes the error."""
    K = 8.0
    rng = np.random.default_rng(3)
    Z = np.column_stack([rng.uniform(-0.4, 0.4, 2000), rng.uniform(-0.06, 0.06, 2000)])
    offline = fit_least_squares(grid_for_data(("f", "x"), Z, 9, 0.8, 0.05), Z, Z[:, 1] - Z[:, 0] / K + 0.01, 1e-12)

    def run(adapt_gain: float) -> tuple[float, float]:
        estimator = Estimator(offline, margin=0.05, adapt_gain=adapt_gain)
        position, errors, forces = 0.0, [], []
        for k in range(int(20.0 / H)):
            t = k * H
            x_Hd = 0.03 * math.sin(1.0 * t)
            f = K * (position - x_Hd)
            x_hat = estimator.estimate(t, (f, position))
            estimator.commit(H)
            position = x_hat
            errors.append(x_hat - x_Hd)
            forces.append(f)
        late = slice(-5000, None)
        return float(np.sqrt(np.mean(np.square(errors[late])))), float(np.sqrt(np.mean(np.square(forces[late]))))

    (error_offline, force_offline), (error_online, force_online) = run(0.0), run(300.0)
    assert error_offline > 8e-3  # the offline network's 10 mm stay
    assert error_online < 0.05 * error_offline
    assert force_online < 0.05 * force_offline


def test_adaptation_is_refused_for_a_limb_model_and_negative_gains():
    with pytest.raises(ValueError, match="limb model"):
        Estimator(exact_limb_model(0.05, 0.3), adapt_gain=1.0)
    with pytest.raises(ValueError, match="adapt_gain"):
        Estimator(wild_network(), adapt_gain=-1.0)
    x_only = fit_least_squares(RBFNetwork.grid(("x",), (-1,), (1,), 3), np.zeros((3, 1)), np.zeros(3))
    with pytest.raises(ValueError, match="network of f and x"):
        Estimator(x_only, adapt_gain=1.0)
