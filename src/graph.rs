//! Undirected sensing graphs of a formation (paper §II).
//!
//! Agents are numbered `0..n`. An undirected edge `k = (i, j)` is stored with
//! `i < j`; its index `k` is the edge label, and `k_ij = k_ji` (one label per
//! unordered pair). There are no self-loops and no duplicate edges.
//!
//! Capacities are const generics: a [`Graph<N, E>`] holds at most `N` agents
//! and `E` edges in fixed storage (no heap). Exceeding a capacity, naming an
//! agent out of range, a self-loop or a duplicate edge is an error
//! ([`GraphError`]), never a panic.

use core::fmt;
use heapless::Vec;

/// An undirected edge `k = (i, j)` with `i < j`.
///
/// The edge vector of the edge is `z_k = x_i − x_j`
/// (`docs/design.md#conventions`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Edge {
    /// The lower-numbered endpoint.
    pub i: usize,
    /// The higher-numbered endpoint.
    pub j: usize,
}

impl Edge {
    /// The endpoint of the edge that is not `agent`, or `None` when `agent`
    /// is not on the edge.
    #[inline]
    pub fn other(&self, agent: usize) -> Option<usize> {
        if agent == self.i {
            Some(self.j)
        } else if agent == self.j {
            Some(self.i)
        } else {
            None
        }
    }

    /// The other endpoint of this edge, labelled `k`, as a neighbour of
    /// `agent`; `None` when `agent` is not on the edge.
    #[inline]
    fn neighbour_of(&self, agent: usize, k: usize) -> Option<Neighbour> {
        Some(Neighbour {
            agent: self.other(agent)?,
            edge: k,
            sign: if agent == self.i { 1 } else { -1 },
        })
    }
}

/// A neighbour `j` of an agent `i`, as seen from `i`.
///
/// The relative vector from `i`'s side is `z_ij = x_i − x_j = sign · z_k`,
/// where `z_k` is the stored edge vector of edge `k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Neighbour {
    /// The neighbour's agent index `j`.
    pub agent: usize,
    /// The label `k` of the edge `{i, j}`.
    pub edge: usize,
    /// `+1` when `i` is the stored edge's first endpoint (`z_ij = z_k`),
    /// `−1` otherwise (`z_ij = −z_k`).
    pub sign: i8,
}

/// What is wrong with a graph being built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum GraphError {
    /// More agents were asked for than the capacity `N` holds.
    AgentCapacity {
        /// The number of agents asked for.
        requested: usize,
        /// The capacity `N`.
        capacity: usize,
    },
    /// An edge would exceed the edge capacity `E`.
    EdgeCapacity {
        /// The capacity `E`.
        capacity: usize,
    },
    /// An edge names an agent that does not exist.
    AgentOutOfRange {
        /// The agent named.
        agent: usize,
        /// The number of agents in the graph.
        n: usize,
    },
    /// An edge from an agent to itself.
    SelfLoop {
        /// The agent.
        agent: usize,
    },
    /// The edge `{i, j}` is already in the graph.
    DuplicateEdge {
        /// Lower endpoint.
        i: usize,
        /// Higher endpoint.
        j: usize,
    },
    /// A shape constructor was asked for too few agents.
    TooFewAgents {
        /// The constructor's name.
        shape: &'static str,
        /// The number of agents asked for.
        requested: usize,
        /// The least number that shape needs.
        minimum: usize,
    },
}

impl fmt::Display for GraphError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::AgentCapacity {
                requested,
                capacity,
            } => write!(
                f,
                "{requested} agents asked for, the graph holds at most {capacity}"
            ),
            Self::EdgeCapacity { capacity } => {
                write!(f, "edge capacity of {capacity} exceeded")
            }
            Self::AgentOutOfRange { agent, n } => {
                write!(f, "agent {agent} does not exist (the graph has {n} agents)")
            }
            Self::SelfLoop { agent } => write!(f, "self-loop at agent {agent}"),
            Self::DuplicateEdge { i, j } => write!(f, "edge ({i}, {j}) is already present"),
            Self::TooFewAgents {
                shape,
                requested,
                minimum,
            } => write!(
                f,
                "`{shape}` needs at least {minimum} agents, {requested} asked for"
            ),
        }
    }
}

impl core::error::Error for GraphError {}

