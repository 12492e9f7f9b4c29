"""Shared helpers of the pytest suite: seeded generators and the
independent numpy forms the bindings are checked against."""

import numpy as np
import pytest


@pytest.fixture
def rng():
    """A fixed-seed generator: every run draws the same inputs."""
    return np.random.default_rng(19)


def edge_vectors(x, edges):
    """z_k = x_i - x_j for every edge (i, j): (..., m, d)."""
    return x[..., edges[:, 0], :] - x[..., edges[:, 1], :]


def law6_numpy(x, edges, d, delta):
    """Law (6), u_i = -sum_j delta_k e_k z_ij, with e_k = |z_k|^2 - d_k^2,
    by scattering each edge's term to its two agents (np.add.at)."""
    z = edge_vectors(x, edges)
    e = np.sum(z * z, axis=-1) - d**2
    g = (delta * e)[..., None] * z
    u = np.zeros_like(x)
    np.add.at(u, (..., edges[:, 0], slice(None)), -g)
    np.add.at(u, (..., edges[:, 1], slice(None)), g)
    return u


def law9_measured_numpy(x, v, edges, d, delta, eta):
    """Law (9) with measured rates: u_i = -sum_j (delta e_k + eta e'_k) z_ij,
    e'_k = 2 z_k . (v_i - v_j)."""
    z = edge_vectors(x, edges)
    e = np.sum(z * z, axis=-1) - d**2
    edot = 2.0 * np.sum(z * edge_vectors(v, edges), axis=-1)
    g = (delta * e + eta * edot)[..., None] * z
    u = np.zeros_like(x)
    np.add.at(u, (..., edges[:, 0], slice(None)), -g)
    np.add.at(u, (..., edges[:, 1], slice(None)), g)
    return u


def rigidity_matrix_numpy(x, edges):
    """R(x): row k holds z_k in agent i's columns, -z_k in agent j's."""
    n, dim = x.shape
    r = np.zeros((len(edges), dim * n))
    for k, (i, j) in enumerate(edges):
        z = x[i] - x[j]
        r[k, dim * i : dim * i + dim] = z
        r[k, dim * j : dim * j + dim] = -z
    return r


def full_rank(n, dim):
    """The rank of R(x) of an infinitesimally rigid framework."""
    return dim * n - dim * (dim + 1) // 2 if n >= dim else n * (n - 1) // 2
