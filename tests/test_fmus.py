"""The four FMUs: compliance, units, stand-alone simulation against components/, independence, errors, state."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from components import arm, arm_motion, controllers, human
from components import rbf_training as training
from components.axis import InteractionAxis
from components.rbf import RBFNetwork
from fmus import build

H = 1e-3
Q0 = np.array(arm.PAPER_Q0)
X0 = arm.forward_kinematics(Q0)
AXIS = InteractionAxis.tangent_at(X0)


@pytest.mark.parametrize("name", list(build.FMU_SPECS))
def test_fmu_passes_fmpy_validation(fmu_paths, name):
    assert validate_fmu(str(fmu_paths[name])) == []


@pytest.mark.parametrize("name", list(build.FMU_SPECS))
def test_fmu_passes_the_checker_of_fmu_manipulation_toolbox(fmu_paths, name):
    """`fmutool -check`: the FMI 2.0 schema and its semantic rules (causality, variability, initial, start, the model
    structure); it exits 7 and logs ERROR lines when the FMU does not comply."""
    fmutool = Path(sys.executable).parent / "fmutool"
    done = subprocess.run(
        [str(fmutool), "-input", str(fmu_paths[name]), "-check"], capture_output=True, text=True, timeout=120
    )
    report = done.stdout + done.stderr
    assert done.returncode == 0 and "ERROR" not in report, report
    assert "compliant with FMI-2.0" in report and "No semantic error against the FMI-2 standard" in report


@pytest.mark.parametrize("name", list(build.FMU_SPECS))
def test_every_real_has_a_declared_unit(fmu_paths, name):
    md = read_model_description(str(fmu_paths[name]))
    defined = {u.name for u in md.unitDefinitions}
    reals = [v for v in md.modelVariables if v.type == "Real"]
    assert reals
    for v in reals:
        assert v.unit in defined, f"{v.name} has unit {v.unit!r}"


def test_key_ports_and_their_units(fmu_paths):
    expected = {
        "arm": {
            "q[1]": "rad",
            "q_dot[2]": "rad/s",
            "x[1]": "m",
            "x_dot[2]": "m/s",
            "tau[1]": "N.m",
            "f[2]": "N",
            "m1": "kg",
            "I2": "kg.m2",
            "l1": "m",
        },
        "human": {"f[1]": "N", "f_axis": "N", "x_Hd": "m", "x_Hd_dot": "m/s", "x[1]": "m", "M_H": "kg"},
        "estimator": {"x_hat_Hd": "m", "f[1]": "N", "x_dot[1]": "m/s"},
        "controller": {"tau[2]": "N.m", "u[1]": "N", "x_hat_Hd": "m", "K": "N.s/m", "M_d": "kg", "x_d[1]": "m"},
    }
    for name, ports in expected.items():
        md = read_model_description(str(fmu_paths[name]))
        units = {v.name: v.unit for v in md.modelVariables}
        for port, unit in ports.items():
            assert units[port] == unit, (name, port)


def test_paper_parameters_are_start_values(fmu_paths):
    md = read_model_description(str(fmu_paths["arm"]))
    start = {v.name: v.start for v in md.modelVariables}
    assert float(start["m1"]) == 1.0 and float(start["l2"]) == 0.2 and float(start["I1"]) == 0.003
    assert float(start["q0[1]"]) == pytest.approx(math.pi / 6, abs=1e-15)
    md = read_model_description(str(fmu_paths["controller"]))
    start = {v.name: v.start for v in md.modelVariables}
    assert start["mode"] == "impedance" and float(start["M_d"]) == 0.1 and float(start["C_d"]) == 1.0


def _write_inputs(path: Path, columns: dict[str, np.ndarray], times: np.ndarray) -> Path:
    names = list(columns)
    rows = np.column_stack([times] + [columns[n] for n in names])
    header = ",".join(["time"] + [f'"{n}"' for n in names])
    np.savetxt(path, rows, delimiter=",", header=header, comments="", fmt="%.17g")
    return path


def _read_csv(path: Path) -> np.ndarray:
    return np.genfromtxt(path, delimiter=",", names=True, deletechars="")


def _arm_inputs(n):
    t = np.arange(n) * H
    return t, {
        "tau[1]": 0.02 * np.sin(3 * t),
        "tau[2]": -0.01 * np.cos(2 * t),
        "f[1]": 0.1 * np.sin(t),
        "f[2]": 0.05 * np.ones_like(t),
    }


def _arm_reference(t, inputs):
    """components.arm on the same held inputs: the state at t_{k+1} after holding the inputs of t_k."""
    state = arm_motion.ArmState(*Q0)
    xs = [arm.forward_kinematics(state.q)]
    for k in range(len(t) - 1):
        tau = (inputs["tau[1]"][k], inputs["tau[2]"][k])
        f = (inputs["f[1]"][k], inputs["f[2]"][k])
        state = arm_motion.integrate(state, tau, f, H)
        xs.append(arm.forward_kinematics(state.q))
    return np.array(xs)


def test_arm_simulates_alone_and_matches_components(fmu_paths, tmp_path):
    t, inputs = _arm_inputs(501)
    csv = _write_inputs(tmp_path / "in.csv", inputs, t)
    signals = np.genfromtxt(csv, delimiter=",", names=True, deletechars="")
    result = simulate_fmu(
        str(fmu_paths["arm"]), stop_time=0.5, step_size=H, output_interval=H, input=signals, output=["x[1]", "x[2]"]
    )
    expected = _arm_reference(t, inputs)
    np.testing.assert_allclose(result["x[1]"], expected[:, 0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(result["x[2]"], expected[:, 1], rtol=0, atol=1e-14)
    assert np.ptp(result["x[1]"]) > 1e-3  # the arm did move


def test_arm_simulates_with_the_fmpy_command_line(fmu_paths, tmp_path):
    t, inputs = _arm_inputs(201)
    csv = _write_inputs(tmp_path / "in.csv", inputs, t)
    out = tmp_path / "out.csv"
    fmpy_command = Path(sys.executable).with_name("fmpy")  # the console script of the environment under test
    command = [
        str(fmpy_command),
        "simulate",
        str(fmu_paths["arm"]),
        "--stop-time",
        "0.2",
        "--step-size",
        str(H),
        "--output-interval",
        str(H),
        "--input-file",
        str(csv),
        "--output-file",
        str(out),
        "--output-variables",
        "x[1]",
        "x[2]",
    ]
    completed = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    result = _read_csv(out)
    expected = _arm_reference(t, inputs)
    np.testing.assert_allclose(result["x[1]"], expected[:, 0], atol=1e-14)
    np.testing.assert_allclose(result["x[2]"], expected[:, 1], atol=1e-14)


def test_human_simulates_alone_and_matches_components(fmu_paths, tmp_path):
    n = 301
    t = np.arange(n) * H
    s = 0.02 * np.sin(5 * t)  # the arm's position along the axis
    points = np.array([AXIS.point(si) for si in s])
    inputs = {"x[1]": points[:, 0], "x[2]": points[:, 1]}
    signals = _read_csv(_write_inputs(tmp_path / "in.csv", inputs, t))
    result = simulate_fmu(
        str(fmu_paths["human"]),
        stop_time=0.3,
        step_size=H,
        output_interval=H,
        input=signals,
        output=["f_axis", "f[1]", "f[2]", "x_Hd"],
    )
    limb = human.HumanLimb()  # the paper's defaults, as the FMU's start values
    # sampled after the step to t_{k+1}, with the inputs of t_k held
    expected = [limb.force(t[k + 1], s[k], 0.0) for k in range(n - 1)]
    np.testing.assert_allclose(result["f_axis"][1:], expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(result["x_Hd"], 0.05 * np.sin(2 * t), atol=1e-15)
    np.testing.assert_allclose(result["f[1]"], result["f_axis"] * AXIS.direction[0], rtol=1e-12)
    assert np.abs(result["f_axis"]).max() > 0.05


def test_human_reads_a_trajectory_table(fmu_paths, tmp_path):
    table = tmp_path / "intention.csv"
    t = np.linspace(0, 1, 101)
    table.write_text("time,x_Hd\n" + "".join(f"{a!r},{0.01 * float(a) ** 2!r}\n" for a in t.tolist()))
    result = simulate_fmu(
        str(fmu_paths["human"]),
        stop_time=0.5,
        step_size=H,
        output_interval=0.01,
        start_values={"trajectory": "table", "trajectory_file": str(table)},
        output=["x_Hd"],
    )
    np.testing.assert_allclose(result["x_Hd"], 0.01 * result["time"] ** 2, atol=1e-6)


@pytest.fixture(scope="module")
def network_file(tmp_path_factory):
    """A network trained on the paper's human: x_Hd = x − f/K_H(x), inputs (f, x)."""
    rng = np.random.default_rng(1)
    K = human.PaperSineStiffness()
    f = rng.uniform(-0.6, 0.6, 3000)
    x = rng.uniform(-0.07, 0.07, 3000)
    y = np.array([human.static_intention(fi, xi, K) for fi, xi in zip(f, x)])
    Z = np.column_stack([f, x])
    net = training.fit_least_squares(training.grid_for_data(("f", "x"), Z, nodes_per_input=9, width_scale=0.8), Z, y)
    return net.save(tmp_path_factory.mktemp("net") / "network.npz")