/// An undirected graph of at most `N` agents and `E` edges, in fixed storage.
///
/// ```
/// use hitl_formation::graph::Graph;
/// let g = Graph::<4, 6>::square_with_diagonal().unwrap();
/// assert_eq!((g.agent_count(), g.edge_count()), (4, 5));
/// assert_eq!(g.neighbours(0).count(), 3);
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "crate::config::RawGraph<E>", into = "crate::config::RawGraph<E>")
)]
pub struct Graph<const N: usize, const E: usize> {
    n: usize,
    edges: Vec<Edge, E>,
}

impl<const N: usize, const E: usize> Graph<N, E> {
    /// A graph of `n` agents and no edges.
    ///
    /// # Errors
    /// [`GraphError::AgentCapacity`] when `n > N`.
    pub fn new(n: usize) -> Result<Self, GraphError> {
        if n > N {
            return Err(GraphError::AgentCapacity {
                requested: n,
                capacity: N,
            });
        }
        Ok(Self {
            n,
            edges: Vec::new(),
        })
    }

    /// A graph of `n` agents with the given edges, labelled in list order.
    ///
    /// # Errors
    /// Any error of [`Graph::new`] or [`Graph::add_edge`], for the first
    /// offending edge.
    pub fn from_edges(n: usize, edges: &[(usize, usize)]) -> Result<Self, GraphError> {
        let mut g = Self::new(n)?;
        for &(i, j) in edges {
            g.add_edge(i, j)?;
        }
        Ok(g)
    }

    /// The complete graph `K_n`: every pair of agents joined.
    ///
    /// # Errors
    /// [`GraphError::AgentCapacity`] or [`GraphError::EdgeCapacity`].
    pub fn complete(n: usize) -> Result<Self, GraphError> {
        let mut g = Self::new(n)?;
        for i in 0..n {
            for j in (i + 1)..n {
                g.push_new(i, j)?;
            }
        }
        Ok(g)
    }

    /// The complete bipartite graph `K_{a,b}`: agents `0..a` each joined to
    /// agents `a..a+b`. `K_{3,3}` is generically rigid in the plane.
    ///
    /// # Errors
    /// [`GraphError::AgentCapacity`] or [`GraphError::EdgeCapacity`].
    pub fn complete_bipartite(a: usize, b: usize) -> Result<Self, GraphError> {
        let mut g = Self::new(a.saturating_add(b))?;
        for i in 0..a {
            for j in a..a + b {
                g.push_new(i, j)?;
            }
        }
        Ok(g)
    }

    /// The cycle `C_n`: edges `(i, i+1)` and `(0, n−1)`. Flexible for `n ≥ 4`.
    ///
    /// # Errors
    /// [`GraphError::TooFewAgents`] when `n < 3`, or a capacity error.
    pub fn cycle(n: usize) -> Result<Self, GraphError> {
        if n < 3 {
            return Err(GraphError::TooFewAgents {
                shape: "cycle",
                requested: n,
                minimum: 3,
            });
        }
        let mut g = Self::new(n)?;
        for i in 0..n - 1 {
            g.push_new(i, i + 1)?;
        }
        g.push_new(0, n - 1)?;
        Ok(g)
    }

    /// The triangle `K_3`, rigid in the plane and in space.
    ///
    /// # Errors
    /// A capacity error when `N < 3` or `E < 3`.
    pub fn triangle() -> Result<Self, GraphError> {
        Self::complete(3)
    }

    /// The tetrahedron `K_4`, minimally rigid in space.
    ///
    /// # Errors
    /// A capacity error when `N < 4` or `E < 6`.
    pub fn tetrahedron() -> Result<Self, GraphError> {
        Self::complete(4)
    }

    /// The square `0-1-2-3-0` with the diagonal `(0, 2)`: minimally rigid in
    /// the plane (5 = 2·4 − 3 edges).
    ///
    /// # Errors
    /// A capacity error when `N < 4` or `E < 5`.
    pub fn square_with_diagonal() -> Result<Self, GraphError> {
        let mut g = Self::cycle(4)?;
        g.push_new(0, 2)?;
        Ok(g)
    }

    /// A triangulated strip (ladder with diagonals) of `n` agents: each agent
    /// `i ≥ 1` is joined to agents `i−1` and `i−2`. It has `2n − 3` edges and
    /// is minimally rigid in the plane (a chain of Henneberg vertex
    /// additions). Numbered along the strip, agents `0, 2, 4, …` form one
    /// rail of the ladder and `1, 3, 5, …` the other.
    ///
    /// # Errors
    /// [`GraphError::TooFewAgents`] when `n < 2`, or a capacity error.
    pub fn triangulated_strip(n: usize) -> Result<Self, GraphError> {
        Self::trilateration_chain(n, 2, "triangulated_strip")
    }

