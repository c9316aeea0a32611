"""Build the FMUs, and bake a trained network into a copy of the estimator FMU.

An FMU here is self-contained: it runs in any FMI host that has a Python 3.11 somewhere on the machine (see
docs/fmus-in-other-tools.md), with nothing of this project installed. Its archive holds

- ``modelDescription.xml``: written by the slave's pythonfmu ``to_xml`` (and ``PhriSlave``'s additions), its start
  values exact (:func:`exact_start_values`);
- ``binaries/linux64/<modelIdentifier>.so``: the loader (``native/phri_fmu_loader.c`` with ``phri_fmu_python.c``),
  which finds and starts a Python, and ``phri_fmu_bridge.so``, the FMI interface on the Python model
  (``native/phri_fmu_bridge.c``); an FMI 3.0 build (``fmi=3``) has ``binaries/x86_64-linux/`` with the FMI 3.0
  loader (``native/phri_fmu_loader3.c``) and the same bridge, its model description from :mod:`fmus.description3`
  and ``resources/phri_fmu3.map``;
- ``resources/phri_fmu.cfg``: the Python version it was built for, and where its model is;
- ``resources/<package>/``: the model's Python code as one private package, named after the model and a hash of
  its content: pythonfmu's runtime modules, the ``components`` the FMU needs (standard library only), the shared
  ``phri_fmu_base`` and the slave script, with their imports of each other made relative. So two FMUs, or an FMU
  and its host, never import each other's modules, whatever the names. Compiled ``.pyc`` files ship beside it.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable
from xml.dom.minidom import parseString
from xml.etree import ElementTree

from . import binaries, description3
from .staging import (
    BASE_MODULES,
    COMPONENTS_DIR,
    FMUS_DIR,
    RUNTIME_COMPONENTS,
    forget_package,
    slave_class,
    stage_package,
)

#: The folder of an explicit ``--out`` build; without one, FMUs go to :func:`default_out`.
DEFAULT_OUT: Path | None = None
#: Name inside the estimator's resources of a baked network (the estimator looks for the same name).
BAKED_NETWORK = "network.npz"
#: The platform folder of the binaries this build makes: FMI 2.0's name, and FMI 3.0's platform tuple.
PLATFORM, PLATFORM3 = "linux64", "x86_64-linux"
#: The FMI versions an FMU can be built for (2 is the default).
FMI_VERSIONS = (2, 3)
#: Archive entries get this timestamp: the same sources give the same archive, apart from the model description's
#: generation date.
ZIP_DATE = (1980, 1, 1, 0, 0, 0)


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
    "sensor": FmuSpec("phri_sensor.py", "PhriSensor"),
}


#: Model options: the slaves save and restore all their hidden state (phri_fmu_base).
BUILD_OPTIONS = {"canGetAndSetFMUstate": True, "canSerializeFMUstate": True}


def source_files(name: str) -> list[Path]:
    """Every file whose change makes the FMU ``name`` out of date."""
    spec = FMU_SPECS[name]
    files = [
        FMUS_DIR / spec.script,
        *(FMUS_DIR / module for module in BASE_MODULES),
        Path(__file__).resolve(),
        Path(binaries.__file__).resolve(),
        Path(description3.__file__).resolve(),
    ]
    files += [FMUS_DIR / script for script in spec.imports]
    files += [COMPONENTS_DIR / module for module in RUNTIME_COMPONENTS]
    files += [binaries.NATIVE_DIR / source for source in binaries.SOURCES]
    return files


def default_out(fmi: int = 2, fresh: bool = False) -> Path:
    """The user's cache (``$XDG_CACHE_HOME/phri-cosim/fmus/<key>``, its ``fmi3`` folder for FMI 3.0), never the
    installed package: one folder per content of the FMUs' sources, the Python and pythonfmu, so that two checkouts
    or versions never share a build. ``fresh``: the sources read again whatever their times say."""
    folder = binaries.cache_folder() / "fmus" / _sources_key(fresh)
    return folder if fmi == 2 else folder / f"fmi{fmi}"


#: the last key of the sources, and the size, times and inode of each file it was read from
_KEY: tuple[tuple, str] | None = None


def _sources_key(fresh: bool = False) -> str:
    """The digest of the FMUs' sources, the Python and pythonfmu; read again only when a source's size, inode,
    modification or change time has changed since (a scenario's check asks for it once per FMU and run: 18 times for
    case 1), or when ``fresh``. The change time (ctime) is the kernel's: restoring a file's mtime moves it."""
    import pythonfmu
    import pythonfmu3

    global _KEY
    paths = sorted({source for name in FMU_SPECS for source in source_files(name)})
    stats = [path.stat() for path in paths]
    signature = tuple((path, s.st_size, s.st_mtime_ns, s.st_ctime_ns, s.st_ino) for path, s in zip(paths, stats))
    if fresh or _KEY is None or _KEY[0] != signature:
        digest = hashlib.sha256(f"{sys.version_info[:2]} {pythonfmu.__version__} {pythonfmu3.__version__}".encode())
        for path in paths:
            digest.update(path.name.encode() + b"\0" + path.read_bytes())
        _KEY = (signature, digest.hexdigest()[:16])
    return _KEY[1]


def fmu_path(name: str, out: Path | None = None, fmi: int = 2) -> Path:
    return Path(out or default_out(fmi)) / FMU_SPECS[name].filename


def is_stale(name: str, out: Path | None = None, fmi: int = 2) -> bool:
    """True when the FMU is missing, or (in a folder given with --out) older than any of its sources."""
    target = fmu_path(name, out, fmi)
    if not target.is_file():
        return True
    if out is None:
        return False  # the default folder is named after the sources' content
    built = target.stat().st_mtime
    return any(source.stat().st_mtime > built for source in source_files(name))


def build(name: str, out: Path | None = None, fmi: int = 2) -> Path:
    """Build one of the product's FMUs, for FMI 2.0 or 3.0 (``fmi``), into ``out``."""
    if name not in FMU_SPECS:
        raise ValueError(f"unknown FMU {name!r}: choose from {', '.join(FMU_SPECS)}")
    spec = FMU_SPECS[name]
    # the cache's folder from the sources as they are now: a build never lands under another content's key
    return build_fmu(
        FMUS_DIR / spec.script,
        Path(out or default_out(fmi, fresh=True)),
        [FMUS_DIR / s for s in spec.imports],
        BUILD_OPTIONS,
        fmi,
    )