def _estimator_inputs(n):
    t = np.arange(n) * H
    s = 0.03 * np.sin(2 * t)
    points = np.array([AXIS.point(si) for si in s])
    force = 0.3 * np.cos(2 * t)
    return (
        t,
        {
            "x[1]": points[:, 0],
            "x[2]": points[:, 1],
            "f[1]": force * AXIS.direction[0],
            "f[2]": force * AXIS.direction[1],
            "x_dot[1]": np.zeros(n),
            "x_dot[2]": np.zeros(n),
        },
        s,
        force,
    )


def test_estimator_predicts_with_a_network_file(fmu_paths, tmp_path, network_file):
    t, inputs, s, force = _estimator_inputs(201)
    signals = _read_csv(_write_inputs(tmp_path / "in.csv", inputs, t))
    result = simulate_fmu(
        str(fmu_paths["estimator"]),
        stop_time=0.2,
        step_size=H,
        output_interval=H,
        input=signals,
        start_values={"network_file": str(network_file), "inputs": "f,x"},
        output=["x_hat_Hd", "z_f", "z_x"],
    )
    net = RBFNetwork.load(network_file)
    expected = training.predict(net, np.column_stack([force[:-1], s[:-1]]))
    np.testing.assert_allclose(result["x_hat_Hd"][1:], expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(result["z_x"][1:], s[:-1], atol=1e-15)
    np.testing.assert_allclose(result["z_f"][1:], force[:-1], atol=1e-14)


def test_baked_estimator_needs_no_network_file(fmu_paths, tmp_path, network_file):
    baked = tmp_path / "PhriEstimator-baked.fmu"
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "fmus",
            "bake",
            str(network_file),
            "--out",
            str(baked),
            "--estimator",
            str(fmu_paths["estimator"]),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert completed.returncode == 0, completed.stderr
    assert validate_fmu(str(baked)) == []
    with zipfile.ZipFile(baked) as archive:
        assert "resources/network.npz" in archive.namelist()
    t, inputs, s, force = _estimator_inputs(101)
    signals = _read_csv(_write_inputs(tmp_path / "in.csv", inputs, t))
    network_file.rename(network_file.with_suffix(".moved"))  # the baked FMU must not read the original
    try:
        result = simulate_fmu(
            str(baked), stop_time=0.1, step_size=H, output_interval=H, input=signals, output=["x_hat_Hd"]
        )
    finally:
        network_file.with_suffix(".moved").rename(network_file)
    expected = training.predict(RBFNetwork.load(network_file), np.column_stack([force[:-1], s[:-1]]))
    np.testing.assert_allclose(result["x_hat_Hd"][1:], expected, rtol=1e-12)


def test_bake_refuses_a_corrupt_network(fmu_paths, tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_text("not a network")
    target = tmp_path / "out.fmu"
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "fmus",
            "bake",
            str(bad),
            "--out",
            str(target),
            "--estimator",
            str(fmu_paths["estimator"]),
        ],
        capture_output=True,
        text=True,
    )
    assert completed.returncode == 2
    assert "bad.npz" in completed.stderr and "Traceback" not in completed.stderr
    assert not target.exists()


