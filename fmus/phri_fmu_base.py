"""What the four phri-cosim FMUs share: declared ports with units and dependencies, a compliant model description,
exceptions turned into logged FMI failures, and FMU state that includes the models' hidden state.

The FMI contract (which call in which state, which variable may be set when, NaN and out-of-range values, the step's
arguments) is kept by the FMU's bridge (native/phri_fmu_bridge.c) before any call reaches a slave: the bridge reads
what each variable is from :meth:`PhriSlave._fmi_interface`, the same declarations the model description is made of.

Every FMU carries a copy of this module in its private Python package, next to the `components` the slaves delegate
to, with the imports of those made relative (fmus/build.py): no FMU ever runs another FMU's copy. Nothing here is
physics.
"""

from __future__ import annotations

import math
import traceback
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence
from xml.etree.ElementTree import Element, SubElement

from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Status, Fmi2Variability
from pythonfmu.fmi2slave import Fmi2Slave
from pythonfmu.variables import Boolean, Integer, Real, String

#: SI units the ports use, as FMI BaseUnit exponents.
UNITS: dict[str, dict[str, int]] = {
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "1": {},
}

_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}


#: "<package>." when this module runs inside an FMU's private package (fmus/build.py), else ""
_PACKAGE_PREFIX = f"{__package__}." if __package__ else ""


class PortError(ValueError):
    """A parameter value an FMU cannot use."""


class FmuCallFailed(Exception):
    """An FMI call failed and the slave has logged why: the bridge returns fmi2Error without a second message."""


#: The log categories of every FMU (the model description's LogCategories, what fmi2SetDebugLogging switches).
LOG_CATEGORIES: dict[str, str] = {
    "logStatusWarning": "warnings (on unless switched off)",
    "logStatusDiscard": "status queries the FMU cannot answer (debug); why a step failed is an error",
    "logStatusError": "errors: calls the FMI standard does not allow in the state, refused arguments and values, "
    "model failures with their traceback (on unless switched off)",
    "logStatusFatal": "fatal errors (on unless switched off)",
    "logAll": "every message, the debug messages included",
}

#: One letter per FMI 2.0 type, causality and variability, as the bridge reads them (_fmi_interface).
_TYPE_LETTER = {Real: "r", Integer: "i", Boolean: "b", String: "s"}
_CAUSALITY_LETTER = {
    "parameter": "p",
    "calculatedParameter": "c",
    "input": "i",
    "output": "o",
    "local": "l",
    "independent": "t",
}
_VARIABILITY_LETTER = {"constant": "k", "fixed": "f", "tunable": "t", "discrete": "d", "continuous": "c"}


def _remembered(vrs: Sequence[int], plans: dict[tuple, tuple], make: Callable[[tuple], tuple]) -> tuple:
    """(vrs, its plan) for a slave to keep as its last list of value references: the plan made once per list and
    kept in ``plans``. A list is kept as None, never matched by identity again: it may change in place."""
    key = vrs if type(vrs) is tuple else tuple(vrs)
    plan = plans.get(key)
    if plan is None:
        plan = plans[key] = make(key)
    return (vrs if type(vrs) is tuple else None, plan)


