"""Test FMU: x' = u with x(0) = x0, exact for an input held over the step (x_{n+1} = x_n + h u_n)."""

from phri_fmu_base import PhriSlave


class PhriTestIntegrator(PhriSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.x0, self.u, self.x = 1.0, 0.0, 1.0
        self.real("x0", "parameter", "1", "initial state", get=lambda: self.x0, set=lambda v: setattr(self, "x0", v))
        self.real("u", "input", "1", "rate", get=lambda: self.u, set=lambda v: setattr(self, "u", v))
        self.real("x", "output", "1", "state", get=lambda: self.x)

    def setup(self):
        self.x = self.x0

    def advance(self, t, h):
        self.x += h * self.u

    def hidden_state(self):
        return {"x": self.x}

    def restore_hidden_state(self, state):
        self.x = state["x"]