def test_controller_simulates_alone_and_matches_components(fmu_paths, tmp_path):
    n = 301
    t = np.arange(n) * H
    q = np.column_stack([Q0[0] + 0.05 * np.sin(2 * t), Q0[1] + 0.03 * np.sin(3 * t)])
    q_dot = np.column_stack([0.1 * np.cos(2 * t), 0.09 * np.cos(3 * t)])
    x = np.array([arm.forward_kinematics(qi) for qi in q])
    x_dot = np.array([arm.end_effector_velocity(qi, wi) for qi, wi in zip(q, q_dot)])
    force = np.column_stack([0.2 * np.sin(4 * t), -0.1 * np.sin(4 * t)])
    inputs = {
        "q[1]": q[:, 0],
        "q[2]": q[:, 1],
        "q_dot[1]": q_dot[:, 0],
        "q_dot[2]": q_dot[:, 1],
        "x[1]": x[:, 0],
        "x[2]": x[:, 1],
        "x_dot[1]": x_dot[:, 0],
        "x_dot[2]": x_dot[:, 1],
        "f[1]": force[:, 0],
        "f[2]": force[:, 1],
    }
    signals = _read_csv(_write_inputs(tmp_path / "in.csv", inputs, t))
    result = simulate_fmu(
        str(fmu_paths["controller"]),
        stop_time=0.3,
        step_size=H,
        output_interval=H,
        input=signals,
        output=["tau[1]", "tau[2]", "x_d[1]"],
    )
    impedance = controllers.ImpedanceModel(0.1, 1.0, 0.0, X0)
    expected = []
    for k in range(n - 1):
        impedance.advance(H, force[k], X0)
        out = controllers.model_based_control(
            q[k],
            q_dot[k],
            x[k],
            x_dot[k],
            impedance.position,
            impedance.velocity,
            impedance.acceleration(force[k], X0),
            force[k],
            50.0,
            20.0,
        )
        expected.append(out.tau)
    np.testing.assert_allclose(
        np.column_stack([result["tau[1]"], result["tau[2]"]])[1:], expected, rtol=1e-12, atol=1e-12
    )  # fmpy interpolates the CSV at float times
    assert np.ptp(result["x_d[1]"]) > 1e-5


