"""Test FMU gated by typed inputs: y = mode·u while enable is true, else 0; it integrates y and echoes its Integer
and String inputs."""

from phri_fmu_base import PhriSlave


class PhriTestGate(PhriSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.y, self.total, self.enable, self.mode, self.tag = 0.0, 0.0, 0.0, True, 1, ""
        self.real("u", "input", "1", "the gated signal", get=lambda: self.u, set=lambda v: setattr(self, "u", v))
        self.discrete("boolean", "enable", "input", "the gate", get=lambda: self.enable,
                      set=lambda v: setattr(self, "enable", bool(v)))
        self.discrete("integer", "mode", "input", "the gain", get=lambda: self.mode,
                      set=lambda v: setattr(self, "mode", int(v)))
        self.discrete("string", "tag", "input", "a label passed through", get=lambda: self.tag,
                      set=lambda v: setattr(self, "tag", v))
        self.real("y", "output", "1", "mode u while enabled", get=lambda: self.y, depends_on=["u"])
        self.real("total", "output", "1", "the integral of y (explicit Euler)", get=lambda: self.total, depends_on=[])
        self.discrete("string", "seen", "output", "the tag last set", get=lambda: self.tag)
        self.discrete("integer", "mode_seen", "output", "the mode last set", get=lambda: self.mode)

    def advance(self, t, h):
        self.total += h * (self.mode * self.u if self.enable else 0.0)

    def compute_outputs(self):
        self.y = self.mode * self.u if self.enable else 0.0

    def hidden_state(self):
        return {"total": self.total}

    def restore_hidden_state(self, state):
        self.total = state["total"]
