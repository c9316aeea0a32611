"""A model of the human limb of eq. (8), identified from training data, and the observer that inverts it.

    M_H ÿ + C_H ẏ + K_H(x) y = f,   y = x − x_Hd                                  (eq. 8)

The paper's estimator learns x_Hd as a static function of the measurements. That is exact for its spring-only limb
(x_Hd = x − f/K_H(x)) and wrong for a limb with inertia or damping: f then also holds M_H ÿ + C_H ẏ, which a static
map reads as intention, and a robot that follows that estimate feeds its own acceleration back into its reference
(docs/limb-with-inertia.md). Eq. (8) itself says what to do instead: along the measured x(t), y = x − x_Hd is
the response of the stable second-order system M_H ÿ + C_H ẏ + K_H(x) y = f to the measured force, so

    x̂_Hd = x − ŷ,   M̂_H ŷ̈ + Ĉ_H ŷ̇ + K̂_H(x) ŷ = f                                   (the observer)

with M̂_H, Ĉ_H and K̂_H(x) identified from the training runs (:mod:`components.limb_identification`). The
observer reads f and x only; its error obeys the same limb dynamics, so it decays at the limb's own rate C_H/(2 M_H)
and what is left is driven by the model's errors alone. With M̂_H = Ĉ_H = 0 it is the paper's static map.

Plain Python: the estimator FMU runs this in any host. K̂_H(x) is an RBF network of x (:mod:`components.rbf`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .rbf import NetworkFileError, RBFNetwork, read_model_file, write_model_file

FILE_FORMAT = "phri-cosim.limb-model"
FILE_VERSION = 1
_STIFFNESS = "stiffness_"  # prefix of the stiffness network's arrays in a limb-model file


@dataclass(frozen=True, eq=False)
class LimbModel:
    """M̂_H, Ĉ_H and the stiffness K̂_H(x) of eq. (8), as identified; the inputs the observer reads are f and x.

    Outside the range of x the stiffness was identified on, K̂_H is held at its value at the nearer end (a person
    does not turn soft where the training did not go); it never falls below ``stiffness_floor``.
    """

    M_H: float  # kg
    C_H: float  # N s/m
    stiffness: RBFNetwork  # K̂_H(x) in N/m, one input "x"
    stiffness_floor: float  # N/m
    output_range: tuple[float, float] | None = None  # (min, max) of the training intentions x_Hd
    report: dict[str, Any] | None = field(default=None, compare=False)

    input_names = ("f", "x")

    def __post_init__(self) -> None:
        for name in ("M_H", "C_H"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
                raise ValueError(f"limb model {name} must be finite and non-negative, got {value!r}")
        if not (math.isfinite(self.stiffness_floor) and self.stiffness_floor > 0.0):
            raise ValueError(f"limb model stiffness_floor must be positive, got {self.stiffness_floor!r}")
        if self.stiffness.input_names != ("x",) or not self.stiffness.trained:
            raise ValueError("the limb model's stiffness must be a trained network of the single input 'x'")
        if self.output_range is not None:
            low, high = (float(v) for v in self.output_range)
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ValueError("limb model output_range must be (min, max) with min ≤ max")
            object.__setattr__(self, "output_range", (low, high))

    @property
    def x_range(self) -> tuple[float, float]:
        """The range of x the stiffness was identified on (the data's, widened by the fit's margin)."""
        return self.stiffness.input_low[0], self.stiffness.input_high[0]

    def K(self, x: float) -> float:
        """K̂_H(x) in N/m: the identified stiffness, held beyond the identified range, at least the floor."""
        low, high = self.x_range
        return max(self.stiffness.predict_one((min(max(x, low), high),)), self.stiffness_floor)

    def inside(self, z: tuple[float, float]) -> bool:
        """Whether the position of (f, x) lies in the identified range (the force is not bounded by the model)."""
        low, high = self.x_range
        return low <= z[1] <= high

    # -- files ----------------------------------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write the model to a versioned ``.npz`` file (read by :meth:`load` and by the estimator FMU)."""
        config = {
            "format": FILE_FORMAT,
            "version": FILE_VERSION,
            "M_H": self.M_H,
            "C_H": self.C_H,
            "stiffness_floor": self.stiffness_floor,
            "output_range": None if self.output_range is None else list(self.output_range),
            "report": self.report,
            "stiffness": self.stiffness.file_config(),
        }
        return write_model_file(path, config, self.stiffness.file_arrays(_STIFFNESS))

    @classmethod
    def load(cls, path: str | Path) -> "LimbModel":
        """Read a model written by :meth:`save`; :class:`NetworkFileError` with the reason if it is not one."""
        path = Path(path)
        config, arrays = read_model_file(path, FILE_FORMAT, FILE_VERSION)
        stiffness_config = config.get("stiffness")
        if not isinstance(stiffness_config, dict):
            raise NetworkFileError(f"{path}: inconsistent limb-model file (no stiffness record)")
        stiffness = RBFNetwork.from_file_record(path, stiffness_config, arrays, _STIFFNESS)
        try:
            output_range = config.get("output_range")
            return cls(
                float(config["M_H"]),
                float(config["C_H"]),
                stiffness,
                float(config["stiffness_floor"]),
                None if output_range is None else tuple(output_range),
                config.get("report"),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise NetworkFileError(f"{path}: inconsistent limb-model file ({error})") from None


def load_estimator_model(path: str | Path) -> RBFNetwork | LimbModel:
    """The model an estimator file holds: the paper's RBF network (eq. 12) or a limb model (this module)."""
    from .rbf import FILE_FORMAT as NETWORK_FORMAT
    from .rbf import file_format

    kind = file_format(path)
    if kind == FILE_FORMAT:
        return LimbModel.load(path)
    if kind == NETWORK_FORMAT:
        return RBFNetwork.load(path)
    raise NetworkFileError(f"{path}: a {kind!r} file, not a {NETWORK_FORMAT} or {FILE_FORMAT} file")


class IntentionObserver:
    """x̂_Hd = x − ŷ with M̂ ŷ̈ + Ĉ ŷ̇ + K̂(x) ŷ = f integrated along the measured f and x.

    Implicit (backward) Euler, which is L-stable: the step is stable for any h, and with M̂ = Ĉ = 0 it gives the
    static map ŷ = f/K̂(x) exactly. The estimate at time t depends on f(t) and x(t) (feedthrough): :meth:`estimate`
    computes the state at t from the committed one without changing it, :meth:`commit` keeps it. Before the first
    commit the limb is taken at rest: ŷ = f/K̂(x), ŷ̇ = 0.
    """

    def __init__(self, model: LimbModel) -> None:
        self.model = model
        # the limb the observer inverts: the identified one, or what an online identification made of it
        # (components.limb_adaptation); the stiffness is the identified shape K̂_H(x) times stiffness_scale
        self.M_H, self.C_H, self.stiffness_scale = model.M_H, model.C_H, 1.0
        self.committed: tuple[float, float, float] | None = None  # (t, ŷ, ŷ̇)
        self._provisional: tuple[float, float, float] | None = None

    def estimate(self, t: float, f: float, x: float) -> float:
        """x̂_Hd at time t for the force and position measured at t."""
        M, C, K = self.M_H, self.C_H, self.stiffness_scale * self.model.K(x)
        if self.committed is None or (M == 0.0 and C == 0.0):
            y, v = f / K, 0.0
        else:
            t0, y0, v0 = self.committed
            h = t - t0
            if h <= 0.0:
                y, v = y0, v0
            else:
                # M (v − v0)/h + C v + K (y0 + h v) = f,  y = y0 + h v
                v = (f - K * y0 + M * v0 / h) / (M / h + C + h * K)
                y = y0 + h * v
        if not (math.isfinite(y) and math.isfinite(v)):
            raise ValueError(f"the intention observer's state is not finite at t = {t:.9g} s (f = {f!r}, x = {x!r})")
        self._provisional = (t, y, v)
        return x - y

    def commit(self) -> None:
        """Keep the state of the last :meth:`estimate` as the observer's state."""
        if self._provisional is not None:
            self.committed = self._provisional

    @property
    def y_dot(self) -> float:
        """ŷ̇ of the last estimate: the limb's velocity relative to the intention."""
        return 0.0 if self._provisional is None else self._provisional[2]

    def state(self) -> list[float] | None:
        return None if self.committed is None else list(self.committed)

    def restore(self, state: list[float] | None) -> None:
        self.committed = None if state is None else (float(state[0]), float(state[1]), float(state[2]))
        self._provisional = None
