"""The human limb of eq. (8) along the interaction axis; its intentions x_Hd(t) are :mod:`components.intentions`'.

    M_H (s̈ − s̈_Hd) + C_H (ṡ − ṡ_Hd) + K_H(s) (s − s_Hd) = f              (eq. 8, 1-D along the axis)

The paper's simulation keeps only the spring, with a position-dependent stiffness "sin x (x − x_Hd) = f"
(Section 5.1). Its numbers are in a length unit that cannot be metres on this arm; :class:`PaperSineStiffness` maps
them (design notes §1): the paper coordinate is ξ = offset + s/L, so f = sin(offset + s/L) (s − s_Hd) / L.
Sign: f is the force of eq. (8); the robot feels −f (eq. 5), so the human pulls the robot toward s_Hd.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

# the intentions, by the names they had here (the FMU and the tests say human.Sine)
from .intentions import (  # noqa: F401
    Constant,
    Engaging,
    MinimumJerkReaches,
    Sine,
    SumOfSines,
    Switched,
    TableTrajectory,
    Trajectory,
    minimum_jerk_blend,
)

# ---------------------------------------------------------------------------------------------------------------
# Stiffness laws G_H(x) of eq. (8)
# ---------------------------------------------------------------------------------------------------------------


class Stiffness(Protocol):
    """A position-dependent stiffness K_H(s) in N/m."""

    def __call__(self, s: float) -> float: ...


@dataclass(frozen=True)
class PaperSineStiffness:
    """K_H(s) = scale · sin(offset + s/L) / L: the paper's "sin x" law (Section 5.1) in metres (design notes §1).

    The law is a stiffness only while sin(offset + s/L) > 0, that is for −offset·L < s < (π − offset)·L
    (−0.1 m to 0.214 m with the defaults); :meth:`__call__` raises outside, where the paper's human would push away
    from its own intention.
    """

    length_unit: float = 0.1  # m per paper length unit (L)
    offset: float = 1.0  # paper coordinate at s = 0
    scale: float = 1.0  # multiplies the whole law: a stiffer (>1) or softer (<1) person

    def __post_init__(self) -> None:
        if not (self.length_unit > 0.0 and math.isfinite(self.length_unit)):
            raise ValueError(f"stiffness length_unit must be a positive number of metres, got {self.length_unit!r}")
        if not (self.scale > 0.0 and math.isfinite(self.scale)):
            raise ValueError(f"stiffness scale must be positive, got {self.scale!r}")

    @staticmethod
    def scale_for(stiffness_at_rest: float, length_unit: float, offset: float = 1.0) -> float:
        """The scale that makes K_H(0) = scale · sin(offset)/L equal ``stiffness_at_rest`` (N/m)."""
        at_rest = math.sin(offset) / length_unit
        if not (stiffness_at_rest > 0.0 and math.isfinite(stiffness_at_rest)):
            raise ValueError(f"the stiffness at rest must be a positive number of N/m, got {stiffness_at_rest!r}")
        if not at_rest > 0.0:
            raise ValueError(f"the law sin({offset} + s/L)/L is no spring at s = 0: no scale gives it a stiffness")
        return stiffness_at_rest / at_rest

    def __call__(self, s: float) -> float:
        k = self.scale * math.sin(self.offset + s / self.length_unit) / self.length_unit
        if not k > 0.0:
            raise ValueError(
                f"human stiffness sin({self.offset} + s/L)/L is not positive at s = {s:.6g} m: the arm has left the "
                f"range ({-self.offset * self.length_unit:.4g}, {(math.pi - self.offset) * self.length_unit:.4g}) m "
                "where the paper's law is a spring"
            )
        return k


@dataclass(frozen=True)
class ConstantStiffness:
    """K_H(s) = k, a linear spring."""

    k: float = 8.0  # N/m

    def __post_init__(self) -> None:
        if not (self.k > 0.0 and math.isfinite(self.k)):
            raise ValueError(f"constant stiffness must be positive, got {self.k!r}")

    def __call__(self, s: float) -> float:
        return self.k


# ---------------------------------------------------------------------------------------------------------------
# The limb (eq. 8)
# ---------------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class HumanLimb:
    """The human limb along the interaction axis: M_H, C_H constant, K_H(s) position-dependent (eq. 8).

    The defaults are the paper's simulation: spring only (M_H = C_H = 0), "sin x" stiffness, x_Hd = 1 + 0.5 sin 2t
    (case 1) mapped to metres.
    """

    stiffness: Stiffness = field(default_factory=PaperSineStiffness)
    M_H: float = 0.0  # kg
    C_H: float = 0.0  # N s/m
    trajectory: Trajectory = field(default_factory=lambda: Sine(0.0, 0.05, 2.0, 0.0))

    def __post_init__(self) -> None:
        for name in ("M_H", "C_H"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"human {name} must be finite and non-negative, got {value!r}")

    def force(self, t: float, s: float, s_dot: float, s_ddot: float = 0.0) -> float:
        """The interaction force f of eq. (8) at time t for the axis position, velocity and acceleration."""
        s_Hd, s_Hd_dot, s_Hd_ddot = self.trajectory.evaluate(t)
        return interaction_force(s, s_dot, s_ddot, s_Hd, s_Hd_dot, s_Hd_ddot, self.stiffness(s), self.M_H, self.C_H)


def interaction_force(
    s: float,
    s_dot: float,
    s_ddot: float,
    s_Hd: float,
    s_Hd_dot: float,
    s_Hd_ddot: float,
    K_H: float,
    M_H: float = 0.0,
    C_H: float = 0.0,
) -> float:
    """f = M_H (s̈ − s̈_Hd) + C_H (ṡ − ṡ_Hd) + K_H (s − s_Hd), eq. (8)."""
    return M_H * (s_ddot - s_Hd_ddot) + C_H * (s_dot - s_Hd_dot) + K_H * (s - s_Hd)


def static_intention(f: float, s: float, stiffness: Stiffness) -> float:
    """s_Hd = s − f / K_H(s): eq. (8) solved for the intention when M_H = C_H = 0 (the paper's simulation).

    This is the function the estimator has to learn (design notes §2): it depends on f and s only.
    """
    return s - f / stiffness(s)
