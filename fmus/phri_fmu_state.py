"""The FMU state of a phri-cosim slave (:class:`SavedState`, a part of :class:`phri_fmu_base.PhriSlave`): the ports
pythonfmu saves, the time, where the slave is in its initialisation, its failure, and the models' hidden state."""

from __future__ import annotations

import traceback
from typing import Any

from pythonfmu.enums import Fmi2Causality
from pythonfmu.fmi2slave import Fmi2Slave

from phri_fmu_errors import FmuCallFailed


class SavedState:
    """FMU state: the ports pythonfmu saves, plus the models' hidden state."""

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
            if self._models_stale and not self.rebuilt_when_needed(state):
                self.setup()
                self._models_stale = False
            self.restore_hidden_state(state["hidden"])
        else:  # saved before the models were built (before initialisation, or in it before any read): rebuilt
            self._models_stale = True  # from the state's parameters when needed
        self._failure = state["failure"]
        self._outputs_stale = True
        if (self._initialising or self._ready) and self._failure is None and not self.rebuilt_when_needed(state):
            if self._models_stale:
                self._ensure_models()
            if self._failure is None:
                self._refresh_outputs()

    def rebuilt_when_needed(self, state: dict[str, Any]) -> bool:
        """Whether a restored ``state`` leaves the models to be rebuilt at the next output or step instead of now:
        a state saved after a parameter was set and before the models were rebuilt (its parameters need not be
        valid on their own until the next set). Default: no such state."""
        return False
