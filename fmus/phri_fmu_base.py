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

import traceback
from typing import Any, Callable, Sequence

from pythonfmu.enums import Fmi2Status
from pythonfmu.fmi2slave import Fmi2Slave
from pythonfmu.variables import Boolean, Integer, Real, String

from description2 import Fmi2Description
from phri_fmu_access import DirectAccess
from phri_fmu_errors import FmuCallFailed
from phri_fmu_ports import PortDeclarations
from phri_fmu_state import SavedState

#: "<package>." when this module runs inside an FMU's private package (fmus/build.py), else ""
_PACKAGE_PREFIX = f"{__package__}." if __package__ else ""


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


class PhriSlave(PortDeclarations, DirectAccess, SavedState, Fmi2Description, Fmi2Slave):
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

    def _ensure_models(self) -> None:
        if not self._models_stale:
            return
        try:
            self.setup()
            self._models_stale = False
            self._outputs_stale = True
        except Exception:
            # logged here with its traceback; the FMI call that needed the models fails with fmi2Error
            where = "initialisation" if not self._ready else f"the models rebuilt at t = {self.time:.9g} s"
            self._report(where, traceback.format_exc())

    def _evaluate(self) -> None:
        self.output_evaluations += 1
        self.compute_outputs()

    def _refresh_outputs(self) -> None:
        try:
            self._evaluate()
            self._outputs_stale = False
        except Exception:
            self._report(f"computing the outputs at t = {self.time:.9g} s", traceback.format_exc())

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
        if self._models_stale:  # a tunable parameter set since the last output: the step runs with it
            self._ensure_models()
            if self._failure is not None:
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
