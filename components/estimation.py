"""What the intention estimator computes at each step, whichever model it holds (eqs. 10-12 or the limb observer):
the estimate, bounded to where it was trained; whether its inputs are in the trained region; and, for the paper's
network, an optional online adaptation of the weights from the interaction force.

Bounds: an RBF network fades to zero away from its centres, and off its data it can give any value (measured on the
landed code: x̂ = −1.07 m at t = 2 ms of an unseen start, a reference a metre away). The estimate is clamped to the
range of the training intentions widened by ``margin``; the controller limits the reference's speed and acceleration
besides (:class:`components.controllers.ReferenceFilter`).

Online adaptation (the paper's network of f and x only; in the spirit of Li and Ge's online RBFNN, which updates
the weights from the interaction force). For the paper's limb, eq. (8) says x_Hd = x − f/K_H(x), and a network that
has learnt it has ∂x̂/∂f = −1/K̂_H: the stiffness it has learnt is in its own slope. So the measurements and the
network's own stiffness imply the intention x + f ∂x̂/∂f, and

    r = x̂ − x − f ∂x̂/∂f                                         (the estimate's disagreement with eq. (8))

is an error signal that needs no x_Hd and is zero wherever the network holds eq. (8). Off the training data (an
intention beyond its range, a stiffer or softer person) r is not zero, and the weights descend ½ r² with the
implied intention held (its slope term left out of the gradient):

    Ẇ = −γ r S(z) − σ (W − W_0)                                                       (σ-modification toward W_0)

with γ (1/s) ``adapt_gain`` and σ (1/s) ``adapt_leak``. The update is frozen while the estimate is clamped (no
wind-up against the bound). An earlier form drove W by the force itself (Ẇ = −γ f S): it cut the force as much,
but by learning to lead the robot's own tracking lag, which made the estimate worse (docs/reproducing-the-paper.md).
While the network adapts, its bound also widens to the positions the person has taken the robot to (± the margin):
a bound fixed at the trained intentions held an intention past them away for good (docs/reproducing-the-paper.md,
"Beyond the range, for other people").
"""

from __future__ import annotations

import math
import operator
from typing import Sequence

from .limb_adaptation import OnlineLimbIdentification
from .limb_model import IntentionObserver, LimbModel
from .rbf import RBFNetwork

EstimatorModel = RBFNetwork | LimbModel


def estimate_bounds(model: EstimatorModel, margin: float) -> tuple[float, float] | None:
    """[min − margin, max + margin] of the intentions the model was trained on; when its file does not record them,
    of the trained range of the position input x; None when it has neither (no bound)."""
    if not (margin >= 0.0 and math.isfinite(margin)):
        raise ValueError(f"the estimate's margin must be a non-negative number of metres, got {margin!r}")
    if model.output_range is not None:
        low, high = model.output_range
    elif isinstance(model, LimbModel):
        low, high = model.x_range
    elif "x" in model.input_names:
        k = model.input_names.index("x")
        low, high = model.input_low[k], model.input_high[k]
    else:
        return None
    return low - margin, high + margin


