"""Compile the native files every FMU carries: its loader (the FMU's binary: one for FMI 2.0, one for FMI 3.0) and
its Python bridge.

They come from ``fmus/native/`` and are compiled with the machine's C compiler (``$CC``, else gcc) against the FMI
headers that fmpy ships and the headers of the Python running this build, whose version the loader then starts in
hosts without a Python (see ``native/phri_fmu_loader.c``). They are compiled once per source content, compiler and
Python, into a cache folder, and copied into each FMU.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path
from typing import NamedTuple

NATIVE_DIR = Path(__file__).resolve().parent / "native"
SOURCES = (
    "phri_fmu_python.c",
    "phri_fmu_python.h",
    "phri_fmu_loader.c",
    "phri_fmu_loader3.c",
    "phri_fmu_bridge.c",
    "phri_fmu_state.c",
    "phri_fmu_bridge.h",
    "phri_fmu_contract.h",
    "phri_fmu_registry.h",
    "phri_fmu_runtime.h",
)
LOADER, LOADER3, BRIDGE = "loader.so", "loader3.so", "phri_fmu_bridge.so"
FLAGS = [
    "-std=gnu11",
    "-O2",
    "-shared",
    "-fPIC",
    "-pthread",
    "-fvisibility=hidden",
    "-Wall",
    "-Wno-unused-parameter",
    "-Wno-format-truncation",
]


class BuildError(RuntimeError):
    """The native part of an FMU cannot be built on this machine; the message says what to install."""


def fmi_headers() -> Path:
    """The folder of fmi2Functions.h and fmi3Functions.h: fmpy's ``c-code``."""
    import fmpy

    folder = Path(fmpy.__file__).resolve().parent / "c-code"
    for version, header in (("2.0", "fmi2Functions.h"), ("3.0", "fmi3Functions.h")):
        if not (folder / header).is_file():
            raise BuildError(f"the FMI {version} headers are missing from fmpy ({folder}); reinstall fmpy")
    return folder


def python_headers() -> Path:
    """The folder of this Python's Python.h."""
    folder = Path(sysconfig.get_paths()["include"])
    if not (folder / "Python.h").is_file():
        version = f"{sys.version_info.major}.{sys.version_info.minor}"
        raise BuildError(
            f"Python.h is not in {folder}: install this Python's headers (Debian: apt-get install python{version}-dev)"
        )
    return folder


def compiler() -> str:
    """The C compiler: $CC, else gcc, else cc."""
    chosen = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not chosen:
        raise BuildError("no C compiler found (set CC, or install gcc: Debian apt-get install gcc)")
    return chosen


def _key(cc: str, include: Path, fmi: Path) -> str:
    digest = hashlib.sha256()
    for name in SOURCES:
        digest.update(name.encode() + b"\0" + (NATIVE_DIR / name).read_bytes() + b"\0")
    version = subprocess.run([cc, "--version"], capture_output=True, text=True).stdout
    for part in (
        cc,
        version,
        str(include),
        (include / "patchlevel.h").read_text(errors="replace"),
        (fmi / "fmi2Functions.h").read_text(errors="replace"),
        (fmi / "fmi3Functions.h").read_text(errors="replace"),
        " ".join(FLAGS),
    ):
        digest.update(part.encode() + b"\0")
    return digest.hexdigest()[:16]


def cache_folder() -> Path:
    """Where compiled binaries are kept: ``$XDG_CACHE_HOME/phri-cosim`` (default ``~/.cache/phri-cosim``)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "phri-cosim"


class NativeBinaries(NamedTuple):
    """The compiled files: the FMI 2.0 loader, the FMI 3.0 loader and the bridge both load."""

    loader: Path
    loader3: Path
    bridge: Path


def native_binaries(cache: Path | None = None) -> NativeBinaries:
    """The compiled loaders and bridge (compiled into ``cache``/native, default :func:`cache_folder`, when not there
    yet)."""
    cc, include, fmi = compiler(), python_headers(), fmi_headers()
    folder = Path(cache or cache_folder()) / "native" / _key(cc, include, fmi)
    made = NativeBinaries(folder / LOADER, folder / LOADER3, folder / BRIDGE)
    if all(path.is_file() for path in made):
        return made
    folder.mkdir(parents=True, exist_ok=True)
    common = [cc, *FLAGS, f"-I{include}", f"-I{fmi}", f"-I{NATIVE_DIR}"]
    python = str(NATIVE_DIR / "phri_fmu_python.c")
    # a loader must reference no Python symbol (--no-undefined proves it); the bridge's resolve against the
    # Python the loader found
    jobs = [
        (made.loader, [*common, python, str(NATIVE_DIR / "phri_fmu_loader.c"), "-Wl,--no-undefined", "-ldl"]),
        (made.loader3, [*common, python, str(NATIVE_DIR / "phri_fmu_loader3.c"), "-Wl,--no-undefined", "-ldl"]),
        (made.bridge, [*common, str(NATIVE_DIR / "phri_fmu_bridge.c"), str(NATIVE_DIR / "phri_fmu_state.c")]),
    ]
    for target, command in jobs:
        tmp = target.with_name(f"{target.name}.{os.getpid()}.tmp")
        done = subprocess.run([*command, "-o", str(tmp)], capture_output=True, text=True)
        if done.returncode != 0:
            tmp.unlink(missing_ok=True)
            first = next((line for line in done.stderr.splitlines() if "error" in line), done.stderr.strip())
            raise BuildError(f"compiling {target.name} failed: {first}")
        os.replace(tmp, target)
    return made


def recorded_python() -> dict[str, str]:
    """What the FMUs record of the Python they were built with (resources/phri_fmu.cfg): its version only. No path
    of the build machine: on another machine it could name a file someone else can create (the loader's order of
    discovery is in native/phri_fmu_loader.c)."""
    return {"python_version": f"{sys.version_info.major}.{sys.version_info.minor}"}


def building_python() -> dict[str, str]:
    """The shared library and prefix of the Python running this build ("" for a Python built without
    --enable-shared): what PHRI_FMU_PYTHON would name to run the FMUs with this Python in a host without one."""
    library = ""
    if sysconfig.get_config_var("Py_ENABLE_SHARED"):
        libdir = Path(sysconfig.get_config_var("LIBDIR") or "")
        for name in (sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")):
            if name and (libdir / name).is_file():
                library = str(libdir / name)
                break
    return {"libpython": library, "python_home": sys.base_prefix}
