//! The prescribed shape: graph + desired distances, errors (7), potential (8).

use core::fmt;

use heapless::Vec;
use nalgebra::SVector;

use crate::error::Value;
use crate::formation::realise::check_realisable;
use crate::framework::{FrameworkError, check_positions, pebble_game};
use crate::graph::{Adjacency, Graph, GraphError};
use crate::math::{Real, c, sqrt};

/// What is wrong with a formation, or with the data passed to one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum FormationError {
    /// The number of distances differs from the number of edges.
    DistanceCount {
        /// Edges in the graph.
        expected: usize,
        /// Distances given.
        got: usize,
    },
    /// A prescribed distance is zero or negative (it must be `> 0`).
    NonPositiveDistance {
        /// The edge label `k`.
        edge: usize,
        /// The distance given (m).
        value: Value,
    },
    /// A prescribed distance is NaN or infinite.
    NonFiniteDistance {
        /// The edge label `k`.
        edge: usize,
    },
    /// A prescribed distance is finite and positive but its square `d_k²`,
    /// which the laws use, is not representable: it overflows to `∞` (above
    /// about `1.8·10¹⁹` m for `f32`, `1.3·10¹⁵⁴` m for `f64`) or underflows
    /// to zero (below about `10⁻²²` m for `f32`, `10⁻¹⁶¹` m for `f64`).
    DistanceOutOfRange {
        /// The edge label `k`.
        edge: usize,
        /// The distance given or measured (m).
        value: Value,
    },
    /// The reference configuration puts both ends of an edge at the same
    /// point, so it prescribes a zero distance.
    ZeroLengthEdge {
        /// The edge label `k`.
        edge: usize,
    },
    /// Three prescribed distances on a triangle of the graph violate the
    /// triangle inequality (e.g. 1, 1, 5 m): no configuration meets them.
    ImpossibleTriangle {
        /// The triangle's agents.
        agents: [usize; 3],
    },
    /// Three prescribed distances on a triangle of the graph meet the
    /// triangle inequality with equality (e.g. 1, 2, 3 m): their only
    /// realisations are collinear, which are not infinitesimally rigid.
    DegenerateTriangle {
        /// The triangle's agents.
        agents: [usize; 3],
    },
    /// The six distances of a 4-clique of the graph have faces that close
    /// but a negative Cayley–Menger determinant (`288 V² < 0`): no
    /// configuration in any dimension meets them.
    ImpossibleTetrahedron {
        /// The tetrahedron's agents.
        agents: [usize; 4],
    },
    /// A graph error, shown as it is.
    Graph(GraphError),
    /// A position or buffer error, shown as it is.
    Framework(FrameworkError),
}

impl fmt::Display for FormationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::DistanceCount { expected, got } => {
                write!(f, "{got} distances given for {expected} edges")
            }
            Self::NonPositiveDistance { edge, value } => {
                write!(f, "distance of edge {edge} = {value} m must be > 0")
            }
            Self::NonFiniteDistance { edge } => {
                write!(f, "distance of edge {edge} must be finite")
            }
            Self::DistanceOutOfRange { edge, value } => write!(
                f,
                "distance of edge {edge} = {value} m is out of range (its square overflows or underflows)"
            ),
            Self::ZeroLengthEdge { edge } => write!(
                f,
                "reference configuration gives edge {edge} zero length (coincident agents)"
            ),
            Self::ImpossibleTriangle { agents: [i, j, k] } => write!(
                f,
                "distances of triangle ({i}, {j}, {k}) violate the triangle inequality"
            ),
            Self::DegenerateTriangle { agents: [i, j, k] } => write!(
                f,
                "distances of triangle ({i}, {j}, {k}) make it collinear (not rigid)"
            ),
            Self::ImpossibleTetrahedron { agents: [i, j, k, l] } => write!(
                f,
                "distances of tetrahedron ({i}, {j}, {k}, {l}) violate the Cayley-Menger condition"
            ),
            Self::Graph(e) => fmt::Display::fmt(&e, f),
            Self::Framework(e) => fmt::Display::fmt(&e, f),
        }
    }
}

impl core::error::Error for FormationError {}

impl From<GraphError> for FormationError {
    fn from(e: GraphError) -> Self {
        Self::Graph(e)
    }
}