def test_two_instances_in_one_process_are_independent(fmu_paths, open_slave):
    a = open_slave(fmu_paths["arm"], "a").initialize()
    b = open_slave(fmu_paths["arm"], "b").initialize({"q0[1]": 0.1, "m2": 2.0})
    a.set_many({"tau[1]": 0.05})
    for k in range(100):
        a.step(k * H, H)
        b.step(k * H, H)
    qa, qb = a.get("q[1]")[0], b.get("q[1]")[0]
    assert qb == 0.1  # b had no torque: it did not move, although a did
    assert qa > arm.PAPER_Q0[0] + 1e-4
    # and a alone gives the same as a with b beside it
    c = open_slave(fmu_paths["arm"], "c").initialize()
    c.set_many({"tau[1]": 0.05})
    for k in range(100):
        c.step(k * H, H)
    assert c.get("q[1]")[0] == qa


def test_reads_and_writes_of_changing_lists_of_variables_each_get_their_own(fmu_paths, open_slave):
    """The FMU keeps a plan per list of value references and remembers the last one it was given: a read or write
    of another list, or of the first again, must touch exactly the variables it names."""
    slave = open_slave(fmu_paths["arm"], "lists").initialize()
    slave.set_many({"tau[1]": 0.05, "tau[2]": -0.02})
    slave.step(0.0, H)
    alone = {name: slave.get(name)[0] for name in ("q[1]", "q[2]", "x[1]", "x_dot[2]")}
    for names in (("q[1]", "q[2]"), ("x_dot[2]",), ("q[1]", "q[2]"), ("x[1]", "q[2]"), ("q[2]", "x[1]")):
        assert slave.get(*names) == [alone[n] for n in names]
    slave.set_many({"tau[1]": 0.0, "tau[2]": 0.0})
    slave.set_many({"f[2]": 1.5})
    slave.set_many({"tau[1]": 0.0, "tau[2]": 0.0})  # the first list again, then a step with all three values
    slave.step(H, H)
    reference = open_slave(fmu_paths["arm"], "lists_reference").initialize()
    reference.set_many({"tau[1]": 0.05, "tau[2]": -0.02})
    reference.step(0.0, H)
    reference.set_many({"tau[1]": 0.0, "tau[2]": 0.0, "f[2]": 1.5})
    reference.step(H, H)
    assert slave.get("q[1]", "q[2]") == reference.get("q[1]", "q[2]")


def test_an_exception_in_a_component_is_logged_and_the_step_fails(fmu_paths, open_slave, capfd):
    from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

    slave = open_slave(fmu_paths["arm"], "faulty_arm").initialize()
    assert math.isfinite(slave.get("x[1]")[0])  # read before: the FMU's plan for this list is its last one
    slave.step(0.0, H)
    slave.set_many({"tau[1]": 1e308})  # finite, so accepted; the arm's state overflows inside the component
    with pytest.raises(FMICallException, match="fmi2DoStep failed with status 2"):
        slave.step(H, H)
    logged = capfd.readouterr().out
    assert f"PhriArm 'faulty_arm': error in the step from t = {H:g} s: ValueError: math domain error" in logged
    assert "Traceback" in logged and "components/arm_motion.py" in logged  # where the step failed
    # fmi2Discard, as the standard has it: the model gives up for good at the end of the last step completed
    assert slave.fmu.getBooleanStatus(fmi2Terminated) is True
    assert slave.fmu.getRealStatus(fmi2LastSuccessfulTime) == H
    # 'step failed': another step is a call out of order, and the outputs read NaN, not stale numbers
    with pytest.raises(FMICallException, match="status 3"):
        slave.step(2 * H, H)
    assert "fmi2DoStep: not allowed in state 'step failed'" in capfd.readouterr().out
    assert math.isnan(slave.get("x[1]")[0])
    assert math.isnan(slave.get("x[1]")[0])  # the same list again (the remembered plan), NaN again


def test_a_nan_input_is_refused_and_names_the_variable(fmu_paths, open_slave, capfd):
    slave = open_slave(fmu_paths["arm"], "arm").initialize()
    with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):
        slave.set_many({"tau[2]": 0.0, "tau[1]": math.nan})
    assert "fmi2SetReal: input tau[1] is nan: a Real must be finite" in capfd.readouterr().out


def test_a_singular_arm_in_the_controller_fails_cleanly(fmu_paths, open_slave, capfd):
    slave = open_slave(fmu_paths["controller"], "ctrl").initialize()
    slave.set_many({"q[2]": 0.0})  # elbow straight: J is singular
    with pytest.raises(FMICallException, match="fmi2GetReal failed with status 3"):  # the outputs cannot be had
        slave.get("tau[1]")
    assert "SingularConfigurationError" in capfd.readouterr().out
    assert math.isnan(slave.get("tau[1]")[0])  # readable in the error state, for diagnosis: NaN
    with pytest.raises(FMICallException, match="status 3"):
        slave.step(0.0, H)
    assert "fmi2DoStep: not allowed in state 'error'" in capfd.readouterr().out


