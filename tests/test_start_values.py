"""The start values each FMU's modelDescription.xml declares are the values the FMU itself starts from, to the last
bit, and written in the shortest text that reads back as that value (Python's repr): a host that sets the declared
start values before initialisation runs the same model, bit for bit, as one that does not (issue 36: pythonfmu wrote
16 digits, and axis_origin[1], 0.27320508075688776 in the FMU, was declared 0.2732050807568878).

Every variable of every FMU that has a start value, FMI 2.0 (read in Initialization Mode before anything is set: the
2.0 table allows no fmi2Get in Instantiated) and FMI 3.0 (read in Instantiated, where FMI 3.0's table lists
"get variable start values")."""

from __future__ import annotations

import shutil

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


def _declared(text: str, kind: str) -> object:
    if kind in ("Real", "Float64"):
        return float(text)
    if kind == "Boolean":
        return text in ("true", "1")
    if kind == "String":
        return text
    return int(text)


def _shortest(value: object, kind: str) -> str:
    """The text a start value must be written as: repr for a float, FMI's true/false for a Boolean."""
    if kind in ("Real", "Float64"):
        return repr(float(value))
    if kind == "Boolean":
        return "true" if value else "false"
    return str(value)


def _answers2(path) -> list[tuple[str, str, object, str]]:
    """(name, declared text, the FMU's own value, type) of every FMI 2.0 variable with a start value, read in
    Initialization Mode."""
    md = read_model_description(str(path))
    folder = extract(str(path))
    slave = FMU2Slave(
        guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="starts"
    )
    try:
        slave.instantiate(loggingOn=True)
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        getters = {
            "Real": slave.getReal,
            "Integer": slave.getInteger,
            "Boolean": slave.getBoolean,
            "String": slave.getString,
        }
        found = []
        for v in md.modelVariables:
            if v.start is not None:
                value = getters[v.type]([v.valueReference])[0]
                found.append((v.name, str(v.start), value.decode() if isinstance(value, bytes) else value, v.type))
        slave.freeInstance()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return found


def _answers3(path) -> list[tuple[str, str, object, str]]:
    """(name, declared text, the FMU's own values, type) of every FMI 3.0 variable with a start value, read in
    Instantiated."""
    md = read_model_description(str(path))
    folder = extract(str(path))
    slave = FMU3Slave(
        guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="starts"
    )
    try:
        slave.instantiate(loggingOn=True)
        found = []
        for v in md.modelVariables:
            if v.start is None:
                continue
            size = 1
            for dimension in v.dimensions:
                size *= int(dimension.start)
            getter = {
                "Float64": slave.getFloat64,
                "Int32": slave.getInt32,
                "Boolean": slave.getBoolean,
                "String": slave.getString,
            }[v.type]
            values = getter([v.valueReference], nValues=size) if v.type != "String" else getter([v.valueReference])
            values = [x.decode() if isinstance(x, bytes) else x for x in values]
            found.append((v.name, str(v.start), values, v.type))
        slave.freeInstance()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return found


def test_every_fmi2_start_value_is_the_fmus_own_in_its_shortest_exact_text(fmu_paths):
    wrong, checked = [], 0
    for name, path in fmu_paths.items():
        for variable, text, value, kind in _answers2(path):
            checked += 1
            if _declared(text, kind) != value or text != _shortest(value, kind):
                wrong.append((name, variable, text, value))
    assert wrong == [] and checked > 150, (checked, wrong)


def test_every_fmi3_start_value_is_the_fmus_own_in_its_shortest_exact_text(fmu3_paths):
    wrong, checked = [], 0
    for name, path in fmu3_paths.items():
        for variable, text, values, kind in _answers3(path):
            texts = [text] if kind == "String" else text.split()
            checked += len(values)
            if [_declared(t, kind) for t in texts] != values or texts != [_shortest(x, kind) for x in values]:
                wrong.append((name, variable, text, values))
    assert wrong == [] and checked > 150, (checked, wrong)


def test_the_human_axis_origin_is_declared_as_the_fmu_computes_it(fmu_paths):
    """The value the issue found one unit in the last place off."""
    md = read_model_description(str(fmu_paths["human"]))
    assert {v.name: v.start for v in md.modelVariables}["axis_origin[1]"] == "0.27320508075688776"
