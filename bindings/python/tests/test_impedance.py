"""The impedance law (13) on sample sequences against its closed form."""

import numpy as np
import pytest

import hitl_formation as hf


def test_stiffness_alone_is_hooke(rng):
    k = np.array([300.0, 200.0, 100.0])
    imp = hf.Impedance(1e-3, 200.0, stiffness=k)
    e = rng.uniform(-0.01, 0.01, size=(100, 3))
    f = imp.update(hf.ImpedanceState(), e)
    assert f.shape == (100, 3)
    assert np.max(np.abs(f - k * e)) < 1e-12


def test_force_limit_keeps_direction():
    imp = hf.Impedance(1e-3, 200.0, stiffness=300.0, force_limit=10.0)
    e = np.array([[0.01, 0.0, 0.0], [0.1, 0.1, 0.0]])  # 3 N, then 42 N asked
    out = imp.step(hf.ImpedanceState(), e, np.eye(3))
    assert np.max(np.abs(out["force"][0] - [3.0, 0.0, 0.0])) < 1e-12
    assert abs(np.linalg.norm(out["force"][1]) - 10.0) < 1e-12
    assert np.allclose(out["force"][1] / 10.0, [2**-0.5, 2**-0.5, 0.0], atol=1e-12)
    assert list(out["saturated"]) == [False, True]


def test_torques_are_the_transposed_jacobian(rng):
    imp = hf.Impedance(1e-3, 200.0, stiffness=300.0, damping=3.0)
    e = rng.uniform(-0.01, 0.01, size=(30, 3))
    j = rng.normal(size=(30, 3, 3))
    out = imp.step(hf.ImpedanceState(), e, j)
    want = np.einsum("tij,ti->tj", j, out["force"])
    assert np.max(np.abs(out["torque"] - want)) < 1e-12


def test_non_finite_error_faults_and_latches():
    imp = hf.Impedance(1e-3, 200.0, stiffness=300.0)
    state = hf.ImpedanceState()
    out = imp.step(state, [[np.nan, 0, 0], [0.01, 0, 0]], np.eye(3))
    assert list(out["faulted"]) == [True, True]
    assert np.all(out["force"] == 0.0)
    assert state.fault is not None
    state.reset()
    assert state.fault is None


def test_bad_gains_are_refused():
    with pytest.raises(hf.Error, match="stiffness"):
        hf.Impedance(1e-3, 200.0, stiffness=-1.0)
    with pytest.raises(hf.Error, match="period"):
        hf.Impedance(0.0, 200.0)