impl From<FrameworkError> for FormationError {
    fn from(e: FrameworkError) -> Self {
        Self::Framework(e)
    }
}

/// Checks that `d_k²` of a finite, positive distance is finite and positive.
pub(crate) fn check_square<T: Real>(dk: T, edge: usize) -> Result<(), FormationError> {
    let d2 = dk * dk;
    if d2.finite() && d2 > T::zero() {
        Ok(())
    } else {
        Err(FormationError::DistanceOutOfRange {
            edge,
            value: Value::of(dk),
        })
    }
}

/// A prescribed formation shape: a sensing graph `G` (at most `N` agents, `E`
/// edges) and a desired distance `d_k > 0` (m) for every edge `k`.
///
/// The shape is the set `E_{z*}` of configurations with `|z_k| = d_k` for all
/// `k` (eq. 4); it is defined up to rotations, translations (and reflections)
/// as a whole, which is why the graph must be rigid for the distances to pin
/// it down.
///
/// ```
/// use hitl_formation::{formation::Formation, graph::Graph};
/// use hitl_formation::nalgebra::Vector2;
/// let g = Graph::<3, 3>::triangle().unwrap();
/// let f = Formation::from_distances(g, &[1.0, 1.0, 1.0]).unwrap();
/// let h = 3f64.sqrt() / 2.0;
/// let x = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0), Vector2::new(0.5, h)];
/// assert!(f.potential(&x).unwrap() < 1e-20);
/// ```
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(bound(serialize = "T: crate::Real + serde::Serialize", deserialize = "T: crate::Real + serde::Deserialize<'de>")),
    serde(try_from = "crate::config::RawFormation<T, N, E>", into = "crate::config::RawFormation<T, N, E>")
)]
pub struct Formation<T: Real, const N: usize, const E: usize> {
    graph: Graph<N, E>,
    d: Vec<T, E>,
    d2: Vec<T, E>,
    /// Generically rigid in the plane (pebble game), hence possibly rigid
    /// in space; `false` means flexible in every dimension.
    rigid: bool,
    /// Set by [`Formation::allow_flexible`].
    flexible_allowed: bool,
}

impl<T: Real, const N: usize, const E: usize> Formation<T, N, E> {
    /// A formation with the prescribed distances `d[k]` (m), one per edge in
    /// label order.
    ///
    /// # Errors
    /// [`FormationError::DistanceCount`], [`FormationError::NonFiniteDistance`],
    /// [`FormationError::NonPositiveDistance`] or
    /// [`FormationError::DistanceOutOfRange`] naming the first bad edge;
    /// [`FormationError::ImpossibleTriangle`],
    /// [`FormationError::DegenerateTriangle`] or
    /// [`FormationError::ImpossibleTetrahedron`] naming the first triangle or
    /// tetrahedron of the graph whose distances no configuration meets, or
    /// only a collinear one.
    pub fn from_distances(graph: Graph<N, E>, d: &[T]) -> Result<Self, FormationError> {
        if d.len() != graph.edge_count() {
            return Err(FormationError::DistanceCount {
                expected: graph.edge_count(),
                got: d.len(),
            });
        }
        let mut dv = Vec::new();
        let mut d2 = Vec::new();
        for (edge, &dk) in d.iter().enumerate() {
            if !dk.finite() {
                return Err(FormationError::NonFiniteDistance { edge });
            }
            if dk <= T::zero() {
                return Err(FormationError::NonPositiveDistance {
                    edge,
                    value: Value::of(dk),
                });
            }
            check_square(dk, edge)?;
            // Lengths match the edge count, which is at most E.
            let _ = dv.push(dk);
            let _ = d2.push(dk * dk);
        }
        // One adjacency for both set-up checks, which read it many times.
        let rigid = {
            let adj = Adjacency::new(&graph);
            check_realisable(&adj, d)?;
            pebble_game(&adj).rigid
        };
        Ok(Self {
            rigid,
            graph,
            d: dv,
            d2,
            flexible_allowed: false,
        })
    }

    /// Opts out of the rigidity check of the laws: a law built on this
    /// formation is accepted even when its graph is flexible (the distances
    /// then do not pin the shape down, and the laws hold some shape that
    /// meets them, not a chosen one).
    #[must_use]
    pub fn allow_flexible(mut self) -> Self {
        self.flexible_allowed = true;
        self
    }

