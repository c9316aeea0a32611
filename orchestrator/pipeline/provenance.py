"""What made a result, read once and named by its content: the snapshot of a run's inputs and the code's identity.

- :func:`code_identity`: the project's version, a SHA-256 over every source file of ``components/``, ``fmus/`` and
  ``orchestrator/`` (the Python modules and the FMUs' C sources), and the versions of Python, fmpy, pythonfmu,
  numpy and scipy; computed once per process. A sweep's row is reused only under the same identity, and a cluster's
  worker that runs other code is refused.
- :func:`take`: every file a scenario names (its own and those it extends, the FMUs, built first where they are
  this project's, the network files, the intention tables) read once, each with its SHA-256; the :class:`Snapshot`
  holds the validated scenario, those digests and their bytes.
- :meth:`Snapshot.localized`: the scenario with each of those files replaced by its copy in this host's content
  store (``$XDG_CACHE_HOME/phri-cosim/inputs/<sha256><suffix>``), written from the snapshot's bytes. That is what
  runs: a worker, in any directory and on any host, is given the bytes and never opens a user's path, and an edit
  of a file during the run changes nothing of it.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib.util
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from orchestrator.errors import InputError
from orchestrator.pipeline.local import Local  # noqa: F401 - made here (Snapshot.localized)
from orchestrator.pipeline.plan import fmu_files, interface_files
from orchestrator.scenario.types import Scenario, SimulatePhase
from orchestrator.storage.names import resolved

#: the packages whose sources make the code's identity, and the files of theirs that count
PACKAGES = ("components", "fmus", "orchestrator")
SOURCE_SUFFIXES = (".py", ".c", ".h")
#: the parameters that name a file the FMU reads (this project's components)
FILE_PARAMETERS = ("network_file", "trajectory_file")


# -- the code ---------------------------------------------------------------------------------------------------


def _sources() -> list[tuple[str, Path]]:
    """Every source file of the packages that make the code's identity, by its name in the project."""
    found = []
    for package in PACKAGES:
        # the package this process imports, not the first folder of that name on the path (pytest puts tests/ first,
        # and a folder of tests named fmus would pass for fmus)
        module = importlib.import_module(package)
        roots = [os.path.dirname(module.__file__)] if getattr(module, "__file__", None) else []
        for root in roots:
            for folder, folders, files in os.walk(root):
                folders[:] = sorted(f for f in folders if f != "__pycache__")
                for name in sorted(files):
                    if name.endswith(SOURCE_SUFFIXES):
                        path = Path(folder) / name
                        found.append((f"{package}/{path.relative_to(root).as_posix()}", path))
    return found


def _stats(sources: list[tuple[str, Path]]) -> dict[str, tuple[int, int]]:
    found = {}
    for relative, path in sources:
        try:
            status = path.stat()
        except OSError:
            continue
        found[relative] = (status.st_size, status.st_mtime_ns)
    return found


_IDENTITY: dict[str, Any] | None = None
_STATS: dict[str, tuple[int, int]] = {}


class CodeChanged(InputError):
    """The project's code on disk is not what this process loaded: its runs would mix two versions."""


def code_identity() -> dict[str, Any]:
    """The code this process runs: ``version``, ``sources`` (a SHA-256 over each source file's path and
    SHA-256), ``files`` (how many), ``packages`` (the versions of what it runs on) and ``digest`` (of them all).
    Computed once; asked again, the files are looked at (their sizes and times) and :class:`CodeChanged` raised if
    one changed since: a process that loaded the old code (a notebook's kernel) and workers that would start with
    the new one must not make one result."""
    global _IDENTITY, _STATS
    sources = _sources()
    if _IDENTITY is not None:
        now = _stats(sources)
        if now != _STATS:
            changed = sorted(set(now) ^ set(_STATS) | {k for k in now if k in _STATS and now[k] != _STATS[k]})
            raise CodeChanged(
                f"{changed[0]}: the code of phri-cosim changed on disk since this process loaded it"
                f"{f' (and {len(changed) - 1} more files)' if len(changed) > 1 else ''}; its runs "
                "would mix two versions: start the process again (a notebook: restart its kernel)"
            )
        return _IDENTITY
    from orchestrator.storage.results import versions

    stats = _stats(sources)
    listing = hashlib.sha256()
    for relative, path in sources:
        with open(path, "rb") as stream:
            listing.update(f"{relative}\0{hashlib.file_digest(stream, 'sha256').hexdigest()}\n".encode())
    packages = versions()
    identity = {
        "version": packages.get("phri-cosim", "not installed"),
        "sources": listing.hexdigest(),
        "files": len(sources),
        "packages": packages,
    }
    identity["digest"] = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()
    _IDENTITY, _STATS = identity, stats
    return identity


