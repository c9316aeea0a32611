"""Test FMU for fault injection: passes its input through, and at t >= fail_at fails as fault_kind says."""

import math

from phri_fmu_base import PhriSlave


class PhriTestFaulty(PhriSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fail_at, self.fault_kind, self.u, self.y = 1e9, "exception", 0.0, 0.0
        self.real("fail_at", "parameter", "s", "time of the fault", get=lambda: self.fail_at,
                  set=lambda v: setattr(self, "fail_at", v))
        self.discrete("string", "fault_kind", "parameter", "'exception' in the model, or 'nan' on the output",
                      get=lambda: self.fault_kind, set=lambda v: setattr(self, "fault_kind", v))
        self.real("u", "input", "1", "input", get=lambda: self.u, set=lambda v: setattr(self, "u", v))
        self.real("y", "output", "1", "the input, until the fault", get=lambda: self.y)
        self.count = 0
        self.discrete("integer", "count", "input", "an Integer input (for type checks)", get=lambda: self.count,
                      set=lambda v: setattr(self, "count", int(v)))

    def advance(self, t, h):
        if t + h >= self.fail_at and self.fault_kind == "exception":
            raise RuntimeError(f"injected fault at t = {t + h:g} s")
        self.y = math.nan if t + h >= self.fail_at else self.u