    /// `true` when the graph is flexible: not generically rigid in the
    /// plane (Laman, by the pebble game), hence in no dimension.
    pub fn is_flexible(&self) -> bool {
        !self.rigid
    }

    /// `true` after [`Formation::allow_flexible`].
    pub fn flexible_allowed(&self) -> bool {
        self.flexible_allowed
    }

    /// A formation whose prescribed distances are those of a reference
    /// configuration `x_ref` (m): `d_k = |x_i − x_j|`.
    ///
    /// # Errors
    /// [`FormationError::Framework`] for a wrong count or a non-finite
    /// position, [`FormationError::ZeroLengthEdge`] for coincident endpoints,
    /// [`FormationError::DistanceOutOfRange`] for endpoints so far apart or
    /// so close (but distinct) that `d_k` or `d_k²` is not representable.
    pub fn from_reference<const D: usize>(
        graph: Graph<N, E>,
        x_ref: &[SVector<T, D>],
    ) -> Result<Self, FormationError> {
        check_positions(graph.agent_count(), x_ref)?;
        let mut d: Vec<T, E> = Vec::new();
        for (edge, e) in graph.edges().iter().enumerate() {
            // One position per agent (checked above) and endpoints are
            // agents, so both are found.
            let (Some(xi), Some(xj)) = (x_ref.get(e.i), x_ref.get(e.j)) else {
                return Err(FormationError::Framework(FrameworkError::PositionCount {
                    expected: graph.agent_count(),
                    got: x_ref.len(),
                }));
            };
            let z = xi - xj;
            if z.iter().all(|v| *v == T::zero()) {
                return Err(FormationError::ZeroLengthEdge { edge });
            }
            let dk = sqrt(z.norm_squared());
            if !dk.finite() || dk <= T::zero() {
                return Err(FormationError::DistanceOutOfRange {
                    edge,
                    value: Value::of(dk),
                });
            }
            let _ = d.push(dk);
        }
        Self::from_distances(graph, &d)
    }

    /// The sensing graph.
    #[inline]
    pub fn graph(&self) -> &Graph<N, E> {
        &self.graph
    }

    /// The prescribed distances `d_k` (m), by edge label.
    #[inline]
    pub fn distances(&self) -> &[T] {
        &self.d
    }

    /// The squared prescribed distances `d_k²` (m²), by edge label.
    #[inline]
    pub fn distances_squared(&self) -> &[T] {
        &self.d2
    }

    /// Writes the errors `e_k = |z_k|² − d_k²` (eq. 7, m²) into `out[..|E|]`.
    /// Positive `e_k`: the edge is too long.
    ///
    /// # Errors
    /// [`FormationError::Framework`] for a wrong position count, a
    /// non-finite position or a short `out`.
    pub fn errors<const D: usize>(
        &self,
        x: &[SVector<T, D>],
        out: &mut [T],
    ) -> Result<(), FormationError> {
        check_positions(self.graph.agent_count(), x)?;
        let m = self.graph.edge_count();
        if out.len() < m {
            return Err(FrameworkError::BufferTooSmall {
                buffer: "out",
                needed: m,
                got: out.len(),
            }
            .into());
        }
        for ((o, e), d2) in out.iter_mut().zip(self.graph.edges()).zip(self.d2.iter()) {
            *o = (x[e.i] - x[e.j]).norm_squared() - *d2;
        }
        Ok(())
    }

    /// The potential `V = ¼ Σ_k e_k²` (eq. 8, m⁴): zero exactly on the
    /// prescribed shape.
    ///
    /// # Errors
    /// [`FormationError::Framework`] for a wrong count or non-finite
    /// position.
    pub fn potential<const D: usize>(&self, x: &[SVector<T, D>]) -> Result<T, FormationError> {
        check_positions(self.graph.agent_count(), x)?;
        let mut v = T::zero();
        for (e, d2) in self.graph.edges().iter().zip(self.d2.iter()) {
            let ek = (x[e.i] - x[e.j]).norm_squared() - *d2;
            v += ek * ek;
        }
        Ok(v * c(0.25))
    }