def code_digest() -> str:
    """:func:`code_identity`'s digest (what a sweep asks each worker for)."""
    return code_identity()["digest"]


def code_summary(identity: dict[str, Any]) -> str:
    """A code identity in a few words, for a message: version, code digest, the Python it runs on."""
    packages = identity.get("packages", {})
    return (
        f"phri-cosim {identity.get('version')}, code {str(identity.get('digest'))[:12]}, Python "
        f"{packages.get('python')}, fmpy {packages.get('fmpy')}"
    )


# -- the files a scenario names ---------------------------------------------------------------------------------


def _parameter_layers(scenario: Scenario) -> list[dict[str, Any]]:
    """Every mapping of one instance's parameters the scenario holds: the instances', the phases', the runs'."""
    layers = [ref.parameters for ref in scenario.fmus.values()]
    for phase in scenario.phases:
        if isinstance(phase, SimulatePhase):
            layers += list(phase.parameters.values())
            layers += [values for run in phase.runs for values in run.parameters.values()]
    return layers


def inputs(scenario: Scenario) -> list[Path]:
    """Every file the scenario reads: its own and those it extends, the FMUs (and the interfaces they must match),
    the network files and the intention tables its runs load. None of them may lie in its results folder."""
    found: list[Path] = [scenario.path, *scenario.sources]
    found += [ref.path for ref in scenario.fmus.values() if ref.path is not None]
    found += [path for path in interface_files(scenario).values() if isinstance(path, Path)]
    found += [p.network_file for p in scenario.phases if isinstance(p, SimulatePhase) and p.network_file is not None]
    for values in _parameter_layers(scenario):
        for key in FILE_PARAMETERS:
            if isinstance(values.get(key), str) and values[key]:
                found.append(Path(values[key]))
    return [resolved(path) for path in dict.fromkeys(found)]


# -- the snapshot -----------------------------------------------------------------------------------------------


@dataclass
class Snapshot:
    """A run's inputs as they were read: the validated ``scenario`` (with the user's paths), each instance's FMU
    file (``fmus``) and interface (``interfaces``), the SHA-256 of every file read (``files``, by resolved path),
    their bytes (``blobs``, by SHA-256; None once handed over another way, as a dask cluster's futures) and the
    code's identity."""

    scenario: Scenario
    fmus: dict[str, str]
    interfaces: dict[str, str]
    files: dict[str, str]
    blobs: dict[str, bytes] | None = field(default=None, repr=False)
    code: dict[str, Any] = field(default_factory=lambda: code_identity())  # looked up when made

    @functools.cached_property
    def inputs(self) -> str:
        """The digest of what the run reads: the merged scenario, and each file's content."""
        content = {
            "scenario": repr(self.scenario),
            "files": dict(sorted(self.files.items())),
            "fmus": {i: self.files.get(p) for i, p in sorted(self.fmus.items())},
        }
        return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()

    def key(self) -> dict[str, str]:
        """What a result of this snapshot is valid for: its inputs' digest and the code's."""
        return {"inputs": self.inputs, "code": self.code["digest"]}

    def record(self) -> dict[str, Any]:
        """meta.json's account of what made the run: these digests, each file's SHA-256 by its path, the code."""
        return {
            "inputs": self.inputs,
            "files": dict(sorted(self.files.items())),
            "code": {k: v for k, v in self.code.items() if k != "packages"},
        }

    def without_blobs(self) -> Snapshot:
        """The snapshot without its bytes (sent apart, once per worker)."""
        return dataclasses.replace(self, blobs=None)

    def localized(self, store: Path | None = None) -> Local:
        """The scenario and FMU files with each file read replaced by its copy in the content store ``store``
        (default: this host's), written there from the bytes if missing or not what they should be."""
        if self.blobs is None:
            raise ValueError("a snapshot without its bytes cannot be localized")
        store = store or default_store()
        local: dict[str, str] = {}  # the user's path → its copy in the store
        for path, sha in self.files.items():
            local[path] = str(store_copy(store, store_name(path, sha), self.blobs[sha]))
        return Local(
            self,
            _with_files(self.scenario, lambda text: local.get(text, text)),
            {i: Path(local.get(p, p)) for i, p in self.fmus.items()},
            {i: Path(local.get(p, p)) for i, p in self.interfaces.items()},
            _originals(local),
        )


def _originals(local: dict[str, str]) -> dict[str, str]:
    """A copy's path → the user's path it was read from; the user's files of the same bytes share one copy, said
    as all of them (``a.csv (or b.csv: the same bytes)``)."""
    found: dict[str, list[str]] = {}
    for original, copy in local.items():
        found.setdefault(copy, []).append(original)
    return {
        copy: names[0] + (f" (or {', '.join(names[1:])}: the same bytes)" if len(names) > 1 else "")
        for copy, names in found.items()
    }