class Estimator:
    """x̂_Hd from the measurements along the axis, bounded, with the time its inputs spent outside the trained
    region; an adapting network's weights or the observer's state advance at :meth:`commit`.

    ``estimate`` depends on the inputs at time t (feedthrough) and changes no state; ``commit(h)`` keeps the state
    of the last estimate and accounts the step of h seconds that follows it.
    """

    def __init__(
        self,
        model: EstimatorModel,
        margin: float = 0.02,
        adapt_gain: float = 0.0,
        adapt_leak: float = 0.0,
        limb_memory: float = 0.0,
        limb_dead_zone: float = 0.25,
    ) -> None:
        for name, value in (("adapt_gain", adapt_gain), ("adapt_leak", adapt_leak)):
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(f"{name} must be a non-negative number, got {value!r}")
        if adapt_gain > 0.0 and not isinstance(model, RBFNetwork):
            raise ValueError(
                "adapt_gain adapts the weights of the paper's RBF network; this estimator holds a limb "
                "model (set adapt_gain to 0)"
            )
        if isinstance(model, RBFNetwork) and not model.trained:
            raise ValueError("the network is not trained: fit it or load a trained network first")
        if adapt_gain > 0.0 and not {"f", "x"} <= set(model.input_names):
            raise ValueError(
                f"online adaptation needs a network of f and x (eq. 8's static form), not of "
                f"{','.join(model.input_names)}"
            )
        self.model = model
        self.input_names: tuple[str, ...] = model.input_names
        self.bounds = estimate_bounds(model, margin)
        self.observer = IntentionObserver(model) if isinstance(model, LimbModel) else None
        self.adapt_gain, self.adapt_leak = float(adapt_gain), float(adapt_leak)
        self.offline_weights = tuple(model.weights) if isinstance(model, RBFNetwork) else ()
        self.weights = list(self.offline_weights)  # W, adapted online when adapt_gain > 0
        self.outside = False  # the inputs of the last estimate were outside the trained region
        self.clamped = False  # the last estimate was held at a bound
        self.outside_time = 0.0  # s, committed time with the inputs outside
        self.elapsed = 0.0  # s, committed time
        self._basis: tuple[float, ...] | None = None
        self._residual = 0.0  # r of the last estimate
        self.margin = float(margin)
        self.reached: tuple[float, float] | None = None  # (min, max) of the positions committed, while adapting
        self._position: float | None = None  # x of the last estimate, while adapting
        if not (limb_memory >= 0.0 and math.isfinite(limb_memory)):
            raise ValueError(f"limb_memory must be a non-negative number of seconds, got {limb_memory!r}")
        if limb_memory > 0.0 and self.observer is None:
            raise ValueError(
                "limb_memory identifies a limb model online; this estimator holds the paper's network "
                "(set limb_memory to 0)"
            )
        self.limb_identification = (
            OnlineLimbIdentification(model.M_H, model.C_H, limb_memory, limb_dead_zone) if limb_memory > 0.0 else None
        )

    @property
    def stateful(self) -> bool:
        """Whether a step needs the estimate of the current inputs (the observer's state, the adapted weights)."""
        return self.observer is not None or self.adapt_gain > 0.0

    def account(self, z: Sequence[float]) -> None:
        """Note whether the inputs z are outside the trained region, without estimating (a stateless estimator's
        step needs no more)."""
        self.outside = not self.model.inside(z)

    @property
    def outside_fraction(self) -> float:
        """The fraction of the time so far that the inputs were outside the trained region."""
        return self.outside_time / self.elapsed if self.elapsed > 0.0 else float(self.outside)

    def estimate(self, t: float, z: Sequence[float]) -> float:
        """x̂_Hd at time t for the model's inputs z (in the order of ``input_names``)."""
        self.outside = not self.model.inside(z)
        if self.observer is not None:
            raw = self.observer.estimate(t, z[0], z[1])
        elif self.adapt_gain > 0.0:
            k_f, k_x = self.input_names.index("f"), self.input_names.index("x")
            self._basis, slope = self.model.basis_and_slope(z, k_f)
            raw = sum(map(operator.mul, self.weights, self._basis))
            x_hat_f = sum(map(operator.mul, self.weights, slope))  # ∂x̂/∂f = −1/K̂_H
            self._residual = raw - z[k_x] - z[k_f] * min(x_hat_f, 0.0)  # a negative stiffness is read as none
        else:
            raw = self.model.predict_one(z)
        if not math.isfinite(raw):
            raise ValueError(f"the estimate is not finite at t = {t:.9g} s for inputs {dict(zip(self.input_names, z))}")
        low, high = self.current_bounds
        x_hat = min(max(raw, low), high)
        self.clamped = x_hat != raw
        self._position = z[self.input_names.index("x")] if self.adapt_gain > 0.0 else None
        return x_hat

    def identify_online(self, f: float, x: float, h: float) -> None:
        """Give the online identification the sample of the step just committed (the measured force and position
        along the axis); the observer inverts what it makes of the limb from the next estimate on."""
        if self.limb_identification is None:
            return
        observer = self.observer
        if self.limb_identification.update(f, x, observer.model.K(x), h):
            observer.M_H, observer.C_H, observer.stiffness_scale = self.limb_identification.theta

    def velocity(self, x_dot: float) -> float:
        """ẋ̂_Hd of the last estimate, ẋ − ŷ̇: the measured velocity less the observer's limb velocity relative to
        the intention (a limb model's observer only: the paper's static map has no state to give ŷ̇ from)."""
        if self.observer is None:
            raise ValueError("the estimate's velocity needs a limb model's observer (the paper's network gives none)")
        return x_dot - self.observer.y_dot

    def led(self, x_hat: float, x_dot: float, lead_time: float) -> float:
        """The estimate ``lead_time`` seconds ahead, x̂_Hd + lead_time · ẋ̂_Hd, within the estimate's bounds.

        What the robot does with the estimate comes late: the reference filter lags it by 2ζ/ω_f (4 ms at
        500 rad/s) and the sensors' delay has made it late already (2 ms). The residual force is the identified
        limb's impedance times the robot's lag behind the estimate (f = Ẑ_H (x − x̂_Hd), the observer's own equation),
        so a stiffer person pays more for the same lag; leading the estimate by the lags the robot knows removes it to
        first order (docs/real-robot.md, "People as they vary")."""
        if not (lead_time >= 0.0 and math.isfinite(lead_time)):
            raise ValueError(f"the lead time must be a non-negative number of seconds, got {lead_time!r}")
        if lead_time == 0.0:
            return x_hat
        low, high = self.current_bounds
        return min(max(x_hat + lead_time * self.velocity(x_dot), low), high)

    @property
    def current_bounds(self) -> tuple[float, float]:
        """The estimate's bounds now: the trained intentions widened by the margin and, while the network adapts,
        the positions the person has taken the robot to, widened alike. An adapting network learns where the
        person leads past its data, and may lead the robot by the margin wherever the person has led it (no
        further: an estimate that overshoots the intention meets the person's force, and r, pulling it back)."""
        if self.bounds is None:
            return -math.inf, math.inf
        if self.reached is None:
            return self.bounds
        return min(self.bounds[0], self.reached[0] - self.margin), max(self.bounds[1], self.reached[1] + self.margin)

    def commit(self, h: float) -> None:
        """Keep the state of the last estimate and account the step of h seconds after it."""
        if self.observer is not None:
            self.observer.commit()
        if self._position is not None:
            x = self._position
            self.reached = (x, x) if self.reached is None else (min(self.reached[0], x), max(self.reached[1], x))
        if h <= 0.0:
            return
        self.elapsed += h
        self.outside_time += h if self.outside else 0.0
        if self.adapt_gain > 0.0 and self._basis is not None and not self.clamped:
            gain, leak = h * self.adapt_gain * self._residual, h * self.adapt_leak
            self.weights = [
                w - gain * s - leak * (w - w0) for w, s, w0 in zip(self.weights, self._basis, self.offline_weights)
            ]

    def state(self) -> dict:
        """What an FMU state must carry to resume exactly here."""
        return {
            "observer": None if self.observer is None else self.observer.state(),
            "weights": list(self.weights),
            "outside_time": self.outside_time,
            "elapsed": self.elapsed,
            "reached": None if self.reached is None else list(self.reached),
            "limb": None if self.limb_identification is None else self.limb_identification.state(),
        }

    def restore(self, state: dict) -> None:
        if self.observer is not None:
            self.observer.restore(state["observer"])
        self.weights = [float(w) for w in state["weights"]]
        self.outside_time, self.elapsed = float(state["outside_time"]), float(state["elapsed"])
        reached = state.get("reached")
        self.reached = None if reached is None else (float(reached[0]), float(reached[1]))
        if self.limb_identification is not None and state.get("limb") is not None:
            self.limb_identification.restore(state["limb"])
            self.observer.M_H, self.observer.C_H, self.observer.stiffness_scale = self.limb_identification.theta
        self._basis, self._position = None, None


