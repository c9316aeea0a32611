"""Algebraic loops judged output by output from the FMUs' model structure, and solved where a scenario asks
(issue 36), on tests/models/c/feed.c: z = k u + c + a sin(omega t) depends on u (declared), w on every input (no
dependencies declared), y = x on none (dependencies="").

- A chain the instances alone cannot order (a.z -> b.u, b.y -> a.u: a needs b and b needs a, but b.y needs nothing)
  runs without ``order``, in its right order, with no delay; a real loop is refused in one line that names its
  connections; ``order`` breaks it with the one step of delay its message says.
- ``algebraic_loops`` solves a ring of feedthroughs by fixed-point iteration at every communication point, checked
  against the ring's closed-form solution; a loop that cannot converge stops the run with a fault that names it.
"""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestrator.core.master import Master, SetupError, System
from orchestrator.errors import LINE, one_line
from orchestrator.scenario import Connection, Integration, Signal
from orchestrator.scenario.types import AlgebraicLoops

H, STEPS = 0.01, 50


def _system(c_fmus, connections, parameters=None, record=(), **options) -> System:
    names = {c.split(".")[0].strip() for text in connections for c in text.split("->")}
    return System(
        fmus={name: c_fmus["feed"] for name in sorted(names)},
        connections=tuple(Connection.from_text(c) for c in connections),
        step=H,
        stop=STEPS * H,
        parameters=parameters or {},
        record=tuple(Signal(*r.split(".")) for r in record),
        **options,
    )


def _lag(u: np.ndarray, T: float = 0.1) -> np.ndarray:
    """feed's x by its forward Euler, x += h (u - x) / T, each step from the u of its start: x[n]."""
    x = np.zeros(len(u))
    for n in range(len(u) - 1):
        x[n + 1] = x[n] + H * (u[n] - x[n]) / T
    return x


def test_a_chain_that_is_no_loop_runs_in_its_right_order_without_order(c_fmus):
    """The issue's case: b.y declares no dependency on b.u, so a.z -> b.u, b.y -> a.u is a chain b.y, a.u, a.z,
    b.u (the instances alone were refused as an algebraic loop through a, b)."""
    system = _system(c_fmus, ["a.z -> b.u", "b.y -> a.u"], {"a": {"k": 2.0, "c": 0.5}}, ["a.u", "a.z", "b.u", "b.y"])
    master = Master(system)
    result = master.run()
    assert result.complete, result.fault
    a_u, a_z, b_u, b_y = result.values.T
    # no delay anywhere: every value is of its own communication point
    np.testing.assert_array_equal(a_u, b_y)
    np.testing.assert_array_equal(a_z, 2.0 * a_u + 0.5)
    np.testing.assert_array_equal(b_u, a_z)
    np.testing.assert_array_equal(b_y, _lag(b_u))  # b stepped from the b.u of the same point, bit for bit
    assert [(v.instance, v.inputs, v.outputs) for v in master.schedule] == [
        ("b", (), ("y",)),
        ("a", ("u",), ("z",)),
        ("b", ("u",), ()),
    ]


def test_a_longer_chain_closed_by_a_state_runs_in_order(c_fmus):
    """a -> b -> c by feedthroughs, c's state back to a: c is visited first (its y), then a, b, c."""
    system = _system(
        c_fmus,
        ["a.z -> b.u", "b.z -> c.u", "c.y -> a.u"],
        {"a": {"k": 1.5}, "b": {"k": -2.0, "c": 1.0}},
        ["a.u", "b.u", "c.u", "c.y"],
    )
    result = Master(system).run()
    a_u, b_u, c_u, c_y = result.values.T
    np.testing.assert_array_equal(a_u, c_y)
    np.testing.assert_array_equal(b_u, 1.5 * a_u)
    np.testing.assert_array_equal(c_u, -2.0 * b_u + 1.0)
    np.testing.assert_array_equal(c_y, _lag(c_u))


