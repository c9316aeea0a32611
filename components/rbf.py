"""The radial-basis-function network that estimates the human's intention (eqs. 10-12).

    s_i(z) = exp(−(z − μ_i)ᵀ(z − μ_i) / η_i²),  S(z) = [s_1 … s_l]ᵀ,  x̂_Hd = Wᵀ S(z)        (eqs. 10, 12)

The inputs are normalised to [−1, 1] per input before the basis is applied (the paper is silent on scaling; without
it a force in newtons and a position in metres would share one width). The inputs are named, so that a network
trained on the paper's z = [f, x, ẋ] or on a subset such as [f, x] says which it was trained for.

Training, both linear in W because the centres and widths are fixed:
- :meth:`RBFNetwork.fit_least_squares`: ridge-regularised least squares, one solve;
- :meth:`RBFNetwork.train_gradient`: gradient epochs toward a target MSE (the paper: 1000 epochs, MSE 1e-8), each
  epoch one full-batch gradient step of the conjugate-gradient method on the MSE.
"""

from __future__ import annotations

import io
import json
import math
import os
import zipfile
from dataclasses import dataclass, field, replace
from itertools import product
from pathlib import Path
from typing import Sequence

import numpy as np

FILE_FORMAT = "phri-cosim.rbf-network"
FILE_VERSION = 1
#: Names an input may have; the estimator FMU maps each to one of its ports.
KNOWN_INPUTS = ("f", "x", "x_dot")


class NetworkFileError(ValueError):
    """A network file is missing, corrupt, of another format or version, or inconsistent."""


@dataclass(frozen=True)
class TrainingReport:
    """What a training run achieved."""

    method: str
    epochs: int
    mse: float
    samples: int
    target_mse: float | None = None
    converged: bool = True
    ridge: float | None = None


