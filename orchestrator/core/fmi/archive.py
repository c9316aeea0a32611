"""FMU archives, read as untrusted input: checked before anything is extracted, then extracted once per run (or once
per process for sweep workers).

An FMU is a zip from elsewhere. Before a byte is written to disk the archive must be a zip whose entries stay inside
their folder (no absolute path, no ``..``, no symbolic link or device, no name given twice, no file that is also a
folder), whose declared sizes and entry count stay within the limits (:data:`limits.MAX_FMU_BYTES`,
:data:`limits.MAX_FMU_ENTRIES`; a scenario's ``limits:`` may raise them), with one ``modelDescription.xml`` that the
FMI 2.0 schema accepts, and a binary for this platform, per interface it declares, that this machine can load.
Python's zipfile never writes more than an entry's declared size, so the sizes checked are the sizes extracted.
"""

from __future__ import annotations

import platform
import re
import shutil
import stat
import struct
import sys
import zipfile
from pathlib import Path, PurePosixPath
from typing import Any
from xml.etree import ElementTree

import fmpy
from fmpy import read_model_description

from orchestrator.core import limits
from orchestrator.errors import SetupError, quote

#: FMU file → its extraction, kept for the life of the process (sweep workers: extract once, reuse per task)
_EXTRACTIONS: dict[tuple[str, float], str] | None = None
#: (resolved path, size, mtime, limits) → model description: a file read once per process (check, sweeps, fuzz)
_DESCRIPTIONS: dict[tuple, Any] = {}
#: ELF e_machine of the platforms fmpy runs here
_ELF_MACHINES = {"x86_64": 62, "aarch64": 183}
#: a modelDescription.xml larger than this is refused before it is parsed
MAX_MODEL_DESCRIPTION_BYTES = 64 << 20


def read_fmu(
    path: Path, instance: str, max_bytes: int = limits.MAX_FMU_BYTES, max_entries: int = limits.MAX_FMU_ENTRIES
) -> Any:
    """The model description of an FMI 2.0 FMU (co-simulation, model exchange or both) for this platform;
    :class:`SetupError` says why not, naming the FMU and the entry."""
    where = f"fmus.{instance}: {path}"
    path = Path(path)
    try:
        if path.is_dir():
            raise SetupError([f"{where}: is a folder, not an FMU file (give the .fmu archive)"])
        if not path.is_file():
            raise SetupError([f"{where}: FMU file not found"])
        info = path.stat()
    except OSError as error:
        raise SetupError([f"{where}: cannot read the FMU ({error.strerror or error})"]) from None
    key = (str(path.resolve()), info.st_size, info.st_mtime_ns, max_bytes, max_entries)
    if key not in _DESCRIPTIONS:
        _DESCRIPTIONS[key] = _read_fmu(path, where, max_bytes, max_entries)
    return _DESCRIPTIONS[key]


def _read_fmu(path: Path, where: str, max_bytes: int, max_entries: int) -> Any:
    try:
        if not zipfile.is_zipfile(path):
            raise SetupError([f"{where}: not an FMU (not a zip archive)"])
        if path.stat().st_size > max_bytes:  # an archive is not larger than its entries (stored ones: as large)
            raise SetupError(
                [
                    f"{where}: the archive is {_size(path.stat().st_size)}, more than {_size(max_bytes)} "
                    f"(limits.max_fmu_bytes); refused, nothing extracted"
                ]
            )
        _check_entry_count(path, where, max_entries)
        with zipfile.ZipFile(path) as archive:
            _check_entries(archive.infolist(), where, max_bytes, max_entries)
            md = _check_description(archive, path, where)
            _check_contents(archive, where)
            return md
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError, OSError, EOFError) as error:
        raise SetupError([f"{where}: not a readable FMU archive ({error})"]) from None


def _check_entry_count(path: Path, where: str, max_entries: int) -> None:
    """The entry count from the archive's end record, before its central directory is read (a million entries
    take seconds and hundreds of MB to parse)."""
    with open(path, "rb") as stream:
        end = zipfile._EndRecData(stream)  # type: ignore[attr-defined]  # the stdlib's reader of the end record (zip64 included)
    total = None if end is None else end[zipfile._ECD_ENTRIES_TOTAL]  # type: ignore[attr-defined]
    if total is not None and total > max_entries:
        raise SetupError(
            [
                f"{where}: {total} archive entries, more than {max_entries} "
                f"(limits.max_fmu_entries); refused, nothing extracted"
            ]
        )


