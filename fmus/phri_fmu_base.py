"""What the four phri-cosim FMUs share: declared ports with units and dependencies, a compliant model description,
exceptions turned into logged FMI failures, and FMU state that includes the models' hidden state.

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

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._units: dict[str, str] = {}
        self._minimum: dict[str, float] = {}
        self._raw_get: dict[str, Callable[[], float]] = {}  # Real name → its getter before the output guard
        self._raw_set: dict[str, Callable[[float], None]] = {}  # Real input name → its setter before stale-marking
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
        self._failure: str | None = None  # first error met; the FMU then reports failure on every step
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
    ) -> None:
        """Declare a Real port. Outputs with ``depends_on=()`` are state-like (initial exact, no feedthrough);
        outputs that name their inputs (or ``None`` for all inputs) are feedthrough (initial calculated).
        ``minimum`` is the least value a parameter takes (the model description's ``min``: hosts check it before
        they set the value)."""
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
            options["variability"] = Fmi2Variability.fixed
            set = self._marks_models_stale(name, set) if set is not None else None
        elif causality == "output":
            options["variability"] = Fmi2Variability.continuous
            feedthrough = depends_on is None or len(tuple(depends_on)) > 0
            options["initial"] = Fmi2Initial.calculated if feedthrough else Fmi2Initial.exact
            self._depends[name] = None if depends_on is None else tuple(depends_on)
            get = self._guarded(get)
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
    ) -> None:
        """Declare a String, Integer or Boolean parameter or output (variability fixed or discrete)."""
        cls = {"string": String, "integer": Integer, "boolean": Boolean}[kind]
        variability = Fmi2Variability.fixed if causality == "parameter" else Fmi2Variability.discrete
        options: dict[str, Any] = {"causality": _CAUSALITY[causality], "variability": variability}
        if causality == "output":
            options["initial"] = Fmi2Initial.exact
            self._depends[name] = ()
        elif set is not None:
            set = self._marks_models_stale(name, set)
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
    ) -> None:
        """Declare ``name[1]`` … ``name[n]`` backed by the list ``array`` (structured naming, 1-based)."""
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

    def _marks_models_stale(self, name: str, setter: Callable[[Any], None]) -> Callable[[Any], None]:
        def set_parameter(value: Any) -> None:
            if self._ready:  # variability fixed: the models would restart from scratch
                self._report(f"setting {name}", f"ValueError: parameter {name} is fixed; it cannot change after "
                                                f"initialisation")  # fmt: skip
                return
            minimum = self._minimum.get(name)
            if minimum is not None and not value >= minimum:  # also NaN
                self._report(f"setting {name}", f"ValueError: parameter {name} must be at least {minimum:g} (its "
                                                f"declared min), got {value!r}")  # fmt: skip
                return
            setter(value)
            self._models_stale = True

        return set_parameter

    def _guarded(self, getter: Callable[[], float]) -> Callable[[], float]:
        # Outputs are valid from initialisation mode on (FMI 2.0 lets a master read them there to propagate values
        # before the first step): the models are built from the parameters set so far, then the outputs computed.
        # An exception in a getter is fatal to the FMU in pythonfmu; after a failure outputs read NaN instead,
        # which a master sees on the connection, and the error is in the log and in the next step's status.
        def get_output() -> float:
            if (self._initialising or self._ready) and self._failure is None:
                self._ensure_models()
                if self._outputs_stale and self._failure is None:
                    self._refresh_outputs()
            return math.nan if self._failure is not None else getter()

        return get_output

    def _ensure_models(self) -> None:
        if not self._models_stale:
            return
        try:
            self.setup()
            self._models_stale = False
            self._outputs_stale = True
        except Exception:
            # pythonfmu turns any exception into fmi2Fatal; logged instead, the error reaches the master as NaN
            # outputs and a failed first step, both naming the cause
            self._report("initialisation", traceback.format_exc())

    def declare_evaluation_count(self) -> None:
        """Declare the local Integer ``output_evaluations`` (last, so that no other value reference moves): how many
        times the outputs were computed, for a host to check that a step costs one evaluation."""
        self.discrete("integer", "output_evaluations", "local", "times the outputs were computed so far",
                      get=lambda: self.output_evaluations)  # fmt: skip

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
        are read as one slice)."""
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
            if self._failure is not None:  # outputs read NaN after an error (see _guarded)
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
                array[start:stop] = values[first:first + stop - start]
        if any_input:
            self._outputs_stale = True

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
        writers = self._runs(variables, lambda v: v.name in inputs and v.name in self._slots,
                             lambda v: self._raw_set.get(v.name, v.setter))  # fmt: skip
        return writers, bool(inputs)

    def _runs(self, variables: list, sliceable: Callable[[Any], bool], accessor: Callable[[Any], Callable]
              ) -> tuple[tuple, ...]:  # fmt: skip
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

    def do_step(self, current_time: float, step_size: float) -> bool:
        # no exception may leave do_step: hosts crash on it (design notes §3); log it and report failure instead
        if self._failure is not None:
            self.log(f"{self.modelName} '{self.instance_name}' cannot step after an error: {self._failure}",
                     Fmi2Status.error)  # fmt: skip
            return False
        try:
            if not (math.isfinite(current_time) and step_size >= 0.0):
                raise ValueError(f"invalid step from t = {current_time} by {step_size}")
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
        ports = {}
        for var in self.vars.values():
            if var.causality in (Fmi2Causality.input, Fmi2Causality.parameter):
                ports[var.name] = var.getter()
        return {"ports": ports, "time": self.time, "hidden": self.hidden_state()}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        by_name = {v.name: v for v in self.vars.values()}
        for name, value in state["ports"].items():
            var = by_name[name]
            if var.causality == Fmi2Causality.input and var.setter is not None:
                var.setter(value)
        self.time = state["time"]
        self.restore_hidden_state(state["hidden"])
        self._failure = None
        self._outputs_stale = True
        self._refresh_outputs()

    # -- model description: what pythonfmu leaves out ---------------------------------------------------------------

    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        names = {v.name: i + 1 for i, v in enumerate(self.vars.values())}  # FMI indices are 1-based
        inputs = [v.name for v in self.vars.values() if v.causality == Fmi2Causality.input]

        for element in root.find("ModelVariables"):
            unit = self._units.get(element.get("name"))
            real = element.find("Real")
            if unit and real is not None:
                real.set("unit", unit)
            minimum = self._minimum.get(element.get("name"))
            if minimum is not None and real is not None:
                real.set("min", repr(minimum))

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
        calculated = [v for v in outputs if v.initial == Fmi2Initial.calculated]
        if calculated:
            initial_element = SubElement(structure, "InitialUnknowns")
            for v in calculated:
                SubElement(initial_element, "Unknown", self._unknown(v.name, names, inputs))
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
