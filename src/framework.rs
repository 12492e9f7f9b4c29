//! Frameworks `(G, x)` and their rigidity (paper §II;
//! `docs/design.md#graphs-and-frameworks`).
//!
//! A framework is a graph `G` with a position `x_i ∈ R^D` for every agent
//! (`D` = 2 or 3; any `D ≥ 1` works). For an edge `k = (i, j)`:
//!
//! * edge vector `z_k = x_i − x_j` (metres);
//! * edge function `f_G(x) = col(|z_k|²)` (m²), whose Jacobian is `2 R(x)`;
//! * rigidity matrix `R(x)`, `|E| × (D n)`: row `k` holds `z_kᵀ` in the
//!   column block of agent `i` and `−z_kᵀ` in the block of agent `j`.
//!
//! **Infinitesimal rigidity.** `(G, x)` is infinitesimally rigid in `R^D`
//! when `rank R(x) = r_full`, with `r_full = D n − D(D+1)/2` for `n ≥ D` and
//! `n(n−1)/2` for `n < D` (the complete graph's rank). The rank is read from
//! the singular values `σ_1 ≤ … ≤ σ_{Dn}` of `R(x)` (m), computed from `R`
//! itself by orthogonal transformations (Givens, then one-sided Jacobi), so
//! that each is exact to a few `ε σ_max`: a singular value counts as
//! non-zero when `σ > tol · σ_max`, with the dimensionless `tol` given
//! explicitly ([`default_rank_tol`], `max(|E|, D n) · ε` as numpy's
//! `matrix_rank`, is the rounding floor). The *rigidity eigenvalue*
//! (margin) is the smallest eigenvalue of `RᵀR` that a rigid framework has
//! non-zero, `λ_{Dn − r_full + 1} = σ²` (1-based), in m²: it is 0 for a
//! flexible framework and grows with how far the positions are from a
//! degenerate (e.g. collinear) configuration.
//!
//! **What `f32` can decide.** A rank decision is sound when the smallest
//! non-zero `σ / σ_max` is far above `tol` and the zero ones far below it.
//! In `f32` the exact zeros come out near `max(|E|, D n) · 6·10⁻⁸` of
//! `σ_max`, so a framework whose smallest non-zero `σ / σ_max` is within a
//! small factor of that (a large or nearly degenerate one) cannot be told
//! from a flexible one. On the labelled reference set of `tests/rigidity.rs`
//! (75 random graphs of 2 to 8 agents in the plane, Laman or not, at
//! positions in the unit square) `f32` at the default tolerance gets all 75
//! right; larger or nearly degenerate frameworks are where it fails first,
//! and [`generic_rigidity`] therefore computes in `f64`.
//!
//! **Generic rigidity** is a property of the graph alone: the rank of
//! `R(x)` at generic positions. In the plane it is decided exactly by the
//! (2,3) pebble game ([`pebble_game_2d`], Laman's condition); in any
//! dimension, with probability one, by the rank at seeded random positions
//! ([`generic_rigidity`]).
//!
//! No function here allocates: the singular values are computed in a
//! caller-provided workspace of `(D n)²` scalars. With the `std` feature,
//! [`Framework::rigidity_report`] allocates it for you.

use core::fmt;

use nalgebra::{SVector, Vector2};

use crate::graph::{Adjacency, Graph};
use crate::math::{self, Real, norm};

/// What is wrong with a framework, its positions or a buffer passed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum FrameworkError {
    /// The number of positions differs from the number of agents.
    PositionCount {
        /// Agents in the graph.
        expected: usize,
        /// Positions given.
        got: usize,
    },
    /// A position has a NaN or infinite coordinate.
    NonFinitePosition {
        /// The agent.
        agent: usize,
    },
    /// An output buffer or workspace is too short.
    BufferTooSmall {
        /// The buffer's parameter name.
        buffer: &'static str,
        /// Length needed.
        needed: usize,
        /// Length given.
        got: usize,
    },
}

impl fmt::Display for FrameworkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::PositionCount { expected, got } => {
                write!(f, "{got} positions given for {expected} agents")
            }
            Self::NonFinitePosition { agent } => {
                write!(f, "position of agent {agent} must be finite")
            }
            Self::BufferTooSmall {
                buffer,
                needed,
                got,
            } => write!(f, "buffer `{buffer}` has length {got}, {needed} needed"),
        }
    }
}

impl core::error::Error for FrameworkError {}