class PositionObserver:
    """The position along the axis between encoder counts: predicted from the measured velocity over the step,
    corrected toward the encoders' reading at ``bandwidth`` Hz (a complementary filter; 0: the reading itself).

    Encoders give s in steps of a count; the estimate x̂_Hd = s − ŷ would step with it, and the controller's reference
    filter turn each step into an acceleration the person feels (docs/real-robot.md). The velocity (a
    tachometer's or an observer's, components/sensor.py) does not step, so the prediction carries the position
    between counts and the correction only removes its drift: below ``bandwidth`` the estimate follows the reading,
    above it the velocity. With exact readings and a velocity consistent with them the estimate is the reading to
    within the prediction's error held by the correction: ½ h² |s̈| per step over the correction's gain per step,
    about ½ h |s̈| / (2π bandwidth), of order h (5e-6 m at 1 ms, 5 Hz and 0.4 m/s²)."""

    def __init__(self, bandwidth: float) -> None:
        if not (math.isfinite(bandwidth) and bandwidth >= 0.0):
            raise ValueError(f"the position observer's bandwidth must be finite and not negative, not {bandwidth!r}")
        self.bandwidth = float(bandwidth)
        self.committed: tuple[float, float] | None = None  # (the estimate at the last sample, the step since)

    def estimate(self, s: float, s_dot: float) -> float:
        """The position now, from the reading ``s`` and the velocity ``s_dot`` (the same for repeated calls)."""
        if self.bandwidth <= 0.0 or self.committed is None:
            return s
        before, h = self.committed
        predicted = before + h * s_dot
        return predicted + (1.0 - math.exp(-2.0 * math.pi * self.bandwidth * h)) * (s - predicted)

    def commit(self, s: float, s_dot: float, h: float) -> None:
        """Keep the estimate of these inputs for the step of ``h`` seconds that follows."""
        self.committed = (self.estimate(s, s_dot), float(h))

    def state(self) -> list[float] | None:
        return None if self.committed is None else list(self.committed)

    def restore(self, state: list[float] | None) -> None:
        self.committed = None if state is None else (float(state[0]), float(state[1]))