    /// A tetrahedral strip of `n` agents: each agent `i ≥ 1` is joined to the
    /// (up to) three agents before it. It has `3n − 6` edges for `n ≥ 3` and
    /// is minimally rigid in space.
    ///
    /// # Errors
    /// [`GraphError::TooFewAgents`] when `n < 2`, or a capacity error.
    pub fn tetrahedral_strip(n: usize) -> Result<Self, GraphError> {
        Self::trilateration_chain(n, 3, "tetrahedral_strip")
    }

    fn trilateration_chain(n: usize, d: usize, shape: &'static str) -> Result<Self, GraphError> {
        if n < 2 {
            return Err(GraphError::TooFewAgents {
                shape,
                requested: n,
                minimum: 2,
            });
        }
        let mut g = Self::new(n)?;
        for i in 1..n {
            for j in i.saturating_sub(d)..i {
                g.push_new(j, i)?;
            }
        }
        Ok(g)
    }

    /// Adds the undirected edge `{i, j}` and returns its label `k`.
    ///
    /// Checking for a duplicate scans the edge list: `O(|E|)`.
    ///
    /// # Errors
    /// [`GraphError::AgentOutOfRange`], [`GraphError::SelfLoop`],
    /// [`GraphError::DuplicateEdge`] or [`GraphError::EdgeCapacity`]; the
    /// graph is unchanged on error.
    pub fn add_edge(&mut self, i: usize, j: usize) -> Result<usize, GraphError> {
        for a in [i, j] {
            if a >= self.n {
                return Err(GraphError::AgentOutOfRange {
                    agent: a,
                    n: self.n,
                });
            }
        }
        if i == j {
            return Err(GraphError::SelfLoop { agent: i });
        }
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        if self.edge_between(i, j).is_some() {
            return Err(GraphError::DuplicateEdge { i, j });
        }
        self.push_new(i, j)
    }

    /// Pushes an edge known to be new, valid and ordered (`i < j < n`).
    fn push_new(&mut self, i: usize, j: usize) -> Result<usize, GraphError> {
        let k = self.edges.len();
        self.edges
            .push(Edge { i, j })
            .map_err(|_| GraphError::EdgeCapacity { capacity: E })?;
        Ok(k)
    }

    /// The number of agents `n`.
    #[inline]
    pub fn agent_count(&self) -> usize {
        self.n
    }

    /// The number of edges `|E|`.
    #[inline]
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The edges, indexed by label `k`.
    #[inline]
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// The edge with label `k`, if any.
    #[inline]
    pub fn edge(&self, k: usize) -> Option<Edge> {
        self.edges.get(k).copied()
    }

    /// The label of the edge `{i, j}` (in either order), if present.
    pub fn edge_between(&self, i: usize, j: usize) -> Option<usize> {
        let (i, j) = if i < j { (i, j) } else { (j, i) };
        self.edges.iter().position(|e| e.i == i && e.j == j)
    }

    /// The neighbours `N_i` of agent `i` with edge labels and orientation, in
    /// edge-label order. Empty when `i` is not an agent. `O(|E|)`.
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = Neighbour> + '_ {
        self.edges
            .iter()
            .enumerate()
            .filter_map(move |(k, e)| e.neighbour_of(i, k))
    }

    /// The number of neighbours of agent `i`.
    pub fn degree(&self, i: usize) -> usize {
        self.neighbours(i).count()
    }

    /// `true` when every agent can reach every other along edges
    /// (`n ≤ 1` counts as connected). `O(n·|E|)`, no allocation.
    pub fn is_connected(&self) -> bool {
        if self.n <= 1 {
            return true;
        }
        let mut seen = [false; N];
        if let Some(s) = seen.get_mut(0) {
            *s = true;
        }
        let mut reached = 1;
        // Relax edges until nothing changes: at most n − 1 passes.
        loop {
            let mut changed = false;
            for e in self.edges.iter() {
                let (a, b) = (seen[e.i], seen[e.j]);
                if a != b {
                    seen[e.i] = true;
                    seen[e.j] = true;
                    reached += 1;
                    changed = true;
                }
            }
            if !changed || reached == self.n {
                return reached == self.n;
            }
        }
    }
}