/// Checks that `x` has one finite position per agent of a graph of `n`
/// agents.
///
/// # Errors
/// [`FrameworkError::PositionCount`] or [`FrameworkError::NonFinitePosition`]
/// (the first offending agent).
pub fn check_positions<T: Real, const D: usize>(
    n: usize,
    x: &[SVector<T, D>],
) -> Result<(), FrameworkError> {
    if x.len() != n {
        return Err(FrameworkError::PositionCount {
            expected: n,
            got: x.len(),
        });
    }
    match x.iter().position(|p| p.iter().any(|v| !v.finite())) {
        Some(agent) => Err(FrameworkError::NonFinitePosition { agent }),
        None => Ok(()),
    }
}

/// Checks that a buffer named `buffer` of length `got` holds `needed`
/// entries.
///
/// # Errors
/// [`FrameworkError::BufferTooSmall`] when `got < needed`.
pub(crate) fn check_len(
    buffer: &'static str,
    needed: usize,
    got: usize,
) -> Result<(), FrameworkError> {
    if got < needed {
        Err(FrameworkError::BufferTooSmall {
            buffer,
            needed,
            got,
        })
    } else {
        Ok(())
    }
}

/// A framework `(G, x)`: a borrowed graph and one position per agent in
/// `R^D`, checked finite at construction.
///
/// The square with one diagonal is rigid in the plane; at collinear
/// positions the same graph is not (its margin, the rigidity eigenvalue in
/// m², falls to zero):
///
/// ```
/// use hitl_formation::{framework::Framework, graph::Graph};
/// use hitl_formation::nalgebra::Vector2;
/// let g = Graph::<4, 5>::square_with_diagonal()?;
/// let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].map(Vector2::from);
/// let mut workspace = [0.0; 64]; // (D n)² scalars
/// let r = Framework::try_new(&g, &square)?.rigidity(1e-9, &mut workspace)?;
/// assert!(r.infinitesimally_rigid && r.minimally_rigid && r.margin > 0.1);
/// let line = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]].map(Vector2::from);
/// let r = Framework::try_new(&g, &line)?.rigidity(1e-9, &mut workspace)?;
/// assert!(!r.infinitesimally_rigid);
/// # Ok::<(), hitl_formation::Error>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Framework<'a, T: Real, const D: usize, const N: usize, const E: usize> {
    graph: &'a Graph<N, E>,
    x: &'a [SVector<T, D>],
}

/// The result of an infinitesimal-rigidity test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidityReport<T> {
    /// Numerical rank of `R(x)` at the tolerance used.
    pub rank: usize,
    /// The rank a rigid framework of this many agents has (`r_full`).
    pub full_rank: usize,
    /// `rank == full_rank`.
    pub infinitesimally_rigid: bool,
    /// Infinitesimally rigid with exactly `full_rank` edges (no redundant
    /// edge).
    pub minimally_rigid: bool,
    /// The rigidity eigenvalue `λ_{Dn − r_full + 1}` of `RᵀR` (m²): zero for
    /// a flexible framework.
    pub margin: T,
    /// The largest eigenvalue `λ_max = σ_max²` of `RᵀR` (m²).
    pub lambda_max: T,
}

/// `r_full`: the rank of `R(x)` of an infinitesimally rigid framework of `n`
/// agents in `R^D`.
pub const fn full_rank(n: usize, d: usize) -> usize {
    if n >= d {
        d * n - d * (d + 1) / 2
    } else {
        n * n.saturating_sub(1) / 2
    }
}

impl<'a, T: Real, const D: usize, const N: usize, const E: usize> Framework<'a, T, D, N, E> {
    /// A framework of `graph` at positions `x` (m).
    ///
    /// # Errors
    /// See [`check_positions`].
    pub fn try_new(graph: &'a Graph<N, E>, x: &'a [SVector<T, D>]) -> Result<Self, FrameworkError> {
        check_positions(graph.agent_count(), x)?;
        Ok(Self { graph, x })
    }