def _check_contents(archive: zipfile.ZipFile, where: str) -> None:
    """Every entry read once, as the extraction will: a bad CRC, a compression method this Python cannot read, data
    shorter or longer than declared are refused now, not half-way through an extraction."""
    for entry in archive.infolist():
        try:
            with archive.open(entry) as data:
                while data.read(1 << 20):
                    pass
        except NotImplementedError as error:
            raise SetupError(
                [
                    f"{where}: archive entry {quote(entry.filename)} cannot be read here ({error}); "
                    f"refused, nothing extracted"
                ]
            ) from None
        except (zipfile.BadZipFile, EOFError, OSError, ValueError) as error:
            raise SetupError(
                [f"{where}: archive entry {quote(entry.filename)} is corrupt ({error}); refused, nothing extracted"]
            ) from None


def _check_entries(entries: list[zipfile.ZipInfo], where: str, max_bytes: int, max_entries: int) -> None:
    """Refuse an archive that would write outside its folder, write anything but files and folders, or more than
    the limits allow."""
    if len(entries) > max_entries:  # the end record's count was checked first; this is the directory's own
        raise SetupError(
            [
                f"{where}: {len(entries)} archive entries, more than {max_entries} "
                f"(limits.max_fmu_entries); refused, nothing extracted"
            ]
        )
    total = sum(entry.file_size for entry in entries)
    if total > max_bytes:
        biggest = max(entries, key=lambda entry: entry.file_size)
        raise SetupError(
            [
                f"{where}: {_size(total)} uncompressed (entry {quote(biggest.filename)} alone "
                f"{_size(biggest.file_size)}), more than {_size(max_bytes)} (limits.max_fmu_bytes); "
                f"refused, nothing extracted"
            ]
        )
    files: set[str] = set()
    folders: set[str] = set()
    for entry in entries:
        name = entry.filename
        problem = _entry_problem(entry)
        if problem:
            raise SetupError([f"{where}: archive entry {quote(name)} {problem}; refused, nothing extracted"])
        parts = PurePosixPath(name.replace("\\", "/")).parts
        normal = "/".join(parts)
        if not entry.is_dir() and normal in files:
            raise SetupError([f"{where}: archive entry {quote(name)} is given twice; refused, nothing extracted"])
        (folders if entry.is_dir() else files).add(normal)
        folders.update("/".join(parts[:i]) for i in range(1, len(parts)))
    clash = sorted(files & folders)
    if clash:
        raise SetupError(
            [f"{where}: archive entry {quote(clash[0])} is both a file and a folder; refused, nothing extracted"]
        )


def _size(count: int) -> str:
    return f"{count} bytes" if count < 1 << 20 else f"{count / 2**20:.0f} MiB"


def _entry_problem(entry: zipfile.ZipInfo) -> str | None:
    name = entry.filename
    parts = name.replace("\\", "/").split("/")
    if name.startswith(("/", "\\")) or (parts and ":" in parts[0]):
        return "is an absolute path"
    if ".." in parts:
        return "climbs out of its folder with '..'"
    if "\0" in name:
        return "has a NUL character in its name"
    kind = stat.S_IFMT(entry.external_attr >> 16)  # made on Unix: the file type in the high bits (often left 0)
    if entry.create_system == 3 and kind:
        if kind == stat.S_IFLNK:
            return "is a symbolic link"
        if kind not in (stat.S_IFREG, stat.S_IFDIR):
            return "is not a file or a folder (a device, a pipe or a socket)"
    if entry.flag_bits & 0x1:
        return "is encrypted"
    return None


