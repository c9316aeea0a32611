"""A scenario's snapshot as it runs on this host (:class:`Local`): what every part of the pipeline that runs or
records a run reads. :meth:`orchestrator.pipeline.provenance.Snapshot.localized` makes it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orchestrator.errors import InputError
from orchestrator.scenario.types import Scenario


@dataclass
class Local:
    """A snapshot as it runs on this host: the ``scenario`` and ``fmus`` with the store's copies, and ``originals``
    (a copy's path → the user's path it was read from), to say the user's paths in messages (the records take
    the user's paths from the snapshot itself)."""

    snapshot: Any  # the orchestrator.pipeline.provenance.Snapshot it was made from
    scenario: Scenario
    fmus: dict[str, Path]
    interfaces: dict[str, Path]
    originals: dict[str, str]

    def original(self, value: Any) -> Any:
        """A path (or a text naming one) as the user gave it: a copy's path replaced by its original."""
        if isinstance(value, (str, Path)):
            text = str(value)
            for copy, original in self.originals.items():
                # the whole path, or (a message about the file's name) the name, or the stem: each a digest that
                # names nothing else
                for said, meant in (
                    (copy, original),
                    (Path(copy).name, Path(original).name),
                    (Path(copy).stem, Path(original).stem),
                ):
                    if said in text:
                        text = text.replace(said, meant)
            return type(value)(text) if isinstance(value, Path) else text
        return value

    def user_error(self, error: InputError) -> InputError:
        """``error`` (changed in place) as the user's files would have given it: each copy's path replaced by the
        user's."""
        error.problems = [self.original(problem) for problem in error.problems]
        error.args = (error.problems[0] if len(error.problems) == 1 else "; ".join(error.problems),)
        return error