    /// The graph.
    pub fn graph(&self) -> &'a Graph<N, E> {
        self.graph
    }

    /// The positions.
    pub fn positions(&self) -> &'a [SVector<T, D>] {
        self.x
    }

    /// The edge vector `z_k = x_i − x_j` of edge `k`, or `None` when there is
    /// no edge `k`.
    #[inline]
    pub fn edge_vector(&self, k: usize) -> Option<SVector<T, D>> {
        let e = self.graph.edge(k)?;
        Some(self.x[e.i] - self.x[e.j])
    }

    /// The edge vectors `z_k` in label order.
    pub fn edge_vectors(&self) -> impl Iterator<Item = SVector<T, D>> + '_ {
        self.graph.edges().iter().map(|e| self.x[e.i] - self.x[e.j])
    }

    /// Writes the edge function `f_G(x)_k = |z_k|²` (m²) into `out[..|E|]`.
    ///
    /// # Errors
    /// [`FrameworkError::BufferTooSmall`] when `out.len() < |E|`.
    pub fn edge_function(&self, out: &mut [T]) -> Result<(), FrameworkError> {
        check_len("out", self.graph.edge_count(), out.len())?;
        for (o, z) in out.iter_mut().zip(self.edge_vectors()) {
            *o = z.norm_squared();
        }
        Ok(())
    }

    /// Writes the rigidity matrix `R(x)` (`|E| × D n`, row-major, entries in
    /// metres) into `out[..|E|·D·n]`; the rest of that range is zeroed.
    ///
    /// # Errors
    /// [`FrameworkError::BufferTooSmall`] when `out` is shorter than
    /// `|E|·D·n`.
    pub fn rigidity_matrix(&self, out: &mut [T]) -> Result<(), FrameworkError> {
        let cols = D * self.graph.agent_count();
        let len = cols * self.graph.edge_count();
        check_len("out", len, out.len())?;
        let out = &mut out[..len];
        out.fill(T::zero());
        for (row, (e, z)) in out
            .chunks_exact_mut(cols)
            .zip(self.graph.edges().iter().zip(self.edge_vectors()))
        {
            for d in 0..D {
                row[D * e.i + d] = z[d];
                row[D * e.j + d] = -z[d];
            }
        }
        Ok(())
    }

    /// Writes `R(x)ᵀ R(x)` (`D n × D n`, m²) into `out[..(D n)²]`, built edge by
    /// edge without forming `R`: edge `k = (i, j)` adds `z_k z_kᵀ` to blocks
    /// `(i, i)` and `(j, j)` and subtracts it from `(i, j)` and `(j, i)`.
    ///
    /// # Errors
    /// [`FrameworkError::BufferTooSmall`].
    pub fn rigidity_gram(&self, out: &mut [T]) -> Result<(), FrameworkError> {
        gram_into(self.graph, |a| self.x[a], "out", out)
    }

    /// Tests infinitesimal rigidity at tolerance `tol` (dimensionless,
    /// relative to `σ_max` on the singular values of `R`: see the module
    /// docs; [`Framework::default_tol`] is the rounding floor), using
    /// `workspace` of at least `(D n)²` scalars.
    ///
    /// The singular values come from Givens rotations and one-sided Jacobi
    /// on `R`; the cost is `O(|E| (D n)² + (D n)³)` per sweep, meant for
    /// analysis and set-up, not for the control loop.
    ///
    /// # Errors
    /// [`FrameworkError::BufferTooSmall`].
    pub fn rigidity(
        &self,
        tol: T,
        workspace: &mut [T],
    ) -> Result<RigidityReport<T>, FrameworkError> {
        let m = D * self.graph.agent_count();
        check_len("workspace", m * m, workspace.len())?;
        let sigma = singular_values(self.graph, |a| self.x[a], &mut workspace[..m * m]);
        Ok(report_from_singular(
            self.graph.agent_count(),
            D,
            self.graph.edge_count(),
            tol,
            sigma,
        ))
    }

    /// The default tolerance of [`Framework::rigidity`]:
    /// [`default_rank_tol`] of `R` (`|E| × D n`).
    pub fn default_tol(&self) -> T {
        default_rank_tol(self.graph.edge_count(), D * self.graph.agent_count())
    }

    /// [`Framework::rigidity`] with a workspace allocated on the heap.
    #[cfg(feature = "std")]
    pub fn rigidity_report(&self, tol: T) -> RigidityReport<T> {
        extern crate alloc;
        let m = D * self.graph.agent_count();
        let mut ws = alloc::vec![T::zero(); m * m];
        match self.rigidity(tol, &mut ws) {
            Ok(r) => r,
            // The workspace is sized above: this arm is unreachable.
            Err(_) => RigidityReport {
                rank: 0,
                full_rank: full_rank(self.graph.agent_count(), D),
                infinitesimally_rigid: false,
                minimally_rigid: false,
                margin: T::zero(),
                lambda_max: T::zero(),
            },
        }
    }
}

