"""The HITL tick: the paper's loop at rest, a stale master on both sides of
max_age, a loop built from parts, and the loop's capacity."""

import numpy as np
import pytest

import hitl_formation as hf

UP = np.array([0.0, 0.6, -1.2])  # elbow-up IK seed


def paper_start():
    master, (f1, f2) = hf.Arm.paper_arms()
    tips = np.array([[0.2, 0.0, 0.2], [0.3, -0.12, 0.2], [0.3, 0.12, 0.2]])
    q = [arm.ik_nearest(p, UP) for arm, p in zip((master, f1, f2), tips)]
    return (master, f1, f2), tips, q


def test_paper_loop_at_rest_is_nominal():
    _, tips, q = paper_start()
    hitl = hf.Hitl.paper()
    out = hitl.tick(hitl.new_state(), q[0], np.zeros(3), np.stack(q[1:]))
    assert out["flags"]["nominal"]
    assert np.max(np.abs(out["positions"] - tips)) < 1e-12
    assert np.linalg.norm(out["force"]) < 1e-9
    assert np.max(np.abs(out["follower_rates"])) < 1e-9
    assert out["distance_errors"].shape == (3,)


@pytest.mark.parametrize("age, stale", [(10, False), (11, True)])
def test_master_age_boundary(age, stale):
    _, _, q = paper_start()
    hitl = hf.Hitl.paper("gradient")
    state = hitl.new_state()
    hitl.tick(state, q[0], np.zeros(3), np.stack(q[1:]))
    out = hitl.tick(state, q[0], np.zeros(3), np.stack(q[1:]), master_age=age)
    assert (out["flags"]["fault"] == "master reading is stale") == stale
    if stale:
        assert np.all(out["torque"] == 0.0) and np.all(out["follower_rates"] == 0.0)


def test_loop_from_parts_feels_a_lagging_follower():
    (master, f1, f2), tips, q = paper_start()
    shape = hf.Formation.from_reference(hf.Graph.triangle(), tips)
    law = hf.ModifiedLaw(shape, 200.0, 60.0, period=1e-3, cutoff=50.0, leaders=[0])
    imp = hf.Impedance(1e-3, 200.0, stiffness=300.0, damping=3.0, force_limit=10.0)
    hitl = hf.Hitl(law, master, [f1, f2], imp, leak=0.5)
    state = hitl.new_state()
    # The hand 2 cm away from the shape's place, followers where they were.
    q_m = master.ik_nearest(tips[0] + [0.0, 0.02, 0.0], UP)
    for _ in range(20):
        out = hitl.tick(state, q_m, np.zeros(3), np.stack(q[1:]))
    assert out["flags"]["fault"] is None
    assert np.linalg.norm(out["force"]) > 0.1  # the human feels the lag
    assert np.linalg.norm(out["follower_rates"][1:]) > 0.0
    with pytest.raises(hf.Error, match="state"):
        hf.Hitl.paper().tick(state, q_m, np.zeros(3), np.stack(q[1:]))


def gantry_loop(n):
    rng = np.random.default_rng(n)
    g = hf.Graph.tetrahedral_strip(n)
    x = rng.uniform(-0.5, 0.5, size=(n, 3))
    x[:, 0] += 0.5 * np.arange(n)
    law = hf.GradientLaw(hf.Formation.from_reference(g, x), 1.0, leaders=[0])
    gantry = hf.Arm.cartesian()
    imp = hf.Impedance(1e-3, 200.0, stiffness=100.0)
    return hf.Hitl(law, gantry, [gantry] * (n - 1), imp)


def test_loop_capacity_boundary():
    assert gantry_loop(16).n == 16
    with pytest.raises(hf.Error, match="more than 16 agents or 64 edges"):
        gantry_loop(17)