def test_a_real_loop_is_refused_naming_its_connections_after_the_fix(c_fmus):
    """What to do comes first: a message is cut at errors.LINE characters, after the scenario's path."""
    with pytest.raises(SetupError) as caught:
        Master(_system(c_fmus, ["a.z -> b.u", "b.z -> c.u", "c.z -> a.u"]))
    (problem,) = caught.value.problems
    assert problem == (
        "connections: algebraic loop through a, b, c: give algebraic_loops to solve it, or 'order' to "
        "break it (the loop's first FMU in the order then reads the others' outputs one step late); "
        "each output depends, by the model structure, on the input before it: a.z -> b.u, b.z -> c.u, "
        "c.z -> a.u"
    )
    printed = one_line(f"error: {'/home/someone/projects' * 3}/scenarios/ring.yaml: {problem}")
    assert (
        len(printed) == LINE
        and "or 'order' to break it (the loop's first FMU in the order then reads the others' outputs one step late)"
        in printed
    )
    # a long loop's instances and connections are cut short in the message itself
    names = [f"n{i}" for i in range(8)]
    ring = [f"{a}.z -> {b}.u" for a, b in zip(names, names[1:] + names[:1])]
    with pytest.raises(SetupError) as caught:
        Master(
            System(fmus={name: c_fmus["feed"] for name in names}, connections=tuple(map(Connection.from_text, ring)))
        )
    (problem,) = caught.value.problems
    assert problem.startswith("connections: algebraic loop through n0, n1, n2 … (8 in all): give algebraic_loops")
    assert problem.endswith(": n0.z -> n1.u, n1.z -> n2.u, n2.z -> n3.u … (8 in all)")
    assert "the others' outputs one step late); each" in one_line(
        f"error: {'/home/someone/projects' * 3}/ring.yaml: {problem}"
    )


def test_an_output_without_declared_dependencies_depends_on_every_input(c_fmus):
    """w = v, but its ModelStructure names no dependencies: by FMI it depends on u and v, so a.w -> b.v, b.w -> a.v
    is a loop."""
    with pytest.raises(SetupError, match=r"algebraic loop through a, b: .* input before it: a.w -> b.v, b.w -> a.v$"):
        Master(_system(c_fmus, ["a.w -> b.v", "b.w -> a.v"]))


def test_order_breaks_a_loop_with_the_one_step_of_delay_its_message_says(c_fmus):
    """With order [a, b, c] the first FMU computes its outputs from c's of the step before; the rest is current."""
    parameters = {"a": {"k": 0.5, "c": 1.0}, "b": {"k": -0.5}, "c": {"k": 0.8, "a": 0.3, "omega": 10.0}}
    system = _system(
        c_fmus,
        ["a.z -> b.u", "b.z -> c.u", "c.z -> a.u"],
        parameters,
        ["a.z", "b.u", "c.u", "c.z"],
        order=("a", "b", "c"),
    )
    result = Master(system).run()
    a_z, b_u, c_u, c_z = result.values.T
    np.testing.assert_array_equal(a_z[1:], 0.5 * c_z[:-1] + 1.0)  # a read c.z of the step before
    np.testing.assert_array_equal(b_u, a_z)
    np.testing.assert_array_equal(c_u, -0.5 * b_u)


def test_jacobi_judges_loops_by_the_model_structure_too(c_fmus):
    """The chain that is no loop runs under jacobi without 'order' (before, jacobi refused it as an algebraic loop
    through a, b whose 'order' would add a delay); jacobi reads every output before it sets any input, so each
    connection lags one step, as its message about a real loop says."""
    system = _system(
        c_fmus,
        ["a.z -> b.u", "b.y -> a.u"],
        {"a": {"k": 2.0, "c": 0.5}},
        ["a.u", "a.z", "b.u", "b.y"],
        algorithm="jacobi",
    )
    result = Master(system).run()
    assert result.complete, result.fault
    a_u, a_z, b_u, b_y = result.values.T
    np.testing.assert_array_equal(a_u, b_y)
    np.testing.assert_array_equal(b_u, a_z)
    np.testing.assert_array_equal(a_z[1:], 2.0 * a_u[:-1] + 0.5)  # a's output of the input set a step before
    real = _system(
        c_fmus, ["a.z -> b.u", "b.z -> a.u"], {"a": {"c": 1.0}}, ["a.u", "a.z", "b.u", "b.z"], algorithm="jacobi"
    )
    with pytest.raises(SetupError) as caught:
        Master(real)
    assert caught.value.problems == [
        (
            "connections: algebraic loop through a, b: give 'order' to run it with jacobi's one step of delay on each "
            "connection, or gauss-seidel with algebraic_loops to solve it; each output depends, by the model structure, "
            "on the input before it: a.z -> b.u, b.z -> a.u"
        )
    ]
    real.order = ("a", "b")
    a_u, a_z, b_u, b_z = Master(real).run().values.T
    np.testing.assert_array_equal(a_z[1:], 0.5 * a_u[:-1] + 1.0)  # the delay the message says, on each connection
    np.testing.assert_array_equal(b_z[1:], 0.5 * b_u[:-1])
    np.testing.assert_array_equal(b_u, a_z)