/// Builds `RᵀR` for positions given by `pos(agent)` into `out` (the
/// caller's parameter `buffer`, named if it is too short).
fn gram_into<T: Real, const D: usize, const N: usize, const E: usize>(
    graph: &Graph<N, E>,
    pos: impl Fn(usize) -> SVector<T, D>,
    buffer: &'static str,
    out: &mut [T],
) -> Result<(), FrameworkError> {
    let m = D * graph.agent_count();
    check_len(buffer, m * m, out.len())?;
    let a = &mut out[..m * m];
    a.fill(T::zero());
    for e in graph.edges() {
        let z = pos(e.i) - pos(e.j);
        for r in 0..D {
            for s in 0..D {
                let v = z[r] * z[s];
                a[(D * e.i + r) * m + D * e.i + s] += v;
                a[(D * e.j + r) * m + D * e.j + s] += v;
                a[(D * e.i + r) * m + D * e.j + s] -= v;
                a[(D * e.j + r) * m + D * e.i + s] -= v;
            }
        }
    }
    Ok(())
}

/// The default rank tolerance of a `rows × cols` matrix, relative to its
/// largest singular value (dimensionless): `max(rows, cols) · ε`, as
/// numpy's `matrix_rank`. A singular value `σ ≤ tol · σ_max` counts as
/// zero; for `R(x)` (entries in m) both sides are in m.
pub fn default_rank_tol<T: Real>(rows: usize, cols: usize) -> T {
    T::of_f64(rows.max(cols) as f64) * T::EPSILON
}

/// Reads rank and margin off the singular values `sigma` (m, ascending)
/// of `R`: rank counts `σ > tol · σ_max`.
fn report_from_singular<T: Real>(
    n: usize,
    d: usize,
    edges: usize,
    tol: T,
    sigma: &[T],
) -> RigidityReport<T> {
    let m = sigma.len();
    let full = full_rank(n, d);
    let sigma_max = sigma.last().copied().unwrap_or(T::zero());
    let threshold = tol * sigma_max;
    let rank = sigma.iter().filter(|&&v| v > threshold).count();
    // The rigidity eigenvalue of RᵀR is the square of the singular value
    // of rank `full` from the top.
    let s = sigma.get(m - full.min(m)).copied().unwrap_or(T::zero());
    let margin = if full == 0 || m == 0 { T::zero() } else { s * s };
    let rigid = rank >= full;
    RigidityReport {
        rank,
        full_rank: full,
        infinitesimally_rigid: rigid,
        minimally_rigid: rigid && edges == full,
        margin,
        lambda_max: sigma_max * sigma_max,
    }
}

/// `√(a² + b²)` without overflow or underflow of the squares.
fn hypot<T: Real>(a: T, b: T) -> T {
    norm(&Vector2::new(a, b))
}

/// The singular values of `R` (m, ascending) for positions `pos(agent)`, in
/// the first `D n` entries of `ws` (`(D n)²` scalars). `R` is first reduced
/// row by row to an upper-triangular `U` with `R = QU` by Givens rotations,
/// then `U`'s columns are orthogonalised by one-sided Jacobi
/// ([`math::singular_values`]): both steps
/// are orthogonal, so each `σ` is found to an absolute error of a few `ε
/// σ_max`, where the eigenvalues of `RᵀR` would lose half the digits of
/// the small ones.
fn singular_values<'w, T: Real, const D: usize, const N: usize, const E: usize>(
    graph: &Graph<N, E>,
    pos: impl Fn(usize) -> SVector<T, D>,
    ws: &'w mut [T],
) -> &'w mut [T] {
    let m = D * graph.agent_count();
    ws.fill(T::zero());
    if m < 3 {
        // Below three columns the packed triangle and the row do not fit;
        // `R` is then one edge of one coordinate, `σ = √2 |z|`.
        for e in graph.edges() {
            let z = pos(e.i) - pos(e.j);
            ws[m.saturating_sub(1)] = hypot(z[0], z[0]);
        }
        return &mut ws[..m];
    }
    givens_rows(graph, &pos, m, ws);
    unpack_upper(m, ws);
    math::singular_values(m, ws)
}

/// Index of `(r, c)`, `c ≥ r`, in the row-packed upper triangle of order `m`.
fn packed(m: usize, r: usize, c: usize) -> usize {
    r * m - r * r.saturating_sub(1) / 2 + (c - r)
}

