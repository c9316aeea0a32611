"""The numbers of the README and the manual, made from fresh runs (``python -m orchestrator docs``):
:mod:`.tables` writes the blocks, :mod:`.recipes` says which runs make each."""
