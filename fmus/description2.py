"""The FMI 2.0 model description of a phri-cosim slave (:class:`Fmi2Description`, a part of
:class:`phri_fmu_base.PhriSlave`): what pythonfmu's leaves out (units, ranges, the model structure's dependencies,
the log categories), from the same declarations the bridge reads. Beside it, :mod:`fmus.description3` writes FMI
3.0's at build time; this one is a method pythonfmu's builder calls, so every FMU carries it."""

from __future__ import annotations

from xml.etree.ElementTree import Element, SubElement

from pythonfmu.enums import Fmi2Causality

from phri_fmu_units import UNITS


class Fmi2Description:
    """Model description: what pythonfmu leaves out."""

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
