"""The plain-float code the FMUs run (components without numpy) against numpy and scipy, and its independence of them."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from scipy.interpolate import CubicSpline

from components import controllers as ctl
from components import human, linalg, npz, rbf_training
from components.rbf import RBFNetwork

ROOT = Path(__file__).resolve().parents[1]
#: the modules the FMUs import at run time (fmus/build.py ships exactly these)
RUNTIME_MODULES = (
    "components.arm",
    "components.axis",
    "components.controllers",
    "components.human",
    "components.linalg",
    "components.npz",
    "components.rbf",
)


def test_runtime_modules_need_the_standard_library_only():
    """Imported and used by an interpreter without site-packages (no numpy, no scipy, no project install)."""
    code = (
        f"import sys; sys.path.insert(0, {str(ROOT)!r}); " + "; ".join(f"import {m}" for m in RUNTIME_MODULES) + "; "
        "from components import arm, controllers; "
        "x = arm.forward_kinematics(arm.PAPER_Q0); "
        "f = controllers.ReferenceFilter(300.0, x); f.advance(1e-3, (0.3, 0.2)); "
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('numpy', 'scipy')); "
        "assert not bad, bad; print('ok')"
    )
    done = subprocess.run([sys.executable, "-I", "-S", "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"


@pytest.mark.parametrize("seed", range(6))
def test_expm_equals_scipy(seed):
    rng = np.random.default_rng(seed)
    n = 2 + seed % 3
    A = rng.normal(scale=[0.01, 1.0, 10.0][seed % 3], size=(n, n))
    np.testing.assert_allclose(np.array(linalg.expm(A.tolist())), scipy.linalg.expm(A), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    "a, b, h",
    [
        (500.0**2, 1000.0, 1e-3),
        (300.0**2, 300.0, 1e-3),
        (0.0, 10.0, 1e-3),
        (50.0, 2.0, 0.01),
        (100.0**2, 2 * 0.3 * 100.0, 1e-4),
    ],
)
def test_zero_order_hold_equals_the_block_exponential(a, b, h):
    """Φ, Γ of p̈ = −a p − b ṗ + w, held w, from the plain 3×3 exponential and from scipy's."""
    system = ctl._SecondOrder(a, b, (0.0,))
    p00, p01, p10, p11, g0, g1 = system._discretisation(h)
    E = scipy.linalg.expm(np.array([[0.0, 1.0, 0.0], [-a, -b, 1.0], [0.0, 0.0, 0.0]]) * h)
    np.testing.assert_allclose([[p00, p01, g0], [p10, p11, g1]], E[:2], rtol=1e-12, atol=1e-18)


def test_natural_spline_equals_scipys():
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.01, 0.2, 60))
    x = np.sin(t) + 0.1 * rng.normal(size=60)
    table = human.TableTrajectory(t, x)
    spline = CubicSpline(t, x, bc_type="natural")
    for ti in np.linspace(t[0] + 1e-9, t[-1] - 1e-9, 777):
        value, velocity, acceleration = table.evaluate(float(ti))
        assert value == pytest.approx(float(spline(ti)), rel=1e-12, abs=1e-14)
        assert velocity == pytest.approx(float(spline(ti, 1)), rel=1e-10, abs=1e-12)
        assert acceleration == pytest.approx(float(spline(ti, 2)), rel=1e-9, abs=1e-10)
    two = human.TableTrajectory([0.0, 2.0], [1.0, 3.0])  # two knots: a straight line
    assert two.evaluate(0.5) == pytest.approx((1.5, 1.0, 0.0))


def test_npz_files_round_trip_with_numpy(tmp_path):
    values = np.random.default_rng(1).normal(size=(7, 3))
    np.savez(tmp_path / "by_numpy.npz", matrix=values, vector=values[:, 0].copy(), text=np.array("héllo {json}"))
    read = npz.read(tmp_path / "by_numpy.npz")
    assert read["matrix"].shape == (7, 3) and np.array_equal(np.array(read["matrix"].rows()), values)
    assert read["vector"].values == tuple(values[:, 0]) and read["text"] == "héllo {json}"
    npz.write(tmp_path / "by_us.npz", {"matrix": npz.Array((7, 3), tuple(values.ravel())), "text": "ü"})
    with np.load(tmp_path / "by_us.npz") as data:
        assert np.array_equal(data["matrix"], values) and str(data["text"]) == "ü"
    first = (tmp_path / "by_us.npz").read_bytes()
    npz.write(tmp_path / "by_us.npz", {"matrix": npz.Array((7, 3), tuple(values.ravel())), "text": "ü"})
    assert (tmp_path / "by_us.npz").read_bytes() == first  # no timestamps
    np.savez(tmp_path / "ints.npz", a=np.arange(3))
    with pytest.raises(ValueError, match="dtype '<i8'"):
        npz.read(tmp_path / "ints.npz")


def _grid_network(nodes=(11, 11), seed=0):
    rng = np.random.default_rng(seed)
    Z = np.column_stack([rng.uniform(-0.4, 0.4, 3000), rng.uniform(-0.09, 0.09, 3000)])[:, : len(nodes)]
    y = Z[:, -1] - Z[:, 0] / 8.4
    net = rbf_training.grid_for_data(("f", "x")[: len(nodes)], Z, nodes, width_scale=0.8)
    return rbf_training.fit_least_squares(net, Z, y), Z


@pytest.mark.parametrize("nodes", [(11, 11), (5, 7), (9,)])
def test_the_factorised_grid_evaluation_equals_eq_12(nodes):
    net, Z = _grid_network(nodes)
    assert net._grid_axes is not None
    general = RBFNetwork(
        net.input_names, net.input_low, net.input_high, net.centres[::-1], net.widths, net.weights[::-1]
    )  # the same network with its nodes in another order
    assert general._grid_axes is None
    batch = rbf_training.predict(net, Z[:300])
    scale = float(np.abs(np.array(net.weights)).sum())
    for z, expected in zip(Z[:300], batch):
        fast, direct = net.predict_one(z), general.predict_one(z)
        assert fast == pytest.approx(direct, rel=1e-12, abs=1e-15 * scale)
        assert fast == pytest.approx(expected, rel=1e-10, abs=1e-14 * scale)
    far = [10.0 * v for v in net.input_high]
    assert math.isfinite(net.predict_one(far))
