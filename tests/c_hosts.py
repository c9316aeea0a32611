"""What the tests that run FMUs in C hosts of their own share: the hosts' compilation, a clean environment, and
an unpacked FMU's view (its folder, model description and variables by name)."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

from fmpy import read_model_description

from fmus import binaries

HOSTS = Path(__file__).parent / "host"
#: env -i PATH=/usr/bin:/bin: no PYTHONHOME, PYTHONPATH, LD_PRELOAD, venv
CLEAN_ENV = {"PATH": "/usr/bin:/bin"}


def compile_host(name: str, folder: Path) -> Path:
    """tests/host/NAME.c compiled with the machine's compiler against fmpy's FMI headers, into ``folder``."""
    target = Path(folder) / name
    subprocess.run(
        [
            binaries.compiler(),
            "-O1",
            "-g",
            "-Wall",
            f"-I{binaries.fmi_headers()}",
            str(HOSTS / f"{name}.c"),
            "-o",
            str(target),
            "-ldl",
            "-lm",
            "-pthread",
        ],
        check=True,
        capture_output=True,
    )
    return target


def unpack(fmu_paths: dict[str, Path], root: Path) -> dict[str, Path]:
    """Each FMU extracted into a folder of its own under ``root``, as a host does."""
    folders = {}
    for name, path in fmu_paths.items():
        with zipfile.ZipFile(path) as archive:
            archive.extractall(root / name)
        folders[name] = root / name
    return folders


class Fmu:
    """An extracted FMU: its folder and model description, variables by name."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.md = read_model_description(str(self.folder / "modelDescription.xml"))
        self.identifier = self.md.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in self.md.modelVariables}

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def outputs(self) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
