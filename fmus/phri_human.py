"""FMU adapter of the human limb (components.human, eq. 8) along the interaction axis.

The force f is feedthrough: it depends on the arm's position (and velocity, acceleration when C_H, M_H ≠ 0) at the
same instant. The intention x_Hd and its derivatives depend on time only.
"""

from __future__ import annotations

import math

from components import human, intentions
from phri_fmu_base import PhriSlave

TERMS = 4  # sine terms of the intention: x_Hd = offset + Σ a_k sin(ω_k t + φ_k)


class PhriHuman(PhriSlave):
    """Human limb: M_H(ẍ − ẍ_Hd) + C_H(ẋ − ẋ_Hd) + K_H(x)(x − x_Hd) = f (eq. 8), 1-D along the axis."""

    description = "phri-cosim human limb, eq. (8) with the paper's position-dependent stiffness (Ge, Li, He)"
    author = "phri-cosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        origin = self.axis_parameters()
        self.stiffness_law = "paper_sine"
        self.length_unit, self.stiffness_offset, self.stiffness_scale = 0.1, 1.0, 1.0
        self.stiffness_constant = 8.0
        self.M_H, self.C_H = self.default_limb_dynamics()
        self.trajectory = "sines"
        self.x_Hd_offset = 0.0
        self.x_Hd_amplitude = [0.05] + [0.0] * (TERMS - 1)  # case 1: 1 + 0.5 sin 2t in paper units (L = 0.1 m)
        self.x_Hd_omega = [2.0] + [1.0] * (TERMS - 1)
        self.x_Hd_phase = [0.0] * TERMS
        self.trajectory_file = ""
        self.reach_count = 2
        self.reach_targets = [0.0, 0.15] + [0.0] * (TERMS - 2)
        self.reach_durations = [1.0] * TERMS
        self.reach_pauses = [0.5] * TERMS
        self.x = list(origin)
        self.x_dot = [0.0, 0.0]
        self.x_ddot = [0.0, 0.0]
        self.f = [0.0, 0.0]
        self.x_contact = list(origin)
        self.x_dot_contact = [0.0, 0.0]
        self.f_axis = 0.0
        self.x_axis = 0.0
        self.x_dot_axis = 0.0
        self.x_ddot_axis = 0.0
        self.x_Hd, self.x_Hd_dot, self.x_Hd_ddot = human.Sine(0.0, 0.05, 2.0).evaluate(0.0)  # start values

        self._string(
            "stiffness_law", "'paper_sine': K_H = scale·sin(offset + s/L)/L; 'constant': K_H = stiffness_constant"
        )
        self._scalar("length_unit", "m", "L, metres per paper length unit", minimum=0.0)
        self._scalar("stiffness_offset", "1", "paper coordinate at s = 0")
        self._scalar(
            "stiffness_scale",
            "1",
            "factor on the stiffness law (a stiffer or softer person)",
            minimum=0.0,
            tunable=True,
        )
        self._scalar("stiffness_constant", "N/m", "K_H of the 'constant' law", minimum=0.0, tunable=True)
        self._scalar("M_H", "kg", "inertia of the limb, eq. (8)", minimum=0.0, tunable=True)
        self._scalar("C_H", "N.s/m", "damping of the limb, eq. (8)", minimum=0.0, tunable=True)
        self.discrete(
            "string",
            "trajectory",
            "parameter",
            "'sines': offset + sum of sines; 'table': CSV file trajectory_file; 'reaches': "
            "minimum-jerk moves between reach_targets. Set during a run, the person switches to it "
            "(begun afresh, moved into over switch_blend)",
            get=lambda: self.trajectory,
            set=lambda v: setattr(self, "trajectory", str(v)),
            tunable=True,
        )
        self._scalar("x_Hd_offset", "m", "offset of the intention along the axis", tunable=True)
        self.vector(
            "x_Hd_amplitude", "parameter", "m", "amplitude of each sine term", self.x_Hd_amplitude, tunable=True
        )
        self.vector(
            "x_Hd_omega",
            "parameter",
            "rad/s",
            "angular frequency of each sine term",
            self.x_Hd_omega,
            tunable=True,
        )
        self.vector("x_Hd_phase", "parameter", "rad", "phase of each sine term", self.x_Hd_phase, tunable=True)
        self._string(
            "trajectory_file",
            "CSV with columns time, x_Hd (absolute, or relative to the FMU's resources or the working directory)",
        )
        self.vector("x", "input", "m", "position of the interaction point", self.x)
        self.vector("x_dot", "input", "m/s", "velocity of the interaction point", self.x_dot)
        self.vector("x_ddot", "input", "m/s2", "acceleration of the interaction point (used when M_H > 0)", self.x_ddot)
        feedthrough = [f"{n}[{i}]" for n in ("x", "x_dot", "x_ddot") for i in (1, 2)]
        self.vector("f", "output", "N", "force of eq. (8), exerted on the arm", self.f, depends_on=feedthrough)
        self.real(
            "f_axis",
            "output",
            "N",
            "the force along the axis (the paper's scalar f)",
            get=lambda: self.f_axis,
            depends_on=feedthrough,
        )
        self.real(
            "x_axis",
            "output",
            "m",
            "the arm's position along the axis, s",
            get=lambda: self.x_axis,
            depends_on=["x[1]", "x[2]"],
        )
        # the velocity and acceleration the force was computed with, along the axis: what identifying the limb's
        # M_H and C_H from training data needs (the fit's 'model: limb')
        self.real(
            "x_dot_axis",
            "output",
            "m/s",
            "the arm's velocity along the axis",
            get=lambda: self.x_dot_axis,
            depends_on=["x_dot[1]", "x_dot[2]"],
        )
        self.real(
            "x_ddot_axis",
            "output",
            "m/s2",
            "the arm's acceleration along the axis",
            get=lambda: self.x_ddot_axis,
            depends_on=["x_ddot[1]", "x_ddot[2]"],
        )
        # the position and velocity the force was computed at: a force sensor and an encoder sampled together.
        # A master that delays feedthrough (Jacobi) then still hands the estimator a consistent (f, x) pair.
        self.vector(
            "x_contact",
            "output",
            "m",
            "the position the force f was computed at",
            self.x_contact,
            depends_on=["x[1]", "x[2]"],
        )
        self.vector(
            "x_dot_contact",
            "output",
            "m/s",
            "the velocity the force f was computed at",
            self.x_dot_contact,
            depends_on=["x_dot[1]", "x_dot[2]"],
        )
        self.real("x_Hd", "output", "m", "the human's intention along the axis", get=lambda: self.x_Hd)
        self.real("x_Hd_dot", "output", "m/s", "velocity of the intention", get=lambda: self.x_Hd_dot)
        self.real("x_Hd_ddot", "output", "m/s2", "acceleration of the intention", get=lambda: self.x_Hd_ddot)
        # declared after every port, so that no port's value reference moves
        self.discrete(
            "integer",
            "reach_count",
            "parameter",
            f"targets the reaches visit in turn (2 to {TERMS})",
            get=lambda: self.reach_count,
            set=lambda v: setattr(self, "reach_count", int(v)),
            minimum=2,
            maximum=TERMS,
        )
        self.vector(
            "reach_targets",
            "parameter",
            "m",
            "positions along the axis the reaches go to, in turn",
            self.reach_targets,
            tunable=True,
        )
        self.vector(
            "reach_durations",
            "parameter",
            "s",
            "duration of each move (minimum jerk)",
            self.reach_durations,
            tunable=True,
        )
        self.vector("reach_pauses", "parameter", "s", "rest before each move", self.reach_pauses, tunable=True)
        self.stiffness_at_rest = 0.0
        self._scalar(
            "stiffness_at_rest",
            "N/m",
            "K_H at the axis origin: when above 0, the law's scale is set so that "
            "K_H(0) is this, and stiffness_scale is not used (one number for a "
            "person's stiffness)",
            minimum=0.0,
            tunable=True,
        )
        self.engage_time = 0.0
        self._scalar(
            "engage_time",
            "s",
            "the intention moves into its trajectory from the axis origin, at rest, "
            "over this time (a minimum-jerk blend): the person takes the handle where "
            "it is; 0: the trajectory from t = 0 as it is",
            minimum=0.0,
        )

        self.declare_evaluation_count()
        # declared after the evaluation count, so that no earlier value reference moves
        self.switch_blend = 0.5
        self._scalar(
            "switch_blend",
            "s",
            "when trajectory is set during a run, the time the intention takes to move from the "
            "old trajectory into the new one (a minimum-jerk blend); 0: at once",
            minimum=0.0,
        )
        self._switches: list[tuple[float, float, dict]] = []  # (time, blend, the intention's parameters before)
        self._built: dict | None = None  # the intention's parameters the limb was last built from
        self._built_at: float | None = None  # and when
        self._prior: dict | None = None  # the intention's parameters in force before the last build's point

    def default_limb_dynamics(self) -> tuple[float, float]:
        """M_H (kg) and C_H (N s/m) by default: the paper's simulation keeps the spring only."""
        return 0.0, 0.0

    def _scalar(self, name: str, unit: str, text: str, minimum: float | None = None, tunable: bool = False) -> None:
        # tunable: the limb's only state is its intention's switches (the intention is a function of time and of
        # them, the force of the inputs), so the limb rebuilt from a changed parameter in step mode is, before any
        # switch, the one a run started with that value has
        self.real(
            name,
            "parameter",
            unit,
            text,
            get=lambda: getattr(self, name),
            set=lambda v: setattr(self, name, float(v)),
            minimum=minimum,
            tunable=tunable,
        )

    def _string(self, name: str, text: str) -> None:
        self.discrete(
            "string",
            name,
            "parameter",
            text,
            get=lambda: getattr(self, name),
            set=lambda v: setattr(self, name, str(v)),
        )

    def setup(self) -> None:
        self.axis = self.make_axis()
        if self.stiffness_law == "paper_sine":
            scale = self.stiffness_scale
            if self.stiffness_at_rest > 0.0:
                scale = human.PaperSineStiffness.scale_for(
                    self.stiffness_at_rest, self.length_unit, self.stiffness_offset
                )
            stiffness = human.PaperSineStiffness(self.length_unit, self.stiffness_offset, scale)
        elif self.stiffness_law == "constant":
            stiffness = human.ConstantStiffness(
                self.stiffness_at_rest
                if self.stiffness_at_rest > 0.0
                else self.stiffness_constant * self.stiffness_scale
            )
        else:
            raise ValueError(f"stiffness_law must be 'paper_sine' or 'constant', got {self.stiffness_law!r}")
        current = self._intention_parameters()
        if not self._ready:  # a run's switches begin in step mode: a new run (or a reset) has none yet
            self._switches, self._prior = [], None
        else:
            self._note_switch(current)
        self.limb = human.HumanLimb(stiffness, self.M_H, self.C_H, self._intention(current))
        self._built, self._built_at = current, self.time

    def _note_switch(self, current: dict) -> None:
        """A trajectory set during the run is a switch, from what was in force before this point to what is set
        now: the same whether the host read an output between two sets of one point (a rebuild) or not."""
        if self._built is not None and self._built_at is not None and self.time > self._built_at:
            self._prior = self._built  # the last build was at an earlier point: in force until now
        self._switches = [switch for switch in self._switches if switch[0] != self.time]  # this point's, again
        if self._prior is not None and current["trajectory"] != self._prior["trajectory"]:
            self._switches.append((self.time, self.switch_blend, self._prior))

    # -- the intention, and its switches during a run --------------------------------------------------------------

    def _intention_parameters(self) -> dict:
        """The parameters that make the intention, as plain values (a saved FMU state carries them)."""
        return {
            name: list(value) if isinstance(value, list) else value
            for name, value in ((n, getattr(self, n)) for n in intentions.PARAMETERS)
        }

    def _intention(self, current: dict) -> human.Trajectory:
        """The intention from t = 0: the first trajectory (moved into over engage_time), then each switch's, the
        last one ``current``'s."""
        befores = [before for _, _, before in self._switches]
        kinds = befores + [current]
        after = [(at, blend, kind) for (at, blend, _), kind in zip(self._switches, kinds[1:])]
        return intentions.switched(kinds[0], after, self.engage_time, self.resource_path)

    def hidden_state(self) -> dict:
        return {
            "switches": [[at, blend, before] for at, blend, before in self._switches],
            "built": self._built,
            "built_at": self._built_at,
            "prior": self._prior,
            "stale": self._models_stale,
        }

    def _get_fmu_state(self) -> dict:
        # the switches are the limb's history, not its models': saved whenever the run has begun, even with the
        # models to be rebuilt from a parameter just set
        state = super()._get_fmu_state()
        if state["hidden"] is None and self._ready:
            state["hidden"] = self.hidden_state()
        return state

    def _restore(self, state: dict) -> None:
        # the switches (and what the limb was built from) first: the rebuild of the restored parameters then
        # continues the saved run, whatever this instance did since
        hidden = state["hidden"] or {}
        self._switches = [(at, blend, before) for at, blend, before in hidden.get("switches", [])]
        self._built, self._built_at = hidden.get("built"), hidden.get("built_at")
        self._prior = hidden.get("prior")
        self._models_stale = True
        super()._restore(state)

    def rebuilt_when_needed(self, state: dict) -> bool:
        # saved between a set and the rebuild: the limb is rebuilt as it would have been, at the next output or step
        return bool(state["ready"] and (state["hidden"] or {}).get("stale"))

    def restore_hidden_state(self, state: dict) -> None:
        pass  # restored before the models were rebuilt (_restore)

    def advance(self, t: float, h: float) -> None:
        pass  # nothing to advance: the intention is a function of time (and its switches), the force of the inputs

    def advance_reads_outputs(self) -> bool:
        return False

    def compute_outputs(self) -> None:
        self.x_Hd, self.x_Hd_dot, self.x_Hd_ddot = self.limb.trajectory.evaluate(self.time)
        s = self.axis.coordinate(self.x)
        self.x_axis = s
        self.x_dot_axis = self.axis.component(self.x_dot)
        self.x_ddot_axis = self.axis.component(self.x_ddot)
        self.x_contact[:] = self.x
        self.x_dot_contact[:] = self.x_dot
        self.f_axis = human.interaction_force(
            s,
            self.x_dot_axis,
            self.x_ddot_axis,
            self.x_Hd,
            self.x_Hd_dot,
            self.x_Hd_ddot,
            self.limb.stiffness(s),
            self.M_H,
            self.C_H,
        )
        if not math.isfinite(self.f_axis):
            raise ValueError(f"interaction force is not finite at t = {self.time} s (x = {self.x})")
        self.f[:] = self.axis.vector(self.f_axis)
