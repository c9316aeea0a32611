"""Results on disk: the results folder written in staging and swapped in under a lock (:mod:`.outputs`,
:mod:`.locks`), the marker that lists every file with its size and digest (:mod:`.manifest`, :mod:`.digests`),
CSV traces and JSON metadata (:mod:`.results`), and the names that become files (:mod:`.names`).
It imports neither the engine nor fmpy."""
