"""What a scenario's phases gave: each phase's runs, files, network and fit, and the whole command's outcome."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestrator.core.recording import RunResult
from orchestrator.errors import RunFault


@dataclass
class PhaseOutcome:
    name: str
    kind: str
    runs: dict[str, RunResult] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    network: Path | None = None
    fit: dict[str, Any] | None = None


@dataclass
class Outcome:
    """What a scenario run produced."""

    out: Path
    complete: bool
    phases: list[PhaseOutcome]
    metrics: dict[str, Any]
    fault: RunFault | None = None  # the first cause; metrics.json's ``fault`` is its text, which every reader shows
    figures: list[Path] = field(default_factory=list)
    failures: dict[str, str] = field(default_factory=dict)  # every run that did not complete (its file stem) → why
    run_id: str | None = None  # the results folder's marker's id of this run
