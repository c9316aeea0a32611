"""Training the RBF network of :mod:`components.rbf` on recorded data, and evaluating it on many samples at once.

Both trainings are linear in W because the centres and widths are fixed:
- :func:`fit_least_squares`: ridge-regularised least squares, one solve;
- :func:`train_gradient`: gradient epochs toward a target MSE (the paper: 1000 epochs, MSE 1e-8), each epoch one
  full-batch gradient step of the conjugate-gradient method on the MSE.

This module needs numpy and scipy; the orchestrator's fit phase uses it. The FMUs never import it: they evaluate a
trained network with :meth:`components.rbf.RBFNetwork.predict_one` only.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import scipy.linalg

from .rbf import RBFNetwork, TrainingReport


def grid_for_data(
    input_names: Sequence[str],
    Z: np.ndarray,
    nodes_per_input: int | Sequence[int] = 7,
    width_scale: float = 1.0,
    margin: float = 0.05,
) -> RBFNetwork:
    """A grid network whose normalisation spans the data's range, widened by ``margin`` of it on each side."""
    Z = _as_inputs(Z, len(input_names))
    low, high = Z.min(axis=0), Z.max(axis=0)
    span = np.where(high > low, high - low, 1.0)
    return RBFNetwork.grid(input_names, low - margin * span, high + margin * span, nodes_per_input, width_scale)


def normalise(network: RBFNetwork, Z: np.ndarray) -> np.ndarray:
    """Raw inputs (n, m) in the normalised coordinates of the centres."""
    low, scale = np.array(network.input_low), 2.0 / (np.array(network.input_high) - np.array(network.input_low))
    return (_as_inputs(Z, len(network.input_names)) - low) * scale - 1.0


def basis(network: RBFNetwork, Z: np.ndarray) -> np.ndarray:
    """S(z) of eq. (10) for each row of Z: an array of shape (n, l)."""
    Zn = normalise(network, Z)
    centres = np.array(network.centres)
    d2 = np.sum(Zn * Zn, axis=1)[:, None] - 2.0 * Zn @ centres.T + np.sum(centres * centres, axis=1)[None, :]
    return np.exp(-np.maximum(d2, 0.0) * (1.0 / np.array(network.widths) ** 2))


def predict(network: RBFNetwork, Z: np.ndarray) -> np.ndarray:
    """x̂_Hd = Wᵀ S(z) of eq. (12) for each row of Z (vectorised)."""
    if network.weights is None:
        raise ValueError("the network is not trained: fit it or load a trained network first")
    return basis(network, Z) @ np.array(network.weights)


def mse(network: RBFNetwork, Z: np.ndarray, y: np.ndarray) -> float:
    """Mean-square error of the predictions on (Z, y)."""
    return float(np.mean((predict(network, Z) - np.asarray(y, float).ravel()) ** 2))


def fit_least_squares(network: RBFNetwork, Z: np.ndarray, y: np.ndarray, ridge: float = 1e-10) -> RBFNetwork:
    """Ridge least squares: W = argmin ‖S W − y‖²/n + ridge ‖W‖². Returns the trained network."""
    S, y = _design(network, Z, y)
    if not (ridge >= 0.0 and math.isfinite(ridge)):
        raise ValueError(f"ridge must be a non-negative number, got {ridge!r}")
    n = S.shape[0]
    A = S.T @ S / n + ridge * np.eye(network.nodes)
    b = S.T @ y / n
    try:
        W = scipy.linalg.solve(A, b, assume_a="pos")
    except (np.linalg.LinAlgError, scipy.linalg.LinAlgError):
        # singular without regularisation: fall back on the minimum-norm solution
        W = scipy.linalg.lstsq(S, y)[0]
    error = float(np.mean((S @ W - y) ** 2))
    return network.with_weights(W, TrainingReport("least_squares", 1, error, n, ridge=ridge), _range(y))


def train_gradient(
    network: RBFNetwork,
    Z: np.ndarray,
    y: np.ndarray,
    epochs: int = 1000,
    target_mse: float = 1e-8,
    should_stop: Callable[[], bool] | None = None,
) -> RBFNetwork:
    """Gradient epochs on the MSE until it reaches ``target_mse`` or ``epochs`` run out (the paper's setting), or
    ``should_stop`` (asked after each epoch) says to end early.

    Each epoch takes the full-batch gradient of the MSE and steps along the conjugate-gradient direction with the
    exact step length (the MSE is quadratic in W). Starts from the current weights, or zero.
    """
    if epochs < 1:
        raise ValueError(f"epochs must be at least 1, got {epochs}")
    S, y = _design(network, Z, y)
    n = S.shape[0]
    W = np.zeros(network.nodes) if network.weights is None else np.array(network.weights)
    residual = S @ W - y
    gradient = 2.0 * S.T @ residual / n
    direction = -gradient
    error = float(np.mean(residual**2))
    epoch = 0
    while epoch < epochs and error > target_mse:
        epoch += 1
        S_dir = S @ direction
        curvature = 2.0 * float(S_dir @ S_dir) / n
        if curvature <= 0.0:
            break
        alpha = -float(gradient @ direction) / curvature
        W = W + alpha * direction
        residual = residual + alpha * S_dir
        new_gradient = 2.0 * S.T @ residual / n
        beta = max(0.0, float(new_gradient @ (new_gradient - gradient)) / float(gradient @ gradient))  # PR+
        direction = -new_gradient + beta * direction
        gradient = new_gradient
        error = float(np.mean(residual**2))
        if should_stop is not None and should_stop():
            break
    report = TrainingReport("gradient", epoch, error, n, target_mse=target_mse, converged=error <= target_mse)
    return network.with_weights(W, report, _range(y))


def _range(y: np.ndarray) -> tuple[float, float]:
    """(min, max) of the training targets: the range the estimator's output is bounded to."""
    return float(np.min(y)), float(np.max(y))


def _design(network: RBFNetwork, Z: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    Z = _as_inputs(Z, len(network.input_names))
    y = np.asarray(y, dtype=float).ravel()
    if y.shape[0] != Z.shape[0] or y.shape[0] == 0:
        raise ValueError(f"training needs as many targets as input rows, got {Z.shape[0]} rows, {y.shape[0]} targets")
    if not (np.all(np.isfinite(Z)) and np.all(np.isfinite(y))):
        raise ValueError("training data hold NaN or infinite values")
    return basis(network, Z), y


def _as_inputs(Z: np.ndarray, m: int) -> np.ndarray:
    Z = np.asarray(Z, dtype=float)
    if Z.ndim == 1:
        Z = Z.reshape(1, -1) if Z.shape[0] == m else Z.reshape(-1, 1)
    if Z.ndim != 2 or Z.shape[1] != m:
        raise ValueError(f"network inputs must have {m} column(s), got shape {Z.shape}")
    return Z