/// The edges at each agent of a [`Graph`], in compressed sparse rows: built
/// once in `O(N + |E|)`, so that the set-up algorithms (the pebble game,
/// the realisability checks) find an agent's edges in `O(deg)` rather than
/// by scanning the edge list. Fixed storage, like the graph's.
pub(crate) struct Adjacency<'g, const N: usize, const E: usize> {
    graph: &'g Graph<N, E>,
    /// Where agent `i`'s labels begin in `labels`; they end where agent
    /// `i + 1`'s begin, or at `2|E|` for the last agent of the capacity.
    start: [usize; N],
    /// The `2|E|` edge labels, two slots per edge (one per endpoint), held
    /// as `E` pairs because the capacity `2 E` cannot be written as a const
    /// generic; each agent's labels in increasing order.
    labels: [[usize; 2]; E],
}

impl<'g, const N: usize, const E: usize> Adjacency<'g, N, E> {
    /// The adjacency of `graph`, by a counting sort of the edge labels on
    /// their endpoints.
    pub(crate) fn new(graph: &'g Graph<N, E>) -> Self {
        let mut start = [0usize; N];
        // Degrees, then their running sums: the end of each agent's slots.
        for e in graph.edges() {
            for a in [e.i, e.j] {
                if let Some(s) = start.get_mut(a) {
                    *s += 1;
                }
            }
        }
        let mut end = 0;
        for s in start.iter_mut() {
            end += *s;
            *s = end;
        }
        // Filled from the last label down, each agent's slots come out in
        // increasing label order and its `start` moves back to its first.
        let mut labels = [[0usize; 2]; E];
        let slots = labels.as_flattened_mut();
        for (k, e) in graph.edges().iter().enumerate().rev() {
            for a in [e.i, e.j] {
                if let Some(s) = start.get_mut(a) {
                    *s -= 1;
                    if let Some(slot) = slots.get_mut(*s) {
                        *slot = k;
                    }
                }
            }
        }
        Self {
            graph,
            start,
            labels,
        }
    }

