"""FMUs as the master's slaves: archives read as untrusted input (:mod:`.archive`); the variables as ports and
channels (:mod:`.ports`) and the FMI calls bound to them (:mod:`.calls`); the abstract slave, whose docstring states
FMI's call sequence (:mod:`.slave`); its kinds, by FMI version and interface: FMI 2.0 co-simulation (:mod:`.cosim2`),
FMI 3.0 co-simulation (:mod:`.cosim3`), Model Exchange of both, integrated by the master (:mod:`.model_exchange`);
and what FMUs log (:mod:`.log`). :data:`orchestrator.core.structure.SLAVE_KINDS` chooses the kind."""
