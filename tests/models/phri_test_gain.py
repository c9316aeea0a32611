"""Test FMU: y = k u, a pure feedthrough."""

from phri_fmu_base import PhriSlave


class PhriTestGain(PhriSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k, self.u, self.y = -1.0, 0.0, 0.0
        self.real("k", "parameter", "1", "gain", get=lambda: self.k, set=lambda v: setattr(self, "k", v))
        self.real("u", "input", "1", "input", get=lambda: self.u, set=lambda v: setattr(self, "u", v))
        self.real("y", "output", "1", "k u", get=lambda: self.y, depends_on=["u"])

    def advance(self, t, h):
        pass

    def compute_outputs(self):
        self.y = self.k * self.u