@pytest.mark.parametrize(
    "options, said",
    [
        (
            {"order": ("a", "b")},
            (
                "algebraic_loops: 'order' breaks each loop with one step of delay, so none is left to "
                "solve; give one or the other (without 'order' the master orders the exchange output by "
                "output)"
            ),
        ),
        (
            {"algorithm": "jacobi"},
            (
                "algebraic_loops: jacobi reads every output before it sets any input, so it has no "
                "algebraic loop to solve; give algorithm gauss-seidel, or leave algebraic_loops out"
            ),
        ),
    ],
)
def test_algebraic_loops_beside_order_or_jacobi_is_refused_not_ignored(c_fmus, tmp_path, options, said):
    import orchestrator as phri

    with pytest.raises(SetupError) as caught:
        Master(_system(c_fmus, ["a.z -> b.u", "b.z -> a.u"], algebraic_loops=AlgebraicLoops(), **options))
    assert caught.value.problems == [said]
    key, value = next(iter(options.items()))
    scenario = tmp_path / "loops.yaml"
    scenario.write_text(
        f"name: loops\nstep: 0.01\nstop: 0.1\nfmus:\n  a: {{path: {c_fmus['feed']}}}\n"
        f"  b: {{path: {c_fmus['feed']}}}\nconnections: [a.z -> b.u, b.z -> a.u]\n"
        f"{key}: {list(value) if key == 'order' else value}\nalgebraic_loops: {{}}\n"
    )
    with pytest.raises(phri.InputError) as caught:
        phri.load_scenario(scenario)
    assert caught.value.problems == [f"{scenario}: {said}"]


def test_an_fmi3_array_fed_from_two_places_is_set_whole_in_one_visit(c_fmus, fmi3_fmus):
    """b.u[1..2] come from a, b.u[3] from c's state, and b.y[1] goes back to c: the instances form a cycle, the
    outputs none. fmi3SetFloat64 sets b.u whole, so its three elements are set in one visit, after both sources."""
    system = System(
        fmus={"a": fmi3_fmus["array3"], "b": fmi3_fmus["array3"], "c": c_fmus["feed"]},
        connections=tuple(
            map(Connection.from_text, ("a.y[1] -> b.u[1]", "a.y[2] -> b.u[2]", "c.y -> b.u[3]", "b.y[1] -> c.u"))
        ),
        parameters={"a": {"u": [1.0, 2.0, 3.0]}},
        step=H,
        stop=5 * H,
        record=(Signal("b", "u"), Signal("b", "y"), Signal("c", "y")),
    )
    master = Master(system)
    assert [v.inputs for v in master.schedule if v.instance == "b" and v.inputs] == [("u[1]", "u[2]", "u[3]")]
    result = master.run()
    assert result.complete, result.fault
    u, y, c_y = result.values[:, :3], result.values[:, 3:6], result.values[:, 6]
    np.testing.assert_array_equal(u[:, :2], np.tile([2.0, 4.0], (len(u), 1)))  # a's y = k u, every point
    np.testing.assert_array_equal(u[:, 2], c_y)  # c's state of the same point
    np.testing.assert_array_equal(y[1:], 2.0 * u[:-1])  # b's y after a step: k times the u it stepped with


def _with_alias(fmu: Path, folder: Path, variable: str, alias: str) -> Path:
    """The FMI 3.0 FMU with an ``<Alias name=alias>`` added to ``variable`` (a copy in ``folder``)."""
    with zipfile.ZipFile(fmu) as source:
        items = [(info, source.read(info)) for info in source.infolist()]
    description = next(data for info, data in items if info.filename == "modelDescription.xml").decode()
    start = description.index(f'name="{variable}"')
    end = description.index("/>", start)
    description = description[:end] + f'><Alias name="{alias}"/></Int32' + description[end + 1 :]
    aliased = folder / f"{alias}_{fmu.name}"
    with zipfile.ZipFile(aliased, "w") as out:
        for info, data in items:
            out.writestr(info, description.encode() if info.filename == "modelDescription.xml" else data)
    return aliased