/// Folds every row of `R` into the packed triangle `U` in `ws[..m(m+1)/2]`
/// by Givens rotations, the incoming row held just after it.
fn givens_rows<T: Real, const D: usize, const N: usize, const E: usize>(
    graph: &Graph<N, E>,
    pos: &impl Fn(usize) -> SVector<T, D>,
    m: usize,
    ws: &mut [T],
) {
    let p = m * (m + 1) / 2;
    for e in graph.edges() {
        let z = pos(e.i) - pos(e.j);
        let (u, row) = ws.split_at_mut(p);
        let row = &mut row[..m];
        row.fill(T::zero());
        for d in 0..D {
            row[D * e.i + d] = z[d];
            row[D * e.j + d] = -z[d];
        }
        for c in 0..m {
            if row[c] == T::zero() {
                continue;
            }
            let diag = u[packed(m, c, c)];
            let r = hypot(diag, row[c]);
            let (cs, sn) = (diag / r, row[c] / r);
            // Row c of the triangle is contiguous from its diagonal.
            let start = packed(m, c, c);
            for (a, b) in u[start..start + m - c].iter_mut().zip(&mut row[c..]) {
                let (x, y) = (*a, *b);
                *a = cs * x + sn * y;
                *b = cs * y - sn * x;
            }
        }
    }
}

/// Unpacks the triangle in `ws` to a full row-major `m × m` matrix in
/// place, last entry first (each destination lies at or after its source,
/// so nothing is overwritten before it is moved).
fn unpack_upper<T: Real>(m: usize, ws: &mut [T]) {
    for r in (0..m).rev() {
        for c in (r..m).rev() {
            ws[r * m + c] = ws[packed(m, r, c)];
        }
        for c in 0..r {
            ws[r * m + c] = T::zero();
        }
    }
}

/// The result of the (2,3) pebble game on a graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PebbleReport {
    /// Edges accepted as independent: the rank of the graph in the generic
    /// 2D rigidity matroid (equals `rank R(x)` at generic positions).
    pub independent: usize,
    /// Edges rejected as redundant (`|E| − independent`).
    pub redundant: usize,
    /// Generically rigid in the plane: `independent == r_full(n, 2)`.
    pub rigid: bool,
    /// Generically minimally rigid (Laman): rigid with no redundant edge.
    pub minimally_rigid: bool,
}

/// Decides generic rigidity in the plane by the (2,3) pebble game
/// (Jacobs & Hendrickson 1997), exactly and combinatorially.
///
/// Every agent starts with two pebbles. An edge `(u, v)` is independent iff
/// four pebbles can be gathered on `u` and `v` by reversing directed paths;
/// it then takes one pebble and is directed away from the agent that paid.
/// The number of independent edges is the generic rank of `R`, and the graph
/// is generically rigid iff it reaches `2n − 3` (Laman's theorem).
///
/// Fixed storage of `O(N + E)`. Each pebble search follows the accepted
/// edges out of the agents it reaches, read from the graph's adjacency in
/// `O(deg)`: `O(n + |E|)` per search at worst, and on a graph whose free
/// pebbles stay near the edges being added (a strip, built along its
/// length) a few agents.
pub fn pebble_game_2d<const N: usize, const E: usize>(graph: &Graph<N, E>) -> PebbleReport {
    pebble_game(&Adjacency::new(graph))
}

/// [`pebble_game_2d`] on a graph's adjacency, built by the caller (who
/// may need it for other checks too).
pub(crate) fn pebble_game<const N: usize, const E: usize>(
    adj: &Adjacency<'_, N, E>,
) -> PebbleReport {
    let graph = adj.graph();
    let mut game = PebbleGame::new(adj);
    let independent = graph
        .edges()
        .iter()
        .enumerate()
        .filter(|&(k, e)| game.insert(k, e.i, e.j))
        .count();
    let (n, m) = (graph.agent_count(), graph.edge_count());
    let full = full_rank(n, 2);
    PebbleReport {
        independent,
        redundant: m - independent,
        rigid: independent == full,
        minimally_rigid: independent == full && m == full,
    }
}

