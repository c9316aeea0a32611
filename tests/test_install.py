"""A wheel, not the checkout: installed into a fresh venv, it runs case 1 from an empty folder, builds its FMUs into
the user's cache and writes nothing into site-packages."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if "__pycache__" not in p.parts}


#: what a source distribution leaves out: the checkout's own environment, build output and results
_NOT_SOURCES = shutil.ignore_patterns(
    ".git", ".venv", "build", "dist", "results", "*.egg-info", "__pycache__", ".pytest_cache"
)


def test_a_wheel_in_a_fresh_venv_runs_case_1_from_an_empty_folder(tmp_path):
    # built from a copy of the sources: pip builds a local project in place, in its build/ folder, and two test
    # runs in one checkout at once collided there (File exists: build/bdist.linux-x86_64/wheel/...)
    sources = tmp_path / "sources"
    shutil.copytree(REPO, sources, ignore=_NOT_SOURCES)
    wheels = tmp_path / "wheels"
    done = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels), str(sources)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    wheel = next(wheels.glob("phri_cosim-*.whl"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    done = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", str(wheel)],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    site = Path(
        subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    installed = _files(site)
    empty = tmp_path / "empty"
    empty.mkdir()
    cache = tmp_path / "cache"
    env = {
        "PATH": f"{venv / 'bin'}{os.pathsep}{os.environ['PATH']}",
        "HOME": str(tmp_path),
        "XDG_CACHE_HOME": str(cache),
    }
    done = subprocess.run(["phri-cosim", "init"], capture_output=True, text=True, cwd=empty, env=env, timeout=120)
    shipped = sum(1 for p in (REPO / "scenarios").rglob("*") if p.is_file() and p.suffix in (".yaml", ".md", ".json"))
    assert done.returncode == 0 and f"wrote {shipped} files into scenarios" in done.stdout, done.stderr
    done = subprocess.run(
        ["phri-cosim", "scenarios/case1.yaml", "--quiet"],
        capture_output=True,
        text=True,
        cwd=empty,
        env=env,
        timeout=1800,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    metrics = json.loads((empty / "results" / "case1" / "metrics.json").read_text())
    assert metrics["complete"] is True and metrics["force_reduction"] > 0.9
    assert sorted(p.name for p in (cache / "phri-cosim" / "fmus").iterdir())  # the FMUs went to the cache
    assert list((cache / "phri-cosim" / "fmus").rglob("PhriArm.fmu"))
    assert _files(site) == installed  # and nothing into site-packages
    done = subprocess.run(
        ["phri-cosim", "check", "case2"], capture_output=True, text=True, cwd=empty, env=env, timeout=300
    )
    assert done.returncode == 0 and done.stdout.startswith("case2: ok"), done.stderr  # a shipped one, by its name
