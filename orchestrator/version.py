"""The installed distribution's version (``orchestrator.__version__``), from its package metadata: the version
pyproject.toml gave the wheel or the editable install that this process imports."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

DISTRIBUTION = "phri-cosim"


def version() -> str:
    """The metadata's version; from a source tree that was never installed, the version its pyproject.toml says
    (the same field), so that a checkout on PYTHONPATH still answers."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return _from_pyproject(Path(__file__).resolve().parent.parent / "pyproject.toml")


def _from_pyproject(path: Path) -> str:
    import tomllib

    try:
        return str(tomllib.loads(path.read_text(encoding="utf-8"))["project"]["version"])
    except (OSError, KeyError, tomllib.TOMLDecodeError) as error:
        raise RuntimeError(f"{DISTRIBUTION} is not installed and {path} gives no project.version ({error})") from None