def _check_description(archive: zipfile.ZipFile, path: Path, where: str) -> Any:
    descriptions = [entry for entry in archive.infolist() if entry.filename == "modelDescription.xml"]
    if not descriptions:
        raise SetupError([f"{where}: not an FMU (no modelDescription.xml in the archive)"])
    if descriptions[0].file_size > MAX_MODEL_DESCRIPTION_BYTES:
        raise SetupError(
            [
                f"{where}: modelDescription.xml is {descriptions[0].file_size >> 20} MiB, more than "
                f"{MAX_MODEL_DESCRIPTION_BYTES >> 20} MiB"
            ]
        )
    try:
        version = ElementTree.fromstring(archive.read("modelDescription.xml")).get("fmiVersion")
    except ElementTree.ParseError as error:
        raise SetupError([f"{where}: invalid modelDescription.xml ({error})"]) from None
    if version not in ("2.0", "3.0"):
        raise SetupError([f"{where}: FMI {str(version)[:20]}; this master runs FMI 2.0 and 3.0 FMUs"])
    try:  # the FMI schema, then fmpy's checks of what the schema cannot say (value references, model structure)
        md = read_model_description(str(path), validate=True)
    except Exception as error:  # fmpy raises plain exceptions, the problems one per line after the first
        lines = [line.strip(" -") for line in str(error).splitlines() if line.strip(" -")]
        detail = (
            lines[1] if len(lines) > 1 and lines[0].endswith(":") else (lines[0] if lines else type(error).__name__)
        )
        raise SetupError([f"{where}: modelDescription.xml is not valid FMI {version} ({detail[:160]})"]) from None
    if md.coSimulation is None and md.modelExchange is None:
        if version == "3.0" and md.scheduledExecution is not None:
            raise SetupError(
                [f"{where}: FMI 3.0 Scheduled Execution only; this master runs co-simulation and Model Exchange FMUs"]
            )
        raise SetupError([f"{where}: neither a co-simulation nor a model exchange interface is declared"])
    platform = fmpy.platform_tuple if version == "3.0" else fmpy.platform  # x86_64-linux, linux64
    names = set(archive.namelist())
    for interface in (md.coSimulation, md.modelExchange):
        if interface is None:
            continue
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", interface.modelIdentifier or ""):
            # it names the binary: a path there would load a library from outside the archive
            raise SetupError(
                [
                    f"{where}: modelIdentifier {quote(interface.modelIdentifier)} is not a C identifier "
                    f"(FMI {version} requires one)"
                ]
            )
        binary = f"binaries/{platform}/{interface.modelIdentifier}{fmpy.sharedLibraryExtension}"
        if binary not in names:
            raise SetupError([f"{where}: no binary for this platform ({binary} is missing)"])
        problem = _elf_problem(archive.open(binary).read(20))
        if problem:
            raise SetupError([f"{where}: {binary} {problem}"])
    return md


def set_once(path: Path) -> set[str]:
    """The variables of an FMU (read by :func:`read_fmu` before), by each of their names, that may be set only once
    per super-dense instant in Event Mode (``canHandleMultipleSetPerTimeInstant="false"``, which fmpy does not
    read): such an input cannot be in an algebraic loop solved by iteration (FMI 2.0.4 2.2.7, FMI 3.0.2 2.4.7)."""
    with zipfile.ZipFile(path) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    found: set[str] = set()
    for element in root.iter():
        name = element.get("name")
        if element.get("canHandleMultipleSetPerTimeInstant") == "false" and name:
            found.add(name)
            found.update(alias.get("name") or "" for alias in element.iter("Alias") if alias.get("name"))
    return found


def _elf_problem(header: bytes) -> str | None:
    """Why a shared library cannot be loaded on this machine, from its ELF header; None when it can."""
    if sys.platform != "linux":
        return None
    if len(header) < 20 or header[:4] != b"\x7fELF":
        return "is not an ELF shared library"
    if header[4] != 2:
        return "is a 32-bit library; this machine runs 64-bit ones"
    if header[5] != 1:
        return "is a big-endian library; this machine is little-endian"
    e_type, e_machine = struct.unpack("<HH", header[16:20])
    if e_type != 3:
        return "is an ELF file but not a shared library"
    expected = _ELF_MACHINES.get(platform.machine())
    if expected is not None and e_machine != expected:
        return f"is built for another processor (ELF machine {e_machine}, this machine needs {expected})"
    return None


# ---------------------------------------------------------------------------------------------------------------
# extraction
# ---------------------------------------------------------------------------------------------------------------


def keep_extractions() -> None:
    """From now on this process extracts each FMU file once and reuses the folder; removed at exit."""
    global _EXTRACTIONS
    if _EXTRACTIONS is None:
        import atexit

        _EXTRACTIONS = {}
        atexit.register(release_extractions)


def release_extractions() -> None:
    """Remove the extractions kept so far (at exit; or before, by a caller sure no instance uses them)."""
    for folder in (_EXTRACTIONS or {}).values():
        shutil.rmtree(folder, ignore_errors=True)
    if _EXTRACTIONS:
        _EXTRACTIONS.clear()


def extract_ahead(path: Path) -> None:
    """Extract the FMU now into the folders kept by :func:`keep_extractions`, for the runs to come."""
    if _EXTRACTIONS is None:
        raise RuntimeError("extract_ahead needs keep_extractions() first")
    extraction(path)


def extraction(path: Path) -> tuple[str, bool]:
    """An extraction folder for the FMU (checked by :func:`read_fmu` first), and whether the run owns it (and must
    remove it)."""
    if _EXTRACTIONS is None:
        return _extract(path), True
    key = (str(Path(path).resolve()), Path(path).stat().st_mtime)
    if key not in _EXTRACTIONS:
        _EXTRACTIONS[key] = _extract(path)
    return _EXTRACTIONS[key], False


def _extract(path: Path) -> str:
    from orchestrator.process.owners import make_temporary

    folder = str(make_temporary("phri-fmu-"))  # named and recorded as this process's: a killed one's is removed
    try:
        with zipfile.ZipFile(path) as archive:
            archive.extractall(folder)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return folder