    /// Writes the gradient `∇_x V = R(x)ᵀ e` (eq. 8, m³) into `out[..n]`:
    /// `∂V/∂x_i = Σ_{j ∈ N_i} e_k z_ij`.
    ///
    /// # Errors
    /// [`FormationError::Framework`] for a wrong count, a non-finite
    /// position or a short `out`.
    pub fn gradient<const D: usize>(
        &self,
        x: &[SVector<T, D>],
        out: &mut [SVector<T, D>],
    ) -> Result<(), FormationError> {
        let n = self.graph.agent_count();
        check_positions(n, x)?;
        if out.len() < n {
            return Err(FrameworkError::BufferTooSmall {
                buffer: "out",
                needed: n,
                got: out.len(),
            }
            .into());
        }
        out[..n].fill(SVector::zeros());
        for (e, d2) in self.graph.edges().iter().zip(self.d2.iter()) {
            let z = x[e.i] - x[e.j];
            let g = z * (z.norm_squared() - *d2);
            out[e.i] += g;
            out[e.j] -= g;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn constructor_errors_name_the_edge() {
        let g = Graph::<3, 3>::triangle().unwrap();
        assert_eq!(
            Formation::from_distances(g.clone(), &[1.0f64, 1.0]),
            Err(FormationError::DistanceCount {
                expected: 3,
                got: 2
            })
        );
        assert_eq!(
            Formation::from_distances(g.clone(), &[1.0f64, 0.0, 1.0]),
            Err(FormationError::NonPositiveDistance {
                edge: 1,
                value: Value::new(0.0)
            })
        );
        assert_eq!(
            Formation::from_distances(g.clone(), &[1.0f64, 1.0, -2.0]),
            Err(FormationError::NonPositiveDistance {
                edge: 2,
                value: Value::new(-2.0)
            })
        );
        assert_eq!(
            Formation::from_distances(g.clone(), &[f64::NAN, 1.0, 1.0]),
            Err(FormationError::NonFiniteDistance { edge: 0 })
        );
        assert_eq!(
            Formation::from_distances(g.clone(), &[1.0, f64::INFINITY, 1.0]),
            Err(FormationError::NonFiniteDistance { edge: 1 })
        );
        let x = [
            Vector2::new(0.0f64, 0.0),
            Vector2::new(1.0, 0.0),
            Vector2::new(1.0, 0.0),
        ];
        assert_eq!(
            Formation::from_reference(g.clone(), &x),
            Err(FormationError::ZeroLengthEdge { edge: 2 })
        );
        let bad = [
            Vector2::new(0.0f64, 0.0),
            Vector2::new(f64::NAN, 0.0),
            Vector2::new(1.0, 0.0),
        ];
        assert_eq!(
            Formation::from_reference(g.clone(), &bad),
            Err(FormationError::Framework(
                FrameworkError::NonFinitePosition { agent: 1 }
            ))
        );
        assert_eq!(
            Formation::from_reference(g, &x[..2]),
            Err(FormationError::Framework(FrameworkError::PositionCount {
                expected: 3,
                got: 2
            }))
        );
    }

    #[test]
    fn errors_sign_and_buffers() {
        let g = Graph::<2, 1>::from_edges(2, &[(0, 1)]).unwrap();
        let f = Formation::from_distances(g, &[1.0f64]).unwrap();
        let x = [Vector2::new(0.0, 0.0), Vector2::new(2.0, 0.0)];
        let mut e = [0.0; 1];
        f.errors(&x, &mut e).unwrap();
        assert_eq!(e[0], 3.0); // too long: positive
        assert_eq!(f.potential(&x).unwrap(), 2.25);
        let mut g = [Vector2::zeros(); 2];
        f.gradient(&x, &mut g).unwrap();
        // dV/dx_0 = e z_01 = 3 * (-2, 0)
        assert_eq!(g[0], Vector2::new(-6.0, 0.0));
        assert_eq!(g[1], Vector2::new(6.0, 0.0));
        assert!(matches!(
            f.errors(&x, &mut []),
            Err(FormationError::Framework(
                FrameworkError::BufferTooSmall { .. }
            ))
        ));
        assert!(matches!(
            f.gradient(&x, &mut g[..1]),
            Err(FormationError::Framework(
                FrameworkError::BufferTooSmall { .. }
            ))
        ));
    }
}
