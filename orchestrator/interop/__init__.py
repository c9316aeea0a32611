"""Other FMI tools: SSP packages written and read (:mod:`.ssp`), the same system run in libcosim and Ecos
(:mod:`.engines`), and the container FMU (:mod:`.container`)."""