def build_fmu(
    script: Path, out: Path, imports: Iterable[Path] = (), options: dict[str, bool] | None = None, fmi: int = 2
) -> Path:
    """Build the FMU of a ``PhriSlave`` script (with the other slave scripts it imports) into ``out``: FMI 2.0, or
    FMI 3.0 with ``fmi=3`` (the same slave and bridge; the model description of :mod:`fmus.description3` and the
    FMI 3.0 loader).

    The archive is written to a temporary file and renamed into place, so a failed build never leaves a broken FMU.
    """
    if fmi not in FMI_VERSIONS:
        raise ValueError(f"FMI version {fmi!r}: choose from {', '.join(map(str, FMI_VERSIONS))}")
    script = Path(script)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    native = binaries.native_binaries()
    platform, loader = (PLATFORM, native.loader) if fmi == 2 else (PLATFORM3, native.loader3)
    with tempfile.TemporaryDirectory(prefix="phri-build-", dir=out) as staging:
        resources = Path(staging) / "resources"
        package = stage_package(script, list(imports), resources)
        cls = slave_class(resources, package, script.stem)
        model_identifier = cls.__name__
        instance = cls(instance_name="build", resources=str(resources))
        instance.guid = uuid.uuid5(uuid.NAMESPACE_URL, f"phri-cosim:{package}")  # the same code, the same GUID
        if fmi == 2:
            xml = instance.to_xml(options or {})
            exact_start_values(xml, instance)
        else:
            xml = description3.model_description(instance, model_identifier, str(instance.guid))
            (resources / description3.MAP_FILE).write_text(description3.map_text(description3.variables3(instance)))
        forget_package(package)
        config = {
            **binaries.recorded_python(),
            "package": package,
            "module": script.stem,
            "class": model_identifier,
            "guid": str(instance.guid),
        }
        (resources / "phri_fmu.cfg").write_text(
            "# phri-cosim FMU runtime: the Python version this FMU was built for, and where its model is\n"
            + "".join(f"{key}={value}\n" for key, value in config.items())
        )
        target = out / f"{model_identifier}.fmu"
        tmp = target.with_name(f"{target.name}.{os.getpid()}.tmp")
        try:
            with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
                _write(
                    archive,
                    "modelDescription.xml",
                    parseString(ElementTree.tostring(xml, "UTF-8")).toprettyxml(encoding="UTF-8"),
                )
                _write(archive, f"binaries/{platform}/{model_identifier}.so", loader.read_bytes())
                _write(archive, f"binaries/{platform}/{binaries.BRIDGE}", native.bridge.read_bytes())
                for path in sorted(resources.rglob("*")):
                    if path.is_file():
                        _write(archive, f"resources/{path.relative_to(resources).as_posix()}", path.read_bytes())
            os.replace(tmp, target)
        finally:
            tmp.unlink(missing_ok=True)
    return target


