"""For the project's developers, not its users' runs: the speed benchmark (:mod:`.bench`), its contenders
(:mod:`.contenders`) and the floors it holds the master against (:mod:`.floor`)."""