def test_an_fmi3_alias_of_an_output_depends_on_what_its_variable_depends_on(c_fmus, tmp_path):
    """ball3's bounces declares no dependency (dependencies=""), shown depends on level. Connected by the alias
    nbounces, a.nbounces -> b.level, b.shown -> a.level is still a chain, as it is by the name bounces (the alias
    was looked up by its name, which the model structure does not list, and so depended on every input)."""
    aliased = _with_alias(c_fmus["ball3"], tmp_path, "bounces", "nbounces")
    system = System(
        fmus={"a": aliased, "b": aliased},
        step=H,
        stop=0.2,
        connections=tuple(map(Connection.from_text, ("a.nbounces -> b.level", "b.shown -> a.level"))),
        integration={"a": Integration("euler"), "b": Integration("euler")},
        record=tuple(Signal(*r.split(".")) for r in ("a.bounces", "b.level", "b.shown", "a.level")),
    )
    master = Master(system)
    assert (
        "lvl"
        in Master(System(fmus={"m": _with_alias(c_fmus["ball3"], tmp_path, "level", "lvl")}, connections=()))
        .instances["m"]
        .feedthrough_inputs
    )  # an input's alias too
    assert [(v.instance, v.inputs, v.outputs) for v in master.schedule] == [
        ("a", (), ("nbounces", "bounces")),
        ("b", ("level",), ("shown",)),
        ("a", ("level",), ()),
    ]
    result = master.run()
    assert result.complete, result.fault
    bounces, level, shown, a_level = result.values.T
    np.testing.assert_array_equal(level, bounces)  # of the same point: no delay
    np.testing.assert_array_equal(a_level, shown)


# ---- algebraic loops solved ------------------------------------------------------------------------------------

#: a ring a -> b -> c -> a of z = k u + d(t), d(t) = c + amplitude sin(omega t); loop gain k_a k_b k_c = -0.2
RING = {"a": {"k": 0.5, "c": 1.0}, "b": {"k": -0.5, "c": 0.2}, "c": {"k": 0.8, "a": 0.3, "omega": 10.0}}


def ring_solution(times: np.ndarray, parameters: dict = RING) -> np.ndarray:
    """The ring's inputs u_a, u_b, u_c at each time in closed form: u_a = k_c (k_b (k_a u_a + d_a) + d_b) + d_c."""
    k = {n: parameters[n].get("k", 0.5) for n in "abc"}
    d = {
        n: parameters[n].get("c", 0.0) + parameters[n].get("a", 0.0) * np.sin(parameters[n].get("omega", 0.0) * times)
        for n in "abc"
    }
    u_a = (k["c"] * k["b"] * d["a"] + k["c"] * d["b"] + d["c"]) / (1.0 - k["a"] * k["b"] * k["c"])
    u_b = k["a"] * u_a + d["a"]
    return np.column_stack([u_a, u_b, k["b"] * u_b + d["b"]])


@pytest.mark.parametrize("tolerance", [1e-6, 1e-12])
def test_a_ring_of_feedthroughs_is_solved_at_each_point_as_its_closed_form(c_fmus, tolerance):
    system = _system(
        c_fmus,
        ["a.z -> b.u", "b.z -> c.u", "c.z -> a.u"],
        RING,
        ["a.u", "b.u", "c.u"],
        algebraic_loops=AlgebraicLoops(tolerance, 100),
    )
    master = Master(system)
    result = master.run()
    assert result.complete, result.fault
    # the FMUs' time at point n: their clock adds h to the point they stepped from
    times = np.concatenate([[0.0], np.arange(STEPS) * H + H])
    exact = ring_solution(times)
    error = np.abs(result.values - exact).max() / np.abs(exact).max()
    (loop,) = master.loops
    assert error < 10 * tolerance, error
    # the exchange in initialisation mode, then each of the STEPS + 1 points; the error shrinks fivefold each time
    assert loop.points == STEPS + 2 and loop.most <= math.ceil(math.log(tolerance) / math.log(0.2)) + 2
    assert loop.loop.text == "a.z -> b.u, b.z -> c.u, c.z -> a.u"


