"""Refusals become hitl_formation.Error (a ValueError) naming the
parameter, the value and the limit; boundaries on both sides."""

import numpy as np
import pytest

import hitl_formation as hf


def triangle():
    x = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    return hf.Formation.from_reference(hf.Graph.triangle(), x), x


def test_error_is_a_value_error():
    assert issubclass(hf.Error, ValueError)


def test_gain_boundary():
    f, _ = triangle()
    with pytest.raises(hf.Error, match=r"`delta` of edge 0 = 0 must be finite and > 0"):
        hf.GradientLaw(f, 0.0)
    hf.GradientLaw(f, np.nextafter(0.0, 1.0))  # the least positive gain is accepted
    with pytest.raises(hf.Error, match=r"`delta` of edge 2 = -1"):
        hf.GradientLaw(f, [1.0, 1.0, -1.0])
    with pytest.raises(hf.Error, match="2 values of delta given for 3 edges"):
        hf.GradientLaw(f, [1.0, 1.0])
    with pytest.raises(hf.Error, match=r"`eta`"):
        hf.ModifiedLaw(f, 1.0, -0.5, rate="measured")
    hf.ModifiedLaw(f, 1.0, 0.0, rate="measured")  # eta = 0 is allowed


def test_graph_errors_name_the_edge():
    with pytest.raises(hf.Error, match=r"edge \(0, 1\) is already present"):
        hf.Graph(3, [(0, 1), (1, 0)])
    with pytest.raises(hf.Error, match="self-loop at agent 2"):
        hf.Graph(3, [(2, 2)])
    with pytest.raises(hf.Error, match="agent 3 does not exist"):
        hf.Graph(3, [(0, 3)])


def test_capacity_boundary():
    assert hf.Graph(16384, []).n == 16384
    with pytest.raises(hf.Error, match="16385 agents and 0 edges, the package holds at most 16384"):
        hf.Graph(16385, [])


def test_shapes_are_checked():
    f, x = triangle()
    law = hf.GradientLaw(f, 1.0)
    with pytest.raises(hf.Error, match=r"parameter `x` must have n = 3 rows of d = 2 or 3 coordinates, got shape \(4, 3\)"):
        law.compute(np.zeros((4, 3)))
    with pytest.raises(hf.Error, match=r"got shape \(3, 4\)"):
        law.compute(np.zeros((3, 4)))
    with pytest.raises(hf.Error, match=r"must be \(n, d\) or \(batch, n, d\)"):
        law.compute(np.zeros(9))


def test_non_finite_input_names_the_row_and_agent():
    f, x = triangle()
    law = hf.GradientLaw(f, 1.0)
    xs = np.stack([x, x, x])
    xs[2, 1, 0] = np.nan
    with pytest.raises(hf.Error, match=r"x\[2\]: formation law: position of agent 1 must be finite"):
        law.compute(xs)


def test_inputs_are_converted():
    """Lists, float32 and strided views are taken as float64 arrays."""
    f, x = triangle()
    law = hf.GradientLaw(f, 1.0)
    y = x + 0.1
    want = law.compute(y)
    assert np.array_equal(law.compute(y.tolist()), want)
    wide = np.zeros((3, 6))
    wide[:, ::2] = y
    assert np.array_equal(law.compute(wide[:, ::2]), want)
    assert law.compute(y.astype(np.float32)).dtype == np.float64


def test_options_are_checked():
    f, _ = triangle()
    with pytest.raises(hf.Error, match=r"parameter `rate` must be"):
        hf.ModifiedLaw(f, 1.0, 0.5, rate="guessed")
    with pytest.raises(hf.Error, match=r"parameter `period` is needed"):
        hf.ModifiedLaw(f, 1.0, 0.5)
    with pytest.raises(hf.Error, match="kinds"):
        hf.Arm.dh(np.zeros((3, 4)), "RRX")
    with pytest.raises(hf.Error, match=r"`a2` must be > 0"):
        hf.Arm.elbow(0.1, 0.0, 0.2)


def test_rigidity_size_is_limited():
    g = hf.Graph.tetrahedral_strip(1025)  # D n = 3075 columns
    x = np.random.default_rng(0).normal(size=(1025, 3))
    with pytest.raises(hf.Error, match="3075 columns"):
        hf.Framework(g, x).rigidity()


def strip_formation(n):
    rng = np.random.default_rng(n)
    x = rng.uniform(-0.5, 0.5, size=(n, 3))
    x[:, 0] += 0.5 * np.arange(n)
    return hf.Formation.from_reference(hf.Graph.tetrahedral_strip(n), x)


def test_law9_size_boundary():
    """Law (9) is built up to the medium tier (128 agents, 512 edges)."""
    assert hf.ModifiedLaw(strip_formation(128), 1.0, 0.5, rate="measured").n == 128
    with pytest.raises(hf.Error, match="law \\(9\\) holds at most 128 and 512"):
        hf.ModifiedLaw(strip_formation(129), 1.0, 0.5, rate="measured")


def test_empty_sizes_are_handled():
    """No edges, no agents, an empty stack: empty results or a named refusal."""
    g = hf.Graph(3, [])
    f = hf.Formation(g, [])
    x = np.zeros((3, 3))
    assert f.errors(x).shape == (0,) and f.potential(x) == 0.0
    assert f.errors(np.zeros((0, 3, 3))).shape == (0, 0)
    law = hf.GradientLaw(hf.Formation.from_reference(hf.Graph.triangle(), np.eye(3)), 1.0)
    assert law.compute(np.zeros((0, 3, 3))).shape == (0, 3, 3)
    empty = hf.Graph(0, [])
    assert hf.Framework(empty, np.zeros((0, 2))).rigidity()["rank"] == 0
    try:
        hf.GradientLaw(hf.Formation(empty, []).allow_flexible(), 1.0).compute(np.zeros((0, 3)))
    except hf.Error:
        pass  # a refusal is fine; a crash or a panic is not
