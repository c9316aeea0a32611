"""FMU adapter of the robot's sensors (components.sensor): between the human and the arm on one side and what
measures them (the estimator, the controller) on the other.

Inputs are the true force, joints and end effector; outputs what the sensors give: feedthrough while nothing
delays them. The noise's generator, the filter and the delay line are the FMU's hidden state (saved and restored
with the FMU state). The sensors sample once per communication step; the filter moves by the step taken. A delay is
a number of samples, so with one the FMU must be stepped at ``sample_period``: otherwise the step fails.
"""

from __future__ import annotations

from components import arm, sensor
from phri_fmu_base import PhriSlave

#: the longest delay line, in samples (10 s at 1 kHz)
MAX_DELAY_STEPS = 10_000
#: the relative difference between a step and the sample period that counts as the same
PERIOD_TOLERANCE = 1e-9


class PhriSensor(PhriSlave):
    """Force sensor (first-order low-pass, white noise, resolution) and joint encoders (counts per revolution, x and
    ẋ by eqs. 1-2), delayed by whole samples; every effect off by default."""

    description = "phri-cosim sensors: force sensor bandwidth, noise and resolution, joint encoders, latency"
    author = "phri-cosim"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        defaults = sensor.SensorSettings()
        self.force_noise_std = defaults.force_noise_std
        self.force_bandwidth = defaults.force_bandwidth
        self.force_resolution = defaults.force_resolution
        self.encoder_counts = defaults.encoder_counts
        self.delay_steps = defaults.delay_steps
        self.seed = defaults.seed
        self.sample_period = 1e-3
        self.l1, self.l2 = arm.PAPER_ARM.l1, arm.PAPER_ARM.l2
        x0 = arm.forward_kinematics(arm.PAPER_Q0)
        self.inputs = {
            "f": [0.0, 0.0],
            "q": list(arm.PAPER_Q0),
            "q_dot": [0.0, 0.0],
            "x": list(x0),
            "x_dot": [0.0, 0.0],
        }
        self.outputs = {name: list(values) for name, values in self.inputs.items()}

        for name, unit, text in [
            ("force_noise_std", "N", "white noise added to each force component (standard deviation; 0: none)"),
            ("force_bandwidth", "1/s", "the force sensor's first-order low-pass bandwidth in Hz (-3 dB; 0: none)"),
            ("force_resolution", "N", "the force's quantisation step (0: none)"),
            (
                "sample_period",
                "s",
                "the sensors' sample period (the delay's unit: with a delay the FMU is stepped at it)",
            ),
            ("l1", "m", "length of link 1 (the encoders' kinematics, eq. 1)"),
            ("l2", "m", "length of link 2"),
        ]:
            # the noise is tunable: retuned in place, the generator, the filter and the delay line kept
            self.real(
                name,
                "parameter",
                unit,
                text,
                get=lambda n=name: getattr(self, n),
                set=lambda v, n=name: setattr(self, n, float(v)),
                minimum=0.0,
                tunable=name == "force_noise_std",
                retune=self._retune if name == "force_noise_std" else None,
            )
        for name, text, maximum in [
            ("encoder_counts", "counts per revolution of each joint's encoder (0: exact angles)", 2**31 - 1),
            ("delay_steps", f"samples between sensing and use (0 to {MAX_DELAY_STEPS})", MAX_DELAY_STEPS),
            ("seed", "seed of the noise's generator", 2**31 - 1),
        ]:
            self.discrete(
                "integer",
                name,
                "parameter",
                text,
                get=lambda n=name: getattr(self, n),
                set=lambda v, n=name: setattr(self, n, int(v)),
                minimum=0,
                maximum=maximum,
                retune=self._retune if name == "delay_steps" else None,
            )
        units = {"f": "N", "q": "rad", "q_dot": "rad/s", "x": "m", "x_dot": "m/s"}
        meaning = {
            "f": "force of the human on the end effector",
            "q": "joint angles",
            "q_dot": "joint velocities",
            "x": "end-effector position",
            "x_dot": "end-effector velocity",
        }
        for name, values in self.inputs.items():
            self.vector(name, "input", units[name], f"{meaning[name]}, true", values)
        every_input = [f"{n}[{i}]" for n in self.inputs for i in (1, 2)]
        for name, values in self.outputs.items():
            self.vector(
                f"{name}_measured",
                "output",
                units[name],
                f"{meaning[name]}, as the sensors give it",
                values,
                depends_on=every_input,
            )
        self.declare_evaluation_count()

    def _settings(self) -> sensor.SensorSettings:
        return sensor.SensorSettings(
            self.force_noise_std,
            self.force_bandwidth,
            self.force_resolution,
            self.encoder_counts,
            self.delay_steps,
            self.seed,
        )

    def setup(self) -> None:
        params = arm.ArmParameters(l1=self.l1, l2=self.l2)
        self.sensors = sensor.Sensor(self._settings(), self.sample_period, params)

    def _retune(self) -> None:
        """The noise's standard deviation or the delay set in step mode (tunable): the sensors change in place."""
        self.sensors.retune(self._settings())

    def _true(self) -> tuple:
        return tuple(self.inputs[name] for name in ("f", "q", "q_dot", "x", "x_dot"))

    def compute_outputs(self) -> None:
        measured = self.sensors.measure(*self._true())
        for name in self.outputs:
            self.outputs[name][:] = getattr(measured, name)

    def advance(self, t: float, h: float) -> None:
        if self.delay_steps and abs(h - self.sample_period) > PERIOD_TOLERANCE * self.sample_period:
            raise ValueError(f"a delay of {self.delay_steps} samples of {self.sample_period:g} s; the step is {h:g} s")
        self.sensors.advance(*self._true(), h=h)

    def advance_reads_outputs(self) -> bool:
        return False

    def hidden_state(self) -> dict:
        return self.sensors.state()

    def restore_hidden_state(self, state: dict) -> None:
        self.sensors.restore(state)