/// The state of the (2,3) pebble game: the free pebbles on each agent, the
/// accepted edges and their directions, the rigid sets found so far, and
/// the scratch of the searches.
///
/// Every access is a `get`: the graph keeps agents below `N` and labels
/// below `E`, and each agent is stacked at most once per search, so none
/// fails, and the game is free of panics.
struct PebbleGame<'a, 'g, const N: usize, const E: usize> {
    adj: &'a Adjacency<'g, N, E>,
    pebbles: [u8; N],
    /// Edge `k` is in the independent set.
    accepted: [bool; E],
    /// The agent accepted edge `k` is directed away from (it "owns" the
    /// edge and paid its pebble).
    tail: [usize; E],
    /// The rigid set each agent was last put in (0: none). Agents with the
    /// same non-zero set are in one generically rigid set of the edges so
    /// far, so an edge between them is redundant without a search. Sets
    /// only grow (rigidity is kept as edges are added), so a label stays
    /// true; an agent moved to a newer set is only forgotten by the older.
    set: [u32; N],
    /// The last set number handed out.
    sets: u32,
    /// For an agent outside a set: the set and the agent of it its first
    /// accepted edge into that set reached. A second accepted edge into the
    /// same set, at another agent, makes the agent rigid with the set
    /// (two bars to a rigid body, Henneberg's vertex addition).
    anchor: [(u32, usize); N],
    /// `seen[a] == search`: agent `a` was reached by the current search
    /// (a counter, so that starting a search clears nothing).
    seen: [u32; N],
    search: u32,
    /// The accepted edge the current search reached each agent by.
    via: [usize; N],
    stack: [usize; N],
}

impl<'a, 'g, const N: usize, const E: usize> PebbleGame<'a, 'g, N, E> {
    fn new(adj: &'a Adjacency<'g, N, E>) -> Self {
        Self {
            adj,
            pebbles: [2; N],
            accepted: [false; E],
            tail: [0; E],
            set: [0; N],
            sets: 0,
            anchor: [(0, 0); N],
            seen: [0; N],
            search: 0,
            via: [0; N],
            stack: [0; N],
        }
    }

    fn free(&self, a: usize) -> u8 {
        self.pebbles.get(a).copied().unwrap_or(0)
    }

    fn set_of(&self, a: usize) -> u32 {
        self.set.get(a).copied().unwrap_or(0)
    }

    /// Decides whether edge `k = (u, v)` is independent of the edges
    /// before it, and accepts it if so. An edge inside a known rigid set is
    /// redundant at once; otherwise it gathers as many pebbles as it can on
    /// `u` and `v` (two each at most), and the edge is independent when all
    /// four are there.
    fn insert(&mut self, k: usize, u: usize, v: usize) -> bool {
        if self.set_of(u) != 0 && self.set_of(u) == self.set_of(v) {
            return false;
        }
        for root in [u, v] {
            while self.free(root) < 2 && self.fetch(root, [u, v]) {}
        }
        if self.free(u) + self.free(v) < 4 {
            // Redundant: one more search from an endpoint short of pebbles
            // fails too, and what it reaches is a rigid set.
            let short = if self.free(u) < 2 { u } else { v };
            if !self.fetch(short, [u, v]) {
                self.record_rigid_set();
            }
            return false;
        }
        let (Some(accepted), Some(tail), Some(p)) = (
            self.accepted.get_mut(k),
            self.tail.get_mut(k),
            self.pebbles.get_mut(u),
        ) else {
            return false;
        };
        *accepted = true;
        *tail = u;
        *p -= 1;
        self.attach(u, v);
        self.attach(v, u);
        true
    }

    /// After an accepted edge `(w, p)`: `w` joins `p`'s rigid set on its
    /// second accepted edge into that set at another agent.
    fn attach(&mut self, w: usize, p: usize) {
        let s = self.set_of(p);
        if s == 0 || s == self.set_of(w) {
            return;
        }
        let Some(anchor) = self.anchor.get_mut(w) else {
            return;
        };
        if anchor.0 == s && anchor.1 != p {
            if let Some(label) = self.set.get_mut(w) {
                *label = s;
            }
        } else {
            *anchor = (s, p);
        }
    }

    /// Starts a search: no agent is reached yet.
    fn start_search(&mut self) {
        self.search = self.search.wrapping_add(1);
        if self.search == 0 {
            // Wrapped around: forget every earlier search.
            self.seen = [0; N];
            self.search = 1;
        }
    }

    /// Marks agent `a` reached by the current search; `false` when it was
    /// already (or is not an agent).
    fn reach(&mut self, a: usize) -> bool {
        match self.seen.get_mut(a) {
            Some(s) if *s != self.search => {
                *s = self.search;
                true
            }
            _ => false,
        }
    }

