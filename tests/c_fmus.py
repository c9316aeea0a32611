"""Small FMUs written in C (``tests/models/c``), compiled from source by the tests that need them.

Each model NAME has ``NAME.c`` (the model, on top of the shared FMI 2.0 API in ``fmu_common.h``, or FMI 3.0's in
``fmu3_common.h``) and ``NAME.xml`` (its modelDescription.xml). :func:`build_c_fmu` compiles the C file with gcc
against the FMI headers fmpy ships and zips the shared library with the model description into ``NAME.fmu``.

- ``bouncing_ball``: Model Exchange and Co-Simulation; states h and v, a state event at the floor, Integer and Boolean
  outputs.
- ``clock``: Model Exchange; time events every ``period``, Integer, Enumeration and discrete Real outputs.
- ``lag``: Model Exchange; a first-order lag with a continuous Real input and discrete Integer and Boolean inputs.
- ``ball3``: FMI 3.0 Model Exchange (on ``fmu3_common.h``); a bouncing ball (state events) under a ticking clock (time
  events), with a continuous and a discrete input.
- ``feed``: Co-Simulation; a direct feedthrough (its dependencies declared, and one without) beside a lag whose
  output has none, a local state with an alias, a calculated parameter, and a step discarded with a formatted message
  (logged with a NULL componentEnvironment when anonymous_log is set).
- ``newton``: Co-Simulation; y = (u + r/u)/2, a feedthrough with a pole at u = 0 (a loop y -> u solves sqrt(r)).
- ``latch``: Model Exchange; a discrete feedthrough yd = ud beside a discrete state counting ud's changes, ud refused
  in Continuous-Time Mode.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

from fmus import binaries  # fmi_headers: the FMI headers fmpy ships, as the project's own FMUs build with

SOURCES = Path(__file__).resolve().parent / "models" / "c"
#: the Model Exchange models (tests/test_c_fmus.py runs each through fmpy), and the co-simulation ones of issue 36
C_FMUS: tuple[str, ...] = ("bouncing_ball", "clock", "lag")
CS_FMUS: tuple[str, ...] = ("feed",)
#: Model Exchange models of the corpora's classes (tests/test_corpus_classes.py)
MORE_ME_FMUS: tuple[str, ...] = ("relay", "robertson")
#: FMI 3.0 Model Exchange models (tests/models/c/fmu3_common.h)
FMI3_FMUS: tuple[str, ...] = ("ball3",)
#: the models of the algebraic loops' tests (tests/test_loops.py)
LOOP_FMUS: tuple[str, ...] = ("newton", "latch")
ALL_C_FMUS = C_FMUS + CS_FMUS + MORE_ME_FMUS + FMI3_FMUS + LOOP_FMUS
FLAGS = ("-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra", "-fvisibility=hidden")


class CFmuBuildError(RuntimeError):
    """A test FMU cannot be built: gcc is missing or failed (the message has its stderr)."""


def model_identifier(description: str) -> str:
    """The modelIdentifier of a modelDescription.xml's text (the same for Model Exchange and Co-Simulation)."""
    found = set(re.findall(r'modelIdentifier\s*=\s*"([^"]+)"', description))
    if len(found) != 1:
        raise CFmuBuildError(f"expected one modelIdentifier in the model description, found {sorted(found)}")
    return found.pop()


def build_c_fmu(name: str, out: Path) -> Path:
    """Compile the test model ``name`` (one of :data:`ALL_C_FMUS`) and package it as ``out/<name>.fmu``.

    The FMU holds ``modelDescription.xml`` and ``binaries/linux64/<modelIdentifier>.so``. It is written under a
    temporary name in ``out`` and renamed, so a reader never sees a half-written file. Returns the FMU's path.
    Raises :class:`CFmuBuildError` when gcc is missing or fails (with gcc's stderr), ``ValueError`` for an unknown
    name.
    """
    if name not in ALL_C_FMUS:
        raise ValueError(f"unknown test FMU {name!r}; the C test FMUs are {', '.join(ALL_C_FMUS)}")
    gcc = shutil.which("gcc")
    if gcc is None:
        raise CFmuBuildError("gcc is not installed (Debian: apt-get install gcc)")
    source, description_file = SOURCES / f"{name}.c", SOURCES / f"{name}.xml"
    description = description_file.read_text(encoding="utf-8")
    identifier = model_identifier(description)

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{name}.fmu"
    suffix = f".{os.getpid()}.tmp"
    library = out / f"{identifier}{suffix}.so"
    partial = out / f"{name}.fmu{suffix}"
    try:
        command = [gcc, *FLAGS, f"-I{binaries.fmi_headers()}", f"-I{SOURCES}", str(source), "-o", str(library), "-lm"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            raise CFmuBuildError(
                f"gcc failed to compile {source} (exit {done.returncode}):\n$ {' '.join(command)}\n{done.stderr}"
            )
        platform = "x86_64-linux" if 'fmiVersion="3.0"' in description else "linux64"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("modelDescription.xml", description)
            archive.write(library, f"binaries/{platform}/{identifier}.so")
        os.replace(partial, target)
    finally:
        library.unlink(missing_ok=True)
        partial.unlink(missing_ok=True)
    return target


if __name__ == "__main__":  # python tests/c_fmus.py [OUT]: build them all
    import sys

    folder = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    for each in ALL_C_FMUS:
        print(build_c_fmu(each, folder))