def test_a_bad_parameter_is_reported_at_initialisation(fmu_paths, open_slave, capfd):
    """A failure found at initialisation is fmi2Error there, with its reason, not a failed step later."""
    slave = open_slave(fmu_paths["controller"], "ctrl")
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed with status 3"):
        slave.initialize({"mode": "bogus"})
    logged = capfd.readouterr().out
    assert "mode must be one of impedance, intention, got 'bogus'" in logged
    assert logged.count("[ERROR]") == 1  # said once (with its traceback), not again by the bridge
    with pytest.raises(FMICallException, match="status 3"):
        slave.step(0.0, H)


def test_a_missing_network_file_is_reported(fmu_paths, open_slave, capfd, tmp_path):
    slave = open_slave(fmu_paths["estimator"], "est")
    with pytest.raises(FMICallException, match="fmi2ExitInitializationMode failed with status 3"):
        slave.initialize({"network_file": str(tmp_path / "none.npz")})
    assert "none.npz: network file not found" in capfd.readouterr().out
    assert math.isnan(slave.get("x_hat_Hd")[0])


def _loop_step(arm_slave, human_slave, controller_slave, t):
    """One Gauss-Seidel step of arm → human → controller (the training wiring without the estimator)."""
    x = arm_slave.get("q[1]", "q[2]", "q_dot[1]", "q_dot[2]", "x[1]", "x[2]", "x_dot[1]", "x_dot[2]")
    human_slave.set_many(dict(zip(["x[1]", "x[2]", "x_dot[1]", "x_dot[2]"], x[4:])))
    f = human_slave.get("f[1]", "f[2]")
    names = ["q[1]", "q[2]", "q_dot[1]", "q_dot[2]", "x[1]", "x[2]", "x_dot[1]", "x_dot[2]"]
    controller_slave.set_many({**dict(zip(names, x)), "f[1]": f[0], "f[2]": f[1]})
    tau = controller_slave.get("tau[1]", "tau[2]")
    arm_slave.set_many({"tau[1]": tau[0], "tau[2]": tau[1], "f[1]": f[0], "f[2]": f[1]})
    for slave in (arm_slave, human_slave, controller_slave):
        slave.step(t, H)
    return x[4:6] + tau + controller_slave.get("theta_hat[1]", "theta_hat[2]", "theta_hat[3]", "x_d[1]")


def test_get_and_set_fmu_state_restore_all_hidden_state(fmu_paths, open_slave):
    """step, save, step, restore, step: the two runs after the save agree exactly (joint state, x_d, θ̂)."""
    arm_s = open_slave(fmu_paths["arm"], "arm").initialize()
    human_s = open_slave(fmu_paths["human"], "human").initialize()
    ctrl_s = open_slave(fmu_paths["controller"], "ctrl").initialize({"adaptive": True, "theta_hat0[1]": 0.01})
    for k in range(200):
        _loop_step(arm_s, human_s, ctrl_s, k * H)
    saved = [s.fmu.getFMUstate() for s in (arm_s, human_s, ctrl_s)]
    first = [_loop_step(arm_s, human_s, ctrl_s, k * H) for k in range(200, 400)]
    for slave, state in zip((arm_s, human_s, ctrl_s), saved):
        slave.fmu.setFMUstate(state)
    second = [_loop_step(arm_s, human_s, ctrl_s, k * H) for k in range(200, 400)]
    assert first == second
    assert first[0] != first[-1]  # the state really moved in between
    # serialised state works as well
    data = arm_s.fmu.serializeFMUstate(arm_s.fmu.getFMUstate())
    restored = arm_s.fmu.deSerializeFMUstate(data)
    arm_s.fmu.setFMUstate(restored)