    /// The agent accepted edge `k` leads to from `x`, when `x` owns it.
    fn out_edge(&self, x: usize, k: usize) -> Option<usize> {
        let owned = self.accepted.get(k).copied().unwrap_or(false) && self.tail.get(k) == Some(&x);
        owned.then(|| self.adj.graph().edge(k)?.other(x)).flatten()
    }

    /// Searches depth-first along directed accepted edges from `root`,
    /// never entering `held` (the edge's endpoints), for an agent with a
    /// free pebble; on success moves it to `root`, reversing the path. Out
    /// of line: one copy for its three callers keeps the set-up's flash
    /// small.
    #[inline(never)]
    fn fetch(&mut self, root: usize, held: [usize; 2]) -> bool {
        self.start_search();
        for a in held {
            self.reach(a);
        }
        let adj = self.adj;
        let mut top = 0usize;
        if let Some(slot) = self.stack.get_mut(0) {
            *slot = root;
            top = 1;
        }
        while let Some(&x) = top.checked_sub(1).and_then(|t| self.stack.get(t)) {
            top -= 1;
            for &k in adj.edges_at(x) {
                let Some(y) = self.out_edge(x, k) else {
                    continue;
                };
                if !self.reach(y) {
                    continue;
                }
                if let Some(w) = self.via.get_mut(y) {
                    *w = k;
                }
                if self.free(y) > 0 {
                    self.reverse_path(root, y);
                    return true;
                }
                if let Some(slot) = self.stack.get_mut(top) {
                    *slot = y;
                    top += 1;
                }
            }
        }
        false
    }

    /// Moves a pebble from `y` back to `root` along the search's path: each
    /// edge on it is re-covered by its head, so it reverses.
    fn reverse_path(&mut self, root: usize, y: usize) {
        if let Some(p) = self.pebbles.get_mut(y) {
            *p -= 1;
        }
        let mut w = y;
        while w != root {
            let Some(owner) = self.via.get(w).and_then(|&k| self.tail.get_mut(k)) else {
                break;
            };
            core::mem::swap(owner, &mut w);
        }
        if let Some(p) = self.pebbles.get_mut(root) {
            *p += 1;
        }
    }

    /// After a failed search from `a`, an endpoint of edge `(a, b)` with at
    /// most one free pebble: the set `R` it reached (with `a` and `b`)
    /// holds no other free pebble, and every accepted edge directed out of
    /// an agent of `R` but `b` ends in `R`, or the search would have gone
    /// on. Each agent's two pebbles are free or pay for an edge it owns, so
    /// `R` spans at least `2(|R| − 1) − 1 = 2|R| − 3` accepted edges, as many
    /// as independent edges on `|R|` agents can be: `R` is tight, hence
    /// rigid, and is recorded as a new set.
    fn record_rigid_set(&mut self) {
        let Some(s) = self.sets.checked_add(1) else {
            return;
        };
        self.sets = s;
        for (label, &seen) in self.set.iter_mut().zip(&self.seen) {
            if seen == self.search {
                *label = s;
            }
        }
    }
}

