"""The floors of this design for the bench: the FMUs' own Python models, driven in one Python loop with the values the
master would exchange, and no FMI, no C, no crossing between them.

Each FMU of the system is extracted and its model class (named by ``resources/phri_fmu.cfg``, as the FMU's loader
finds it) instantiated in a process of its own. Two loops then run the master's Gauss-Seidel exchange on the same
value references:

- the models alone: the calls the bridge makes (``set_real``, ``get_real``, ``do_step``), the slave's own handling
  of them included. What the orchestrator's step costs beyond this figure is the FMI layer: C to Python and back;
- the models' arithmetic alone: the values written into and read out of the models' own variables, and
  ``compute_outputs`` and ``advance`` called directly, as a model written for this loop would be. What the models
  alone cost beyond it is the slave's handling of the FMI calls (its plans, its checks, its step).
"""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
import time as clock
from pathlib import Path
from typing import Any

from orchestrator.core.algorithms import set_again

#: the child's script: its argument is the JSON of :func:`_spec`
_CHILD = """
import json, sys
from orchestrator.devtools.floor import _measure_here
print(json.dumps(_measure_here(json.loads(sys.argv[1]))))
"""


def models_alone(system: Any, steps: int) -> dict[str, Any]:
    """CPU µs per step of the models alone (``us_per_step``) and of their arithmetic alone
    (``arithmetic_us_per_step``), in a fresh process, for a system of this project's FMUs (each carries its model's
    Python); each the best of three runs of ``steps`` steps."""
    spec = {
        "fmus": {name: str(path) for name, path in system.fmus.items()},
        "connections": [c.text for c in system.connections],
        "parameters": system.parameters,
        "step": system.step,
        "start": system.start,
        "steps": steps,
    }
    done = subprocess.run(
        [sys.executable, "-c", _CHILD, json.dumps(spec)], capture_output=True, text=True, timeout=3600
    )
    if done.returncode != 0:
        raise RuntimeError(f"the models-alone loop failed: {done.stderr.strip().splitlines()[-1:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _measure_here(spec: dict[str, Any]) -> dict[str, float]:
    """In the child: instantiate every model, initialise it as the master does, run the loop."""
    from orchestrator.core.fmi.archive import extraction, keep_extractions
    from orchestrator.core.master import Master, System
    from orchestrator.scenario.types import Connection

    system = System(
        fmus={k: Path(v) for k, v in spec["fmus"].items()},
        step=spec["step"],
        start=spec["start"],
        connections=tuple(map(Connection.from_text, spec["connections"])),
        parameters=spec["parameters"],
        stop=spec["start"] + spec["steps"] * spec["step"],
    )
    master = Master(system)  # the checks, the order and which inputs and outputs are exchanged; nothing loaded
    keep_extractions()  # the folders removed when this process ends
    folders = {name: extraction(slave.path)[0] for name, slave in master.instances.items()}
    figures: dict[str, Any] = {}
    for key, loop in (("us_per_step", _loop), ("arithmetic_us_per_step", _arithmetic_loop)):
        runs = []
        for _ in range(3):  # fresh models for each run, the best run kept
            models = {name: _model(name, folder) for name, folder in folders.items()}
            for name, model in models.items():
                model.setup_experiment(system.start, None, None)
                model.enter_initialization_mode()
                for port, value in master.instances[name].start_values:
                    setter = {
                        "Real": model.set_real,
                        "Integer": model.set_integer,
                        "Enumeration": model.set_integer,
                        "Boolean": model.set_boolean,
                        "String": model.set_string,
                    }[port.type]
                    setter([port.vr], [value])
            plan = _plan(master, models)
            for model in models.values():
                model.exit_initialization_mode()
            runs.append(loop(plan, models, master.order, system.start, system.step, spec["steps"]))
        figures[key] = 1e6 * min(runs)
        # the outputs read at the last communication point, to hold each loop to the master's exchange (a test does)
        figures["last_outputs" if loop is _loop else "last_outputs_arithmetic"] = {
            name: dict(zip(master.instances[name].outputs["Real"], out_values))
            for model, _, _, _, _, _, out_values in plan
            for name in [model.instance_name]
        }
    return figures


def _model(name: str, directory: str) -> Any:
    """The FMU's model object, made as its loader makes it (the package and class of resources/phri_fmu.cfg)."""
    resources = Path(directory) / "resources"
    config = dict(
        line.split("=", 1)
        for line in (resources / "phri_fmu.cfg").read_text().splitlines()
        if "=" in line and not line.startswith("#")
    )
    sys.path.insert(0, str(resources))
    module = importlib.import_module(f"{config['package']}.{config['module']}")
    return getattr(module, config["class"])(instance_name=name, resources=str(resources))


def _plan(master: Any, models: dict[str, Any]) -> list:
    """Per instance in order: its Real inputs' value references and values, their copies from the sources' outputs
    (forward, and back for sources later in the order), its Real outputs' value references."""
    outputs = {name: [0.0] * len(slave.outputs["Real"]) for name, slave in master.instances.items()}
    plan = []
    for name in master.order:
        slave = master.instances[name]
        in_vrs = tuple(slave.ports[n].vr for n in slave.inputs["Real"])
        out_vrs = tuple(slave.ports[n].vr for n in slave.outputs["Real"])
        forward, back = [], []
        for connection in master.system.connections:
            if connection.target.instance != name:
                continue
            source = master.instances[connection.source.instance]
            copy = (
                slave.inputs["Real"].index(connection.target.variable),
                outputs[source.name],
                source.outputs["Real"].index(connection.source.variable),
            )
            (back if set_again("gauss-seidel", master.order, connection) else forward).append(copy)
        plan.append((models[name], in_vrs, [0.0] * len(in_vrs), forward, back, out_vrs, outputs[name]))
    return plan


def _loop(plan: list, models: dict, order: list[str], start: float, h: float, steps: int) -> float:
    """CPU seconds per step of the Gauss-Seidel exchange and the steps, the models' own methods called directly."""
    steppers = [models[name].do_step for name in order]
    began = clock.process_time()
    for n in range(steps):
        now = start + n * h
        for model, in_vrs, in_values, forward, _, out_vrs, out_values in plan:
            if forward:
                for index, buffer, k in forward:
                    in_values[index] = buffer[k]
                model.set_real(in_vrs, in_values)
            if out_vrs:
                out_values[:] = model.get_real(out_vrs)
        for model, in_vrs, in_values, _, back, _, _ in plan:
            if back:
                for index, buffer, k in back:
                    in_values[index] = buffer[k]
                model.set_real(in_vrs, in_values)
        for do_step in steppers:
            if not do_step(now, h):
                raise RuntimeError(f"a model failed its step at t = {now:g} s")
    return (clock.process_time() - began) / steps


def _arithmetic_loop(plan: list, models: dict, order: list[str], start: float, h: float, steps: int) -> float:
    """CPU seconds per step of the same exchange with the models' arithmetic alone: each value copied straight into
    the model's variable and out of it, ``compute_outputs`` once per step and ``advance``, as ``do_step`` would."""
    direct = []
    for model, in_vrs, _, forward, back, out_vrs, out_values in plan:
        writers, readers = model.direct_ports(in_vrs, writing=True), model.direct_ports(out_vrs, writing=False)
        direct.append((model, _direct(forward, writers), _direct(back, writers), readers, out_values))
    began = clock.process_time()
    for n in range(steps):
        now = start + n * h
        for model, forward, _, readers, out_values in direct:
            for buffer, k, array, index, setter in forward:
                if array is None:
                    setter(buffer[k])
                else:
                    array[index] = buffer[k]
            model.evaluate_directly()
            for j, (array, index, getter) in enumerate(readers):
                out_values[j] = getter() if array is None else array[index]
        for model, _, back, _, _ in direct:
            for buffer, k, array, index, setter in back:
                if array is None:
                    setter(buffer[k])
                else:
                    array[index] = buffer[k]
        for model, *_ in direct:
            model.advance(now, h)
            model.time = now + h
    return (clock.process_time() - began) / steps


def _direct(copies: list, writers: list) -> list[tuple]:
    """Each copy (target input's index, source buffer, its index) as (source buffer, its index, the input's list or
    None, the element's index, the input's setter)."""
    return [(buffer, k, *writers[index]) for index, buffer, k in copies]
