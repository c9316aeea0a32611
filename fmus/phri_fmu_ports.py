"""How a phri-cosim slave declares its ports (:class:`PortDeclarations`, a part of :class:`phri_fmu_base.PhriSlave`):
each variable's type, causality, variability, unit, range and dependencies, and what setting it does to the models
(a fixed parameter marks them to be rebuilt, a tunable one retunes them in step mode, an input marks the outputs
stale). The units are :data:`UNITS`, both standards' model descriptions are made from these declarations."""

from __future__ import annotations

import traceback
from pathlib import Path
from typing import Any, Callable, Iterable

from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

from phri_fmu_errors import FmuCallFailed
from phri_fmu_units import UNITS

_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}


class PortDeclarations:
    """Declaring ports: what :meth:`real`, :meth:`discrete` and :meth:`vector` register, and the setters they wrap."""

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
        tunable: bool = False,
    ) -> None:
        """Declare a String, Integer or Boolean parameter or output (variability fixed or discrete); an Integer's
        ``minimum`` and ``maximum`` are its declared ``min`` and ``max``. A ``tunable`` parameter, or one with
        ``retune``, may be set in step mode, as :meth:`real` says."""
        cls = {"string": String, "integer": Integer, "boolean": Boolean}[kind]
        variability = Fmi2Variability.discrete
        if causality == "parameter":
            variability = Fmi2Variability.tunable if tunable or retune is not None else Fmi2Variability.fixed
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
                tunable=tunable,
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