def test_build_command_and_staleness(tmp_path):
    completed = subprocess.run(
        [sys.executable, "-m", "fmus", "build", "--out", str(tmp_path), "human"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert completed.returncode == 0, completed.stderr
    built = tmp_path / "PhriHuman.fmu"
    assert built.is_file() and not build.is_stale("human", tmp_path)
    assert build.is_stale("arm", tmp_path)  # never built there
    old = min(p.stat().st_mtime for p in build.source_files("human")) - 10
    os.utime(built, (old, old))  # now older than its sources
    assert build.is_stale("human", tmp_path)
    assert build.ensure_built(["human"], tmp_path)["human"] == built and not build.is_stale("human", tmp_path)
    assert [p.name for p in tmp_path.iterdir()] == ["PhriHuman.fmu"]  # no staging folder left behind
    completed = subprocess.run(
        [sys.executable, "-m", "fmus", "build", "--out", str(tmp_path), "hand"], capture_output=True, text=True
    )
    assert completed.returncode == 2 and "unknown FMU hand" in completed.stderr


def test_the_cache_key_follows_a_source_edited_with_its_size_and_mtime_kept(tmp_path, monkeypatch):
    """cp -p, rsync -t and tar keep a file's mtime; the memo of the key must still see the new content."""
    source = tmp_path / "phri_source.py"
    source.write_text("GAIN = 1\n")
    monkeypatch.setattr(build, "source_files", lambda name: [source])
    monkeypatch.setattr(build, "_KEY", None)
    before, stat = build._sources_key(), source.stat()
    assert build._sources_key() == before  # memoised: same file, same key
    source.write_text("GAIN = 2\n")
    os.utime(source, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert source.stat().st_size == stat.st_size and source.stat().st_mtime_ns == stat.st_mtime_ns
    after = build._sources_key()
    assert after != before and build._sources_key(fresh=True) == after
    source.write_text("GAIN = 1\n")
    assert build._sources_key() == before  # the key is the content's, not the file's history


def test_port_table_lists_vectors_once(fmu_paths):
    from fmus.__main__ import port_table

    table = port_table("arm", fmu_paths["arm"])
    assert "| `x[1..2]` | output | Real | m |" in table
    assert "| `m1` | parameter | Real | kg | 1 |" in table


def test_outputs_are_valid_in_initialisation_mode(fmu_paths, open_slave):
    """A master may read outputs in initialisation mode to propagate values before the first step."""
    slave = open_slave(fmu_paths["arm"], "arm")
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    slave.set("q0[1]", 0.2)
    expected = arm.forward_kinematics(np.array([0.2, arm.PAPER_Q0[1]]))
    np.testing.assert_allclose(slave.get("x[1]", "x[2]"), expected, rtol=1e-15)
    slave.set("q0[1]", 0.3)  # still allowed in initialisation mode: the model is rebuilt
    expected = arm.forward_kinematics(np.array([0.3, arm.PAPER_Q0[1]]))
    np.testing.assert_allclose(slave.get("x[1]", "x[2]"), expected, rtol=1e-15)
    slave.fmu.exitInitializationMode()
    np.testing.assert_allclose(slave.get("x[1]", "x[2]"), expected, rtol=1e-15)


def test_a_fixed_parameter_cannot_change_after_initialisation(fmu_paths, open_slave, capfd):
    slave = open_slave(fmu_paths["arm"], "arm").initialize()
    with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):
        slave.set("m1", 2.0)
    assert (
        "fmi2SetReal: parameter m1 cannot be set in state 'step complete': it is a fixed parameter: set it "
        "before fmi2ExitInitializationMode"
    ) in capfd.readouterr().out
    with pytest.raises(FMICallException):
        slave.step(0.0, H)


@pytest.fixture(scope="module")
def limb_model_file(tmp_path_factory):
    """A limb model of the paper's stiffness with M_H = 0.05 kg, C_H = 0.3 N s/m (identified from exact data)."""
    from components.limb_identification import identify_limb

    t = np.arange(0.0, 20.0, 5e-3)
    x_Hd = 0.05 * np.sin(2.0 * t) + 0.02 * np.sin(0.7 * t + 1.0)
    s = 0.7 * x_Hd + 0.015 * np.sin(5.3 * t)
    d = lambda v: np.gradient(v, t, edge_order=2)  # noqa: E731
    stiffness = human.PaperSineStiffness()
    f = 0.05 * d(d(s - x_Hd)) + 0.3 * d(s - x_Hd) + np.array([stiffness(v) for v in s]) * (s - x_Hd)
    model = identify_limb(f, s, d(s), d(d(s)), x_Hd, d(x_Hd), d(d(x_Hd)))
    return model.save(tmp_path_factory.mktemp("limb") / "limb.npz")


def _feed_estimator(slave, samples, start: int = 0):
    """Set (f, s) along the axis, read x̂ and the outside flag, step; per sample, from step number ``start``."""
    out = []
    for k, (force, s) in enumerate(samples, start):
        point = AXIS.point(s)
        slave.set_many(
            {"f[1]": force * AXIS.direction[0], "f[2]": force * AXIS.direction[1], "x[1]": point[0], "x[2]": point[1]}
        )
        out.append(tuple(slave.get("x_hat_Hd", "outside", "outside_fraction")))
        slave.step(k * H, H)
    return out


def test_estimator_runs_the_limb_observer_with_a_limb_model_file(fmu_paths, open_slave, limb_model_file):
    from components.estimation import Estimator
    from components.limb_model import LimbModel

    rng = np.random.default_rng(4)
    samples = list(
        zip(
            0.05 * np.sin(np.arange(500) * 0.01) + 0.01 * rng.standard_normal(500),
            0.03 * np.sin(np.arange(500) * 0.004),
        )
    )
    slave = open_slave(fmu_paths["estimator"], "est").initialize(
        {"network_file": str(limb_model_file), "inputs": "f,x"}
    )
    got = [row[0] for row in _feed_estimator(slave, samples)]
    reference = Estimator(LimbModel.load(limb_model_file))
    expected = []
    for k, (force, s) in enumerate(samples):
        expected.append(reference.estimate(k * H, (force, s)))
        reference.commit(H)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)


def test_estimator_state_carries_the_observer_and_the_adapted_weights(
    fmu_paths, open_slave, limb_model_file, network_file
):
    rng = np.random.default_rng(5)
    samples = list(zip(0.2 * rng.standard_normal(300), 0.05 * rng.uniform(-1, 1, 300)))
    for parameters in (
        {"network_file": str(limb_model_file), "inputs": "f,x"},
        {"network_file": str(network_file), "inputs": "f,x", "adapt_gain": 300.0},
    ):
        slave = open_slave(fmu_paths["estimator"], "est").initialize(parameters)
        _feed_estimator(slave, samples[:100])
        saved = slave.fmu.getFMUstate()
        first = _feed_estimator(slave, samples[100:], 100)
        slave.fmu.setFMUstate(saved)
        second = _feed_estimator(slave, samples[100:], 100)
        assert first == second


def test_the_estimate_is_bounded_and_time_outside_is_reported(fmu_paths, open_slave, network_file, tmp_path):
    trained = RBFNetwork.load(network_file)
    wild = RBFNetwork(
        trained.input_names,
        trained.input_low,
        trained.input_high,
        trained.centres,
        trained.widths,
        tuple(50.0 * w for w in trained.weights),
        None,
        (-0.05, 0.05),
    ).save(tmp_path / "wild.npz")
    slave = open_slave(fmu_paths["estimator"], "est").initialize(
        {"network_file": str(wild), "inputs": "f,x", "x_hat_margin": 0.01}
    )
    # f = -0.7 N lies just beyond the trained forces, where this network gives metres
    rows = _feed_estimator(slave, [(0.0, 0.0)] * 60 + [(-0.7, 0.0)] * 40)
    x_hat = [r[0] for r in rows]
    assert all(abs(v) <= 0.06 + 1e-15 for v in x_hat)
    assert x_hat[-1] == pytest.approx(0.06, abs=1e-15)  # eq. (12) alone gives 2.9 m here: held at the bound
    assert rows[0][1] == 0.0 and rows[-1][1] == 1.0
    assert rows[-1][2] == pytest.approx(39 / 99)  # 39 of the 99 steps taken so far were outside


def test_time_outside_is_counted_whether_or_not_the_outputs_are_read(fmu_paths, open_slave, network_file):
    """The step counts the time outside from the estimate's flag when the outputs were read for its inputs, and
    computes the flag itself when they were not (a master that reads only now and then, or reads before it sets)."""
    samples = [(0.0, 0.0)] * 30 + [(-0.7, 0.0)] * 20 + [(0.0, 0.0)] * 10
    fractions = []
    for read_every in (1, 7, len(samples)):
        slave = open_slave(fmu_paths["estimator"], "est").initialize(
            {"network_file": str(network_file), "inputs": "f,x"}
        )
        for k, (force, s) in enumerate(samples):
            point = AXIS.point(s)
            slave.set_many(
                {
                    "f[1]": force * AXIS.direction[0],
                    "f[2]": force * AXIS.direction[1],
                    "x[1]": point[0],
                    "x[2]": point[1],
                }
            )
            if k % read_every == 0:
                slave.get("x_hat_Hd")
            slave.step(k * H, H)
        fractions.append(slave.get("outside_fraction")[0])
    assert fractions == [pytest.approx(20 / 60)] * 3


def test_a_parameter_below_its_declared_minimum_is_refused(fmu_paths, open_slave, capfd):
    description = read_model_description(str(fmu_paths["estimator"]))
    declared = {v.name: v.min for v in description.modelVariables}
    assert declared["adapt_gain"] == "0.0" and declared["x_hat_margin"] == "0.0"
    slave = open_slave(fmu_paths["estimator"], "est")
    with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):
        slave.initialize({"adapt_gain": -1.0})
    assert "fmi2SetReal: parameter adapt_gain = -1 is outside its declared range [0, inf]" in capfd.readouterr().out


