"""Arms: FK against closed forms written here, the Jacobian against
central differences of FK, the DH tables against the presets."""

import numpy as np
import pytest

import hitl_formation as hf

H = 1e-6  # central-difference step (rad or m)
# Central differences of p (|p| < 1 m, smooth): truncation ~ H² |p'''|,
# rounding ~ eps / H; both far below 1e-8.
FD_TOL = 1e-8


def arms():
    base = np.eye(4)
    base[:3, 3] = [0.4, -0.2, 0.1]
    c, s = np.cos(0.7), np.sin(0.7)
    base[:2, :2] = [[c, -s], [s, c]]
    table = np.array([[0.1, np.pi / 2, 0.2, 0.3], [0.3, 0.0, 0.05, -0.2], [0.0, -np.pi / 2, 0.1, 0.0]])
    return {
        "elbow": hf.Arm.elbow(0.1, 0.2, 0.2, base=base),
        "scara": hf.Arm.scara(0.3, 0.25, 0.2),
        "spherical": hf.Arm.spherical(0.3, 0.05, base=[1.0, 0.0, 0.0]),
        "cylindrical": hf.Arm.cylindrical(0.2),
        "cartesian": hf.Arm.cartesian([0.1, 0.2, 0.3]),
        "dh standard": hf.Arm.dh(table, "RRP", tool=[0.0, 0.0, 0.05]),
        "dh modified": hf.Arm.dh(table, "RPR", convention="modified"),
    }


def joints(rng, m):
    q = rng.uniform(-np.pi, np.pi, size=(m, 3))
    q[:, 2] = rng.uniform(0.05, 0.5, size=m)  # valid for prismatic joints too
    return q


@pytest.mark.parametrize("name", list(arms()))
def test_jacobian_matches_finite_differences(rng, name):
    arm = arms()[name]
    q = joints(rng, 50)
    p, j = arm.fk_jacobian(q)
    assert p.shape == (50, 3) and j.shape == (50, 3, 3)
    for c in range(3):
        dq = np.zeros(3)
        dq[c] = H
        fd = (arm.fk(q + dq) - arm.fk(q - dq)) / (2 * H)
        assert np.max(np.abs(j[:, :, c] - fd)) < FD_TOL
    assert np.array_equal(arm.fk(q), p)
    assert np.array_equal(arm.jacobian(q), j)
    assert np.array_equal(arm.fk(q[3]), p[3])


def test_elbow_fk_matches_its_closed_form(rng):
    d1, a2, a3 = 0.1, 0.2, 0.25
    arm = hf.Arm.elbow(d1, a2, a3)
    q = joints(rng, 100)
    r = a2 * np.cos(q[:, 1]) + a3 * np.cos(q[:, 1] + q[:, 2])
    want = np.stack(
        [np.cos(q[:, 0]) * r, np.sin(q[:, 0]) * r, d1 + a2 * np.sin(q[:, 1]) + a3 * np.sin(q[:, 1] + q[:, 2])],
        axis=1,
    )
    assert np.max(np.abs(arm.fk(q) - want)) < 1e-15


@pytest.mark.parametrize("name", list(arms()))
def test_dh_table_rebuilds_the_arm(rng, name):
    arm = arms()[name]
    table, kinds, convention, tool = arm.dh_table()
    again = hf.Arm.dh(table, kinds, convention, tool)
    q = joints(rng, 20)
    # The base pose is not part of the table: compare in the base frame.
    base_free = {"elbow", "spherical"}
    if name not in base_free:
        assert np.max(np.abs(again.fk(q) - arm.fk(q))) < 1e-14
    assert np.max(np.abs(arm.as_dh().fk(q) - arm.fk(q))) < 1e-14


def test_ik_nearest_reaches_the_target():
    arm = hf.Arm.elbow(0.1, 0.2, 0.2)
    q = arm.ik_nearest([0.25, 0.05, 0.2], [0.0, 0.6, -1.2])
    assert np.max(np.abs(arm.fk(q) - [0.25, 0.05, 0.2])) < 1e-12
    with pytest.raises(hf.Error, match="workspace"):
        arm.ik_nearest([2.0, 0.0, 0.0], [0.0, 0.6, -1.2])