    /// The graph this is the adjacency of.
    #[inline]
    pub(crate) fn graph(&self) -> &'g Graph<N, E> {
        self.graph
    }

    /// The labels of the edges at agent `i`, in increasing order; empty when
    /// `i` is not an agent.
    #[inline]
    pub(crate) fn edges_at(&self, i: usize) -> &[usize] {
        let Some(&lo) = self.start.get(i) else {
            return &[];
        };
        let hi = match self.start.get(i + 1) {
            Some(&hi) => hi,
            None => 2 * self.graph.edge_count(),
        };
        self.labels.as_flattened().get(lo..hi).unwrap_or(&[])
    }

    /// The neighbours of agent `i`, as [`Graph::neighbours`] gives them (in
    /// edge-label order), in `O(deg i)`.
    pub(crate) fn neighbours(&self, i: usize) -> impl Iterator<Item = Neighbour> + '_ {
        self.edges_at(i)
            .iter()
            .filter_map(move |&k| self.graph.edge(k)?.neighbour_of(i, k))
    }

    /// The label of the edge `{i, j}`, as [`Graph::edge_between`] gives it,
    /// in `O(deg i)`. Out of line: the set-up checks call it from several
    /// places, and one copy keeps their flash small.
    #[inline(never)]
    pub(crate) fn edge_between(&self, i: usize, j: usize) -> Option<usize> {
        let joins = |k: usize| self.graph.edge(k).and_then(|e| e.other(i)) == Some(j);
        self.edges_at(i).iter().copied().find(|&k| joins(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_are_ordered_and_labelled() {
        let mut g = Graph::<4, 6>::new(4).unwrap();
        assert_eq!(g.add_edge(2, 0), Ok(0));
        assert_eq!(g.add_edge(1, 3), Ok(1));
        assert_eq!(g.edge(0), Some(Edge { i: 0, j: 2 }));
        assert_eq!(g.edge_between(2, 0), Some(0));
        assert_eq!(g.edge_between(3, 1), Some(1));
        assert_eq!(g.edge_between(0, 1), None);
    }

    #[test]
    fn neighbours_carry_label_and_sign() {
        let g = Graph::<3, 3>::triangle().unwrap();
        let n1: heapless::Vec<Neighbour, 3> = g.neighbours(1).collect();
        assert_eq!(
            n1.as_slice(),
            &[
                Neighbour {
                    agent: 0,
                    edge: 0,
                    sign: -1
                },
                Neighbour {
                    agent: 2,
                    edge: 2,
                    sign: 1
                }
            ]
        );
        assert_eq!(g.neighbours(7).count(), 0);
    }

    #[test]
    fn shape_edge_counts() {
        assert_eq!(Graph::<5, 10>::complete(5).unwrap().edge_count(), 10);
        assert_eq!(
            Graph::<6, 9>::complete_bipartite(3, 3)
                .unwrap()
                .edge_count(),
            9
        );
        assert_eq!(Graph::<6, 6>::cycle(6).unwrap().edge_count(), 6);
        assert_eq!(
            Graph::<10, 17>::triangulated_strip(10)
                .unwrap()
                .edge_count(),
            17
        );
        assert_eq!(
            Graph::<10, 24>::tetrahedral_strip(10).unwrap().edge_count(),
            24
        );
        assert_eq!(
            Graph::<2, 1>::triangulated_strip(2).unwrap().edge_count(),
            1
        );
    }

    #[test]
    fn errors_are_returned_not_panicked() {
        assert_eq!(
            Graph::<3, 3>::new(4),
            Err(GraphError::AgentCapacity {
                requested: 4,
                capacity: 3
            })
        );
        let mut g = Graph::<3, 2>::new(3).unwrap();
        assert_eq!(g.add_edge(1, 1), Err(GraphError::SelfLoop { agent: 1 }));
        assert_eq!(
            g.add_edge(0, 3),
            Err(GraphError::AgentOutOfRange { agent: 3, n: 3 })
        );
        g.add_edge(0, 1).unwrap();
        assert_eq!(
            g.add_edge(1, 0),
            Err(GraphError::DuplicateEdge { i: 0, j: 1 })
        );
        g.add_edge(1, 2).unwrap();
        assert_eq!(
            g.add_edge(0, 2),
            Err(GraphError::EdgeCapacity { capacity: 2 })
        );
        assert_eq!(g.edge_count(), 2);
        assert_eq!(
            Graph::<3, 3>::cycle(2),
            Err(GraphError::TooFewAgents {
                shape: "cycle",
                requested: 2,
                minimum: 3
            })
        );
        assert!(matches!(
            Graph::<5, 10>::triangulated_strip(1),
            Err(GraphError::TooFewAgents { .. })
        ));
        assert_eq!(
            Graph::<4, 5>::complete(4),
            Err(GraphError::EdgeCapacity { capacity: 5 })
        );
        assert_eq!(
            Graph::<3, 3>::from_edges(3, &[(0, 1), (1, 0)]),
            Err(GraphError::DuplicateEdge { i: 0, j: 1 })
        );
    }

    #[test]
    fn connectivity() {
        assert!(Graph::<4, 4>::cycle(4).unwrap().is_connected());
        assert!(
            !Graph::<4, 2>::from_edges(4, &[(0, 1), (2, 3)])
                .unwrap()
                .is_connected()
        );
        assert!(Graph::<1, 0>::new(1).unwrap().is_connected());
        // An edge list that needs more than one relaxation pass.
        assert!(
            Graph::<4, 3>::from_edges(4, &[(2, 3), (1, 2), (0, 1)])
                .unwrap()
                .is_connected()
        );
    }

    /// The adjacency gives each agent's neighbours and edges exactly as the
    /// edge-list scans do, on a graph whose labels are not sorted by agent
    /// and with an isolated agent and spare capacity.
    #[test]
    fn adjacency_agrees_with_the_edge_list() {
        let g = Graph::<7, 9>::from_edges(6, &[(3, 1), (0, 5), (2, 1), (5, 3), (0, 1), (4, 3)])
            .unwrap();
        let adj = Adjacency::new(&g);
        for i in 0..8 {
            let want: heapless::Vec<Neighbour, 9> = g.neighbours(i).collect();
            let got: heapless::Vec<Neighbour, 9> = adj.neighbours(i).collect();
            assert_eq!(got, want, "agent {i}");
            assert_eq!(adj.edges_at(i).len(), g.degree(i), "agent {i}");
            for j in 0..8 {
                assert_eq!(adj.edge_between(i, j), g.edge_between(i, j), "{i}-{j}");
            }
        }
        assert!(adj.edges_at(2).len() == 1 && adj.edges_at(6).is_empty());
        let empty = Graph::<3, 2>::new(3).unwrap();
        assert_eq!(Adjacency::new(&empty).neighbours(0).count(), 0);
    }

    #[test]
    fn display_names_the_problem() {
        extern crate alloc;
        use alloc::string::ToString;
        let s = GraphError::DuplicateEdge { i: 0, j: 1 }.to_string();
        assert!(s.contains("(0, 1)"));
    }
}
