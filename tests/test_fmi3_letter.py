"""Two rules of FMI 3.0 the components' FMI 3.0 FMUs keep to the letter (issue 36):

- with ``loggingOn = fmi3False`` the logMessage callback is never called, errors included (FMI 3.0.1, 2.3.1: "any
  logging is disabled and the logMessage callback function must not be called by the FMU"), until
  fmi3SetDebugLogging switches categories on; the FMI 2.0 FMUs keep saying their errors (docs/fmus.md says why);
- fmi3Get{VariableType} in Instantiated returns the start values (2.3.2, the table of Instantiated: "get variable
  start values as defined in modelDescription.xml"), and refuses a variable that has none.

The expectations are written from the standard, not from the loader."""

from __future__ import annotations

import ctypes

import pytest

from test_fmi3_fmus import DISCARD, ERROR, OK, STANDARD3, STATES3, Raw3, _call, unpacked3  # noqa: F401 (a fixture)


@pytest.fixture(scope="module")
def quiet_arm(unpacked3) -> Raw3:
    return Raw3(unpacked3["arm"])


def _reach_quietly(raw: Raw3, state: str):
    """A new instance of the arm made with loggingOn false, driven to ``state``."""
    instance = raw.instantiate(logging=False)
    assert instance
    if state != "instantiated":
        assert raw.fmi3EnterInitializationMode(instance, False, 0.0, 0.0, True, 1.0) == OK
    if state in ("stepMode", "stepDiscarded", "terminated", "error"):
        assert raw.fmi3ExitInitializationMode(instance) == OK
    if state == "stepDiscarded":
        assert raw.fmi3SetFloat64(instance, raw.vrs("tau"), 1, raw.floats([1e308, 0.0]), 2) == OK
        assert raw.step(instance, 0.0)[:2] == (DISCARD, True)  # the model's exception: said nowhere
    elif state == "terminated":
        assert raw.fmi3Terminate(instance) == OK
    elif state == "error":
        assert raw.fmi3EnterEventMode(instance) == ERROR
    return instance


def test_with_logging_off_no_call_in_any_state_calls_the_log(quiet_arm):
    """Every call of the state table in every state, refused ones and a discarded step among them: the statuses
    the standard says, and not one line."""
    raw, refused = quiet_arm, 0
    raw.lines.clear()
    for state in STATES3:
        for function, allowed in STANDARD3.items():
            instance = _reach_quietly(raw, state)
            status = _call(raw, instance, function)
            assert status == (OK if state in allowed else ERROR), (state, function)
            refused += status == ERROR
            raw.fmi3FreeInstance(instance)
    assert refused > 50 and raw.lines == []


def test_with_logging_off_bad_arguments_and_failed_instantiations_are_silent(quiet_arm):
    raw = quiet_arm
    raw.lines.clear()
    instance = _reach_quietly(raw, "stepMode")
    assert raw.fmi3GetFloat64(instance, None, 1, raw.floats([0.0, 0.0]), 2) == ERROR
    raw.fmi3FreeInstance(instance)
    instance = _reach_quietly(raw, "stepMode")
    assert raw.fmi3SetFloat64(instance, raw.vrs("tau"), 1, raw.floats([float("nan"), 0.0]), 2) == ERROR
    raw.fmi3FreeInstance(instance)
    assert not raw.instantiate(logging=False, event_mode=True)
    assert not raw.instantiate(logging=False, token=b"not-the-token")
    assert not raw.fmi3InstantiateModelExchange(b"m", raw.fmu.md.guid.encode(), b"/", False, False, None, raw._log)
    assert raw.lines == []


def test_fmi3_set_debug_logging_switches_the_lines_on_and_off_again(quiet_arm):
    raw = quiet_arm
    instance = _reach_quietly(raw, "stepMode")
    raw.lines.clear()
    categories = (ctypes.c_char_p * 1)(b"logStatusError")
    assert raw.fmi3SetDebugLogging(instance, True, 1, categories) == OK
    assert raw.fmi3EnterEventMode(instance) == ERROR
    assert len(raw.errors()) == 1 and raw.errors()[0].startswith("fmi3EnterEventMode")
    assert raw.fmi3SetDebugLogging(instance, False, 0, None) == OK  # every category off: silent again
    raw.lines.clear()
    assert (
        raw.fmi3DoStep(
            instance,
            0.0,
            1e-3,
            True,
            *[ctypes.byref(ctypes.c_bool()) for _ in range(3)],
            ctypes.byref(ctypes.c_double()),
        )
        == ERROR
    )
    assert raw.lines == []
    raw.fmi3FreeInstance(instance)


def test_fmi3_getters_in_instantiated_read_start_values_and_refuse_the_rest(quiet_arm):
    raw = quiet_arm
    instance = raw.instantiate()
    values = raw.floats([0.0, 0.0])
    assert raw.fmi3GetFloat64(instance, raw.vrs("q0"), 1, values, 2) == OK
    assert list(values) == [0.5235987755982988] * 2  # the declared start, pi/6
    assert raw.fmi3SetFloat64(instance, raw.vrs("q0"), 1, raw.floats([0.1, 0.2]), 2) == OK
    assert raw.fmi3GetFloat64(instance, raw.vrs("q0"), 1, values, 2) == OK and list(values) == [0.1, 0.2]
    number = ctypes.c_int32()
    assert raw.fmi3GetInt32(instance, raw.vrs("substeps"), 1, ctypes.byref(number), 1) == OK and number.value == 1
    raw.fmi3FreeInstance(instance)
    for name, says in (
        ("x", "x[1] is an output without a start value"),
        ("time", "time is the independent variable, without a start value"),
        ("output_evaluations", "output_evaluations is a local variable without a start value"),
    ):
        instance = raw.instantiate()
        raw.lines.clear()
        if name == "output_evaluations":
            status = raw.fmi3GetInt32(instance, raw.vrs(name), 1, ctypes.byref(number), 1)
        else:
            status = raw.fmi3GetFloat64(instance, raw.vrs(name), 1, values, 2 if name == "x" else 1)
        assert status == ERROR and len(raw.errors()) == 1 and says in raw.errors()[0], raw.lines
        assert "in state 'Instantiated' only start values are read" in raw.errors()[0]
        raw.fmi3FreeInstance(instance)


def test_fmi3_strings_and_booleans_read_their_start_values_in_instantiated(unpacked3):
    raw = Raw3(unpacked3["controller"])
    instance = raw.instantiate()
    texts = (ctypes.c_char_p * 1)()
    assert raw.fmi3GetString(instance, raw.vrs("mode"), 1, texts, 1) == OK and texts[0] == b"impedance"
    truth = (ctypes.c_bool * 1)(True)
    assert raw.fmi3GetBoolean(instance, raw.vrs("adaptive"), 1, truth, 1) == OK and truth[0] is False
    raw.fmi3FreeInstance(instance)
