"""Law (6) from Python on a large formation: the package's batch call
against vectorised numpy, wall-clock, median of repeated runs in one
process, call overhead included.

    python bindings/python/bench/law6_numpy.py [--agents 10000] [--runs 200]

The formation is the workloads crate's 3-D case, drawn here with numpy:
the tetrahedral strip (agent i joined to i-1, i-2, i-3; 3n - 6 edges), its
reference a seeded walk along x with edges of order 1 m, the positions
within 0.1 m of it. Both
sides get the same arrays; numpy's edge list, distances and scatter
indices are prepared once, outside the timing, as a fair user would.
"""

import argparse
import statistics
import time

import numpy as np

import hitl_formation as hf


def case(n, seed=0xF0):
    rng = np.random.default_rng(seed)
    x_ref = rng.uniform(-0.5, 0.5, size=(n, 3))
    x_ref[:, 0] += 0.5 * np.arange(n)
    x = x_ref + rng.uniform(-0.1, 0.1, size=(n, 3))
    return x_ref, x


class Numpy:
    """Law (6), u = -R(x)ᵀ Δ e, in vectorised numpy: gather the edge
    vectors, then scatter each edge's term to its two agents."""

    def __init__(self, edges, d, delta, n):
        self.i, self.j = edges[:, 0].copy(), edges[:, 1].copy()
        self.d2 = d**2
        self.delta = delta
        self.n = n
        # One bincount over (agent, coordinate) slots for all edges.
        c = np.arange(3)
        self.slots = np.concatenate([3 * self.i[:, None] + c, 3 * self.j[:, None] + c]).ravel()
        # Edges grouped by endpoint, for segment sums (np.add.reduceat).
        self.by_i, self.by_j = np.argsort(self.i, kind="stable"), np.argsort(self.j, kind="stable")
        self.agents_i, self.starts_i = np.unique(self.i[self.by_i], return_index=True)
        self.agents_j, self.starts_j = np.unique(self.j[self.by_j], return_index=True)

    def terms(self, x):
        z = x[self.i] - x[self.j]
        e = np.einsum("kc,kc->k", z, z) - self.d2
        return (self.delta * e)[:, None] * z

    def bincount(self, x):
        g = self.terms(x)
        w = np.concatenate([-g, g]).ravel()
        return np.bincount(self.slots, weights=w, minlength=3 * self.n).reshape(self.n, 3)

    def bincount_per_axis(self, x):
        g = self.terms(x)
        cols = [
            np.bincount(self.j, weights=g[:, c], minlength=self.n) - np.bincount(self.i, weights=g[:, c], minlength=self.n)
            for c in range(3)
        ]
        return np.stack(cols, axis=1)

    def reduceat(self, x):
        g = self.terms(x)
        u = np.zeros((self.n, 3))
        u[self.agents_i] -= np.add.reduceat(g[self.by_i], self.starts_i)
        u[self.agents_j] += np.add.reduceat(g[self.by_j], self.starts_j)
        return u

    def add_at(self, x):
        g = self.terms(x)
        u = np.zeros((self.n, 3))
        np.add.at(u, self.i, -g)
        np.add.at(u, self.j, g)
        return u


FORMS = ("bincount", "bincount_per_axis", "reduceat", "add_at")


def median_ns(f, x, runs):
    f(x)  # warm caches and allocators
    times = []
    for _ in range(runs):
        t0 = time.perf_counter_ns()
        f(x)
        times.append(time.perf_counter_ns() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, default=10_000)
    ap.add_argument("--runs", type=int, default=200)
    args = ap.parse_args()

    x_ref, x = case(args.agents)
    graph = hf.Graph.tetrahedral_strip(args.agents)
    formation = hf.Formation.from_reference(graph, x_ref)
    law = hf.GradientLaw(formation, 1.0)
    ref = Numpy(graph.edges, formation.distances, 1.0, args.agents)

    ours = law.compute(x)
    for name in FORMS:
        diff = np.max(np.abs(getattr(ref, name)(x) - ours))
        assert diff < 1e-10, f"numpy {name} differs from the package by {diff}"

    t_ours = median_ns(law.compute, x, args.runs)
    print(f"law (6), {args.agents} agents, {graph.edge_count} edges, median of {args.runs} runs (wall-clock)")
    print(f"  hitl_formation GradientLaw.compute: {t_ours / 1e3:9.1f} µs")
    best = None
    for name in FORMS:
        t = median_ns(getattr(ref, name), x, args.runs)
        print(f"  numpy ({name}): {t / 1e3:9.1f} µs  ({t / t_ours:.1f}x ours)")
        best = t if best is None else min(best, t)
    print(f"speed-up over the fastest numpy form: {best / t_ours:.1f}x")


if __name__ == "__main__":
    main()
