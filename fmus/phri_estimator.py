"""FMU adapter of the intention estimator (components.estimation: the RBF network of eqs. 10-12, or the limb
observer of components.limb_model).

Training wiring: it exposes the network's inputs z (the force, position and velocity projected on the interaction
axis) for the orchestrator to record beside the target x_Hd. Predicting wiring: it loads a trained model from
``network_file`` — the paper's network (x̂_Hd = Wᵀ S(z), eq. 12) or an identified limb model (x̂_Hd = x − ŷ, the
observer of eq. 8) — and outputs the estimate, bounded to the trained intentions ± ``x_hat_margin``. Without a file
the estimate is the current position.
"""

from __future__ import annotations

from pathlib import Path

from components.estimation import Estimator, PositionObserver
from components.limb_model import LimbModel, load_estimator_model
from components.rbf import KNOWN_INPUTS, RBFNetwork
from phri_fmu_base import PhriSlave

BAKED_NETWORK = "network.npz"  # name of a baked network in the resources (fmus.build.bake_network)


class PhriEstimator(PhriSlave):
    """Intention estimator: x̂_Hd = Wᵀ S(z) (eq. 12), z ⊆ [f, x, ẋ], or x̂_Hd = x − ŷ (limb observer), along the axis."""

    description = "phri-cosim human intention estimator: RBF network, eqs. (10)-(12), or limb observer (Ge, Li, He)"
    author = "phri-cosim"
    version = "0.2.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        origin = self.axis_parameters()
        self.network_file = ""
        self.inputs = ",".join(KNOWN_INPUTS)  # the paper's z = [f, x, ẋ]
        self.x_hat_margin = 0.02  # m beyond the training intentions
        self.adapt_gain, self.adapt_leak = 0.0, 0.0
        self.f = [0.0, 0.0]
        self.x = list(origin)
        self.x_dot = [0.0, 0.0]
        self.z = {"f": 0.0, "x": 0.0, "x_dot": 0.0}
        self.x_hat_Hd = 0.0
        self.outside = 0.0
        self.outside_fraction = 0.0
        self.estimator: Estimator | None = None
        baked = Path(self.resources or "") / BAKED_NETWORK
        if self.resources and baked.is_file():
            # a network baked into the resources is the default: the FMU alone is enough in another tool
            self.network_file = BAKED_NETWORK
            self.inputs = ",".join(load_estimator_model(baked).input_names)

        self.discrete(
            "string",
            "network_file",
            "parameter",
            "trained model (.npz): an RBF network or a limb model; relative paths are looked up in the FMU's "
            "resources, then the working directory; empty: no model, the estimate is the current position",
            get=lambda: self.network_file,
            set=lambda v: setattr(self, "network_file", str(v)),
        )
        self.discrete(
            "string",
            "inputs",
            "parameter",
            "comma-separated model inputs, a subset of f,x,x_dot (a limb model reads f,x)",
            get=lambda: self.inputs,
            set=lambda v: setattr(self, "inputs", str(v)),
        )
        for name, unit, text in [
            ("x_hat_margin", "m", "the estimate is bounded to the training intentions' range widened by this"),
            (
                "adapt_gain",
                "1/s",
                "online adaptation of the network's weights, dW/dt = -adapt_gain r S(z) - "
                "adapt_leak (W - W0), r = x_hat - x - f dx_hat/df; 0: off",
            ),
            ("adapt_leak", "1/s", "leakage of the adapted weights toward the trained ones"),
        ]:
            self.real(
                name,
                "parameter",
                unit,
                text,
                get=lambda n=name: getattr(self, n),
                set=lambda v, n=name: setattr(self, n, float(v)),
                minimum=0.0,
            )
        self.vector("f", "input", "N", "interaction force", self.f)
        self.vector("x", "input", "m", "position of the interaction point", self.x)
        self.vector("x_dot", "input", "m/s", "velocity of the interaction point", self.x_dot)
        every_input = None
        self.real(
            "x_hat_Hd",
            "output",
            "m",
            "estimated intention along the axis, eq. (12) or the limb observer",
            get=lambda: self.x_hat_Hd,
            depends_on=every_input,
        )
        self.real(
            "z_f",
            "output",
            "N",
            "network input: force along the axis",
            get=lambda: self.z["f"],
            depends_on=["f[1]", "f[2]"],
        )
        self.real(
            "z_x",
            "output",
            "m",
            "network input: position along the axis (the position observer's, when on)",
            get=lambda: self.z["x"],
            depends_on=["x[1]", "x[2]", "x_dot[1]", "x_dot[2]"],
        )
        self.real(
            "z_x_dot",
            "output",
            "m/s",
            "network input: velocity along the axis",
            get=lambda: self.z["x_dot"],
            depends_on=["x_dot[1]", "x_dot[2]"],
        )
        self.real(
            "outside",
            "output",
            "1",
            "1 while the model's inputs are outside its trained region, else 0",
            get=lambda: self.outside,
            depends_on=every_input,
        )
        self.real(
            "outside_fraction",
            "output",
            "1",
            "fraction of the time so far with the inputs outside the trained region",
            get=lambda: self.outside_fraction,
            depends_on=every_input,
        )
        # declared after every port, so that no port's value reference moves
        self.position_observer_bandwidth = 0.0
        self.real(
            "position_observer_bandwidth",
            "parameter",
            "1/s",
            "in Hz: the position between encoder counts "
            "from the velocity, corrected toward the reading at this bandwidth (0: the reading itself)",
            get=lambda: self.position_observer_bandwidth,
            set=lambda v: setattr(self, "position_observer_bandwidth", float(v)),
            minimum=0.0,
        )
        self.lead_time = 0.0
        self.x_reference = 0.0
        self.real(
            "lead_time",
            "parameter",
            "s",
            "x_reference leads the estimate by this along its velocity "
            "(x_hat_Hd + lead_time * (x_dot - y_hat_dot), a limb model only; without a model x_reference is the "
            "position): the robot's own lags, its reference filter's 2 zeta/omega and the sensors' delay; 0: "
            "x_reference is x_hat_Hd",
            get=lambda: self.lead_time,
            set=lambda v: setattr(self, "lead_time", float(v)),
            minimum=0.0,
        )
        self.real(
            "x_reference",
            "output",
            "m",
            "the estimate led by lead_time, bounded as it is: the reference for the controller's x_hat_Hd",
            get=lambda: self.x_reference,
            depends_on=every_input,
        )
        self.limb_memory, self.limb_dead_zone = 0.0, 0.25
        self.real(
            "limb_memory",
            "parameter",
            "s",
            "a limb model identified online from the force and the motion in "
            "the 5-50 Hz band (recursive least squares forgetting over this time; components.limb_adaptation), "
            "for another person than the trained one; 0: the trained limb as it is",
            get=lambda: self.limb_memory,
            set=lambda v: setattr(self, "limb_memory", float(v)),
            minimum=0.0,
        )
        self.real(
            "limb_dead_zone",
            "parameter",
            "N",
            "the online identification learns only from band forces the model mispredicts by more than this",
            get=lambda: self.limb_dead_zone,
            set=lambda v: setattr(self, "limb_dead_zone", float(v)),
            minimum=0.0,
        )
        self.limb_M_H, self.limb_C_H, self.limb_stiffness_scale = 0.0, 0.0, 0.0
        for name, unit, text in [
            ("limb_M_H", "kg", "the mass of the limb the observer inverts (as identified in training, or online)"),
            ("limb_C_H", "N.s/m", "the damping of the limb the observer inverts"),
            (
                "limb_stiffness_scale",
                "1",
                "the scale on the identified stiffness K_H(x) the observer inverts (1 as trained)",
            ),
        ]:
            self.real(name, "output", unit, f"{text}; 0 without a limb model", get=lambda n=name: getattr(self, n))
        self.declare_evaluation_count()

    def setup(self) -> None:
        self.axis = self.make_axis()
        self.position_observer = PositionObserver(self.position_observer_bandwidth)
        names = tuple(n.strip() for n in self.inputs.split(",") if n.strip())
        unknown = [n for n in names if n not in KNOWN_INPUTS]
        if not names or unknown:
            raise ValueError(
                f"inputs must be a comma-separated subset of {','.join(KNOWN_INPUTS)}, got {self.inputs!r}"
            )
        self.input_names = names
        self.estimator = None
        if self.network_file:
            path = self.resource_path(self.network_file)
            model = load_estimator_model(path)
            if isinstance(model, RBFNetwork):
                model = RBFNetwork.load(path, expect_inputs=names)  # refuses a network trained for other inputs
            elif names != LimbModel.input_names:
                raise ValueError(
                    f"{path}: a limb model reads the inputs f,x; the estimator is configured for {','.join(names)}"
                )
            self.estimator = Estimator(
                model, self.x_hat_margin, self.adapt_gain, self.adapt_leak, self.limb_memory, self.limb_dead_zone
            )
        elif self.adapt_gain > 0.0:
            raise ValueError("adapt_gain needs a network to adapt (network_file is empty)")
        if self.lead_time > 0.0 and self.estimator is not None and self.estimator.observer is None:
            raise ValueError(
                "lead_time leads a limb model's estimate along its velocity; the paper's network in "
                f"{self.network_file} gives no velocity (set lead_time to 0)"
            )

    def advance(self, t: float, h: float) -> None:
        if self.estimator is not None:
            if not self.estimator.stateful and self._outputs_stale:
                # the outputs are those of the inputs before (Jacobi reads, then sets): only the flag, for these inputs
                self._project()
                self.estimator.account([self.z[n] for n in self.input_names])
            self.estimator.commit(h)
            self.estimator.identify_online(self.z["f"], self.z["x"], h)
        if self.position_observer.bandwidth > 0.0:  # last: the step above used the position of its inputs
            self.position_observer.commit(self.axis.coordinate(self.x), self.axis.component(self.x_dot), h)

    def advance_reads_outputs(self) -> bool:
        return self.estimator is not None and self.estimator.stateful

    def _project(self) -> None:
        z = self.z
        z["f"] = self.axis.component(self.f)
        z["x_dot"] = self.axis.component(self.x_dot)
        s = self.axis.coordinate(self.x)
        z["x"] = self.position_observer.estimate(s, z["x_dot"]) if self.position_observer.bandwidth > 0.0 else s

    def compute_outputs(self) -> None:
        self._project()
        z = self.z
        if self.estimator is None:
            self.x_hat_Hd = self.x_reference = z["x"]
            return
        self.x_hat_Hd = self.estimator.estimate(self.time, [z[n] for n in self.input_names])
        self.x_reference = self.estimator.led(self.x_hat_Hd, z["x_dot"], self.lead_time)
        observer = self.estimator.observer
        if observer is not None:
            self.limb_M_H, self.limb_C_H, self.limb_stiffness_scale = (
                observer.M_H,
                observer.C_H,
                observer.stiffness_scale,
            )
        self.outside = 1.0 if self.estimator.outside else 0.0
        self.outside_fraction = self.estimator.outside_fraction

    def hidden_state(self) -> dict:
        return {
            "network_file": self.network_file,
            "position_observer": self.position_observer.state(),
            "estimator": None if self.estimator is None else self.estimator.state(),
        }

    def restore_hidden_state(self, state: dict) -> None:
        if state["network_file"] != self.network_file:
            raise ValueError("the saved state belongs to an estimator with another network")
        self.position_observer.restore(state["position_observer"])
        if self.estimator is not None and state.get("estimator") is not None:
            self.estimator.restore(state["estimator"])
