"""A seeded fuzz of the scenario checks: thousands of scenarios mutated from the shipped ones (keys dropped, values
copied, retyped, made extreme or odd) go through `check` in this process; the only exceptions allowed are the
project's own (InputError and its kinds), each one line."""

from __future__ import annotations

import copy
import math
import random
from pathlib import Path

import pytest
import yaml

from orchestrator.errors import InputError
from orchestrator.pipeline import phases as pipeline
from orchestrator.scenario import from_raw, load, read_raw

HERE = Path(__file__).parent
REPO = HERE.parent
SEEDS = [
    REPO / "scenarios" / name
    for name in (
        "case1.yaml",
        "case2.yaml",
        "system.yaml",
        "training.yaml",
        "case1_jacobi.yaml",
        "swap_human_full.yaml",
    )
] + [HERE / "scenarios" / "small.yaml", *sorted((REPO / "scenarios" / "ablation").glob("*.yaml"))]
MUTANTS = 4000
ODD_VALUES = [
    "",
    "x",
    "../../..",
    "/etc/passwd",
    "a\0b",
    "é",
    "x" * 5000,
    "[1]",
    "a.b",
    "a -> b",
    ".",
    "..",
    0,
    -1,
    1,
    2**31,
    -(2**31) - 1,
    10**400,
    1e308,
    -1e308,
    1e-300,
    math.nan,
    math.inf,
    -math.inf,
    True,
    False,
    None,
    [],
    {},
    [1, 2],
    [[1]],
    {"a": 1},
    {"name": "x"},
    0.5,
    -0.001,
    3.7,
]


def _containers(node, path=()):
    """Every mapping and list of the tree, with where it is."""
    if isinstance(node, dict):
        yield path, node
        for key, value in node.items():
            yield from _containers(value, (*path, key))
    elif isinstance(node, list):
        yield path, node
        for index, value in enumerate(node):
            yield from _containers(value, (*path, index))


def mutate(raw: dict, rng: random.Random) -> dict:
    """One to three of: drop a key, copy a value over another, retype a value, add an unknown key."""
    raw = copy.deepcopy(raw)
    for _ in range(rng.randint(1, 3)):
        places = [c for _, c in _containers(raw) if c]
        if not places:
            break
        container = rng.choice(places)
        keys = list(container) if isinstance(container, dict) else list(range(len(container)))
        key = rng.choice(keys)
        operation = rng.randrange(5)
        if operation == 0:  # drop
            del container[key]
        elif operation == 1:  # copy a value over another
            other = rng.choice(keys)
            container[key] = copy.deepcopy(container[other])
        elif operation == 2 and isinstance(container, list):  # duplicate an element (two phases of one name)
            container.append(copy.deepcopy(container[key]))
        elif operation == 3 and isinstance(container, dict):  # a key nobody knows
            container[rng.choice(["stpo", "x" * 300, "", "phases", "name", "kind", "runs"])] = rng.choice(ODD_VALUES)
        else:  # retype or make extreme
            container[key] = copy.deepcopy(rng.choice(ODD_VALUES))
    return raw


@pytest.fixture(scope="module")
def seeds():
    for path in SEEDS:
        pipeline.check(load(path), Path("/nonexistent"))  # the seeds are valid (and their FMUs built)
    return [(path, *read_raw(path)) for path in SEEDS]


def test_mutated_scenarios_give_only_the_projects_errors(seeds, tmp_path):
    rng = random.Random(20261214)
    refused = 0
    through_yaml = 0
    for n in range(MUTANTS):
        path, raw, sources = seeds[n % len(seeds)]
        mutant = mutate(raw, rng)
        try:
            if n % 8 == 0:  # a share goes through the file reader as well
                through_yaml += 1
                copy_path = tmp_path / f"mutant{n}.yaml"
                copy_path.write_text(yaml.safe_dump(mutant, allow_unicode=True))
                scenario = load(copy_path)
            else:
                scenario = from_raw(path, mutant, sources)
            pipeline.check(scenario, tmp_path / "out")
        except InputError as error:
            refused += 1
            assert all("\n" not in p and len(p) < 2000 for p in error.problems), error.problems
        except RecursionError:
            pytest.fail(f"mutant {n} of {path.name}: RecursionError")
        except Exception as error:  # noqa: BLE001 - anything else is a bug the fuzz found
            pytest.fail(f"mutant {n} of {path.name} raised {type(error).__name__}: {error}\n{mutant!r}"[:3000])
    assert refused > MUTANTS // 2  # most mutants are broken, so the fuzz does reach the checks
    assert through_yaml == MUTANTS // 8
    assert not (tmp_path / "out").exists()