@pytest.mark.parametrize("reads_first", [False, True], ids=["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("name", ["human", "estimator", "controller"])
def test_a_step_computes_the_outputs_once_whichever_master(fmu_paths, open_slave, network_file, name, reads_first):
    """A Gauss-Seidel master sets the inputs, then reads; a Jacobi master reads (the inputs of the step before), then
    sets: either way one evaluation of the outputs per step, none more inside doStep (the estimator's network is
    stateless; the observer and the adaptation need the evaluation of the new inputs, and have it)."""
    parameters = {"estimator": {"network_file": str(network_file), "inputs": "f,x"}}.get(name, {})
    slave = open_slave(fmu_paths[name], name).initialize(parameters)
    inputs = [v.name for v in slave.description.modelVariables if v.causality == "input"]
    outputs = [v.name for v in slave.description.modelVariables if v.causality == "output" and v.type == "Real"]
    count = slave.vr["output_evaluations"]
    before = slave.fmu.getInteger([count])[0]
    steps = 50
    for k in range(steps):
        values = {n: (0.27 if n.startswith("x[") else 0.5 if n.startswith("q[") else 0.001 * (k % 7)) for n in inputs}
        if reads_first:
            slave.get(*outputs)
            slave.set_many(values)
        else:
            slave.set_many(values)
            slave.get(*outputs)
        slave.step(k * H, H)
    evaluations = slave.fmu.getInteger([count])[0] - before
    # reading first, the first step reads what exitInitializationMode computed
    assert evaluations == (steps - 1 if reads_first else steps)


def test_the_manuals_port_tables_are_the_fmus_own(fmu_paths, fmu3_paths):
    """docs/fmus.md's tables of ports are what `python -m fmus ports [--fmi 3]` prints for the FMUs built from these
    sources."""
    from fmus.__main__ import port_table

    readme = (Path(__file__).parent.parent / "docs" / "fmus.md").read_text()
    for version, paths in (("", fmu_paths), (" --fmi 3", fmu3_paths)):
        for name, path in paths.items():
            table = port_table(name, path)
            body = table[table.index("| name |") :]
            assert body in readme, (
                f"docs/fmus.md: the table of {name} differs from `python -m fmus ports{version} {name}`"
            )


def test_the_human_fmu_reaches_as_the_component_does(fmu_paths):
    """trajectory 'reaches': the FMU's x_Hd and its derivatives are components.human.MinimumJerkReaches'."""
    from components.human import MinimumJerkReaches

    start = {
        "trajectory": "reaches",
        "reach_count": 3,
        "reach_targets[1]": 0.0,
        "reach_targets[2]": 0.15,
        "reach_targets[3]": -0.05,
        "reach_durations[1]": 0.9,
        "reach_durations[2]": 1.3,
        "reach_durations[3]": 1.1,
        "reach_pauses[1]": 0.5,
        "reach_pauses[2]": 0.7,
        "reach_pauses[3]": 0.6,
    }
    result = simulate_fmu(
        str(fmu_paths["human"]),
        stop_time=6.0,
        output_interval=0.01,
        start_values=start,
        output=["x_Hd", "x_Hd_dot", "x_Hd_ddot"],
    )
    reaches = MinimumJerkReaches((0.0, 0.15, -0.05), (0.9, 1.3, 1.1), (0.5, 0.7, 0.6))
    expected = np.array([reaches.evaluate(t) for t in result["time"]])
    got = np.column_stack([result["x_Hd"], result["x_Hd_dot"], result["x_Hd_ddot"]])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_the_arm_fmu_carrying_a_limb_integrates_its_inertia_as_the_component_does(fmu_paths, open_slave):
    """carried_mass: the force the FMU receives holds M_H (dᵀẍ) d with the x_ddot it published (as the human's
    eq. (8) computes it); the FMU takes it out and integrates the mass with the arm (components.arm)."""
    d, mass, h = (-0.7071067811865475, 0.7071067811865476), 1.5, 1e-3
    opened = open_slave(fmu_paths["arm"], "a").initialize(
        {"carried_mass": mass, "carried_direction[1]": d[0], "carried_direction[2]": d[1]}
    )
    slave, vr = opened.fmu, opened.vr
    carried = arm_motion.CarriedMass(mass, d)
    state, x_ddot = arm_motion.ArmState(*arm.PAPER_Q0), (0.0, 0.0)
    for k in range(200):
        published = slave.getReal([vr["x_ddot[1]"], vr["x_ddot[2]"]])
        assert published == pytest.approx(list(x_ddot), abs=1e-12)
        rest = (0.2 * np.sin(3 * k * h), -0.1)  # the force less the limb's inertia
        along = d[0] * published[0] + d[1] * published[1]
        f = [rest[0] + mass * along * d[0], rest[1] + mass * along * d[1]]
        tau = [0.05 * np.cos(2 * k * h), 0.02]
        slave.setReal([vr["f[1]"], vr["f[2]"], vr["tau[1]"], vr["tau[2]"]], f + tau)
        slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        state = arm_motion.integrate_carrying(state, tau, rest, h, carried, substeps=arm.DEFAULT_SUBSTEPS)
        qdd = arm_motion.joint_acceleration_carrying(state.q, state.q_dot, tau, rest, carried)
        x_ddot = arm.end_effector_acceleration(state.q, state.q_dot, qdd)
    q = slave.getReal([vr["q[1]"], vr["q[2]"]])
    assert q == pytest.approx([state.q1, state.q2], abs=1e-9)
