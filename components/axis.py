"""The interaction axis: the one Cartesian direction along which the human and the robot interact (Section 5.1).

The paper limits the interaction "to one direction" without saying which. The project's default is the unit axis
tangent to the arm's reach circle at its initial end-effector point (design notes §1): the arm moves freely along it
in both directions from q0, which lies 14 mm inside the 0.4 m reach. The axis coordinate is s = d · (x − origin).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence


@dataclass(frozen=True)
class InteractionAxis:
    """A line through ``origin`` (m) along the unit vector ``direction``."""

    origin: tuple[float, float]
    direction: tuple[float, float]

    def __post_init__(self) -> None:
        values = (*self.origin, *self.direction)
        if len(self.origin) != 2 or len(self.direction) != 2 or not all(math.isfinite(v) for v in values):
            raise ValueError(f"interaction axis needs finite 2-D origin and direction, got {self}")
        norm = math.hypot(*self.direction)
        if norm < 1e-12:
            raise ValueError("interaction axis direction must not be the zero vector")
        # normalise so that s is a length in metres whatever the caller wrote
        object.__setattr__(self, "direction", (self.direction[0] / norm, self.direction[1] / norm))

    @classmethod
    def tangent_at(cls, x0: Sequence[float]) -> "InteractionAxis":
        """The axis through x0 tangent to the circle about the base through x0 (counter-clockwise direction)."""
        r = math.hypot(float(x0[0]), float(x0[1]))
        if r < 1e-12:
            raise ValueError("no tangent direction at the arm's base")
        return cls(origin=(float(x0[0]), float(x0[1])), direction=(-float(x0[1]) / r, float(x0[0]) / r))

    @property
    def normal(self) -> tuple[float, float]:
        """The unit vector across the axis (direction rotated by +90°)."""
        return (-self.direction[1], self.direction[0])

    def coordinate(self, x: Sequence[float]) -> float:
        """s = d · (x − origin), in metres."""
        return self.direction[0] * (float(x[0]) - self.origin[0]) + self.direction[1] * (float(x[1]) - self.origin[1])

    def component(self, v: Sequence[float]) -> float:
        """d · v for a velocity, acceleration or force vector (no origin shift)."""
        return self.direction[0] * float(v[0]) + self.direction[1] * float(v[1])

    def point(self, s: float) -> tuple[float, float]:
        """The Cartesian point at axis coordinate s."""
        return (self.origin[0] + s * self.direction[0], self.origin[1] + s * self.direction[1])

    def vector(self, magnitude: float) -> tuple[float, float]:
        """A Cartesian vector of the given signed magnitude along the axis."""
        return (magnitude * self.direction[0], magnitude * self.direction[1])
