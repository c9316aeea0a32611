"""The FMI 3.0 face of a ``PhriSlave``: its variables as FMI 3.0 variables (a vector ``x[1]``, ``x[2]`` is one
``Float64`` array ``x`` with its ``<Dimension>``), the model description written with pythonfmu3, and the map the
FMI 3.0 loader reads (``resources/phri_fmu3.map``: which element of the slave each array's values are).

Both come from :func:`variables3`, so the model description and the loader never disagree. Build time only: an FMU
carries none of this module, only its output. The slave under both faces is one and the same ``PhriSlave``
(``components`` code, one implementation); pythonfmu3 writes the model description, and the project's loader and
bridge run the slave (pythonfmu3's own binary links libpython's symbols and cannot run in a host without a Python:
docs/fmus.md, "FMI 3.0").
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any
from xml.etree.ElementTree import Element, SubElement

from .phri_fmu_units import UNITS

#: A vector element's name, ``x[2]``.
ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<index>\d+)\]$")
#: FMI 3.0 types of the slave's pythonfmu (2.0) variable classes, and the loader's letter for each.
TYPES = {"Real": ("Float64", "r"), "Integer": ("Int32", "i"), "Boolean": ("Boolean", "b"), "String": ("String", "s")}
#: Display units of the units that have a more readable one (FMI 3.0 ``<DisplayUnit>``: value = factor · SI value).
DISPLAY_UNITS = {
    "rad": ("deg", 57.29577951308232),
    "rad/s": ("deg/s", 57.29577951308232),
    "rad/s2": ("deg/s2", 57.29577951308232),
}
#: The FMI 3.0 loader's file of the variables, in the FMU's resources.
MAP_FILE = "phri_fmu3.map"
#: FMI 3.0 co-simulation capabilities (what the loader and the bridge implement; see native/phri_fmu_loader3.c).
COSIMULATION = {
    "needsExecutionTool": "true",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canGetAndSetFMUState": "true",
    "canSerializeFMUState": "true",
    "providesDirectionalDerivatives": "false",
    "providesAdjointDerivatives": "false",
    "providesPerElementDependencies": "false",
    "canHandleVariableCommunicationStepSize": "true",
    "maxOutputDerivativeOrder": "0",
    "providesIntermediateUpdate": "false",
    "mightReturnEarlyFromDoStep": "false",
    "canReturnEarlyAfterIntermediateUpdate": "false",
    "hasEventMode": "false",
    "providesEvaluateDiscreteStates": "false",
}


@dataclass(frozen=True)
class Variable3:
    """One FMI 3.0 variable: its value reference, name and type, and the slave's variables that are its elements
    (one for a scalar; none for the independent variable ``time``, value reference 0)."""

    vr: int
    name: str
    type: str
    elements: tuple[Any, ...]

    @property
    def letter(self) -> str:
        return "t" if not self.elements else TYPES[type(self.elements[0]).__name__][1]


def variables3(slave: Any) -> list[Variable3]:
    """The slave's variables as FMI 3.0 variables, in value-reference order: ``time`` first, then each variable or
    run of consecutive elements ``name[1]`` … ``name[n]`` of one vector as one array."""
    found = [Variable3(0, "time", "Float64", ())]
    runs: list[tuple[str, list]] = []
    for v in slave.vars.values():
        match = ELEMENT.match(v.name) if v.name in slave._slots else None
        base = match["base"] if match else v.name
        last = runs[-1] if runs else None
        if match and last and last[0] == base and int(match["index"]) == len(last[1]) + 1:
            last[1].append(v)
        else:
            runs.append((base, [v]))
    for base, elements in runs:
        found.append(Variable3(len(found), base, TYPES[type(elements[0]).__name__][0], tuple(elements)))
    return found


def map_text(variables: list[Variable3]) -> str:
    """resources/phri_fmu3.map: "vr type n element-vr ... name" per variable (native/phri_fmu_loader3.c reads it)."""
    lines = [
        "# phri-cosim FMI 3.0 variables: value reference, type, size, the bridge's value reference of each element,"
        " name\n"
    ]
    for v in variables:
        elements = [e.value_reference for e in v.elements] or [0]
        lines.append(f"{v.vr} {v.letter} {len(elements)} {' '.join(map(str, elements))} {v.name}\n")
    return "".join(lines)


def model_description(slave: Any, model_identifier: str, guid: str) -> Element:
    """The FMI 3.0 model description of ``slave`` (a ``PhriSlave`` built from the slave script), written by
    pythonfmu3 and completed with what it leaves out: the co-simulation capabilities, units with display units,
    min and max, exact start values, and the ModelStructure's dependencies."""
    from pythonfmu3 import CoSimulation, Fmi3SlaveBase, Unit

    variables = variables3(slave)

    class Description(Fmi3SlaveBase, CoSimulation):
        def do_step(self, current_time: float, step_size: float) -> bool:  # never run: it only writes XML
            return True

    description = Description(instance_name="build")
    description.modelName = model_identifier
    description.guid = guid
    for attribute in ("description", "author", "license", "version", "copyright"):  # class attributes, as pythonfmu
        setattr(description, attribute, getattr(type(slave), attribute, getattr(slave, attribute, None)))
    description.log_categories = dict(slave.log_categories)
    used = sorted({slave._units[e.name] for v in variables for e in v.elements if e.name in slave._units})
    description.register_units([Unit(unit, **UNITS[unit]) for unit in used])
    for v in variables:
        description.register_variable(_pythonfmu3_variable(v, slave), nested=False)
    root = description.to_xml()
    _complete(root, slave, variables, model_identifier, used)
    return root


