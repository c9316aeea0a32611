"""For the project's developers, not its users' runs: the speed benchmark (:mod:`.bench`) and the floors it holds
the master against (:mod:`.floor`)."""