@dataclass(frozen=True, eq=False)
class RBFNetwork:
    """A Gaussian RBF network with per-input normalisation; ``weights`` is None until trained."""

    input_names: tuple[str, ...]
    input_low: np.ndarray  # (m,) value of each input mapped to −1
    input_high: np.ndarray  # (m,) value of each input mapped to +1
    centres: np.ndarray  # (l, m) μ_i, in normalised coordinates
    widths: np.ndarray  # (l,) η_i, in normalised coordinates
    weights: np.ndarray | None = None  # (l,) W
    report: TrainingReport | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        names = tuple(self.input_names)
        object.__setattr__(self, "input_names", names)
        m = len(names)
        if m == 0 or len(set(names)) != m:
            raise ValueError(f"network inputs must be distinct and at least one, got {names}")
        unknown = [n for n in names if n not in KNOWN_INPUTS]
        if unknown:
            raise ValueError(f"unknown network input(s) {unknown}: choose from {list(KNOWN_INPUTS)}")
        for attr, shape in (("input_low", (m,)), ("input_high", (m,))):
            arr = np.asarray(getattr(self, attr), dtype=float)
            if arr.shape != shape or not np.all(np.isfinite(arr)):
                raise ValueError(f"network {attr} must be {m} finite numbers, got {arr!r}")
            object.__setattr__(self, attr, arr)
        if np.any(self.input_high <= self.input_low):
            raise ValueError("network input_high must exceed input_low for every input")
        centres = np.asarray(self.centres, dtype=float)
        widths = np.asarray(self.widths, dtype=float)
        if centres.ndim != 2 or centres.shape[1] != m or centres.shape[0] == 0:
            raise ValueError(f"network centres must have shape (l, {m}), got {centres.shape}")
        if widths.shape != (centres.shape[0],) or not np.all(widths > 0.0):
            raise ValueError(f"network widths must be {centres.shape[0]} positive numbers")
        object.__setattr__(self, "centres", centres)
        object.__setattr__(self, "widths", widths)
        if self.weights is not None:
            weights = np.asarray(self.weights, dtype=float)
            if weights.shape != (centres.shape[0],) or not np.all(np.isfinite(weights)):
                raise ValueError(f"network weights must be {centres.shape[0]} finite numbers")
            object.__setattr__(self, "weights", weights)
        # cached for the per-sample path of the FMU
        object.__setattr__(self, "_scale", 2.0 / (self.input_high - self.input_low))
        object.__setattr__(self, "_inv_width2", 1.0 / widths**2)

    # -- construction ---------------------------------------------------------------------------------------------

    @classmethod
    def grid(
        cls,
        input_names: Sequence[str],
        input_low: Sequence[float],
        input_high: Sequence[float],
        nodes_per_input: int | Sequence[int] = 7,
        width_scale: float = 1.0,
    ) -> "RBFNetwork":
        """Centres on a regular grid over [−1, 1]^m; each width is ``width_scale`` times the smallest grid spacing."""
        m = len(input_names)
        counts = [nodes_per_input] * m if isinstance(nodes_per_input, int) else list(nodes_per_input)
        if len(counts) != m or any(int(c) < 2 for c in counts):
            raise ValueError(f"nodes_per_input needs {m} counts of at least 2, got {nodes_per_input!r}")
        if not (width_scale > 0.0 and math.isfinite(width_scale)):
            raise ValueError(f"width_scale must be positive, got {width_scale!r}")
        axes = [np.linspace(-1.0, 1.0, int(c)) for c in counts]
        centres = np.array(list(product(*axes)))
        spacing = min(2.0 / (int(c) - 1) for c in counts)
        widths = np.full(len(centres), width_scale * spacing)
        return cls(tuple(input_names), np.asarray(input_low, float), np.asarray(input_high, float), centres, widths)

    @classmethod
    def grid_for_data(
        cls,
        input_names: Sequence[str],
        Z: np.ndarray,
        nodes_per_input: int | Sequence[int] = 7,
        width_scale: float = 1.0,
        margin: float = 0.05,
    ) -> "RBFNetwork":
        """A grid whose normalisation spans the data's range, widened by ``margin`` of it on each side."""
        Z = _as_inputs(Z, len(input_names))
        low, high = Z.min(axis=0), Z.max(axis=0)
        span = np.where(high > low, high - low, 1.0)
        return cls.grid(input_names, low - margin * span, high + margin * span, nodes_per_input, width_scale)

    @property
    def nodes(self) -> int:
        """l, the number of nodes."""
        return int(self.centres.shape[0])

    @property
    def trained(self) -> bool:
        return self.weights is not None

    # -- eqs. (10) and (12) ---------------------------------------------------------------------------------------

    def normalise(self, Z: np.ndarray) -> np.ndarray:
        """Map raw inputs to the normalised coordinates of the centres."""
        return (_as_inputs(Z, len(self.input_names)) - self.input_low) * self._scale - 1.0

    def basis(self, Z: np.ndarray) -> np.ndarray:
        """S(z) of eq. (10) for each row of Z: an array of shape (n, l)."""
        Zn = self.normalise(Z)
        d2 = (
            np.sum(Zn * Zn, axis=1)[:, None]
            - 2.0 * Zn @ self.centres.T
            + np.sum(self.centres * self.centres, axis=1)[None, :]
        )
        return np.exp(-np.maximum(d2, 0.0) * self._inv_width2)

    def predict(self, Z: np.ndarray) -> np.ndarray:
        """x̂_Hd = Wᵀ S(z) of eq. (12) for each row of Z (vectorised); a 1-D z gives a 1-element array."""
        if self.weights is None:
            raise ValueError("the network is not trained: fit it or load a trained network first")
        return self.basis(Z) @ self.weights

    def predict_one(self, z: Sequence[float]) -> float:
        """Eq. (12) for one input vector, without the batch machinery (the FMU's per-step call)."""
        if self.weights is None:
            raise ValueError("the network is not trained: fit it or load a trained network first")
        zn = (np.asarray(z, dtype=float) - self.input_low) * self._scale - 1.0
        diff = self.centres - zn
        return float(np.exp(-np.einsum("ij,ij->i", diff, diff) * self._inv_width2) @ self.weights)

    # -- training -------------------------------------------------------------------------------------------------

    def fit_least_squares(self, Z: np.ndarray, y: np.ndarray, ridge: float = 1e-10) -> "RBFNetwork":
        """Ridge least squares: W = argmin ‖S W − y‖²/n + ridge ‖W‖². Returns the trained network."""
        S, y = self._design(Z, y)
        if not (ridge >= 0.0 and math.isfinite(ridge)):
            raise ValueError(f"ridge must be a non-negative number, got {ridge!r}")
        import scipy.linalg

        n = S.shape[0]
        A = S.T @ S / n + ridge * np.eye(self.nodes)
        b = S.T @ y / n
        try:
            W = scipy.linalg.solve(A, b, assume_a="pos")
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgError):
            # singular without regularisation: fall back on the minimum-norm solution
            W = scipy.linalg.lstsq(S, y)[0]
        mse = float(np.mean((S @ W - y) ** 2))
        return replace(self, weights=W, report=TrainingReport("least_squares", 1, mse, n, ridge=ridge))

    def train_gradient(
        self, Z: np.ndarray, y: np.ndarray, epochs: int = 1000, target_mse: float = 1e-8
    ) -> "RBFNetwork":
        """Gradient epochs on the MSE until it reaches ``target_mse`` or ``epochs`` run out (the paper's setting).

        Each epoch takes the full-batch gradient of the MSE and steps along the conjugate-gradient direction with the
        exact step length (the MSE is quadratic in W). Starts from the current weights, or zero.
        """
        if epochs < 1:
            raise ValueError(f"epochs must be at least 1, got {epochs}")
        S, y = self._design(Z, y)
        n = S.shape[0]
        W = np.zeros(self.nodes) if self.weights is None else self.weights.copy()
        residual = S @ W - y
        gradient = 2.0 * S.T @ residual / n
        direction = -gradient
        mse = float(np.mean(residual**2))
        epoch = 0
        while epoch < epochs and mse > target_mse:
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
            mse = float(np.mean(residual**2))
        report = TrainingReport("gradient", epoch, mse, n, target_mse=target_mse, converged=mse <= target_mse)
        return replace(self, weights=W, report=report)

    def mse(self, Z: np.ndarray, y: np.ndarray) -> float:
        """Mean-square error of the predictions on (Z, y)."""
        return float(np.mean((self.predict(Z) - np.asarray(y, float).ravel()) ** 2))

    def _design(self, Z: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Z = _as_inputs(Z, len(self.input_names))
        y = np.asarray(y, dtype=float).ravel()
        if y.shape[0] != Z.shape[0] or y.shape[0] == 0:
            raise ValueError(f"training needs as many targets as input rows, got {Z.shape[0]} rows, {y.shape[0]} targets")
        if not (np.all(np.isfinite(Z)) and np.all(np.isfinite(y))):
            raise ValueError("training data hold NaN or infinite values")
        return self.basis(Z), y

    # -- files ----------------------------------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write the trained network to a versioned ``.npz`` file (written to a temporary file, then renamed)."""
        if self.weights is None:
            raise ValueError("only a trained network can be saved")
        path = Path(path)
        config = {
            "format": FILE_FORMAT,
            "version": FILE_VERSION,
            "input_names": list(self.input_names),
            "nodes": self.nodes,
            "report": None if self.report is None else self.report.__dict__,
        }
        buffer = io.BytesIO()
        np.savez(
            buffer,
            config=np.array(json.dumps(config)),
            input_low=self.input_low,
            input_high=self.input_high,
            centres=self.centres,
            widths=self.widths,
            weights=self.weights,
        )
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_bytes(buffer.getvalue())
        os.replace(tmp, path)
        return path

    @classmethod
    def load(cls, path: str | Path, expect_inputs: Sequence[str] | None = None) -> "RBFNetwork":
        """Read a network written by :meth:`save`; raise :class:`NetworkFileError` with the reason if it is not one.

        ``expect_inputs`` refuses a network trained for other inputs than the caller feeds it.
        """
        path = Path(path)
        if not path.is_file():
            raise NetworkFileError(f"{path}: network file not found")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
            raise NetworkFileError(f"{path}: not a network file (corrupt or truncated .npz: {error})") from None
        missing = [k for k in ("config", "input_low", "input_high", "centres", "widths", "weights") if k not in arrays]
        if missing:
            raise NetworkFileError(f"{path}: not a network file (missing {', '.join(missing)})")
        try:
            config = json.loads(str(arrays["config"]))
        except json.JSONDecodeError:
            raise NetworkFileError(f"{path}: the network's configuration record is not valid JSON") from None
        if not isinstance(config, dict) or config.get("format") != FILE_FORMAT:
            raise NetworkFileError(f"{path}: not a {FILE_FORMAT} file")
        if config.get("version") != FILE_VERSION:
            raise NetworkFileError(
                f"{path}: network file version {config.get('version')!r}, this program reads version {FILE_VERSION}"
            )
        report = config.get("report")
        try:
            network = cls(
                tuple(config["input_names"]),
                arrays["input_low"],
                arrays["input_high"],
                arrays["centres"],
                arrays["widths"],
                arrays["weights"],
                TrainingReport(**report) if isinstance(report, dict) else None,
            )
        except (KeyError, TypeError, ValueError) as error:
            raise NetworkFileError(f"{path}: inconsistent network file ({error})") from None
        if network.nodes != config.get("nodes"):
            raise NetworkFileError(f"{path}: the file says {config.get('nodes')} nodes but holds {network.nodes}")
        if expect_inputs is not None and tuple(expect_inputs) != network.input_names:
            raise NetworkFileError(
                f"{path}: network trained for inputs {list(network.input_names)}, "
                f"but the estimator is configured for {list(expect_inputs)}"
            )
        return network


def _as_inputs(Z: np.ndarray, m: int) -> np.ndarray:
    Z = np.asarray(Z, dtype=float)
    if Z.ndim == 1:
        Z = Z.reshape(1, -1) if Z.shape[0] == m else Z.reshape(-1, 1)
    if Z.ndim != 2 or Z.shape[1] != m:
        raise ValueError(f"network inputs must have {m} column(s), got shape {Z.shape}")
    return Z
