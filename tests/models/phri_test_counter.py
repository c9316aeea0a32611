"""Test FMU with ports of every FMI 2.0 type: counts its steps and says so as an Integer, a Boolean, a String and a
Real (no inputs)."""

from phri_fmu_base import PhriSlave


class PhriTestCounter(PhriSlave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.every, self.prefix, self.steps = 1, "n", 0
        self.discrete("integer", "every", "parameter", "steps per count", get=lambda: self.every,
                      set=lambda v: setattr(self, "every", int(v)), minimum=1)
        self.discrete("string", "prefix", "parameter", "the label's prefix", get=lambda: self.prefix,
                      set=lambda v: setattr(self, "prefix", v))
        self.discrete("integer", "count", "output", "steps taken // every", get=lambda: self.steps // self.every)
        self.discrete("boolean", "odd", "output", "whether the count is odd", get=lambda: self.steps // self.every % 2 == 1)
        self.discrete("string", "label", "output", "the prefix, then the count",
                      get=lambda: f"{self.prefix}{self.steps // self.every}")
        self.real("level", "output", "1", "the count as a Real", get=lambda: float(self.steps // self.every))

    def advance(self, t, h):
        self.steps += 1

    def compute_outputs(self):
        pass

    def hidden_state(self):
        return {"steps": self.steps}

    def restore_hidden_state(self, state):
        self.steps = state["steps"]
