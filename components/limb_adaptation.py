"""The limb of eq. (8) identified online, from the force and the motion alone, for a robot another person takes over.

The training identifies the limb with the intention known (:mod:`components.limb_identification`). Online it is not,
but a person's intention is slow: minimum-jerk reaches and movements of a hertz or less. Above that band, eq. (8)
holds without it: band-passed, x_Hd is gone and

    f_B = M_H ẍ_B + C_H ẋ_B + κ K̂_H(x) x_B                              (eq. 8 in the band, K_H(x) = κ K̂_H(x))

with every signal through the same band-pass B (the stiffness shape K̂_H(x) of the training kept, its scale κ
adapted: the position changes the stiffness slowly next to the band). Recursive least squares with forgetting
(memory ``memory`` seconds) gives θ = (M_H, C_H, κ) from the samples.

When the model is right the robot follows the person so closely that little is left in the band, and that little
is mostly the intention's residue there (a reach's onset), which the regression would read as a softer limb. So the
update has a dead zone: it learns only from samples whose band force the model mispredicts by more than
``dead_zone`` newtons, and only the part beyond it. A model wrong enough for its person makes the loop oscillate
near the model's own natural frequency (measured, docs/real-robot.md "A shared robot": a model of 300 N/m, 1.5 kg,
10 N s/m held by a 0.8 kg person of 600 N/m or of 30 N s/m, at 1.5-2.9 Hz); that oscillation and its harmonics in the
band are the excitation, the model learns from them, and the oscillation stops. It need not end at the person's
limb: the residual force is the model's impedance times the robot's lag, so a model that keeps the loop still is
enough. θ is projected onto M_H, C_H ≥ 0 and κ ≥ ``KAPPA_FLOOR``.

Plain Python: the estimator FMU runs it. Each filter is a first-order section advanced by its exact zero-order hold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

#: the band, Hz: above the intentions' (the held-out reaches' spectrum is below 10⁻⁴ of its peak from 5 Hz on, the
#: sines are at most 0.8 Hz) and well below the sampling and the force sensor's 500 Hz
BAND_LOW_HZ, BAND_HIGH_HZ = 5.0, 50.0
#: the least stiffness scale: a limb is never taken for less than a tenth of the trained one's stiffness
KAPPA_FLOOR = 0.1
#: the initial confidence: θ's covariance starts at these variances (kg², (N s/m)², 1): the trained values are a
#: guess at another person, good to a factor of a few
INITIAL_VARIANCE = (1.0, 100.0, 1.0)
#: the filters' settling, in time constants 1/ω_l of the high-pass: 0.16 s (measured on a robot trained at 150 N/m,
#: 0.8 kg, 30 N s/m and taken over by 600 N/m, 2.5 kg, 5 N s/m: waiting 10 of them, 0.32 s, let the oscillation grow
#: to 110 N before the model learnt from it; 5 held it to 63 N)
SETTLING_TIMES = 5.0


class BandPass:
    """B(s) = (s/(s + ω_l))³ ω_h/(s + ω_h): three first-order high-passes at ω_l, then a first-order low-pass at ω_h.

    The high-pass is of third order because the intention is in the position at amplitudes a hundred times the
    band's: a sum of sines of 0.12 m at 0.41 Hz leaves 0.12 (0.41/5)³ = 0.07 mm above 5 Hz, where a first order would
    leave 10 mm, and the regression would read the intention's residue as a softer limb. :meth:`sample` returns the
    output y and its exact derivative ẏ = ω_h (u_hp − y) (the low-pass's), then advances the sections over the step
    with the input held. It starts as if the input had been at its first value for ever (output zero): a start from
    zero would read the first sample as a step."""

    HIGH_PASS_ORDER = 3

    def __init__(self, low_hz: float = BAND_LOW_HZ, high_hz: float = BAND_HIGH_HZ) -> None:
        if not (0.0 < low_hz < high_hz and math.isfinite(high_hz)):
            raise ValueError(f"the band must be 0 < low < high, got {low_hz!r}, {high_hz!r} Hz")
        self.omega_low, self.omega_high = 2.0 * math.pi * low_hz, 2.0 * math.pi * high_hz
        self.slow: list[float] | None = None  # each high-pass's low-pass state (its input's slow part)
        self.output = 0.0  # the low-pass's state, y
        self._decay: dict[float, tuple[float, float]] = {}

    def sample(self, u: float, h: float) -> tuple[float, float]:
        if self.slow is None:  # at rest before: each section's slow part is its (constant) input, 0 after the first
            self.slow = [u] + [0.0] * (self.HIGH_PASS_ORDER - 1)
        inputs, fast = [], u
        for slow in self.slow:
            inputs.append(fast)
            fast = fast - slow
        y, y_dot = self.output, self.omega_high * (fast - self.output)
        if h > 0.0:
            decay = self._decay.get(h)
            if decay is None:
                decay = self._decay[h] = (math.exp(-self.omega_low * h), math.exp(-self.omega_high * h))
            low, high = decay
            self.slow = [low * slow + (1.0 - low) * v for slow, v in zip(self.slow, inputs)]
            self.output = high * self.output + (1.0 - high) * fast
        return y, y_dot

    def state(self) -> list | None:
        return [None if self.slow is None else list(self.slow), self.output]

    def restore(self, state: Sequence) -> None:
        self.slow = None if state[0] is None else [float(v) for v in state[0]]
        self.output = float(state[1])


@dataclass
class LimbEstimate:
    """θ = (M_H, C_H, κ): the limb's mass, damping and the scale of the trained stiffness shape."""

    M_H: float
    C_H: float
    kappa: float


class OnlineLimbIdentification:
    """θ = (M_H, C_H, κ) of eq. (8) in the band, by recursive least squares with forgetting and a dead zone.

    The band's velocity and acceleration are central differences of the band-passed position, so that every
    regressor is the same sampled filter of the same samples (the sampled filter does not commute with a derivative
    taken of another channel: a band-passed velocity differed from the band-passed position's derivative by 16 % at
    9 Hz); the sample regressed is therefore the one before the last."""

    def __init__(
        self,
        M_H: float,
        C_H: float,
        memory: float,
        dead_zone: float,
        band: tuple[float, float] = (BAND_LOW_HZ, BAND_HIGH_HZ),
    ) -> None:
        if not (memory > 0.0 and math.isfinite(memory)):
            raise ValueError(f"the online identification's memory must be a positive number, got {memory!r}")
        if not (dead_zone >= 0.0 and math.isfinite(dead_zone)):  # 0: it learns from every band force
            raise ValueError(f"the online identification's dead_zone must be 0 or more, got {dead_zone!r}")
        self.memory, self.dead_zone = float(memory), float(dead_zone)
        self.theta = [float(M_H), float(C_H), 1.0]
        self.P = [[INITIAL_VARIANCE[i] if i == j else 0.0 for j in range(3)] for i in range(3)]
        self.filters = {name: BandPass(*band) for name in ("f", "x")}
        self.recent: list[tuple[float, float, float]] = []  # (f_B, x_B, K̂_H) of the last samples
        self.updates = 0  # samples learnt from (outside the dead zone)
        # the filters start as if their inputs had been constant before, which a moving limb's were not: their
        # start transients obey no eq. (8) (measured: 3 N of misfit in the first 0.3 s, which sent κ to its floor)
        self.settling = SETTLING_TIMES / self.filters["f"].omega_low  # s, learning nothing before it
        self.elapsed = 0.0

    @property
    def estimate(self) -> LimbEstimate:
        return LimbEstimate(*self.theta)

    def update(self, f: float, x: float, stiffness: float, h: float) -> bool:
        """Take one sample of the force and the position along the axis (``stiffness``: the trained K̂_H at x) at
        the step ``h``; True when θ changed."""
        if not h > 0.0:
            return False
        sample = (self.filters["f"].sample(f, h)[0], self.filters["x"].sample(x, h)[0], stiffness)
        self.elapsed += h
        if self.elapsed < self.settling:
            return False
        self.recent.append(sample)
        if len(self.recent) < 3:
            return False
        (_, x0, _), (f_b, x_b, k_b), (_, x2, _) = self.recent[-3:]
        del self.recent[0]
        phi = ((x2 - 2.0 * x_b + x0) / (h * h), (x2 - x0) / (2.0 * h), k_b * x_b)
        theta, P = self.theta, self.P
        error = f_b - (phi[0] * theta[0] + phi[1] * theta[1] + phi[2] * theta[2])
        if not abs(error) > self.dead_zone:
            return False
        forget = math.exp(-h / self.memory)
        P_phi = [P[i][0] * phi[0] + P[i][1] * phi[1] + P[i][2] * phi[2] for i in range(3)]
        denominator = forget + phi[0] * P_phi[0] + phi[1] * P_phi[1] + phi[2] * P_phi[2]
        gain = [p / denominator for p in P_phi]
        # only the part of the error beyond the dead zone is learnt (the dead-zone law: noise-sized errors move nothing)
        learnt = error - math.copysign(self.dead_zone, error)
        theta = [t + g * learnt for t, g in zip(theta, gain)]
        self.theta = [max(theta[0], 0.0), max(theta[1], 0.0), max(theta[2], KAPPA_FLOOR)]
        self.P = [[(P[i][j] - gain[i] * P_phi[j]) / forget for j in range(3)] for i in range(3)]
        self.updates += 1
        return True

    def state(self) -> dict:
        return {
            "theta": list(self.theta),
            "P": [list(row) for row in self.P],
            "updates": self.updates,
            "elapsed": self.elapsed,
            "recent": [list(r) for r in self.recent],
            "filters": {name: band.state() for name, band in self.filters.items()},
        }

    def restore(self, state: dict) -> None:
        self.theta = [float(v) for v in state["theta"]]
        self.P = [[float(v) for v in row] for row in state["P"]]
        self.updates = int(state["updates"])
        self.elapsed = float(state["elapsed"])
        self.recent = [tuple(float(v) for v in r) for r in state["recent"]]
        for name, band in self.filters.items():
            band.restore(state["filters"][name])
