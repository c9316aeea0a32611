"""FMU adapter of the 2-DOF robot arm (components.arm, eqs. 1-7, 19-21).

Inputs τ (joint torques) and f (the human's force at the end effector, eq. 4) are held over each step; the outputs
are the arm's state at the end of the step, so none of them is feedthrough.
"""

from __future__ import annotations

from components import arm, arm_motion
from phri_fmu_base import PhriSlave

#: RK4 substeps per communication step at most (1 µs substeps at a 1 ms step)
MAX_SUBSTEPS = 1000


class PhriArm(PhriSlave):
    """Robot arm: M(q) q̈ + C(q, q̇) q̇ + G(q) = τ − Jᵀ(q) f (eq. 4), integrated by RK4 inside each step."""

    description = "phri-cosim 2-DOF planar robot arm (Ge, Li, He, eqs. 1-7, 19-21)"
    author = "phri-cosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        defaults = arm.PAPER_ARM
        self.m1, self.m2 = defaults.m1, defaults.m2
        self.l1, self.l2 = defaults.l1, defaults.l2
        self.I1, self.I2 = defaults.I1, defaults.I2
        self.lc1, self.lc2 = defaults.lc1, defaults.lc2
        self.q0 = list(arm.PAPER_Q0)
        self.q0_dot = [0.0, 0.0]
        self.substeps = arm.DEFAULT_SUBSTEPS
        self.tau = [0.0, 0.0]
        self.f = [0.0, 0.0]
        self.q = list(self.q0)
        self.q_dot = [0.0, 0.0]
        self.x = list(arm.forward_kinematics(self.q0))
        self.x_dot = [0.0, 0.0]
        self.x_ddot = [0.0, 0.0]
        self.carried_mass = 0.0
        self.carried_direction = [0.0, 0.0]

        for name, unit, text in [
            ("m1", "kg", "mass of link 1"),
            ("m2", "kg", "mass of link 2"),
            ("l1", "m", "length of link 1"),
            ("l2", "m", "length of link 2"),
            ("I1", "kg.m2", "inertia of link 1 about its centre of mass"),
            ("I2", "kg.m2", "inertia of link 2 about its centre of mass"),
            ("lc1", "m", "joint 1 to centre of mass of link 1"),
            ("lc2", "m", "joint 2 to centre of mass of link 2"),
        ]:
            self.real(
                name,
                "parameter",
                unit,
                text,
                get=lambda n=name: getattr(self, n),
                set=lambda v, n=name: setattr(self, n, float(v)),
            )
        self.vector("q0", "parameter", "rad", "initial joint angles", self.q0)
        self.vector("q0_dot", "parameter", "rad/s", "initial joint velocities", self.q0_dot)
        # more would make every step hang for minutes: the bridge refuses a value outside the declared range
        self.discrete(
            "integer",
            "substeps",
            "parameter",
            f"RK4 substeps per communication step (1 to {MAX_SUBSTEPS})",
            get=lambda: self.substeps,
            set=lambda v: setattr(self, "substeps", int(v)),
            minimum=1,
            maximum=MAX_SUBSTEPS,
        )
        self.vector("tau", "input", "N.m", "joint torques", self.tau)
        self.vector("f", "input", "N", "force of the human on the end effector, eq. (4)", self.f)
        self.vector("q", "output", "rad", "joint angles", self.q)
        self.vector("q_dot", "output", "rad/s", "joint velocities", self.q_dot)
        self.vector("x", "output", "m", "end-effector position, eq. (1)", self.x)
        self.vector("x_dot", "output", "m/s", "end-effector velocity, eq. (2)", self.x_dot)
        self.vector(
            "x_ddot",
            "output",
            "m/s2",
            "end-effector acceleration at the end of the last step with its held "
            "inputs, eq. (3) (zero before the first step; no feedthrough)",
            self.x_ddot,
        )

        # declared after every port, so that no port's value reference moves
        self.real(
            "carried_mass",
            "parameter",
            "kg",
            "a limb's mass M_H the end effector carries along "
            "carried_direction, integrated with the arm's own: the force f then holds M_H (dᵀẍ) d with this "
            "arm's x_ddot output (the human reading it), which the arm takes out. It must be the human's M_H, "
            "and carried_direction its axis (0: none)",
            get=lambda: self.carried_mass,
            set=lambda v: setattr(self, "carried_mass", float(v)),
            minimum=0.0,
        )
        self.vector(
            "carried_direction",
            "parameter",
            "1",
            "the unit direction the carried mass moves along (the interaction axis)",
            self.carried_direction,
        )
        self.declare_evaluation_count()

    def setup(self) -> None:
        self.params = arm.ArmParameters(self.m1, self.m2, self.l1, self.l2, self.I1, self.I2, self.lc1, self.lc2)
        self.carried = (
            arm_motion.CarriedMass(self.carried_mass, tuple(self.carried_direction))
            if self.carried_mass > 0.0
            else None
        )
        self.state = arm_motion.ArmState(self.q0[0], self.q0[1], self.q0_dot[0], self.q0_dot[1])
        self.x_ddot[:] = [0.0, 0.0]  # no step yet
        self._publish()

    def advance(self, t: float, h: float) -> None:
        if self.carried is None:
            self.state = arm_motion.integrate(self.state, self.tau, self.f, h, self.params, self.substeps)
        else:
            self.state = arm_motion.integrate_carrying(
                self.state, self.tau, self._without_carried(), h, self.carried, self.params, self.substeps
            )
        self._publish(with_acceleration=True)

    def _without_carried(self) -> tuple[float, float]:
        """f less the carried mass's inertial force M_H (dᵀẍ) d, with the x_ddot this arm published (the human's)."""
        (d1, d2), m = self.carried.direction, self.carried.mass
        along = d1 * self.x_ddot[0] + d2 * self.x_ddot[1]
        return self.f[0] - m * along * d1, self.f[1] - m * along * d2

    def advance_reads_outputs(self) -> bool:
        return False  # its outputs are its state, published by advance

    def _publish(self, with_acceleration: bool = False) -> None:
        s = self.state
        x1, x2, v1, v2, a1, a2 = arm_motion.end_effector_motion(s, self.tau, self.f, self.params)
        if self.carried is not None and with_acceleration:  # the carried mass's acceleration, with the arm's
            f_rest = self._without_carried()
            qdd = arm_motion.joint_acceleration_carrying(s.q, s.q_dot, self.tau, f_rest, self.carried, self.params)
            a1, a2 = arm.end_effector_acceleration(s.q, s.q_dot, qdd, self.params)
        self.q[0], self.q[1], self.q_dot[0], self.q_dot[1] = s.q1, s.q2, s.q1_dot, s.q2_dot
        self.x[0], self.x[1], self.x_dot[0], self.x_dot[1] = x1, x2, v1, v2
        if with_acceleration:  # the acceleration at the end of the step, with the inputs held over it
            self.x_ddot[0], self.x_ddot[1] = a1, a2

    def hidden_state(self) -> dict:
        s = self.state
        return {"q": [s.q1, s.q2], "q_dot": [s.q1_dot, s.q2_dot], "x_ddot": list(self.x_ddot)}

    def restore_hidden_state(self, state: dict) -> None:
        self.state = arm_motion.ArmState(*state["q"], *state["q_dot"])
        self.x_ddot[:] = state["x_ddot"]
        self._publish()
