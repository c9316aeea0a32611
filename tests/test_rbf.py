"""The RBF network of eqs. (10)-(12): approximation, training, files."""

import json
import math

import numpy as np
import pytest

from components import rbf_training as training
from components.rbf import NetworkFileError, RBFNetwork

RNG = np.random.default_rng(7)


def _two_input_data(n=2000):
    Z = np.column_stack([RNG.uniform(-0.5, 0.5, n), RNG.uniform(-0.06, 0.06, n)])  # (f [N], x [m])
    y = Z[:, 1] - Z[:, 0] / (10.0 * np.sin(1.0 + Z[:, 1] / 0.1))  # the static intention of the paper's human
    return Z, y


def test_basis_is_eq_10():
    net = RBFNetwork.grid(("f", "x"), (-1.0, -2.0), (1.0, 2.0), 3, width_scale=0.8)
    z = np.array([0.3, -0.5])
    zn = np.array([0.3, -0.25])  # normalised to [−1, 1]
    expected = np.exp(-np.sum((zn - np.array(net.centres)) ** 2, axis=1) / np.array(net.widths) ** 2)
    np.testing.assert_allclose(training.basis(net, z)[0], expected, rtol=1e-13)
    np.testing.assert_allclose(net.basis_one(z), expected, rtol=1e-13)


def test_least_squares_approximates_a_two_input_function():
    Z, y = _two_input_data()
    net = training.fit_least_squares(training.grid_for_data(("f", "x"), Z, nodes_per_input=9, width_scale=0.8), Z, y)
    Z_test, y_test = _two_input_data(500)
    err = training.predict(net, Z_test) - y_test
    span = np.ptp(y_test)  # ≈ 0.38 m over the box, corners included
    assert np.sqrt(np.mean(err**2)) < 2e-3 * span
    assert np.abs(err).max() < 2e-2 * span
    assert net.report.method == "least_squares" and net.report.mse < 1e-6


def test_gradient_epochs_approximate_a_three_input_function():
    n = 3000
    Z = RNG.uniform(-1.0, 1.0, size=(n, 3))
    y = np.sin(Z[:, 0]) * np.cos(0.5 * Z[:, 1]) + 0.3 * Z[:, 2] ** 2
    net = RBFNetwork.grid(("f", "x", "x_dot"), (-1.1,) * 3, (1.1,) * 3, 6, width_scale=0.8)
    trained = training.train_gradient(net, Z, y, epochs=1000, target_mse=1e-8)
    assert trained.report.method == "gradient"
    assert trained.report.epochs <= 1000
    Z_test = RNG.uniform(-1.0, 1.0, size=(500, 3))
    y_test = np.sin(Z_test[:, 0]) * np.cos(0.5 * Z_test[:, 1]) + 0.3 * Z_test[:, 2] ** 2
    assert np.sqrt(np.mean((training.predict(trained, Z_test) - y_test) ** 2)) < 5e-3 * np.ptp(
        y_test
    )  # 0.5 % of the range
    # gradient epochs reach what the one-shot least-squares solve reaches
    assert trained.report.mse <= 1.01 * training.fit_least_squares(net, Z, y, ridge=0.0).report.mse
    # the MSE it reports is the one it reached
    assert trained.report.mse == pytest.approx(training.mse(trained, Z, y), rel=1e-6)


def test_gradient_training_stops_at_target_mse():
    Z, y = _two_input_data(800)
    net = training.grid_for_data(("f", "x"), Z, nodes_per_input=7, width_scale=0.8)
    reachable = 1.5 * training.fit_least_squares(net, Z, y, ridge=0.0).report.mse
    trained = training.train_gradient(net, Z, y, 1000, target_mse=reachable)
    assert trained.report.converged and trained.report.mse <= reachable
    assert trained.report.epochs < 1000
    unreachable = training.train_gradient(net, Z, y, 50, target_mse=1e-30)
    assert not unreachable.report.converged and unreachable.report.epochs == 50


def test_predict_one_equals_vectorised_predict():
    Z, y = _two_input_data(500)
    net = training.fit_least_squares(training.grid_for_data(("f", "x"), Z, 5), Z, y)
    batch = training.predict(net, Z[:20])
    single = [net.predict_one(z) for z in Z[:20]]
    np.testing.assert_allclose(single, batch, rtol=1e-12, atol=1e-15)


def test_save_load_round_trip_gives_identical_predictions(tmp_path):
    Z, y = _two_input_data(500)
    net = training.fit_least_squares(training.grid_for_data(("f", "x"), Z, 6), Z, y)
    path = net.save(tmp_path / "net.npz")
    loaded = RBFNetwork.load(path)
    np.testing.assert_array_equal(training.predict(loaded, Z), training.predict(net, Z))
    assert [loaded.predict_one(z) for z in Z[:50]] == [net.predict_one(z) for z in Z[:50]]
    assert loaded.input_names == ("f", "x") and loaded.report == net.report
    assert not (tmp_path / "net.npz.tmp").exists()


def test_corrupt_and_wrong_files_are_refused(tmp_path):
    Z, y = _two_input_data(300)
    net = training.fit_least_squares(training.grid_for_data(("f", "x"), Z, 4), Z, y)
    good = net.save(tmp_path / "good.npz")

    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(NetworkFileError, match="truncated.npz: not a network file"):
        RBFNetwork.load(truncated)

    garbage = tmp_path / "garbage.npz"
    garbage.write_text("this is not a network")
    with pytest.raises(NetworkFileError, match="garbage.npz"):
        RBFNetwork.load(garbage)

    with pytest.raises(NetworkFileError, match="not found"):
        RBFNetwork.load(tmp_path / "absent.npz")

    other = tmp_path / "other.npz"
    np.savez(other, a=np.zeros(3))
    with pytest.raises(NetworkFileError, match="missing"):
        RBFNetwork.load(other)

    future = tmp_path / "future.npz"
    with np.load(good) as data:
        arrays = {k: data[k] for k in data.files}
    config = json.loads(str(arrays["config"]))
    config["version"] = 99
    np.savez(future, **{**arrays, "config": np.array(json.dumps(config))})
    with pytest.raises(NetworkFileError, match="version 99"):
        RBFNetwork.load(future)

    broken = tmp_path / "broken.npz"
    np.savez(broken, **{**arrays, "weights": np.zeros(3)})
    with pytest.raises(NetworkFileError, match="inconsistent"):
        RBFNetwork.load(broken)

    with pytest.raises(NetworkFileError, match=r"trained for inputs \['f', 'x'\].*\['f', 'x', 'x_dot'\]"):
        RBFNetwork.load(good, expect_inputs=("f", "x", "x_dot"))


def test_configuration_errors_are_clear():
    with pytest.raises(ValueError, match="unknown network input"):
        RBFNetwork.grid(("force",), (0.0,), (1.0,), 3)
    with pytest.raises(ValueError, match="not trained"):
        RBFNetwork.grid(("f",), (0.0,), (1.0,), 3).predict_one([0.5])
    with pytest.raises(ValueError, match="NaN"):
        training.fit_least_squares(
            RBFNetwork.grid(("f",), (0.0,), (1.0,), 3), np.array([[0.1], [math.nan]]), [0.0, 1.0]
        )
