"""A child process of the bench (:mod:`.bench`), run in a checkout's own Python, an older checkout's and this one's
alike, each in a fresh process (neither pays for the bench's own process, which has run dozens of systems by then):
that code's master on its own case 1 predicting system, its CPU per step marginal to setup (two run lengths), and
the calibration loop in the same process. Prints both as JSON.

    python baseline_child.py '{"checkout": ..., "network_folder": ..., "steps": ..., "algorithm": ...}'

It imports the checkout's code by name: a checkout from before the subpackages (issue 35) has ``orchestrator.pipeline``
and ``orchestrator.master`` as modules of their own.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from pathlib import Path


def _code() -> tuple:
    """The checkout's pipeline module and Master class, in either layout."""
    try:
        pipeline = importlib.import_module("orchestrator.pipeline.phases")
        master = importlib.import_module("orchestrator.core.master")
    except ImportError:  # before the subpackages
        pipeline = importlib.import_module("orchestrator.pipeline")
        master = importlib.import_module("orchestrator.master")
    return pipeline, master.Master


#: the calibration loop's length (what a step's cost is divided by, in the bench and in this child alike)
CALIBRATION_ITERATIONS = 1_000_000


def calibration(repeat: int = 5) -> float:
    """CPU seconds of a fixed pure-Python loop (the best of ``repeat``), in this process: what a step's cost is
    divided by. The bench (:mod:`.bench`) times its own process with this same function."""
    best = float("inf")
    for _ in range(repeat):
        started = time.process_time()
        total = 0.0
        for i in range(CALIBRATION_ITERATIONS):
            total += i * 0.5
        best = min(best, time.process_time() - started)
    return best


def main(argv: list[str]) -> None:
    """Measure the checkout the JSON argument names and print its CPU per step and its calibration."""
    args = json.loads(argv[1])
    sys.path.insert(0, args["checkout"])
    load = importlib.import_module("orchestrator.scenario").load
    pipeline, master_class = _code()
    scenario = load(Path(args["checkout"]) / "scenarios" / "case1_jacobi.yaml")
    networks = pipeline.planned_networks(scenario, Path(args["network_folder"]))
    systems = pipeline.systems(scenario, pipeline.fmu_files(scenario), networks)
    system = next(s for p, r, s in systems if p.name == "predict")
    system.algorithm = args["algorithm"]

    def cpu(stop: float) -> tuple[float, int]:
        system.stop = stop
        started = time.process_time()
        result = master_class(system).run()
        assert result.complete, result.fault
        return time.process_time() - started, result.steps

    (short, n_short), (long, n_long) = cpu(1.0), cpu(1.0 + args["steps"] * system.step)
    per_step = (long - short) / (n_long - n_short)
    print(json.dumps({"cpu_per_step": per_step, "calibration": calibration(5)}))


if __name__ == "__main__":
    main(sys.argv)