def test_a_loop_that_does_not_converge_stops_the_run_naming_it(c_fmus):
    """Loop gain -1: the iteration swings for ever. The records up to the fault are kept."""
    parameters = {"a": {"k": 1.0, "c": 1.0}, "b": {"k": 1.0}, "c": {"k": -1.0}}
    system = _system(
        c_fmus,
        ["a.z -> b.u", "b.z -> c.u", "c.z -> a.u"],
        parameters,
        ["a.u"],
        algebraic_loops=AlgebraicLoops(1e-10, 25),
    )
    result = Master(system).run()
    assert not result.complete and result.fault.time == 0.0
    assert result.fault.cause.startswith(
        "an algebraic loop did not converge in 25 iterations (algebraic_loops.max_iterations): "
    )
    assert "still moved by" in result.fault.cause
    assert result.fault.cause.endswith("; the loop: a.z -> b.u, b.z -> c.u, c.z -> a.u")


def test_a_loop_beside_a_chain_is_solved_and_the_chain_reads_its_solution(c_fmus):
    """The ring feeds d, which feeds nothing back: d.u is set from the solved c.z, in the same exchange."""
    system = _system(
        c_fmus,
        ["a.z -> b.u", "b.z -> c.u", "c.z -> a.u", "c.z -> d.u"],
        RING,
        ["c.z", "d.u", "d.z"],
        algebraic_loops=AlgebraicLoops(1e-12, 100),
    )
    result = Master(system).run()
    c_z, d_u, d_z = result.values.T
    np.testing.assert_array_equal(d_u, c_z)
    np.testing.assert_array_equal(d_z, 0.5 * d_u)


def test_a_loop_iterates_first_from_the_start_values_then_from_the_point_before(c_fmus):
    """newton's y = (u + 2/u)/2 fed back to u has the fixed point sqrt(2) and a pole at u = 0. The first point
    iterates from u's start value, 1 (from 0, the first iterate was infinite); each later point from the point
    before, which is already the solution: one iteration."""
    system = System(
        fmus={"a": c_fmus["newton"]},
        connections=(Connection.from_text("a.y -> a.u"),),
        step=H,
        stop=3 * H,
        record=(Signal("a", "u"), Signal("a", "y")),
        algebraic_loops=AlgebraicLoops(1e-12, 100),
    )
    master = Master(system)
    result = master.run()
    assert result.complete, result.fault
    np.testing.assert_allclose(result.values, math.sqrt(2.0), rtol=1e-12)
    (loop,) = master.loops
    # the initialisation's exchange, then the 4 points of which the first (at the start time again) and the later
    # ones start at the solution: 1 iteration each
    assert loop.points == 5 and loop.iterations - loop.most == 4
    # a start value the scenario gives is the first guess too: from u = 4, Newton takes more iterations than from 1
    system.parameters = {"a": {"u": 4.0}}
    again = Master(system)
    assert again.run().complete
    assert again.loops[0].iterations - again.loops[0].most == 4 and again.loops[0].most > loop.most


def test_a_loop_through_a_discrete_input_of_a_model_exchange_fmu_commits_only_its_solution(c_fmus):
    """g.z = 0.5 u + sin(10 t) -> m.ud and m.yd = ud -> g.u: the solution is ud = 2 sin(10 t). m counts, in its
    discrete state, the event instants that found ud changed. The iterates are set in one Event Mode (m refuses ud in
    Continuous-Time Mode) and the discrete states updated once the loop is solved (FMI 2.0.4 3.2.3, FMI 3.0.2
    2.2.11): one change per point, where handling an event per iterate counted each iterate (32 at the second)."""
    system = System(
        fmus={"g": c_fmus["feed"], "m": c_fmus["latch"]},
        step=H,
        stop=10 * H,
        connections=tuple(map(Connection.from_text, ("g.z -> m.ud", "m.yd -> g.u"))),
        parameters={"g": {"k": 0.5, "a": 1.0, "omega": 10.0}},
        integration={"m": Integration("euler")},
        record=(Signal("m", "ud"), Signal("m", "changes"), Signal("m", "x")),
        algebraic_loops=AlgebraicLoops(1e-12, 100),
    )
    master = Master(system)
    result = master.run()
    assert result.complete, result.fault
    ud, changes, x = result.values.T
    np.testing.assert_allclose(ud, 2.0 * np.sin(10.0 * result.time), rtol=0, atol=1e-11)
    np.testing.assert_array_equal(changes, np.arange(len(changes)))  # ud moves at every point after the first
    np.testing.assert_allclose(x[1:], np.cumsum(ud[:-1]) * H, rtol=1e-12)  # Euler over the ud each step held


