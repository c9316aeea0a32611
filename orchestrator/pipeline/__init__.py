"""A scenario's phases run in order, each handing its results on (:mod:`.phases`): simulate runs (in worker
processes, :mod:`.parallel`), the network's fit, metrics and figures, with what made each result
(:mod:`.provenance`)."""
