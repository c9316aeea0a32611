"""Plain-Python models of the paper's system, in SI units, with no FMI machinery.

- :mod:`components.arm`: the 2-DOF arm, eqs. (1)-(7), (19)-(21)
- :mod:`components.axis`: the interaction axis of Section 5.1
- :mod:`components.human`: the human limb, eq. (8), and intention trajectories
- :mod:`components.rbf`: the RBF network, eqs. (10)-(12)
- :mod:`components.controllers`: impedance model, computed torque, adaptive law, eqs. (13)-(18)
"""