def test_a_loop_through_an_input_that_may_be_set_once_per_instant_is_refused(c_fmus, tmp_path):
    """canHandleMultipleSetPerTimeInstant="false": FMI forbids such an input in an algebraic loop (set again by
    every iterate)."""
    with zipfile.ZipFile(c_fmus["latch"]) as source:
        items = [(info, source.read(info)) for info in source.infolist()]
    once = tmp_path / "latch_once.fmu"
    with zipfile.ZipFile(once, "w") as out:
        for info, data in items:
            if info.filename == "modelDescription.xml":
                data = data.replace(
                    b'name="ud" valueReference="2"',
                    b'name="ud" valueReference="2" canHandleMultipleSetPerTimeInstant="false"',
                )
            out.writestr(info, data)
    system = System(
        fmus={"g": c_fmus["feed"], "m": once},
        step=H,
        stop=H,
        connections=tuple(map(Connection.from_text, ("g.z -> m.ud", "m.yd -> g.u"))),
        algebraic_loops=AlgebraicLoops(),
    )
    with pytest.raises(SetupError) as caught:
        Master(system)
    assert caught.value.problems == [
        (
            "algebraic_loops: cannot solve the loop g.z -> m.ud, m.yd -> g.u: m.ud may be set only once per instant "
            "(canHandleMultipleSetPerTimeInstant=\"false\") and the iteration sets it again; break the loop with 'order' "
            "instead (one step of delay)"
        )
    ]


def _ring_scenario(c_fmus, tmp_path, loops: str = "") -> Path:
    scenario = tmp_path / "ring.yaml"
    scenario.write_text(f"""\
name: ring
step: {H}
stop: {STEPS * H}
fmus:
  a: {{path: {c_fmus["feed"]}, parameters: {{k: 0.5, c: 1.0}}}}
  b: {{path: {c_fmus["feed"]}, parameters: {{k: -0.5, c: 0.2}}}}
  c: {{path: {c_fmus["feed"]}, parameters: {{k: 0.8, a: 0.3, omega: 10.0}}}}
connections: [a.z -> b.u, b.z -> c.u, c.z -> a.u]
record: [a.u, b.u, c.u]
{loops}""")
    return scenario


def test_a_scenario_opts_in_with_algebraic_loops(c_fmus, tmp_path):
    import orchestrator as phri

    with pytest.raises(phri.InputError, match=r"connections: algebraic loop through a, b, c: .* c.z -> a.u$"):
        phri.check(phri.load_scenario(_ring_scenario(c_fmus, tmp_path)))
    scenario = phri.load_scenario(_ring_scenario(c_fmus, tmp_path, "algebraic_loops: {tolerance: 1.0e-12}\n"))
    assert scenario.algebraic_loops == AlgebraicLoops(1e-12, 100)
    with phri.run(scenario, workers=1) as result:
        trace = result.traces["run"]
        times = np.concatenate([[0.0], np.arange(STEPS) * H + H])
        np.testing.assert_allclose(trace[["a.u", "b.u", "c.u"]].to_numpy(), ring_solution(times), rtol=0, atol=1e-11)


if __name__ == "__main__":  # python tests/test_loops.py: the figures docs/orchestrator.md gives
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from c_fmus import build_c_fmu

    with tempfile.TemporaryDirectory() as folder:
        fmus = {"feed": build_c_fmu("feed", Path(folder))}
        times = np.concatenate([[0.0], np.arange(STEPS) * H + H])
        for tolerance in (1e-6, 1e-10, 1e-12):
            master = Master(
                _system(
                    fmus,
                    ["a.z -> b.u", "b.z -> c.u", "c.z -> a.u"],
                    RING,
                    ["a.u", "b.u", "c.u"],
                    algebraic_loops=AlgebraicLoops(tolerance, 100),
                )
            )
            values = master.run().values
            exact = ring_solution(times)
            (loop,) = master.loops
            print(
                f"tolerance {tolerance:g}: largest error {np.abs(values - exact).max():.3g} "
                f"(relative {np.abs(values - exact).max() / np.abs(exact).max():.3g}), iterations "
                f"{loop.iterations / loop.points:.2f} a point on average, {loop.most} at most, over {loop.points}"
            )
