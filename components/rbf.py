"""The radial-basis-function network that estimates the human's intention (eqs. 10-12): definition, evaluation, files.

    s_i(z) = exp(−(z − μ_i)ᵀ(z − μ_i) / η_i²),  S(z) = [s_1 … s_l]ᵀ,  x̂_Hd = Wᵀ S(z)        (eqs. 10, 12)

The inputs are normalised to [−1, 1] per input before the basis is applied (the paper is silent on scaling; without
it a force in newtons and a position in metres would share one width). The inputs are named, so that a network
trained on the paper's z = [f, x, ẋ] or on a subset such as [f, x] says which it was trained for.

This module is plain Python (the estimator FMU evaluates eq. 12 with it in any host); the training, which needs
numpy and scipy, is :mod:`components.rbf_training`.
"""

from __future__ import annotations

import json
import math
import operator
import os
import zipfile
from dataclasses import dataclass, field, replace
from itertools import product
from pathlib import Path
from typing import Sequence

from . import npz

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


def _floats(values: Sequence[float], name: str, count: int | None = None) -> tuple[float, ...]:
    try:
        result = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        raise ValueError(f"network {name} must be numbers, got {values!r}") from None
    if (count is not None and len(result) != count) or not all(math.isfinite(v) for v in result):
        raise ValueError(f"network {name} must be {count if count is not None else 'some'} finite numbers")
    return result


