"""FMU adapter of the human limb with the full mass-damper-spring model of eq. (8): M_H and C_H not zero.

The same ports as PhriHuman, so that a scenario swaps it in by naming it. Its force uses the arm's acceleration
x_ddot, which the arm FMU gives from the previous step (no feedthrough, so no algebraic loop through the limb's
inertia). The defaults M_H = 0.05 kg, C_H = 0.3 N s/m are an example, not the paper's (the paper keeps the spring
only): with the mapped stiffness of 8.4 N/m they give the limb a natural frequency of 13 rad/s, damping ratio 0.23.
"""

from __future__ import annotations

from phri_human import PhriHuman


class PhriHumanFull(PhriHuman):
    """Human limb: M_H(ẍ − ẍ_Hd) + C_H(ẋ − ẋ_Hd) + K_H(x)(x − x_Hd) = f (eq. 8) with inertia and damping."""

    description = "phri-cosim human limb, the full mass-damper-spring model of eq. (8) (Ge, Li, He)"

    def default_limb_dynamics(self) -> tuple[float, float]:
        return 0.05, 0.3  # M_H (kg), C_H (N s/m)
