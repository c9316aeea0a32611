"""FMU adapter of the interaction controller (components.controllers, eqs. 13-18).

Two modes (Fig. 2 of the paper):
- ``impedance`` (training): x_d from the impedance model of eq. (13), driven by the measured force f;
- ``intention`` (predicting): x_d from the estimated intention x̂_Hd through the reference filter.
In both, the computed-torque law of eqs. (14)-(15), or with ``adaptive`` the law of eqs. (17)-(18), gives τ = Jᵀ u.
The torque is feedthrough: it uses the measurements of the same instant.
"""

from __future__ import annotations

from components import arm, controllers
from phri_fmu_base import PhriSlave

MODES = ("impedance", "intention")
#: The reference's limits in mode 'intention': ISO 10218-1's 250 mm/s for hand guiding, and 20 m/s², above the
#: 18.8 m/s² of case 1's first milliseconds (the filter, at rest, catching an intention that starts at 0.1 m/s), so
#: the paper's cases run as without limits. Whatever the estimate does, the arm is not asked for more.
MAX_REFERENCE_SPEED = 0.25  # m/s
MAX_REFERENCE_ACCELERATION = 20.0  # m/s²


class PhriController(PhriSlave):
    """Interaction controller: impedance model or intention following, computed torque or adaptive law."""

    description = "phri-cosim interaction controller: impedance (13), computed torque (14-16), adaptive (17-18)"
    author = "phri-cosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        model = arm.PAPER_ARM
        x0 = arm.forward_kinematics(arm.PAPER_Q0)
        self.axis_parameters()
        self.mode = "impedance"
        self.adaptive = False
        self.K, self.gamma, self.Gamma = 50.0, 20.0, 0.5
        self.M_d, self.C_d, self.G_d = 0.1, 1.0, 0.0  # the paper's 0.01, 0.1 per paper length unit L = 0.1 m
        self.filter_omega, self.filter_zeta = 300.0, 1.0
        self.max_reference_speed, self.max_reference_acceleration = MAX_REFERENCE_SPEED, MAX_REFERENCE_ACCELERATION
        self.reference_limited = 0.0
        self.m1, self.m2, self.l1, self.l2 = model.m1, model.m2, model.l1, model.l2
        self.I1, self.I2, self.lc1, self.lc2 = model.I1, model.I2, model.lc1, model.lc2
        self.theta_hat0 = list(model.theta())
        self.x_0 = list(x0)
        self.q, self.q_dot = list(arm.PAPER_Q0), [0.0, 0.0]
        self.x, self.x_dot = list(x0), [0.0, 0.0]
        self.f = [0.0, 0.0]
        self.x_hat_Hd = 0.0
        self.tau, self.u, self.e = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
        self.x_d, self.x_d_dot, self.x_d_ddot = list(x0), [0.0, 0.0], [0.0, 0.0]
        self.theta_hat = list(self.theta_hat0)

        self.discrete(
            "string",
            "mode",
            "parameter",
            "'impedance' (training) or 'intention' (x_d = estimated x_Hd)",
            get=lambda: self.mode,
            set=lambda v: setattr(self, "mode", str(v)),
        )
        self.discrete(
            "boolean",
            "adaptive",
            "parameter",
            "use the adaptive law of eqs. (17)-(18)",
            get=lambda: self.adaptive,
            set=lambda v: setattr(self, "adaptive", bool(v)),
        )
        for name, unit, text in [
            ("K", "N.s/m", "gain K of eq. (14), K·I"),
            ("gamma", "1/s", "γ of eq. (15)"),
            ("Gamma", "1", "adaptation gain Γ of eq. (18), Γ·I"),
            ("M_d", "kg", "desired inertia of eq. (13), M_d·I"),
            ("C_d", "N.s/m", "desired damping of eq. (13)"),
            ("G_d", "N/m", "desired stiffness of eq. (13)"),
            ("filter_omega", "rad/s", "bandwidth of the reference filter on x̂_Hd"),
            ("filter_zeta", "1", "damping ratio of the reference filter"),
            ("max_reference_speed", "m/s", "bound on |x_d_dot| in mode 'intention'"),
            ("max_reference_acceleration", "m/s2", "bound on |x_d_ddot| in mode 'intention'"),
            ("m1", "kg", "model: mass of link 1"),
            ("m2", "kg", "model: mass of link 2"),
            ("l1", "m", "model: length of link 1"),
            ("l2", "m", "model: length of link 2"),
            ("I1", "kg.m2", "model: inertia of link 1"),
            ("I2", "kg.m2", "model: inertia of link 2"),
            ("lc1", "m", "model: joint 1 to centre of mass 1"),
            ("lc2", "m", "model: joint 2 to centre of mass 2"),
        ]:
            self.real(
                name,
                "parameter",
                unit,
                text,
                get=lambda n=name: getattr(self, n),
                set=lambda v, n=name: setattr(self, n, float(v)),
                minimum=0.0,
            )  # every gain, mass, length and limit is non-negative
        self.vector("theta_hat0", "parameter", "kg.m2", "initial estimate of θ (Property 3)", self.theta_hat0)
        self.vector("x_0", "parameter", "m", "rest position x_0 of eq. (13)", self.x_0)
        self.vector("q", "input", "rad", "joint angles", self.q)
        self.vector("q_dot", "input", "rad/s", "joint velocities", self.q_dot)
        self.vector("x", "input", "m", "end-effector position", self.x)
        self.vector("x_dot", "input", "m/s", "end-effector velocity", self.x_dot)
        self.vector("f", "input", "N", "measured interaction force", self.f)
        self.real(
            "x_hat_Hd",
            "input",
            "m",
            "estimated intention along the axis (mode 'intention')",
            get=lambda: self.x_hat_Hd,
            set=lambda v: setattr(self, "x_hat_Hd", float(v)),
        )
        every_input = None
        self.vector("tau", "output", "N.m", "joint torques τ = Jᵀ u", self.tau, depends_on=every_input)
        self.vector("u", "output", "N", "operational-space command, eq. (14) or (17)", self.u, depends_on=every_input)
        self.vector("e", "output", "m", "tracking error e = x_d − x", self.e, depends_on=["x[1]", "x[2]"])
        self.vector("x_d", "output", "m", "desired trajectory", self.x_d)
        self.vector("x_d_dot", "output", "m/s", "desired velocity", self.x_d_dot)
        self.vector(
            "x_d_ddot", "output", "m/s2", "desired acceleration", self.x_d_ddot, depends_on=["f[1]", "f[2]", "x_hat_Hd"]
        )
        self.vector("theta_hat", "output", "kg.m2", "estimate θ̂ of the adaptive law", self.theta_hat)
        self.real(
            "reference_limited",
            "output",
            "1",
            "1 when the last reference step was speed- or acceleration-limited, else 0",
            get=lambda: self.reference_limited,
            depends_on=["x_hat_Hd"],
        )

        self.declare_evaluation_count()

    def setup(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        self.model = arm.ArmParameters(self.m1, self.m2, self.l1, self.l2, self.I1, self.I2, self.lc1, self.lc2)
        self.axis = self.make_axis()
        rest = tuple(self.x_0)
        self._rest = rest
        if self.mode == "impedance":
            self.reference = controllers.ImpedanceModel(self.M_d, self.C_d, self.G_d, rest)
        else:
            self.reference = controllers.ReferenceFilter(
                self.filter_omega, rest, self.filter_zeta, self.max_reference_speed, self.max_reference_acceleration
            )
        self.law = (
            controllers.AdaptiveController(self.theta_hat0, self.Gamma, self.K, self.gamma, self.model)
            if self.adaptive
            else None
        )
        self._last_step: float | None = None  # the communication step, known from the first doStep on

    def _reference_input(self) -> tuple[float, float]:
        return self.axis.point(self.x_hat_Hd)

    def compute_outputs(self) -> None:
        f = self.f
        if self.mode == "impedance":
            x_d_ddot = self.reference.acceleration(f, self._rest)
        elif self._last_step is None:
            x_d_ddot = self.reference.acceleration(self._reference_input())
        else:
            # held over the coming step: the filter's mean acceleration, not its peak (see ReferenceFilter)
            x_d_ddot = self.reference.step_acceleration(self._reference_input(), self._last_step)
        if self.mode == "intention":
            self.reference_limited = 1.0 if self.reference.limited else 0.0
        x_d, x_d_dot = self.reference.position, self.reference.velocity
        if self.law is None:
            out = controllers.model_based_control(
                self.q, self.q_dot, self.x, self.x_dot, x_d, x_d_dot, x_d_ddot, f, self.K, self.gamma, self.model
            )
        else:
            out = self.law.control(self.q, self.q_dot, self.x, self.x_dot, x_d, x_d_dot, x_d_ddot, f)
            self.theta_hat[:] = self.law.theta_hat
        self.tau[:] = out.tau
        self.u[:] = out.u
        self.e[:] = out.e
        self.x_d[:] = x_d
        self.x_d_dot[:] = x_d_dot
        self.x_d_ddot[:] = x_d_ddot

    def advance(self, t: float, h: float) -> None:
        self._last_step = h if h > 0.0 else self._last_step
        if self.mode == "impedance":
            self.reference.advance(h, self.f, self._rest)
        else:
            self.reference.advance(h, self._reference_input())
        if self.law is not None:
            self.law.advance(h)
            self.theta_hat[:] = self.law.theta_hat

    def advance_reads_outputs(self) -> bool:
        return self.law is not None  # the adaptive law's step (eq. 18) uses Y and r of the current inputs

    def hidden_state(self) -> dict:
        state = {
            "x_d": list(self.reference.position),
            "x_d_dot": list(self.reference.velocity),
            "last_step": self._last_step,
            "r_before": getattr(self.reference, "reference_before", None),
        }
        if self.law is not None:
            state["theta_hat"] = list(self.law.theta_hat)
        return state

    def restore_hidden_state(self, state: dict) -> None:
        self.reference.position = [float(v) for v in state["x_d"]]
        self.reference.velocity = [float(v) for v in state["x_d_dot"]]
        if isinstance(self.reference, controllers.ReferenceFilter):
            before = state.get("r_before")
            self.reference.reference_before = None if before is None else [float(v) for v in before]
        self._last_step = state["last_step"]
        if self.law is not None:
            self.law.theta_hat = [float(v) for v in state["theta_hat"]]
            self.theta_hat[:] = self.law.theta_hat
