"""The rigidity matrix and its rank against numpy; generic rigidity by the
pebble game and by the rank at random positions."""

import numpy as np
import pytest

import hitl_formation as hf
from conftest import full_rank, rigidity_matrix_numpy


def random_graph(rng, n, p):
    edges = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < p]
    return hf.Graph(n, edges)


@pytest.mark.parametrize("dim", [2, 3])
def test_rigidity_matrix_and_rank_match_numpy(rng, dim):
    for _ in range(40):
        n = int(rng.integers(2, 9))
        g = random_graph(rng, n, rng.uniform(0.3, 0.9))
        x = rng.uniform(-1, 1, size=(n, dim))
        fw = hf.Framework(g, x)
        r = fw.rigidity_matrix()
        want = rigidity_matrix_numpy(x, g.edges) if g.edge_count else np.zeros((0, dim * n))
        assert r.shape == (g.edge_count, dim * n)
        assert np.array_equal(r, want)
        rep = fw.rigidity()
        rank = np.linalg.matrix_rank(want) if g.edge_count else 0
        assert rep["rank"] == rank == fw.rank()
        assert rep["full_rank"] == full_rank(n, dim)
        assert rep["rigid"] == (rank == full_rank(n, dim))


def test_known_shapes():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert not hf.Framework(hf.Graph.cycle(4), square).rigidity()["rigid"]
    braced = hf.Framework(hf.Graph.square_with_diagonal(), square).rigidity()
    assert braced["rigid"] and braced["minimally_rigid"] and braced["margin"] > 0.0
    # Collinear: the triangle loses rank, its margin is zero.
    line = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    rep = hf.Framework(hf.Graph.triangle(), line).rigidity()
    assert rep["rank"] == 2 and not rep["rigid"] and rep["margin"] < 1e-20


def test_pebble_game_agrees_with_the_rank_at_random_positions(rng):
    for _ in range(40):
        n = int(rng.integers(3, 9))
        g = random_graph(rng, n, rng.uniform(0.3, 0.9))
        pebble = g.pebble_game()
        rank = hf.Framework(g, rng.uniform(-1, 1, size=(n, 2))).rank()
        assert pebble["independent"] == rank
        assert pebble["redundant"] == g.edge_count - rank
        assert pebble["rigid"] == (rank == 2 * n - 3)
        assert g.generic_rigidity(dim=2)["rank"] == rank


def test_strips_are_minimally_rigid():
    assert hf.Graph.triangulated_strip(30).pebble_game()["minimally_rigid"]
    rep = hf.Graph.tetrahedral_strip(30).generic_rigidity(dim=3)
    assert rep["rigid"] and rep["minimally_rigid"]
