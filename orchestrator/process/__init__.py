"""This process among others: who it is (:mod:`.identity`), the folders it makes and marks as its own
(:mod:`.owners`), the signals it takes (:mod:`.signals`) and the worker processes it starts (:mod:`.spawning`).
It imports nothing of the project above :mod:`orchestrator.errors`: the engine and the file layer both use it."""
