"""One FMU from an exported package: the four FMUs combined into a container FMU by fmu-manipulation-toolbox.

The toolbox (PyPI ``fmu-manipulation-toolbox``, Renault) writes a C container FMU that embeds other FMUs, links their
ports and steps them as one; any FMI 2.0 host then runs the whole system as a single FMU. Its own SSP reader takes
the connections but ignores the package's ``.ssv`` parameter sets, so this recipe does not hand it the package: it
reads the package here (FMUs, connections, parameter sets, step) and gives the toolbox a JSON description whose
``start`` values are those parameter sets. The container exposes as outputs the signals of the package's
``reference.csv``, under the same names (``instance.variable``), so its trace compares column by column.

Its scheduling is Jacobi, as libcosim's: every embedded FMU steps with the inputs of the previous communication
point, and an output read after a step is the one computed before the new inputs are set (``reference.csv``).
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import shutil
import tempfile
from pathlib import Path

from orchestrator.interop.ssp_files import SspError, read_ssp
from orchestrator.process.owners import temporary_prefix
from orchestrator.storage.results import read_csv


class ContainerError(RuntimeError):
    """The container cannot be built: the toolbox is missing or refused the description."""


def check_fmu_target(target: Path) -> None:
    """An FMU file to write: a .fmu name in a folder that can be written, replacing nothing but an FMU."""
    import zipfile

    from orchestrator.errors import InputError

    target = Path(target)
    if target.suffix != ".fmu":
        raise InputError(f"{target}: an FMU file's name ends in .fmu")
    if target.is_dir() or (target.exists() and not zipfile.is_zipfile(target)):
        raise InputError(f"{target}: exists and is not an FMU; choose another name")
    folder = target.parent if target.parent.exists() else target.parent.parent
    if str(target.resolve()).startswith(("/proc/", "/sys/", "/dev/")) or not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"{target}: cannot write there")


def description(directory: Path, fmu_files: dict[str, str], name: str) -> tuple[dict, float, float, float]:
    """The toolbox's JSON description of the package in ``directory`` (its FMUs given as ``fmu_files``), and the
    package's start, stop and step."""
    package = read_ssp(Path(directory) / "system.ssp")
    try:
        signals = read_csv(Path(directory) / "reference.csv")[0][1:]
        text = {True: "true", False: "false"}
        start_values = [
            [
                fmu_files[instance],
                variable,
                text[value] if isinstance(value, bool) else repr(value) if isinstance(value, float) else str(value),
            ]
            for instance, values in package.parameters.items()
            for variable, value in values.items()
        ]
        assembly = {
            "name": name,
            "step_size": package.step,
            "auto_link": False,
            "auto_input": False,
            "auto_output": False,
            "auto_parameter": False,
            "fmu": [fmu_files[instance] for instance in package.fmus],
            "link": [
                [fmu_files[c.source.instance], c.source.variable, fmu_files[c.target.instance], c.target.variable]
                for c in package.connections
            ],
            "output": [[fmu_files[s.split(".", 1)[0]], s.split(".", 1)[1], s] for s in signals],
            "start": start_values,
        }
        return assembly, package.start, package.stop, package.step
    finally:
        package.cleanup()


def build_container(directory: Path, target: Path | None = None) -> Path:
    """Write ``directory/container.fmu`` (or ``target``) from the package ``directory/system.ssp``."""
    try:
        from fmu_manipulation_toolbox.assembly import Assembly, AssemblyError
    except ImportError:
        raise ContainerError(
            f"{directory}: the container needs fmu-manipulation-toolbox: pip install -e '.[interop]'"
        ) from None
    directory = Path(directory)
    target = Path(target) if target else directory / "container.fmu"
    check_fmu_target(target)
    with _results_lock(target.parent):  # refused while an export writes that folder, never raced
        return _build(directory, target, Assembly, AssemblyError)


def _build(directory: Path, target: Path, Assembly, AssemblyError) -> Path:
    package = read_ssp(directory / "system.ssp")
    with tempfile.TemporaryDirectory(prefix=temporary_prefix("phri-container-")) as work:  # a killed one's: removed
        try:
            fmu_files = {}
            for instance, fmu in package.fmus.items():
                # one file per instance; not "<instance>.fmu": the toolbox names its link variables after the file,
                # and "arm.x[1]" must stay free for the output of that name
                fmu_files[instance] = f"{Path(fmu).stem}_{instance}.fmu"
                shutil.copyfile(fmu, Path(work) / fmu_files[instance])
        finally:
            package.cleanup()
        assembly, *_ = description(directory, fmu_files, target.name)
        (Path(work) / "container.json").write_text(json.dumps(assembly, indent=1))
        toolbox_log = logging.getLogger("fmu_manipulation_toolbox")
        level = toolbox_log.level
        toolbox_log.setLevel(logging.ERROR)  # it reports every unconnected port at INFO and WARNING
        try:
            Assembly("container.json", fmu_directory=Path(work)).make_fmu()
        except (AssemblyError, Exception) as error:  # the toolbox raises its own and plain errors alike
            raise ContainerError(f"{directory}: fmu-manipulation-toolbox refused the container: {error}") from None
        finally:
            toolbox_log.setLevel(level)
        built = Path(work) / target.name
        if not built.is_file():
            raise ContainerError(f"{directory}: fmu-manipulation-toolbox wrote no {target.name}")
        _put(built, target)
    return target


@contextlib.contextmanager
def _results_lock(folder: Path):
    """The lock of ``folder`` if it is a results folder (the export's, by default), held while the container is
    read from it and written into it; nothing otherwise."""
    from orchestrator.storage import manifest
    from orchestrator.storage.locks import FolderLock

    found = manifest.read(folder) if folder.is_dir() else None
    if found is None or found.kind != "run" or found.legacy:
        yield
        return
    with FolderLock(folder):
        yield


def _put(built: Path, target: Path) -> None:
    """Copy the container FMU to ``target`` whole (:func:`orchestrator.storage.results.atomic_write`). In a results folder
    it is listed in the marker: a rerun of the export replaces it as its own."""
    from orchestrator.storage import manifest
    from orchestrator.storage.results import atomic_write

    folder = target.parent
    atomic_write(target, built.read_bytes())
    manifest.sync_folder(folder)
    found = manifest.read(folder)
    if found is not None and found.kind == "run" and not found.legacy:
        manifest.add(folder, [target.name])


__all__ = ["ContainerError", "SspError", "build_container", "description"]
