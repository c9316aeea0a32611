"""A child process of the bench (:mod:`.bench`): libcosim or Ecos on an SSP package, pinned to one core (the
engines' best setting here), recording the given signals; prints its wall seconds per step.

    python engine_child.py '{"repo": ..., "engine": "libcosim", "ssp": ..., "signals": [...], "step": ..., "stop": ...}'
"""

from __future__ import annotations

import json
import os
import sys


def main(argv: list[str]) -> None:
    """Run the engine the JSON argument names and print its wall seconds per step."""
    args = json.loads(argv[1])
    sys.path.insert(0, args["repo"])
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    from orchestrator.interop import engines  # after the checkout is on the path: the bench's own code

    registry = getattr(engines, "ENGINES", None)  # a baseline checkout from before the registry: its run_NAME
    run = registry[args["engine"]].run if registry is not None else getattr(engines, f"run_{args['engine']}")
    trace = run(args["ssp"], args["signals"], args["step"], args["stop"], record=True)
    print(json.dumps(trace.wall_time / trace.steps))


if __name__ == "__main__":
    main(sys.argv)
