"""FMUs as the master's slaves: archives read as untrusted input (:mod:`.archive`), the slave interface and FMI 2.0
co-simulation (:mod:`.slaves`), FMI 3.0 co-simulation (:mod:`.cosim3`), Model Exchange of both versions
integrated by the master (:mod:`.model_exchange`), and what FMUs log (:mod:`.log`)."""