class PhriSlave(Fmi2Slave):
    """Base of the phri-cosim slaves: subclasses declare ports in ``__init__`` and implement the hooks below.

    Hooks:
    - ``setup()``: build the component models from the parameters (at exit of initialisation mode);
    - ``advance(t, h)``: advance the models from t to t + h with the inputs held;
    - ``compute_outputs()``: update feedthrough outputs from the current inputs and state;
    - ``hidden_state()`` / ``restore_hidden_state(state)``: what get/set FMU state must carry beyond the ports.
    """

    log_categories = LOG_CATEGORIES

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._units: dict[str, str] = {}
        self._minimum: dict[str, float] = {}
        self._maximum: dict[str, float] = {}
        self._raw_get: dict[str, Callable[[], float]] = {}  # Real name → its getter
        self._raw_set: dict[str, Callable[[float], None]] = {}  # Real input name → its setter before stale-marking
        self._raw_parameter_set: dict[str, Callable[[Any], None]] = {}  # parameter name → its setter, unchecked
        self._slots: dict[str, tuple[list[float], int]] = {}  # vector element name → (its list, its index)
        self._get_plans: dict[tuple, tuple] = {}  # value references of an fmi2GetReal → what to read
        self._set_plans: dict[tuple, tuple] = {}  # value references of an fmi2SetReal → what to write
        self._last_get: tuple = (None, None)  # (the last tuple of value references, its plan)
        self._last_set: tuple = (None, None)
        self._depends: dict[str, Sequence[str] | None] = {}
        self._outputs_stale = True
        self._models_stale = True  # parameters changed since the models were built
        self._initialising = False
        self._ready = False
        self._failure: str | None = None  # the first model error, logged; the outputs then read NaN
        self.time = 0.0
        self.output_evaluations = 0  # how often compute_outputs ran (the local variable of the same name)

    # -- declaring ports ------------------------------------------------------------------------------------------

    def real(
        self,
        name: str,
        causality: str,
        unit: str,
        description: str,
        get: Callable[[], float],
        set: Callable[[float], None] | None = None,
        depends_on: Iterable[str] | None = (),
        minimum: float | None = None,
        tunable: bool = False,
        retune: Callable[[], None] | None = None,
    ) -> None:
        """Declare a Real port. Outputs with ``depends_on=()`` are state-like (no feedthrough); outputs that name their
        inputs (or ``None`` for all inputs) are feedthrough. Every output is ``initial="calculated"``: computed from
        the parameters (and inputs) in initialisation mode, never set by a host. ``minimum`` is the least value a
        parameter takes (the model description's ``min``: the bridge refuses a value below it, hosts check it before
        they set the value). A ``tunable``
        parameter may be set in step mode too (FMI 2.0.4 4.2.4, FMI 3.0.2 Step Mode): the models are rebuilt from the
        parameters before the next output is computed, so the slave must hold no state its :meth:`setup` would reset
        (a stateless model, as the human's); or, given ``retune``, that is called instead once the models are built
        (the models change in place, their state kept: the sensor's noise and delay)."""
        if unit not in UNITS:
            raise ValueError(f"unit {unit!r} of {name} is not declared in UNITS")
        if minimum is not None:
            self._minimum[name] = float(minimum)
        kind = _CAUSALITY[causality]
        options: dict[str, Any] = {"causality": kind, "description": description}
        self._raw_get[name] = get
        if causality == "input" and set is not None:
            self._raw_set[name] = set
        if causality == "parameter":
            options["variability"] = Fmi2Variability.tunable if tunable else Fmi2Variability.fixed
            if set is not None:
                self._raw_parameter_set[name] = set
            set = self._marks_models_stale(set, retune) if set is not None else None
        elif causality == "output":
            options["variability"] = Fmi2Variability.continuous
            options["initial"] = Fmi2Initial.calculated
            self._depends[name] = None if depends_on is None else tuple(depends_on)
        else:
            options["variability"] = Fmi2Variability.continuous
        if causality == "input" and set is not None:
            set = self._marks_stale(set)
        self._units[name] = unit
        self.register_variable(Real(name, getter=get, setter=set, **options), nested=False)

    def discrete(
        self,
        kind: str,
        name: str,
        causality: str,
        description: str,
        get: Callable[[], Any],
        set: Callable[[Any], None] | None = None,
        minimum: int | None = None,
        maximum: int | None = None,
        retune: Callable[[], None] | None = None,
    ) -> None:
        """Declare a String, Integer or Boolean parameter or output (variability fixed or discrete); an Integer's
        ``minimum`` and ``maximum`` are its declared ``min`` and ``max``. A parameter with ``retune`` is tunable, as
        :meth:`real` says."""
        cls = {"string": String, "integer": Integer, "boolean": Boolean}[kind]
        variability = Fmi2Variability.discrete
        if causality == "parameter":
            variability = Fmi2Variability.fixed if retune is None else Fmi2Variability.tunable
        options: dict[str, Any] = {"causality": _CAUSALITY[causality], "variability": variability}
        if minimum is not None:
            self._minimum[name] = minimum
        if maximum is not None:
            self._maximum[name] = maximum
        if causality == "output":
            options["initial"] = Fmi2Initial.calculated
            self._depends[name] = ()
        elif set is not None:
            self._raw_parameter_set[name] = set
            set = self._marks_models_stale(set, retune)
        self.register_variable(cls(name, getter=get, setter=set, description=description, **options), nested=False)

    def vector(
        self,
        name: str,
        causality: str,
        unit: str,
        description: str,
        array: list[float],
        depends_on: Iterable[str] | None = (),
        settable: bool | None = None,
        tunable: bool = False,
        retune: Callable[[], None] | None = None,
    ) -> None:
        """Declare ``name[1]`` … ``name[n]`` backed by the list ``array`` (structured naming, 1-based); ``tunable``
        and ``retune`` as :meth:`real` says (a ``retune`` makes the parameter tunable)."""
        settable = causality in ("parameter", "input") if settable is None else settable
        for i in range(len(array)):
            self._slots[f"{name}[{i + 1}]"] = (array, i)
            self.real(
                f"{name}[{i + 1}]",
                causality,
                unit,
                f"{description} (component {i + 1})",
                get=lambda i=i: array[i],
                set=(lambda v, i=i: array.__setitem__(i, float(v))) if settable else None,
                depends_on=depends_on,
                tunable=tunable or retune is not None,
                retune=retune,
            )

    def axis_parameters(self) -> tuple[float, float]:
        """Declare ``axis_origin[1..2]`` and ``axis_direction[1..2]`` with the default axis (tangent to the reach
        circle at the paper arm's q0); return the default origin. :meth:`make_axis` builds the axis from them."""
        from components import arm
        from components.axis import InteractionAxis

        default = InteractionAxis.tangent_at(arm.forward_kinematics(arm.PAPER_Q0))
        self.axis_origin = list(default.origin)
        self.axis_direction = list(default.direction)
        self.vector("axis_origin", "parameter", "m", "a point of the interaction axis", self.axis_origin)
        self.vector("axis_direction", "parameter", "1", "direction of the interaction axis", self.axis_direction)
        return default.origin

    def make_axis(self):
        """The interaction axis of the parameters."""
        from components.axis import InteractionAxis

        return InteractionAxis(tuple(self.axis_origin), tuple(self.axis_direction))

    def resource_path(self, name: str) -> Path:
        """A file parameter: absolute, or relative to the FMU's resources if there, else to the working directory."""
        path = Path(name)
        if not path.is_absolute() and self.resources and (Path(self.resources) / path).is_file():
            return Path(self.resources) / path
        return path

    def _marks_stale(self, setter: Callable[[float], None]) -> Callable[[float], None]:
        def set_and_mark(value: float) -> None:
            setter(value)
            self._outputs_stale = True

        return set_and_mark

    def _marks_models_stale(
        self, setter: Callable[[Any], None], retune: Callable[[], None] | None = None
    ) -> Callable[[Any], None]:
        # the bridge lets a fixed parameter through only before the end of initialisation (a tunable one in step
        # mode too), and only within its declared min and max: the models are rebuilt from the parameters when next
        # needed
        def set_parameter(value: Any) -> None:
            setter(value)
            self._models_stale = True

        def set_and_retune(value: Any) -> None:
            setter(value)
            if self._ready and not self._models_stale:  # in step mode: the models change, their state kept
                try:
                    retune()
                except Exception:
                    self._report("retuning", traceback.format_exc())
                    raise FmuCallFailed(self._failure) from None
                self._outputs_stale = True
            else:
                self._models_stale = True

        return set_parameter if retune is None else set_and_retune

    def _ensure_models(self) -> None:
        if not self._models_stale:
            return
        try:
            self.setup()
            self._models_stale = False
            self._outputs_stale = True
        except Exception:
            # logged here with its traceback; the FMI call that needed the models fails with fmi2Error
            self._report("initialisation", traceback.format_exc())

    def declare_evaluation_count(self) -> None:
        """Declare the local Integer ``output_evaluations`` (last, so that no other value reference moves): how many
        times the outputs were computed, for a host to check that a step costs one evaluation."""
        self.discrete(
            "integer",
            "output_evaluations",
            "local",
            "times the outputs were computed so far",
            get=lambda: self.output_evaluations,
        )

    def _evaluate(self) -> None:
        self.output_evaluations += 1
        self.compute_outputs()

    def _refresh_outputs(self) -> None:
        try:
            self._evaluate()
            self._outputs_stale = False
        except Exception:
            self._report(f"computing the outputs at t = {self.time:.9g} s", traceback.format_exc())

    # -- the per-step FMI calls, in one Python call each ------------------------------------------------------------

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        """fmi2GetReal: the outputs computed at most once for the inputs set (pythonfmu's loop, without a guard
        and a type check per value: both are done once per list of value references; runs of a vector's elements
        are read as one slice). Outputs that cannot be computed raise :class:`FmuCallFailed` (logged), and read NaN
        after that (for diagnosis: the table of FMI 2.0 allows reading in the error state)."""
        last = self._last_get
        if vrs is not last[0]:  # the bridge passes one tuple again and again: no hash of it per call
            last = self._last_get = _remembered(vrs, self._get_plans, self._plan_get)
        readers, outputs = last[1]
        if outputs:
            if (self._initialising or self._ready) and self._failure is None:
                if self._models_stale:
                    self._ensure_models()
                if self._outputs_stale and self._failure is None:
                    self._refresh_outputs()
                if self._failure is not None:
                    raise FmuCallFailed(self._failure)
            if self._failure is not None:  # after a model error the outputs read NaN, nothing stale
                getters = [self._raw_get[self.vars[vr].name] for vr in vrs]
                return [math.nan if is_output else get() for get, is_output in zip(getters, outputs)]
        values: list[float] = []
        for array, start, stop, get, _ in readers:
            if array is None:
                values.append(get())
            else:
                values += array[start:stop]
        return values

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        """fmi2SetReal: inputs written directly (runs of a vector's elements as one slice) and the outputs marked
        stale once; parameters through their checks."""
        last = self._last_set
        if vrs is not last[0]:
            last = self._last_set = _remembered(vrs, self._set_plans, self._plan_set)
        writers, any_input = last[1]
        for array, start, stop, set_value, first in writers:
            if array is None:
                set_value(values[first])
            else:
                array[start:stop] = values[first : first + stop - start]
        if any_input:
            self._outputs_stale = True

    def direct_ports(self, vrs: Sequence[int], writing: bool) -> list[tuple[list[float] | None, int, Any]]:
        """For the bench's floor of the models' arithmetic (orchestrator/devtools/floor.py): each Real as (its vector's list,
        the element's index, None), or (None, 0, its getter or, ``writing``, its setter) for a scalar; the values then
        move with no call, no check and no stale-marking, and the caller calls ``compute_outputs`` and ``advance``
        itself."""
        ports = []
        for vr in vrs:
            name = self._real(vr).name
            if name in self._slots:
                ports.append((*self._slots[name], None))
            else:
                ports.append((None, 0, (self._raw_set if writing else self._raw_get)[name]))
        return ports

    def evaluate_directly(self) -> None:
        """``compute_outputs`` for the floor loop, the outputs then current for ``advance`` (as after fmi2GetReal)."""
        self.compute_outputs()
        self._outputs_stale = False

    def _real(self, vr: int) -> Any:
        var = self.vars.get(vr)
        if not isinstance(var, Real):
            raise TypeError(f"Variable with valueReference={vr} is not of type Real!")
        return var

    def _plan_get(self, vrs: Sequence[int]) -> tuple[tuple, tuple[bool, ...] | None]:
        variables = [self._real(vr) for vr in vrs]
        outputs = tuple(v.causality == Fmi2Causality.output for v in variables)
        readers = self._runs(variables, lambda v: v.name in self._slots, lambda v: self._raw_get[v.name])
        return readers, (outputs if any(outputs) else None)

    def _plan_set(self, vrs: Sequence[int]) -> tuple[tuple, bool]:
        variables = [self._real(vr) for vr in vrs]
        for v in variables:
            if v.setter is None:
                raise TypeError(f"Variable {v.name} cannot be set")
        inputs = {v.name for v in variables if v.name in self._raw_set}
        # only inputs are written straight into their lists; a parameter keeps its checked setter
        writers = self._runs(
            variables,
            lambda v: v.name in inputs and v.name in self._slots,
            lambda v: self._raw_set.get(v.name, v.setter),
        )
        return writers, bool(inputs)

    def _runs(
        self, variables: list, sliceable: Callable[[Any], bool], accessor: Callable[[Any], Callable]
    ) -> tuple[tuple, ...]:
        """The variables as runs (list, start, stop, None, position) of consecutive elements of one vector, and
        (None, 0, 0, accessor(v), position) for each other variable; position: the first value's index in the call."""
        runs: list[list] = []
        for position, v in enumerate(variables):
            if sliceable(v):
                array, index = self._slots[v.name]
                last = runs[-1] if runs else None
                if last is not None and last[0] is array and last[2] == index:
                    last[2] = index + 1
                    continue
                runs.append([array, index, index + 1, None, position])
            else:
                runs.append([None, 0, 0, accessor(v), position])
        return tuple(tuple(r) for r in runs)

    # -- hooks ----------------------------------------------------------------------------------------------------

    def setup(self) -> None:
        """Build the models from the parameters."""

    def advance(self, t: float, h: float) -> None:
        raise NotImplementedError

    def compute_outputs(self) -> None:
        """Update the feedthrough outputs from the inputs (default: none)."""

    def advance_reads_outputs(self) -> bool:
        """Whether ``advance`` needs the outputs computed for the current inputs. A master that reads the outputs
        before it sets the inputs (Jacobi) would otherwise pay for a second evaluation every step, inside doStep."""
        return True

    def hidden_state(self) -> dict[str, Any]:
        return {}

    def restore_hidden_state(self, state: dict[str, Any]) -> None:
        pass

    # -- FMI calls ------------------------------------------------------------------------------------------------

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self.time = float(start_time)

    def enter_initialization_mode(self) -> None:
        self._initialising = True

    def exit_initialization_mode(self) -> None:
        self._initialising = False
        self._ensure_models()
        self._ready = True
        if self._failure is None:
            self._refresh_outputs()
        if self._failure is not None:  # logged: the bridge returns fmi2Error here, not a failed step later
            raise FmuCallFailed(self._failure)

    def do_step(self, current_time: float, step_size: float) -> bool:
        # the bridge has checked the state and the arguments (a positive step from the FMU's time). An exception in
        # the models is logged and the step reported failed (fmi2Discard): the FMU then stays in 'step failed'
        if self._failure is not None:  # reached only after fmi2SetFMUstate of a state saved after an error
            self.log(
                f"{self.modelName} '{self.instance_name}' cannot step after an error: {self._failure}", Fmi2Status.error
            )
            return False
        try:
            if self._outputs_stale and self.advance_reads_outputs():
                self._evaluate()  # the step uses the outputs of the inputs it was given
            self.advance(current_time, step_size)
            self.time = current_time + step_size
            # computed when first read: a master that sets new inputs before reading (Gauss-Seidel) then pays
            # for one evaluation per step, not two; one that reads first (Jacobi) gets the same values as before
            self._outputs_stale = True
            return True
        except Exception:
            self._report(f"the step from t = {current_time:.9g} s", traceback.format_exc())
            return False

    def _report(self, where: str, trace: str) -> None:
        # "components.arm.SingularConfigurationError: ...", without the FMU's private package name in front
        last = trace.strip().splitlines()[-1].removeprefix(_PACKAGE_PREFIX)
        self._failure = f"error in {where}: {last}"
        self.log(f"{self.modelName} '{self.instance_name}': {self._failure}\n{trace}", Fmi2Status.error)

    # -- FMU state: the ports pythonfmu saves, plus the models' hidden state -----------------------------------------

    def _get_fmu_state(self) -> dict[str, Any]:
        """The parameters and inputs, the time, where the slave is in its initialisation, its failure if any, and
        the models' hidden state once they are built (the FMI table allows saving a state from instantiation on)."""
        ports = {}
        for var in self.vars.values():
            if var.causality in (Fmi2Causality.input, Fmi2Causality.parameter):
                ports[var.name] = var.getter()
        built = not self._models_stale and (self._initialising or self._ready)
        return {
            "ports": ports,
            "time": self.time,
            "initialising": self._initialising,
            "ready": self._ready,
            "failure": self._failure,
            "hidden": self.hidden_state() if built else None,
        }

    @staticmethod
    def _fmu_state_from_bytes(data: bytes) -> dict[str, Any]:
        """pythonfmu's JSON, checked to be a state of a PhriSlave (the bridge checks the bytes' integrity)."""
        state = Fmi2Slave._fmu_state_from_bytes(data)
        shape = {
            "ports": dict,
            "time": (int, float),
            "initialising": bool,
            "ready": bool,
            "failure": (str, type(None)),
            "hidden": (dict, type(None)),
        }
        if not (
            isinstance(state, dict)
            and set(state) == set(shape)
            and all(isinstance(state[key], kinds) for key, kinds in shape.items())
        ):
            raise ValueError("the bytes are not a saved state of a phri-cosim slave")
        return state

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        try:
            self._restore(state)
        except Exception:
            self._report("restoring an FMU state", traceback.format_exc())
            raise FmuCallFailed(self._failure) from None
        if self._failure is not None and state["failure"] is None:  # the outputs of the state cannot be computed
            raise FmuCallFailed(self._failure)

    def _restore(self, state: dict[str, Any]) -> None:
        by_name = {v.name: v for v in self.vars.values()}
        for name, value in state["ports"].items():
            var = by_name[name]
            if var.causality == Fmi2Causality.input and var.setter is not None:
                var.setter(value)
            elif name in self._raw_parameter_set and value != var.getter():  # a state saved before other values
                self._raw_parameter_set[name](value)
                self._models_stale = True
        self.time = state["time"]
        self._initialising, self._ready = state["initialising"], state["ready"]
        if state["hidden"] is not None:
            if self._models_stale:
                self.setup()
                self._models_stale = False
            self.restore_hidden_state(state["hidden"])
        else:  # saved before the models were built (before initialisation, or in it before any read): rebuilt
            self._models_stale = True  # from the state's parameters when needed
        self._failure = state["failure"]
        self._outputs_stale = True
        if (self._initialising or self._ready) and self._failure is None:
            if self._models_stale:
                self._ensure_models()
            if self._failure is None:
                self._refresh_outputs()

    # -- what the bridge needs to know ------------------------------------------------------------------------------

    def _fmi_interface(self) -> tuple[list[tuple], list[str], type]:
        """For the bridge: each variable as (value reference, type, causality, variability, min, max, name) in
        one-letter codes, the log categories, and the exception type of a failure already logged."""
        rows = []
        for v in self.vars.values():
            minimum, maximum = self._minimum.get(v.name), self._maximum.get(v.name)
            rows.append(
                (
                    v.value_reference,
                    _TYPE_LETTER[type(v)],
                    _CAUSALITY_LETTER[v.causality.name],
                    _VARIABILITY_LETTER[v.variability.name],
                    None if minimum is None else float(minimum),
                    None if maximum is None else float(maximum),
                    v.name,
                )
            )
        return rows, list(self.log_categories), FmuCallFailed

    # -- model description: what pythonfmu leaves out ---------------------------------------------------------------

    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        names = {v.name: i + 1 for i, v in enumerate(self.vars.values())}  # FMI indices are 1-based
        inputs = [v.name for v in self.vars.values() if v.causality == Fmi2Causality.input]

        for element in root.find("ModelVariables"):
            name = element.get("name")
            unit = self._units.get(name)
            real = element.find("Real")
            if unit and real is not None:
                real.set("unit", unit)
            typed = real if real is not None else element.find("Integer")
            for attribute, bounds in (("min", self._minimum), ("max", self._maximum)):
                if name in bounds and typed is not None:
                    typed.set(attribute, repr(bounds[name]))

        # UnitDefinitions go right after the CoSimulation element (schema order)
        used = sorted({u for u in self._units.values()})
        unit_definitions = Element("UnitDefinitions")
        for unit in used:
            unit_element = SubElement(unit_definitions, "Unit", {"name": unit})
            SubElement(unit_element, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, unit_definitions)

        # ModelStructure: outputs with their dependencies, and the InitialUnknowns pythonfmu never writes
        structure = root.find("ModelStructure")
        for child in list(structure):
            structure.remove(child)
        outputs = [v for v in self.vars.values() if v.causality == Fmi2Causality.output]
        if outputs:
            outputs_element = SubElement(structure, "Outputs")
            for v in outputs:
                SubElement(outputs_element, "Unknown", self._unknown(v.name, names, inputs))
        if outputs:  # every output is calculated; in initialisation mode it depends on parameters and inputs alike,
            # so no 'dependencies' (FMI 2.0: then it depends on every known)
            initial_element = SubElement(structure, "InitialUnknowns")
            for v in outputs:
                SubElement(initial_element, "Unknown", {"index": str(names[v.name])})
        return root

    def _unknown(self, name: str, index: dict[str, int], inputs: list[str]) -> dict[str, str]:
        depends = self._depends.get(name)
        attributes = {"index": str(index[name])}
        if depends is None:
            depends = inputs
        attributes["dependencies"] = " ".join(str(index[d]) for d in sorted(depends, key=index.__getitem__))
        if depends:
            attributes["dependenciesKind"] = " ".join("dependent" for _ in depends)
        return attributes
