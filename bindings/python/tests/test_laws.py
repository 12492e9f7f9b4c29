"""Laws (6) and (9) against independent numpy implementations, on random
formations, stacks of configurations, both dimensions."""

import numpy as np
import pytest

import hitl_formation as hf
from conftest import law6_numpy, law9_measured_numpy

# Agreement of two sums of the same few terms in another order: a few
# ulps of the largest term (|e z| ~ 10 for the sizes drawn here).
TOL = 1e-12


def strip(dim, n):
    return hf.Graph.tetrahedral_strip(n) if dim == 3 else hf.Graph.triangulated_strip(n)


def reference(rng, n, dim):
    """A generic walk along x with edges of order 1 m (the strip is rigid)."""
    x = rng.uniform(-0.5, 0.5, size=(n, dim))
    x[:, 0] += 0.5 * np.arange(n)
    return x


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("n", [4, 20, 300])
def test_law6_matches_numpy_on_a_stack(rng, dim, n):
    g = strip(dim, n)
    xr = reference(rng, n, dim)
    f = hf.Formation.from_reference(g, xr)
    delta = rng.uniform(0.5, 2.0, size=g.edge_count)
    law = hf.GradientLaw(f, delta)
    x = xr + rng.uniform(-0.2, 0.2, size=(5, n, dim))
    u = law.compute(x)
    assert u.shape == x.shape
    want = law6_numpy(x, g.edges, f.distances, delta)
    assert np.max(np.abs(u - want)) < TOL
    # One configuration gives the row of the stack.
    assert np.array_equal(law.compute(x[2]), u[2])


def test_law6_leaders_change_nothing_in_the_formula(rng):
    """Leaders mark which entries are commands; (6) itself is unchanged."""
    g = hf.Graph.complete(6)
    xr = rng.normal(size=(6, 3))
    f = hf.Formation.from_reference(g, xr)
    x = xr + 0.1 * rng.normal(size=(6, 3))
    free = hf.GradientLaw(f, 1.5).compute(x)
    led = hf.GradientLaw(f, 1.5, leaders=[0, 4]).compute(x)
    assert np.array_equal(led, free)
    with pytest.raises(hf.Error, match="leader"):
        hf.GradientLaw(f, 1.5, leaders=[6])


def test_law6_is_zero_on_the_shape_and_sums_to_zero(rng):
    g = hf.Graph.tetrahedral_strip(12)
    xr = reference(rng, 12, 3)
    law = hf.GradientLaw(hf.Formation.from_reference(g, xr), 2.0)
    assert np.max(np.abs(law.compute(xr))) < 1e-13
    u = law.compute(xr * 1.1)  # every edge 10% long: the formation contracts
    assert np.max(np.abs(u.sum(axis=0))) < 1e-12
    assert np.max(np.abs(u)) > 1e-2


@pytest.mark.parametrize("dim", [2, 3])
def test_law9_measured_matches_numpy(rng, dim):
    n = 30
    g = strip(dim, n)
    xr = reference(rng, n, dim)
    f = hf.Formation.from_reference(g, xr)
    law = hf.ModifiedLaw(f, 1.0, 0.5, rate="measured")
    x = xr + rng.uniform(-0.1, 0.1, size=(4, n, dim))
    v = rng.uniform(-0.2, 0.2, size=(4, n, dim))
    u = law.compute(x, v)
    want = law9_measured_numpy(x, v, g.edges, f.distances, 1.0, 0.5)
    assert np.max(np.abs(u - want)) < TOL


def test_law9_without_eta_is_law6(rng):
    g = hf.Graph.tetrahedral_strip(10)
    xr = reference(rng, 10, 3)
    f = hf.Formation.from_reference(g, xr)
    x = xr + 0.1 * rng.normal(size=(3, 10, 3))
    v = rng.normal(size=(3, 10, 3))
    u9 = hf.ModifiedLaw(f, 2.0, 0.0, rate="measured").compute(x, v)
    assert np.max(np.abs(u9 - hf.GradientLaw(f, 2.0).compute(x))) < TOL


def test_law9_filtered_state_carries_across_calls(rng):
    """A stack is consecutive samples: the same as one call per row with
    one state, and a fresh state per call forgets the past."""
    g = hf.Graph.triangle()
    xr = np.array([[0.2, 0.0, 0.2], [0.3, -0.12, 0.2], [0.3, 0.12, 0.2]])
    law = hf.ModifiedLaw(hf.Formation.from_reference(g, xr), 200.0, 60.0, period=1e-3, cutoff=50.0)
    x = xr + np.cumsum(1e-4 * rng.normal(size=(50, 3, 3)), axis=0)
    whole = law.compute(x)
    state = hf.LawState()
    rows = np.stack([law.compute(x[k], state=state) for k in range(50)])
    assert np.array_equal(whole, rows)
    assert not np.array_equal(law.compute(x[-1]), whole[-1])


def test_law9_needs_velocities_when_measured(rng):
    f = hf.Formation.from_reference(hf.Graph.triangle(), rng.normal(size=(3, 3)))
    law = hf.ModifiedLaw(f, 1.0, 0.5, rate="measured")
    with pytest.raises(hf.Error, match="veloc"):
        law.compute(rng.normal(size=(3, 3)))
    with pytest.raises(hf.Error, match="`v`"):
        law.compute(rng.normal(size=(3, 3)), v=np.zeros((2, 3)))


def test_potential_and_errors_match_numpy(rng):
    g = hf.Graph.complete(5)
    xr = rng.normal(size=(5, 2))
    f = hf.Formation.from_reference(g, xr)
    x = xr + 0.3 * rng.normal(size=(7, 5, 2))
    z = x[:, g.edges[:, 0]] - x[:, g.edges[:, 1]]
    e = np.sum(z * z, axis=-1) - f.distances**2
    assert np.max(np.abs(f.errors(x) - e)) < 1e-12
    assert np.max(np.abs(f.potential(x) - 0.25 * np.sum(e * e, axis=-1))) < 1e-12
    assert isinstance(f.potential(x[0]), float)


def test_large_tier_law6(rng):
    """A formation beyond the medium tier (128 agents) runs in the large."""
    n = 200
    g = hf.Graph.tetrahedral_strip(n)
    xr = reference(rng, n, 3)
    f = hf.Formation.from_reference(g, xr)
    x = xr + rng.uniform(-0.1, 0.1, size=(n, 3))
    u = hf.GradientLaw(f, 1.0).compute(x)
    assert np.max(np.abs(u - law6_numpy(x, g.edges, f.distances, 1.0))) < TOL