def take(scenario: Scenario, read: dict[str, tuple[str, bytes]] | None = None) -> Snapshot:
    """Build the FMUs the scenario needs, and read every file it names once (``read``: files already read, by
    resolved path, shared by the variants of a sweep). A file that cannot be read (missing, a folder) is left out:
    the checks that follow say what is wrong with it, by its own path."""
    read = {} if read is None else read
    # every file there is by its full path, resolved here: a relative one is the working directory's of this
    # command, not of the worker that runs it (one that is not there stays as written, for the checks to say so)
    scenario = _with_files(scenario, lambda text: str(resolved(text)) if os.path.isfile(text) else text)
    fmus = {i: str(resolved(p)) for i, p in fmu_files(scenario).items()}
    interfaces = {i: str(resolved(p)) for i, p in interface_files(scenario).items()}
    paths = dict.fromkeys([str(p) for p in inputs(scenario)] + list(fmus.values()) + list(interfaces.values()))
    files: dict[str, str] = {}
    blobs: dict[str, bytes] = {}
    for path in paths:
        if path not in read:
            try:
                with open(path, "rb") as stream:
                    data = stream.read()
            except OSError:
                continue
            read[path] = (hashlib.sha256(data).hexdigest(), data)
            _check_results_file(Path(path), read[path][0])
        sha, data = read[path]
        files[path] = sha
        blobs[sha] = data
    return Snapshot(scenario, fmus, interfaces, files, blobs)


def _check_results_file(path: Path, sha: str) -> None:
    """A file another run wrote (``network_from: SCENARIO/FIT``'s network, a trace as an intention table) is read as
    that run's results are: against its folder's marker, InputError if it changed since."""
    from orchestrator.storage import manifest

    found = manifest.read(path.parent)
    if found is None or found.kind != "run" or path.name not in found.hashes:
        return
    if found.hashes[path.name] != sha:
        raise InputError(
            f"{path}: changed after the run that wrote it (its content is not what its folder's marker "
            f"lists); run that scenario again, or give a file of your own"
        )


def default_store() -> Path:
    """This host's content store of inputs, beside the FMUs' build cache."""
    from fmus.binaries import cache_folder

    return cache_folder() / "inputs"


def store_name(path: str, sha: str) -> str:
    """The name of a file's copy in the store: its digest, with the original's suffix (which readers look at)."""
    return f"{sha}{Path(path).suffix}"


def store_copy(store: Path, name: str, data: bytes) -> Path:
    """The store's copy ``name`` (:func:`store_name`) of ``data``, written atomically when missing or not what it
    should be (its name's digest)."""
    path = store / name
    sha = name[:64]
    try:
        with open(path, "rb") as stream:
            if hashlib.file_digest(stream, "sha256").hexdigest() == sha:
                return path
    except OSError:
        pass
    store.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=store)  # a name of this call's own
    tmp = Path(name)
    try:
        with os.fdopen(fd, "wb") as stream:
            stream.write(data)
        os.chmod(tmp, 0o444)  # read-only: a copy is never edited in place
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _with_files(scenario: Scenario, change: Callable[[str], str]) -> Scenario:
    """``scenario`` with every file it names given by ``change`` (a path's text → another's): the FMU files and
    interfaces, the phases' network files, the file parameters of the instances, phases and runs."""

    def swap(path: Any) -> Any:
        return Path(change(str(path))) if isinstance(path, Path) else path

    def parameters(values: dict[str, Any]) -> dict[str, Any]:
        out = dict(values)
        for key in FILE_PARAMETERS:
            if isinstance(out.get(key), str) and out[key]:
                out[key] = change(out[key])
        return out

    fmus = {
        name: dataclasses.replace(
            ref, path=swap(ref.path), interface=swap(ref.interface), parameters=parameters(ref.parameters)
        )
        for name, ref in scenario.fmus.items()
    }
    phases = []
    for phase in scenario.phases:
        if isinstance(phase, SimulatePhase):
            runs = tuple(
                dataclasses.replace(run, parameters={i: parameters(v) for i, v in run.parameters.items()})
                for run in phase.runs
            )
            phase = dataclasses.replace(
                phase,
                network_file=swap(phase.network_file),
                runs=runs,
                parameters={i: parameters(v) for i, v in phase.parameters.items()},
            )
        phases.append(phase)
    return dataclasses.replace(scenario, fmus=fmus, phases=tuple(phases))


__all__ = [
    "code_identity",
    "code_digest",
    "code_summary",
    "fmu_files",
    "interface_files",
    "inputs",
    "Snapshot",
    "Local",
    "take",
    "default_store",
    "store_name",
    "store_copy",
]
