"""The Python code an FMU carries: one private package under its resources, holding pythonfmu's run-time modules,
the components, the base modules and the slave script, their imports of each other made relative
(:func:`stage_package`), and the slave class imported from it as the FMU's bridge will (:func:`slave_class`)."""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import py_compile
import re
import sys
from pathlib import Path

import components

FMUS_DIR = Path(__file__).resolve().parent
COMPONENTS_DIR = Path(components.__file__).resolve().parent
#: The modules of ``components`` the FMUs run (plain Python, standard library only; the training stays out).
RUNTIME_COMPONENTS = (
    "__init__.py",
    "arm.py",
    "arm_motion.py",
    "axis.py",
    "controllers.py",
    "estimation.py",
    "human.py",
    "intentions.py",
    "limb_adaptation.py",
    "limb_model.py",
    "linalg.py",
    "npz.py",
    "rbf.py",
    "sensor.py",
)
#: pythonfmu's modules an Fmi2Slave needs at run time (its builder and command line stay out).
PYTHONFMU_RUNTIME = ("_version.py", "default_experiment.py", "enums.py", "fmi2slave.py", "logmsg.py", "variables.py")
#: The modules of fmus/ every FMU carries beside its slave script: phri_fmu_base's PhriSlave and its parts.
BASE_MODULES = (
    "phri_fmu_base.py",
    "phri_fmu_ports.py",
    "phri_fmu_access.py",
    "phri_fmu_state.py",
    "phri_fmu_errors.py",
    "phri_fmu_units.py",
    "description2.py",
)


def stage_package(script: Path, imports: list[Path], resources: Path) -> str:
    """Copy the FMU's Python code into one package under ``resources``, compiled too; return its name."""
    import pythonfmu

    pythonfmu_dir = Path(pythonfmu.__file__).resolve().parent
    files: dict[str, bytes] = {
        "__init__.py": b'"""The Python code of one phri-cosim FMU (see fmus/build.py)."""\n',
        "pythonfmu/__init__.py": b'"""The run-time modules of pythonfmu, unchanged; its builder stays out of the FMU."""\n',
    }
    for name in PYTHONFMU_RUNTIME:
        files[f"pythonfmu/{name}"] = (pythonfmu_dir / name).read_bytes()
    for name in RUNTIME_COMPONENTS:
        files[f"components/{name}"] = (COMPONENTS_DIR / name).read_bytes()
    base = [FMUS_DIR / module for module in BASE_MODULES]
    own = {"components", "pythonfmu", *(p.stem for p in base), script.stem, *(p.stem for p in imports)}
    for path in (*base, *imports, script):
        files[path.name] = relative_imports(path.read_text(), own, str(path)).encode()
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + files[name] + b"\0")
    package = f"_{script.stem}_{digest.hexdigest()[:12]}"
    written = []
    for name, data in files.items():
        path = resources / package / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
        written.append(path)
    for path in written:  # a 3.11 host imports these without compiling; others compile the sources
        relative = path.relative_to(resources).as_posix()
        cache = path.parent / "__pycache__" / f"{path.stem}.{sys.implementation.cache_tag}.pyc"
        py_compile.compile(
            str(path),
            cfile=str(cache),
            dfile=relative,
            doraise=True,
            invalidation_mode=py_compile.PycInvalidationMode.UNCHECKED_HASH,
        )
    return package


def relative_imports(source: str, own: set[str], filename: str = "<source>") -> str:
    """``source`` with every ``from X... import`` of a module in ``own`` made relative (``from .X... import``).

    The FMU's modules sit at the root of its package; ``import X`` of an own module cannot be made relative and is
    refused, so that no FMU module ever imports a top-level name another FMU could also have.
    """
    lines = source.splitlines(keepends=True)
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] in own for a in node.names):
            raise ValueError(f"{filename}:{node.lineno}: write 'from ... import ...' for the FMU's own modules")
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module.split(".")[0] in own:
            line = lines[node.lineno - 1]
            head, tail = line[: node.col_offset], line[node.col_offset :]
            lines[node.lineno - 1] = head + re.sub(
                rf"^from\s+{re.escape(node.module)}\b", f"from .{node.module}", tail, count=1
            )
    return "".join(lines)


def slave_class(resources: Path, package: str, module: str) -> type:
    """The slave class, imported from the staged package as the FMU's bridge imports it."""
    root = resources / package
    spec = importlib.util.spec_from_file_location(package, root / "__init__.py", submodule_search_locations=[str(root)])
    sys.modules[package] = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(sys.modules[package])
        slave_module = importlib.import_module(f"{package}.{module}")
        from_pythonfmu = importlib.import_module(f"{package}.pythonfmu.fmi2slave").Fmi2Slave
    except BaseException:
        forget_package(package)
        raise
    classes = [
        c
        for c in vars(slave_module).values()
        if isinstance(c, type) and issubclass(c, from_pythonfmu) and c.__module__ == slave_module.__name__
    ]
    if len(classes) != 1:
        forget_package(package)
        raise ValueError(f"{module}.py must define exactly one Fmi2Slave class, found {len(classes)}")
    return classes[0]


def forget_package(package: str) -> None:
    for name in [n for n in sys.modules if n == package or n.startswith(package + ".")]:
        del sys.modules[name]