@dataclass(frozen=True, eq=False)
class RBFNetwork:
    """A Gaussian RBF network with per-input normalisation; ``weights`` is None until trained."""

    input_names: tuple[str, ...]
    input_low: tuple[float, ...]  # (m,) value of each input mapped to −1
    input_high: tuple[float, ...]  # (m,) value of each input mapped to +1
    centres: tuple[tuple[float, ...], ...]  # (l, m) μ_i, in normalised coordinates
    widths: tuple[float, ...]  # (l,) η_i, in normalised coordinates
    weights: tuple[float, ...] | None = None  # (l,) W
    report: TrainingReport | None = field(default=None, compare=False)
    output_range: tuple[float, float] | None = None  # (min, max) of the training targets; None if not recorded

    def __post_init__(self) -> None:
        names = tuple(self.input_names)
        object.__setattr__(self, "input_names", names)
        m = len(names)
        if m == 0 or len(set(names)) != m:
            raise ValueError(f"network inputs must be distinct and at least one, got {names}")
        unknown = [n for n in names if n not in KNOWN_INPUTS]
        if unknown:
            raise ValueError(f"unknown network input(s) {unknown}: choose from {list(KNOWN_INPUTS)}")
        low, high = _floats(self.input_low, "input_low", m), _floats(self.input_high, "input_high", m)
        if any(h <= lo for lo, h in zip(low, high)):
            raise ValueError("network input_high must exceed input_low for every input")
        centres = tuple(_floats(c, "centres", m) for c in self.centres)
        if not centres:
            raise ValueError(f"network centres must have shape (l, {m}) with l ≥ 1")
        widths = _floats(self.widths, "widths", len(centres))
        if not all(w > 0.0 for w in widths):
            raise ValueError(f"network widths must be {len(centres)} positive numbers")
        object.__setattr__(self, "input_low", low)
        object.__setattr__(self, "input_high", high)
        object.__setattr__(self, "centres", centres)
        object.__setattr__(self, "widths", widths)
        if self.weights is not None:
            object.__setattr__(self, "weights", _floats(self.weights, "weights", len(centres)))
        if self.output_range is not None:
            output_range = _floats(self.output_range, "output_range", 2)
            if output_range[1] < output_range[0]:
                raise ValueError("network output_range must be (min, max) with min ≤ max")
            object.__setattr__(self, "output_range", output_range)
        # cached for the per-sample path of the FMU
        object.__setattr__(self, "_scale", tuple(2.0 / (h - lo) for lo, h in zip(low, high)))
        object.__setattr__(self, "_inv_width2", tuple(1.0 / (w * w) for w in widths))
        object.__setattr__(self, "_grid_axes", _tensor_grid_axes(centres, widths))
        if self.weights is not None and self._grid_axes is not None:  # W by rows of the last input's grid line
            n = len(self._grid_axes[-1])
            object.__setattr__(
                self, "_weight_rows", tuple(self.weights[i : i + n] for i in range(0, len(self.weights), n))
            )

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
        axes = [_linspace(-1.0, 1.0, int(c)) for c in counts]
        centres = tuple(product(*axes))
        spacing = min(2.0 / (int(c) - 1) for c in counts)
        widths = (width_scale * spacing,) * len(centres)
        return cls(tuple(input_names), tuple(input_low), tuple(input_high), centres, widths)

    def with_weights(
        self,
        weights: Sequence[float],
        report: TrainingReport | None = None,
        output_range: tuple[float, float] | None = None,
    ) -> "RBFNetwork":
        """The same network with trained weights W (and the range of the targets they were fitted to)."""
        return replace(
            self,
            weights=tuple(float(w) for w in weights),
            report=report,
            output_range=self.output_range if output_range is None else output_range,
        )

    @property
    def nodes(self) -> int:
        """l, the number of nodes."""
        return len(self.centres)

    @property
    def trained(self) -> bool:
        return self.weights is not None

    # -- eqs. (10) and (12) ---------------------------------------------------------------------------------------

    def normalise_one(self, z: Sequence[float]) -> list[float]:
        """One raw input vector in the normalised coordinates of the centres (a list comprehension: the FMU's per-step
        call, where a generator expression cost a third more)."""
        return [(float(v) - lo) * s - 1.0 for v, lo, s in zip(z, self.input_low, self._scale)]

    def basis_one(self, z: Sequence[float]) -> tuple[float, ...]:
        """S(z) of eq. (10) for one input vector."""
        zn = self.normalise_one(z)
        return tuple(
            math.exp(-sum((a - b) ** 2 for a, b in zip(zn, c)) * iw2) for c, iw2 in zip(self.centres, self._inv_width2)
        )

    def basis_factored(self, z: Sequence[float]) -> tuple[float, ...]:
        """S(z) of eq. (10), computed per input on a tensor grid of equal widths (one exponential per input and grid
        line, as :meth:`predict_one`); :meth:`basis_one` otherwise. Equal to :meth:`basis_one` to rounding."""
        if self._grid_axes is None:
            return self.basis_one(z)
        iw2 = self._inv_width2[0]
        values: list[float] = [1.0]
        for value, axis in zip(self.normalise_one(z), self._grid_axes):  # the last input varies fastest
            factors = [math.exp(-(value - c) * (value - c) * iw2) for c in axis]
            values = [v * g for v in values for g in factors]
        return tuple(values)

    def basis_and_slope(self, z: Sequence[float], k: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """S(z) and ∂S/∂z_k (the basis' slope along the raw input k), from the per-input factors of the grid."""
        zn = self.normalise_one(z)
        iw2 = self._inv_width2[0] if self._grid_axes is not None else None
        if iw2 is None:  # not a tensor grid: the direct sum
            S = self.basis_one(z)
            slope = tuple(
                s * -2.0 * (zn[k] - c[k]) * iw * self._scale[k] for s, c, iw in zip(S, self.centres, self._inv_width2)
            )
            return S, slope
        values, slopes = [1.0], [0.0]
        for j, (value, axis) in enumerate(zip(zn, self._grid_axes)):  # the last input varies fastest
            factors = [math.exp(-(value - c) * (value - c) * iw2) for c in axis]
            if j == k:
                derivatives = [g * -2.0 * (value - c) * iw2 * self._scale[k] for g, c in zip(factors, axis)]
                slopes = [v * d for v in values for d in derivatives]
            else:
                slopes = [s * g for s in slopes for g in factors]
            values = [v * g for v in values for g in factors]
        return tuple(values), tuple(slopes)

    def predict_one(self, z: Sequence[float]) -> float:
        """x̂_Hd = Wᵀ S(z) of eq. (12) for one input vector (the FMU's per-step call).

        On a tensor-product grid of equal widths (what :meth:`grid` builds) the Gaussian factorises per input,
        s_i(z) = Π_k exp(−(z_k − μ_ik)²/η²), and the sum contracts one input at a time: for the 11 × 11 grid, 22
        exponentials instead of 121. Equal to the direct sum of eq. (12) to rounding (tests).
        """
        if self.weights is None:
            raise ValueError("the network is not trained: fit it or load a trained network first")
        if self._grid_axes is None:
            return sum(w * s for w, s in zip(self.weights, self.basis_one(z)))
        zn = self.normalise_one(z)
        exp, iw2 = math.exp, self._inv_width2[0]
        axes = self._grid_axes
        value = zn[-1]
        factors = [exp(-(value - c) * (value - c) * iw2) for c in axes[-1]]  # the last input varies fastest
        values = [sum(map(operator.mul, row, factors)) for row in self._weight_rows]
        for value, axis in zip(reversed(zn[:-1]), reversed(axes[:-1])):
            factors = [exp(-(value - c) * (value - c) * iw2) for c in axis]
            n = len(axis)
            if len(values) == n:  # the first input: one dot product (the same sum, without the slices)
                return sum(map(operator.mul, values, factors))
            values = [sum(map(operator.mul, values[i : i + n], factors)) for i in range(0, len(values), n)]
        return values[0]

    # -- the trained region ---------------------------------------------------------------------------------------

    def inside(self, z: Sequence[float]) -> bool:
        """Whether every input lies within the trained range [input_low, input_high] (the data's range and the fit's
        margin): outside it the Gaussians fade and eq. (12) extrapolates toward zero."""
        for v, lo, hi in zip(z, self.input_low, self.input_high):  # a loop, not all(genexpr): the FMU's per-step call
            if not lo <= v <= hi:
                return False
        return True

    # -- files ----------------------------------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write the trained network to a versioned ``.npz`` file (written to a temporary file, then renamed)."""
        config = {"format": FILE_FORMAT, "version": FILE_VERSION, **self.file_config()}
        return write_model_file(path, config, self.file_arrays())

    def file_config(self) -> dict:
        """The network's scalar record in a file (shared with the files that embed a network)."""
        if self.weights is None:
            raise ValueError("only a trained network can be saved")
        return {
            "input_names": list(self.input_names),
            "nodes": self.nodes,
            "output_range": None if self.output_range is None else list(self.output_range),
            "report": None if self.report is None else self.report.__dict__,
        }

    def file_arrays(self, prefix: str = "") -> dict[str, "npz.Array"]:
        """The network's arrays in a file, their names prefixed by ``prefix``."""
        m = len(self.input_names)
        return {
            f"{prefix}input_low": npz.Array((m,), self.input_low),
            f"{prefix}input_high": npz.Array((m,), self.input_high),
            f"{prefix}centres": npz.Array((self.nodes, m), tuple(v for c in self.centres for v in c)),
            f"{prefix}widths": npz.Array((self.nodes,), self.widths),
            f"{prefix}weights": npz.Array((self.nodes,), self.weights or ()),
        }

    @classmethod
    def from_file_record(cls, path: Path, config: dict, arrays: dict, prefix: str = "") -> "RBFNetwork":
        """The network of a file's record (:meth:`file_config`, :meth:`file_arrays`); :class:`NetworkFileError` if
        it is inconsistent."""
        keys = ("input_low", "input_high", "centres", "widths", "weights")
        missing = [prefix + k for k in keys if prefix + k not in arrays]
        if missing:
            raise NetworkFileError(f"{path}: not a network file (missing {', '.join(missing)})")
        report, output_range = config.get("report"), config.get("output_range")
        try:
            values = {k: arrays[prefix + k] for k in keys}
            if not all(isinstance(v, npz.Array) for v in values.values()):
                raise ValueError("an array of the network is a string")
            network = cls(
                tuple(config["input_names"]),
                values["input_low"].values,
                values["input_high"].values,
                values["centres"].rows(),
                values["widths"].values,
                values["weights"].values,
                TrainingReport(**report) if isinstance(report, dict) else None,
                None if output_range is None else tuple(output_range),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise NetworkFileError(f"{path}: inconsistent network file ({error})") from None
        if network.nodes != config.get("nodes"):
            raise NetworkFileError(f"{path}: the file says {config.get('nodes')} nodes but holds {network.nodes}")
        return network

    @classmethod
    def load(cls, path: str | Path, expect_inputs: Sequence[str] | None = None) -> "RBFNetwork":
        """Read a network written by :meth:`save`; raise :class:`NetworkFileError` with the reason if it is not one.

        ``expect_inputs`` refuses a network trained for other inputs than the caller feeds it.
        """
        path = Path(path)
        config, arrays = read_model_file(path, FILE_FORMAT, FILE_VERSION)
        network = cls.from_file_record(path, config, arrays)
        if expect_inputs is not None and tuple(expect_inputs) != network.input_names:
            raise NetworkFileError(
                f"{path}: network trained for inputs {list(network.input_names)}, "
                f"but the estimator is configured for {list(expect_inputs)}"
            )
        return network


def write_model_file(path: str | Path, config: dict, arrays: dict) -> Path:
    """Write a model file: its JSON ``config`` record beside its arrays (a temporary file, then renamed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        npz.write(tmp, {"config": json.dumps(config), **arrays})
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def file_format(path: str | Path) -> str:
    """The ``format`` a model file's record names (``phri-cosim.rbf-network``, ``phri-cosim.limb-model``, …);
    :class:`NetworkFileError` if it is not a model file at all."""
    return read_model_file(Path(path), None, None)[0]["format"]


def read_model_file(path: Path, expect_format: str | None, expect_version: int | None) -> tuple[dict, dict]:
    """A model file's config record and arrays, checked for the format and version given (None: any)."""
    if path.is_dir():
        raise NetworkFileError(f"{path}: is a directory, not a network file")
    if not path.is_file():
        raise NetworkFileError(f"{path}: network file not found")
    try:
        arrays = npz.read(path)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, NotImplementedError) as error:
        raise NetworkFileError(f"{path}: not a network file (corrupt or truncated .npz: {error})") from None
    if "config" not in arrays:
        raise NetworkFileError(f"{path}: not a network file (missing config)")
    try:
        config = json.loads(arrays["config"]) if isinstance(arrays["config"], str) else None
    except json.JSONDecodeError:
        raise NetworkFileError(f"{path}: the network's configuration record is not valid JSON") from None
    if not isinstance(config, dict) or not isinstance(config.get("format"), str):
        raise NetworkFileError(f"{path}: not a {expect_format or FILE_FORMAT} file")
    if expect_format is not None and config["format"] != expect_format:
        raise NetworkFileError(f"{path}: not a {expect_format} file")
    if expect_version is not None and config.get("version") != expect_version:
        raise NetworkFileError(
            f"{path}: network file version {config.get('version')!r}, this program reads version {expect_version}"
        )
    return config, arrays


def _linspace(low: float, high: float, count: int) -> tuple[float, ...]:
    """``count`` points from low to high, both included: numpy's linspace to the last bit."""
    step = (high - low) / (count - 1)
    points = [low + i * step for i in range(count)]
    points[-1] = high
    return tuple(points)


def _tensor_grid_axes(
    centres: tuple[tuple[float, ...], ...], widths: tuple[float, ...]
) -> tuple[tuple[float, ...], ...] | None:
    """The per-input centre values when the centres are exactly their product (last input fastest) and all widths
    are equal; otherwise None."""
    if len(set(widths)) != 1:
        return None
    m = len(centres[0])
    axes = tuple(tuple(sorted({c[k] for c in centres})) for k in range(m))
    if math.prod(len(a) for a in axes) != len(centres) or tuple(product(*axes)) != centres:
        return None
    return axes
