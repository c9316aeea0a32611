"""The per-step value transfer of a phri-cosim slave (:class:`DirectAccess`, a part of :class:`phri_fmu_base.PhriSlave`):
fmi2GetReal and fmi2SetReal in one Python call each, through access plans made once per list of value references,
and the ports the bridge reads and writes directly."""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

from pythonfmu.enums import Fmi2Causality
from pythonfmu.variables import Real

from phri_fmu_errors import FmuCallFailed


def _remembered(vrs: Sequence[int], plans: dict[tuple, tuple], make: Callable[[tuple], tuple]) -> tuple:
    """(vrs, its plan) for a slave to keep as its last list of value references: the plan made once per list and
    kept in ``plans``. A list is kept as None, never matched by identity again: it may change in place."""
    key = vrs if type(vrs) is tuple else tuple(vrs)
    plan = plans.get(key)
    if plan is None:
        plan = plans[key] = make(key)
    return (vrs if type(vrs) is tuple else None, plan)


class DirectAccess:
    """The per-step FMI calls, in one Python call each, and the plans they keep."""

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
