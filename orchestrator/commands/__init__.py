"""The command line's parts: its arguments (:mod:`.arguments`), the commands that run scenarios and sweeps
(:mod:`.runs`) and the others (:mod:`.tools`). :mod:`orchestrator.cli` is the entry that dispatches to them."""