/// A reproducible pseudo-random coordinate in `[−1, 1)`: SplitMix64 of
/// `seed` and the coordinate's index.
fn random_coordinate(seed: u64, index: u64) -> f64 {
    let mut z = seed ^ index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    // 53 random bits to [0, 1), then to [-1, 1).
    (z >> 11) as f64 * (1.0 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// Tests generic rigidity in `R^D` from the rank of `R(x)` at seeded
/// pseudo-random positions (uniform in `[−1, 1)^D`, a function of `seed` and
/// the agent index only, so no position buffer is needed).
///
/// Generic rigidity is a property of the graph, so this computes in `f64`
/// whatever scalar the rest of the program uses: `f32` cannot separate a
/// small genuine singular value from rounding on larger graphs. A graph that is
/// generically rigid is infinitesimally rigid at almost all positions, so the
/// answer is right with probability one; an unlucky draw (positions close to
/// a degenerate configuration, where a singular value falls below the
/// tolerance) can only under-report the rank, never over-report it. So when
/// the rank falls short of `min(|E|, r_full)`, the test is repeated at up to
/// [`GENERIC_RIGIDITY_DRAWS`]` − 1` further positions derived from `seed`,
/// and the report of the highest rank is returned. `tol` is as in
/// [`Framework::rigidity`] (relative to `σ_max`; `1e-9`, far above the
/// `f64` floor [`default_rank_tol`] and far below the smallest non-zero
/// `σ / σ_max` of random positions, is a good choice); `workspace` needs
/// `(D n)²` entries.
///
/// # Errors
/// [`FrameworkError::BufferTooSmall`] when `workspace` is too short.
pub fn generic_rigidity<const D: usize, const N: usize, const E: usize>(
    graph: &Graph<N, E>,
    seed: u64,
    tol: f64,
    workspace: &mut [f64],
) -> Result<RigidityReport<f64>, FrameworkError> {
    let (n, m) = (graph.agent_count(), graph.edge_count());
    let ceiling = m.min(full_rank(n, D));
    let mut draw = |k: u64| -> Result<RigidityReport<f64>, FrameworkError> {
        let s = seed ^ k.wrapping_mul(0xD1B5_4A32_D192_ED03);
        let pos =
            |a: usize| SVector::<f64, D>::from_fn(|r, _| random_coordinate(s, (a * D + r) as u64));
        let dn = D * n;
        check_len("workspace", dn * dn, workspace.len())?;
        let sigma = singular_values(graph, pos, &mut workspace[..dn * dn]);
        Ok(report_from_singular(n, D, m, tol, sigma))
    };
    let mut best = draw(0)?;
    for k in 1..GENERIC_RIGIDITY_DRAWS {
        if best.rank >= ceiling {
            break;
        }
        let r = draw(k)?;
        if r.rank > best.rank {
            best = r;
        }
    }
    Ok(best)
}

/// How many random positions [`generic_rigidity`] tries at most before it
/// accepts a rank below `min(|E|, r_full)`.
pub const GENERIC_RIGIDITY_DRAWS: u64 = 3;

/// [`generic_rigidity`] with seed 1, tolerance `1e-9` and a workspace
/// allocated on the heap.
#[cfg(feature = "std")]
pub fn generic_rigidity_report<const D: usize, const N: usize, const E: usize>(
    graph: &Graph<N, E>,
) -> RigidityReport<f64> {
    extern crate alloc;
    let m = D * graph.agent_count();
    let mut ws = alloc::vec![0.0; m * m];
    generic_rigidity::<D, N, E>(graph, 1, f64::RANK_TOL, &mut ws).unwrap_or(RigidityReport {
        rank: 0,
        full_rank: full_rank(graph.agent_count(), D),
        infinitesimally_rigid: false,
        minimally_rigid: false,
        margin: 0.0,
        lambda_max: 0.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn full_rank_formula() {
        assert_eq!(full_rank(3, 2), 3);
        assert_eq!(full_rank(4, 3), 6);
        assert_eq!(full_rank(3, 3), 3);
        assert_eq!(full_rank(2, 3), 1);
        assert_eq!(full_rank(1, 3), 0);
        assert_eq!(full_rank(2, 2), 1);
    }

    #[test]
    fn rigidity_matrix_layout() {
        let g = Graph::<2, 1>::from_edges(2, &[(0, 1)]).unwrap();
        let x = [Vector2::new(1.0, 2.0), Vector2::new(0.5, -1.0)];
        let f = Framework::try_new(&g, &x).unwrap();
        let mut r = [0.0f64; 4];
        f.rigidity_matrix(&mut r).unwrap();
        assert_eq!(r, [0.5, 3.0, -0.5, -3.0]);
        let mut short = [0.0f64; 3];
        assert_eq!(
            f.rigidity_matrix(&mut short),
            Err(FrameworkError::BufferTooSmall {
                buffer: "out",
                needed: 4,
                got: 3
            })
        );
    }

    #[test]
    fn triangle_margin_is_positive() {
        let g = Graph::<3, 3>::triangle().unwrap();
        let x = [
            Vector3::new(0.0f64, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
        ];
        let f = Framework::try_new(&g, &x).unwrap();
        let mut ws = [0.0f64; 81];
        let r = f.rigidity(1e-9, &mut ws).unwrap();
        assert_eq!((r.rank, r.full_rank), (3, 3));
        assert!(r.infinitesimally_rigid && r.minimally_rigid);
        assert!(r.margin > 0.1);
    }

    #[test]
    fn random_coordinates_in_range() {
        for i in 0..1000 {
            let v = random_coordinate(7, i);
            assert!((-1.0..1.0).contains(&v));
        }
        assert_ne!(random_coordinate(1, 0), random_coordinate(2, 0));
    }
}