def exact_start_values(root: ElementTree.Element, slave: object) -> None:
    """Each Real's ``start`` in an FMI 2.0 model description as the shortest text that reads back as the value the
    slave starts from (``repr``). pythonfmu writes 16 significant digits, which for some values is one unit in the
    last place off (``axis_origin[1]``: 0.27320508075688776 in the FMU, ``0.2732050807568878`` written), so that a
    host that sets the declared start values runs another model than one that does not. The FMI 3.0 description
    writes its start values the same way (:mod:`fmus.description3`)."""
    variables = {v.name: v for v in slave.vars.values()}
    for element in root.find("ModelVariables"):
        real = element.find("Real")
        if real is not None and "start" in real.attrib:
            real.set("start", repr(float(variables[element.get("name")].getter())))


def _write(archive: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = (0o755 if name.endswith(".so") else 0o644) << 16
    archive.writestr(info, data)


def ensure_built(names: list[str] | None = None, out: Path | None = None, fmi: int = 2) -> dict[str, Path]:
    """Build the FMUs (FMI 2.0, or 3.0 with ``fmi=3``) that are missing or out of date; return the path of each."""
    paths = {}
    for name in names or list(FMU_SPECS):
        paths[name] = build(name, out, fmi) if is_stale(name, out, fmi) else fmu_path(name, out, fmi)
    return paths


def bake_network(estimator_fmu: Path, network_file: Path, target: Path) -> Path:
    """Copy the estimator FMU to ``target`` with the network in its resources and ``network_file`` pointing at it.

    The network is checked (it must load) before anything is written; the copy is written to a temporary file and
    renamed, so a failure never leaves a half-written FMU.
    """
    from components.limb_model import load_estimator_model

    network = load_estimator_model(network_file)  # refuse a corrupt network (or limb model) before writing
    estimator_fmu, target = Path(estimator_fmu), Path(target)
    if target.suffix != ".fmu" or target.is_dir() or (target.exists() and not zipfile.is_zipfile(target)):
        raise ValueError(f"{target}: not a name for an FMU file (it must end in .fmu, and replace nothing but an FMU)")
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
    """The model description with the String parameter ``variable`` starting at ``value`` (FMI 2.0: a
    ``ScalarVariable``'s ``<String start>``; FMI 3.0: a ``<String>``'s ``<Start value>``)."""
    root = ElementTree.fromstring(model_description)
    for element in root.find("ModelVariables"):
        if element.get("name") == variable:
            if element.tag == "String":
                element.find("Start").set("value", value)
            else:
                element.find("String").set("start", value)
            break
    else:
        raise ValueError(f"the FMU has no variable {variable!r} to bake a network into")
    return ElementTree.tostring(root, encoding="UTF-8", xml_declaration=True)


def clean(out: Path | None = None) -> None:
    """Remove the build folder."""
    shutil.rmtree(out or default_out(), ignore_errors=True)
