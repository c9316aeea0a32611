"""Limits checked before anything runs, so that a typo cannot ask for petabytes, hours of hanging or a crash.

The first five can be raised by the input that needs more: a scenario's ``limits:`` mapping (``max_steps``,
``max_recorded_values``, ``max_fmu_bytes``, ``max_fmu_entries``) and a sweep file's ``limits:`` (``max_variants``).
The others protect the readers and are fixed. scenarios/README.md lists them.
"""

from __future__ import annotations

from dataclasses import dataclass

#: steps of one run: 10⁸ (a day of simulated time at 1 ms; about two hours of CPU at today's speed)
MAX_STEPS = 10**8
#: recorded values (samples × signals) of one run: 2.5·10⁸, about 5 GB of CSV
MAX_RECORDED_VALUES = 250_000_000
#: variants of one sweep
MAX_VARIANTS = 100_000
#: a scenario or sweep file, refused before it is parsed
MAX_YAML_BYTES = 1 << 20
#: a trajectory table or a network file
MAX_DATA_BYTES = 256 << 20
#: nesting depth of a YAML file
MAX_YAML_DEPTH = 32
#: a Model Exchange FMU's Euler steps in one communication step (a stop request is seen between two of these)
MAX_SUBSTEPS = 100_000
#: an FMU archive's entries, uncompressed (all of them together): 1 GiB
MAX_FMU_BYTES = 1 << 30
#: an FMU archive's entries
MAX_FMU_ENTRIES = 20_000
#: the FMI 2.0 Integer range (fmi2Integer is a 32-bit int)
FMI_INTEGER = (-(2**31), 2**31 - 1)
#: the largest magnitude of an FMI 3.0 integer (UInt64): a scenario's whole numbers up to it stay exact
FMI3_INTEGER_MAGNITUDE = 2**64 - 1
#: the most elements of one FMI 3.0 array the master takes (each is a port of its own)
MAX_ARRAY_ELEMENTS = 100_000
#: the Gaussians of one fit (nodes_per_input to the power of its inputs): the paper's case has 121, 7 per input over
#: three inputs 343; 100,000 per input over two would be 10¹⁰ centres
MAX_RBF_CENTRES = 100_000
#: samples × Gaussians of one fit's design matrix: 2 GB of doubles (case 1's is 28,007 × 121 = 3.4 million)
MAX_DESIGN_VALUES = 250_000_000
#: the keys a scenario's or a sweep's ``limits:`` may set
SCENARIO_LIMITS = ("max_steps", "max_recorded_values", "max_fmu_bytes", "max_fmu_entries")
SWEEP_LIMITS = ("max_variants",)


@dataclass(frozen=True)
class Limits:
    """The limits that apply to one scenario or sweep."""

    max_steps: int = MAX_STEPS
    max_recorded_values: int = MAX_RECORDED_VALUES
    max_variants: int = MAX_VARIANTS
