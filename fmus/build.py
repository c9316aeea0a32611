"""Build the four FMUs with pythonfmu, and bake a trained network into a copy of the estimator FMU.

Each FMU carries, in its resources, its own slave script, the shared `phri_fmu_base` module and the whole
`components` package: the FMU needs only a Python 3.11 host with numpy and scipy, not this repository.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import components

FMUS_DIR = Path(__file__).resolve().parent
COMPONENTS_DIR = Path(components.__file__).resolve().parent
#: Where built FMUs go unless told otherwise (git-ignored).
DEFAULT_OUT = FMUS_DIR / "dist"
#: Name inside the estimator's resources of a baked network (the estimator looks for the same name).
BAKED_NETWORK = "network.npz"


@dataclass(frozen=True)
class FmuSpec:
    """One FMU of the product: its slave script, the model identifier (the class name) it builds to, and the other
    slave scripts it imports."""

    script: str
    model_identifier: str
    imports: tuple[str, ...] = ()

    @property
    def filename(self) -> str:
        return f"{self.model_identifier}.fmu"


FMU_SPECS: dict[str, FmuSpec] = {
    "arm": FmuSpec("phri_arm.py", "PhriArm"),
    "human": FmuSpec("phri_human.py", "PhriHuman"),
    "estimator": FmuSpec("phri_estimator.py", "PhriEstimator"),
    "controller": FmuSpec("phri_controller.py", "PhriController"),
    "human_full": FmuSpec("phri_human_full.py", "PhriHumanFull", imports=("phri_human.py",)),
}

#: pythonfmu model options: the slaves save and restore all their hidden state (phri_fmu_base).
BUILD_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}


def source_files(name: str) -> list[Path]:
    """Every file whose change makes the FMU ``name`` out of date."""
    spec = FMU_SPECS[name]
    files = [FMUS_DIR / spec.script, FMUS_DIR / "phri_fmu_base.py", Path(__file__).resolve()]
    files += [FMUS_DIR / script for script in spec.imports]
    files += sorted(COMPONENTS_DIR.glob("*.py"))
    return files


def fmu_path(name: str, out: Path = DEFAULT_OUT) -> Path:
    return Path(out) / FMU_SPECS[name].filename


def is_stale(name: str, out: Path = DEFAULT_OUT) -> bool:
    """True when the FMU is missing or older than any of its sources."""
    target = fmu_path(name, out)
    if not target.is_file():
        return True
    built = target.stat().st_mtime
    return any(source.stat().st_mtime > built for source in source_files(name))


def build(name: str, out: Path = DEFAULT_OUT) -> Path:
    """Build one FMU into ``out`` (written to a temporary file first, then renamed into place)."""
    from pythonfmu.builder import FmuBuilder

    if name not in FMU_SPECS:
        raise ValueError(f"unknown FMU {name!r}: choose from {', '.join(FMU_SPECS)}")
    spec = FMU_SPECS[name]
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="phri-build-", dir=out) as staging:
        built = FmuBuilder.build_FMU(
            FMUS_DIR / spec.script,
            dest=staging,
            project_files=[FMUS_DIR / "phri_fmu_base.py", COMPONENTS_DIR, *(FMUS_DIR / s for s in spec.imports)],
            **BUILD_OPTIONS,
        )
        target = out / spec.filename
        os.replace(built, target)
    return target


def ensure_built(names: list[str] | None = None, out: Path = DEFAULT_OUT) -> dict[str, Path]:
    """Build the FMUs that are missing or out of date; return the path of each."""
    paths = {}
    for name in names or list(FMU_SPECS):
        paths[name] = build(name, out) if is_stale(name, out) else fmu_path(name, out)
    return paths


def bake_network(estimator_fmu: Path, network_file: Path, target: Path) -> Path:
    """Copy the estimator FMU to ``target`` with the network in its resources and ``network_file`` pointing at it.

    The network is checked (it must load) before anything is written; the copy is written to a temporary file and
    renamed, so a failure never leaves a half-written FMU.
    """
    from components.rbf import RBFNetwork

    network = RBFNetwork.load(network_file)  # refuse a corrupt network before writing
    estimator_fmu, target = Path(estimator_fmu), Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=target.name, suffix=".tmp", dir=target.parent)
    os.close(fd)
    try:
        with zipfile.ZipFile(estimator_fmu) as source, zipfile.ZipFile(tmp_name, "w", zipfile.ZIP_DEFLATED) as copy:
            for item in source.infolist():
                data = source.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = _set_start(data, "network_file", BAKED_NETWORK)
                    data = _set_start(data, "inputs", ",".join(network.input_names))
                elif item.filename == f"resources/{BAKED_NETWORK}":
                    continue
                copy.writestr(item, data)
            copy.write(network_file, f"resources/{BAKED_NETWORK}")
        os.replace(tmp_name, target)
    finally:
        if os.path.exists(tmp_name):
            os.remove(tmp_name)
    return target


def _set_start(model_description: bytes, variable: str, value: str) -> bytes:
    root = ElementTree.fromstring(model_description)
    for element in root.find("ModelVariables"):
        if element.get("name") == variable:
            element.find("String").set("start", value)
            break
    else:
        raise ValueError(f"the FMU has no variable {variable!r} to bake a network into")
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def clean(out: Path = DEFAULT_OUT) -> None:
    """Remove the build folder."""
    shutil.rmtree(out, ignore_errors=True)
