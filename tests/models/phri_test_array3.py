"""Test FMU in FMI 3.0 (pythonfmu3), for the master's FMI 3.0 co-simulation: on a Float64 array of three, y after a
step = k·u of the inputs the step was given (k·u at the start); total = ∫ (Σy + offset) dt (explicit Euler, an Int32
offset); the steps taken (Int32), 5·10⁹ + that (an Int64), total > 0 (a Boolean). From t = fail_at on, a step
fails."""

import numpy as np
from pythonfmu3 import (Boolean, Dimension, Float64, Fmi3Causality, Fmi3Initial, Fmi3Slave, Fmi3Status,
                        Fmi3Variability, Int32, Int64)


class PhriTestArray3(Fmi3Slave):
    description = "phri-cosim test FMU: an FMI 3.0 gain on an array"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "phri-cosim tests"
        self.time = 0.0
        self.k = 2.0
        self.u = np.zeros(3)
        self.y = np.zeros(3)
        self.offset = 0
        self.total = 0.0
        self.count = 0
        self.big = 5_000_000_000
        self.positive = False
        self.fail_at = 1e9
        continuous, discrete = Fmi3Variability.continuous, Fmi3Variability.discrete
        self.register_variable(Float64("time", causality=Fmi3Causality.independent, variability=continuous))
        self.register_variable(Float64("k", causality=Fmi3Causality.parameter, variability=Fmi3Variability.fixed,
                                       start=2.0))
        self.register_variable(Float64("fail_at", causality=Fmi3Causality.parameter,
                                       variability=Fmi3Variability.fixed, start=1e9))
        # the setter given: pythonfmu3 0.3.4's own for arrays calls np.reshape(newshape=...), gone in numpy 2.1
        self.register_variable(Float64("u", causality=Fmi3Causality.input, variability=continuous, start=self.u,
                                       dimensions=[Dimension(start="3")],
                                       setter=lambda v: setattr(self, "u", np.array(v, dtype=float))))
        self.register_variable(Int32("offset", causality=Fmi3Causality.input, variability=discrete, start=0))
        self.register_variable(Float64("y", causality=Fmi3Causality.output, variability=continuous,
                                       initial=Fmi3Initial.calculated, dimensions=[Dimension(start="3")]))
        self.register_variable(Float64("total", causality=Fmi3Causality.output, variability=continuous,
                                       initial=Fmi3Initial.calculated))
        self.register_variable(Int32("count", causality=Fmi3Causality.output, variability=discrete,
                                     initial=Fmi3Initial.calculated))
        self.register_variable(Int64("big", causality=Fmi3Causality.output, variability=discrete,
                                     initial=Fmi3Initial.calculated))
        self.register_variable(Boolean("positive", causality=Fmi3Causality.output, variability=discrete,
                                       initial=Fmi3Initial.calculated))

    def exit_initialization_mode(self):
        self.y = self.k * self.u

    def do_step(self, current_time, step_size):
        if current_time >= self.fail_at:
            self.log(f"the test FMU fails at t = {current_time:g} s, as asked", Fmi3Status.error)
            return False
        self.total += step_size * (float(np.sum(self.y)) + self.offset)
        self.y = self.k * self.u
        self.count += 1
        self.big = 5_000_000_000 + self.count
        self.positive = self.total > 0.0
        self.time = current_time + step_size
        return True
