"""FMU adapter of the RBF intention estimator (components.rbf, eqs. 10-12).

Training wiring: it exposes the network's inputs z (the force, position and velocity projected on the interaction
axis) for the orchestrator to record beside the target x_Hd. Predicting wiring: it loads a trained network from
``network_file`` and outputs x̂_Hd = Wᵀ S(z) (eq. 12). Without a network the estimate is the current position.
"""

from __future__ import annotations

from pathlib import Path

from components.rbf import KNOWN_INPUTS, RBFNetwork
from phri_fmu_base import PhriSlave

BAKED_NETWORK = "network.npz"  # name of a baked network in the resources (fmus.build.bake_network)


class PhriEstimator(PhriSlave):
    """Intention estimator: x̂_Hd = Wᵀ S(z), z = [f, x, ẋ] or a subset, along the interaction axis (eq. 12)."""

    description = "phri-cosim RBF neural-network human intention estimator, eqs. (10)-(12) (Ge, Li, He)"
    author = "phri-cosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        origin = self.axis_parameters()
        self.network_file = ""
        self.inputs = ",".join(KNOWN_INPUTS)  # the paper's z = [f, x, ẋ]
        self.f = [0.0, 0.0]
        self.x = list(origin)
        self.x_dot = [0.0, 0.0]
        self.z = {"f": 0.0, "x": 0.0, "x_dot": 0.0}
        self.x_hat_Hd = 0.0
        self.network: RBFNetwork | None = None
        baked = Path(self.resources or "") / BAKED_NETWORK
        if self.resources and baked.is_file():
            # a network baked into the resources is the default: the FMU alone is enough in another tool
            self.network_file = BAKED_NETWORK
            self.inputs = ",".join(RBFNetwork.load(baked).input_names)

        self.discrete("string", "network_file", "parameter",
                      "trained network (.npz); relative paths are looked up in the FMU's resources, then the working "
                      "directory; empty: no network, the estimate is the current position",
                      get=lambda: self.network_file, set=lambda v: setattr(self, "network_file", str(v)))  # fmt: skip
        self.discrete("string", "inputs", "parameter", "comma-separated network inputs, a subset of f,x,x_dot",
                      get=lambda: self.inputs, set=lambda v: setattr(self, "inputs", str(v)))  # fmt: skip
        self.vector("f", "input", "N", "interaction force", self.f)
        self.vector("x", "input", "m", "position of the interaction point", self.x)
        self.vector("x_dot", "input", "m/s", "velocity of the interaction point", self.x_dot)
        every_input = None
        self.real("x_hat_Hd", "output", "m", "estimated intention along the axis, eq. (12)",
                  get=lambda: self.x_hat_Hd, depends_on=every_input)  # fmt: skip
        self.real("z_f", "output", "N", "network input: force along the axis", get=lambda: self.z["f"],
                  depends_on=["f[1]", "f[2]"])  # fmt: skip
        self.real("z_x", "output", "m", "network input: position along the axis", get=lambda: self.z["x"],
                  depends_on=["x[1]", "x[2]"])  # fmt: skip
        self.real("z_x_dot", "output", "m/s", "network input: velocity along the axis", get=lambda: self.z["x_dot"],
                  depends_on=["x_dot[1]", "x_dot[2]"])  # fmt: skip

    def setup(self) -> None:
        self.axis = self.make_axis()
        names = tuple(n.strip() for n in self.inputs.split(",") if n.strip())
        unknown = [n for n in names if n not in KNOWN_INPUTS]
        if not names or unknown:
            raise ValueError(f"inputs must be a comma-separated subset of {','.join(KNOWN_INPUTS)}, got {self.inputs!r}")
        self.input_names = names
        self.network = RBFNetwork.load(self.resource_path(self.network_file), expect_inputs=names) if self.network_file else None

    def advance(self, t: float, h: float) -> None:
        pass  # a static map: nothing to integrate

    def compute_outputs(self) -> None:
        z = self.z
        z["f"] = self.axis.component(self.f)
        z["x"] = self.axis.coordinate(self.x)
        z["x_dot"] = self.axis.component(self.x_dot)
        if self.network is None:
            self.x_hat_Hd = z["x"]
        else:
            self.x_hat_Hd = self.network.predict_one([z[n] for n in self.input_names])

    def hidden_state(self) -> dict:
        return {"network_file": self.network_file}

    def restore_hidden_state(self, state: dict) -> None:
        if state["network_file"] != self.network_file:
            raise ValueError("the saved state belongs to an estimator with another network")