def _pythonfmu3_variable(v: Variable3, slave: Any) -> Any:
    import pythonfmu3
    from pythonfmu3 import Dimension, Fmi3Causality, Fmi3Initial, Fmi3Variability

    if not v.elements:
        return pythonfmu3.Float64(
            "time",
            causality=Fmi3Causality.independent,
            variability=Fmi3Variability.continuous,
            description="simulation time",
            getter=lambda: 0.0,
        )
    first = v.elements[0]
    options: dict[str, Any] = {
        "causality": Fmi3Causality[first.causality.name],
        "variability": Fmi3Variability[first.variability.name],
        "description": re.sub(r" \(component \d+\)$", "", first.description or ""),
    }
    if first.initial is not None:
        options["initial"] = Fmi3Initial[first.initial.name]
    cls = getattr(pythonfmu3, v.type)
    if len(v.elements) > 1:
        options["dimensions"] = [Dimension(start=str(len(v.elements)))]
        options["getter"] = lambda: [e.getter() for e in v.elements]
    else:
        options["getter"] = first.getter
    if v.type == "Float64":
        options["unit"] = slave._units.get(first.name)
    return cls(v.name, **options)


def _complete(root: Element, slave: Any, variables: list[Variable3], model_identifier: str, used: list[str]) -> None:
    cosimulation = root.find("CoSimulation")
    cosimulation.attrib.clear()
    cosimulation.attrib.update({"modelIdentifier": model_identifier, **COSIMULATION})
    for unit in root.iter("Unit"):
        if unit.get("name") in DISPLAY_UNITS:
            name, factor = DISPLAY_UNITS[unit.get("name")]
            SubElement(unit, "DisplayUnit", {"name": name, "factor": repr(factor)})
    by_vr = {v.vr: v for v in variables}
    for element in root.find("ModelVariables"):
        v = by_vr[int(element.get("valueReference"))]
        if not v.elements:
            continue
        first = v.elements[0]
        if "start" in element.attrib or element.find("Start") is not None:
            _set_start(element, v)
        unit = element.get("unit")
        if unit in DISPLAY_UNITS:
            element.set("displayUnit", DISPLAY_UNITS[unit][0])
        for attribute, bounds in (("min", slave._minimum), ("max", slave._maximum)):
            if first.name in bounds:
                bound = bounds[first.name]
                element.set(attribute, repr(float(bound)) if v.type == "Float64" else str(int(bound)))
    _model_structure(root.find("ModelStructure"), slave, variables)


def _set_start(element: Element, v: Variable3) -> None:
    """Start values exact (pythonfmu3 writes 16 digits, and cuts long arrays); a String's as its <Start>."""
    values = [e.getter() for e in v.elements]
    if v.type == "String":
        element.find("Start").set("value", str(values[0]))
    elif v.type == "Float64":
        element.set("start", " ".join(repr(float(x)) for x in values))
    elif v.type == "Boolean":
        element.set("start", " ".join(str(bool(x)).lower() for x in values))
    else:
        element.set("start", " ".join(str(int(x)) for x in values))


def _model_structure(structure: Element, slave: Any, variables: list[Variable3]) -> None:
    """Outputs with the arrays their elements depend on (the slave's ``depends_on``), and every calculated output as
    an initial unknown (FMI 3.0, section 2.4.8)."""
    for child in list(structure):
        structure.remove(child)
    owner = {e.name: v for v in variables for e in v.elements}
    inputs = [v for v in variables if v.elements and v.elements[0].causality.name == "input"]
    outputs = [v for v in variables if v.elements and v.elements[0].causality.name == "output"]
    for v in outputs:
        depends = set()
        for e in v.elements:
            names = slave._depends.get(e.name)
            depends |= {owner[d].vr for d in names} if names is not None else {i.vr for i in inputs}
        attributes = {"valueReference": str(v.vr), "dependencies": " ".join(map(str, sorted(depends)))}
        if depends:
            attributes["dependenciesKind"] = " ".join("dependent" for _ in depends)
        SubElement(structure, "Output", attributes)
    for v in outputs:
        SubElement(structure, "InitialUnknown", {"valueReference": str(v.vr)})
