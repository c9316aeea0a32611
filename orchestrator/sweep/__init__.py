"""Parameter sweeps and Monte Carlo studies on dask.distributed: the sweep file (:mod:`.file`), the study and its
table (:mod:`.study`), a variant as a task (:mod:`.variant`) and the cluster that runs them (:mod:`.cluster`)."""
