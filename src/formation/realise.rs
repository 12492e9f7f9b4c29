//! Set-up checks of prescribed distances: can any configuration meet them,
//! and is one that does rigid (`docs/design.md#realisable-distances`)?
//!
//! The graph's triangles and tetrahedra (3- and 4-cliques) are checked,
//! since only there do distances constrain one another without a
//! dimension: three distances close a triangle iff its squared area is not
//! negative, and six close a tetrahedron iff its faces do and the
//! Cayley–Menger determinant (`288 V²`) is not negative. A triangle of
//! zero area is collinear, and a framework containing it is not
//! infinitesimally rigid (its middle vertex moves normal to the line at
//! first order), so it is refused too. Flexibility is decided for the
//! graph by the pebble game in the plane (a graph flexible there is
//! flexible in space too).

use crate::formation::FormationError;
use crate::graph::Adjacency;
use crate::math::{Real, c};

/// The squared-area measure `16 A² / (4 a⁴)` (dimensionless, `= (h_a/a)²`
/// for a real triangle, `h_a` its height on the longest side `a`), from the
/// side lengths (m) by Kahan's ordering of Heron's formula, which keeps its
/// sign right to rounding even for needle-like triangles. The sides are
/// first divided by `a` (one more rounding of `ε` each), so that no power
/// of a large distance overflows.
fn triangle_measure<T: Real>(s: [T; 3]) -> T {
    let mut s = s;
    s.sort_unstable_by(|x, y| y.partial_cmp(x).unwrap_or(core::cmp::Ordering::Equal));
    let [a, b, cc] = s;
    let (b, cc) = (b / a, cc / a);
    let a = T::one();
    let p = (a + (b + cc)) * (cc - (a - b)) * (cc + (a - b)) * (a + (b - cc));
    p / c::<T>(4.0)
}

/// `det` of the Gram of a tetrahedron's edge vectors from vertex 0, over
/// `d_max⁶` (dimensionless): `(6V)² / d_max⁶`, computed on the squared
/// distances over `d_max²`. `d2[..3]` are the squared
/// distances 01, 02, 03 and `d2[3..]` 12, 13, 23 (m²).
fn tetrahedron_measure<T: Real>(d2: [T; 6]) -> T {
    // Scaled by the largest first, so that no product overflows.
    let m = d2.iter().fold(T::zero(), |m, &v| m.max(v));
    let d2 = d2.map(|v| v / m);
    let half: T = c(0.5);
    let g = |a: usize, b: usize, ab: usize| (d2[a] + d2[b] - d2[ab]) * half;
    let (g11, g22, g33) = (d2[0], d2[1], d2[2]);
    let (g12, g13, g23) = (g(0, 1, 3), g(0, 2, 4), g(1, 2, 5));
    g11 * (g22 * g33 - g23 * g23) - g12 * (g12 * g33 - g23 * g13) + g13 * (g12 * g23 - g22 * g13)
}

/// How far from zero a measure must be to count as non-zero: each distance
/// carries a relative rounding of `ε`, which moves the triangle measure by
/// at most about `1.5 ε` (its derivative in the slack `b + c − a` is at
/// most `1/(2a)`, and the slack moves by `3 ε a`); 16 ε leaves a factor 10.
fn tolerance<T: Real>() -> T {
    c::<T>(16.0) * T::EPSILON
}

/// Refuses distances `d` (m, by edge label) that no configuration meets on
/// a triangle or tetrahedron of the graph, or that make a triangle
/// collinear. Each triangle `i < j < k` is found once from its edge
/// `(i, j)` and the neighbours `k > j` of `i`, and each tetrahedron from its
/// triangle and the neighbours `l > k` of `i`, all read from the graph's
/// adjacency: `O(|E| · deg³)` at most, a set-up cost. The first refused
/// triangle or tetrahedron is the first in that order (edges by label,
/// neighbours by edge label).
pub(crate) fn check_realisable<T: Real, const N: usize, const E: usize>(
    adj: &Adjacency<'_, N, E>,
    d: &[T],
) -> Result<(), FormationError> {
    let dist = |i: usize, j: usize| adj.edge_between(i, j).and_then(|k| d.get(k).copied());
    for (kij, e) in adj.graph().edges().iter().enumerate() {
        let (i, j) = (e.i.min(e.j), e.i.max(e.j));
        let dij = d.get(kij).copied().unwrap_or(T::zero());
        for nk in adj.neighbours(i).filter(|nb| nb.agent > j) {
            let k = nk.agent;
            let Some(djk) = dist(j, k) else { continue };
            let dik = d.get(nk.edge).copied().unwrap_or(T::zero());
            let q = triangle_measure([dij, dik, djk]);
            let agents = [i, j, k];
            if q < -tolerance::<T>() {
                return Err(FormationError::ImpossibleTriangle { agents });
            }
            if q <= tolerance::<T>() {
                return Err(FormationError::DegenerateTriangle { agents });
            }
            check_apexes(adj, d, agents, [dij, dik, djk])?;
        }
    }
    Ok(())
}

/// The tetrahedra on the triangle `[i, j, k]` (`i < j < k`, sides
/// `d_ij, d_ik, d_jk`) with a fourth agent `l > k` adjacent to all three.
fn check_apexes<T: Real, const N: usize, const E: usize>(
    adj: &Adjacency<'_, N, E>,
    d: &[T],
    [i, j, k]: [usize; 3],
    [dij, dik, djk]: [T; 3],
) -> Result<(), FormationError> {
    let dist = |a: usize, b: usize| adj.edge_between(a, b).and_then(|e| d.get(e).copied());
    for nl in adj.neighbours(i).filter(|nb| nb.agent > k) {
        let l = nl.agent;
        let (Some(djl), Some(dkl)) = (dist(j, l), dist(k, l)) else {
            continue;
        };
        let dil = d.get(nl.edge).copied().unwrap_or(T::zero());
        // From vertex i: edges to j, k, l, then jk, jl, kl.
        let sq = [dij, dik, dil, djk, djl, dkl].map(|v| v * v);
        if tetrahedron_measure(sq) < -tolerance::<T>() {
            return Err(FormationError::ImpossibleTetrahedron {
                agents: [i, j, k, l],
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;

    /// The checks as they were written before the adjacency: the same
    /// scans over the edge list (`Graph::neighbours`, `Graph::edge_between`).
    fn by_edge_list<const N: usize, const E: usize>(
        graph: &Graph<N, E>,
        d: &[f64],
    ) -> Result<(), FormationError> {
        let dist = |i: usize, j: usize| graph.edge_between(i, j).and_then(|k| d.get(k).copied());
        for (kij, e) in graph.edges().iter().enumerate() {
            let (i, j, dij) = (e.i, e.j, d[kij]);
            for nk in graph.neighbours(i).filter(|nb| nb.agent > j) {
                let k = nk.agent;
                let Some(djk) = dist(j, k) else { continue };
                let dik = d[nk.edge];
                let q = triangle_measure([dij, dik, djk]);
                if q < -tolerance::<f64>() {
                    return Err(FormationError::ImpossibleTriangle { agents: [i, j, k] });
                }
                if q <= tolerance::<f64>() {
                    return Err(FormationError::DegenerateTriangle { agents: [i, j, k] });
                }
                for nl in graph.neighbours(i).filter(|nb| nb.agent > k) {
                    let l = nl.agent;
                    let (Some(djl), Some(dkl)) = (dist(j, l), dist(k, l)) else {
                        continue;
                    };
                    let sq = [dij, dik, d[nl.edge], djk, djl, dkl].map(|v| v * v);
                    if tetrahedron_measure(sq) < -tolerance::<f64>() {
                        return Err(FormationError::ImpossibleTetrahedron {
                            agents: [i, j, k, l],
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// On dense random graphs (labels in random order, so that an agent's
    /// edges are not contiguous) with distances from a small set (so that
    /// impossible, collinear and possible triangles and tetrahedra all
    /// occur), the adjacency's checks give exactly the edge-list scan's
    /// answer, the same first triangle or tetrahedron included.
    #[test]
    fn same_answer_as_the_edge_list_scan() {
        let mut z = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = |m: usize| {
            z ^= z << 13;
            z ^= z >> 7;
            z ^= z << 17;
            (z % m as u64) as usize
        };
        let lengths = [1.0, 1.0, 1.0, 1.2, 2.0, 3.0, 0.9];
        // Accepted, impossible triangle, collinear triangle, impossible
        // tetrahedron.
        let mut seen = [0; 4];
        for _ in 0..400 {
            let n = 4 + next(5);
            let mut g = Graph::<8, 28>::new(n).unwrap();
            for _ in 0..3 * n {
                let _ = g.add_edge(next(n), next(n));
            }
            let d: heapless::Vec<f64, 28> =
                (0..g.edge_count()).map(|_| lengths[next(lengths.len())]).collect();
            let want = by_edge_list(&g, &d);
            assert_eq!(check_realisable(&Adjacency::new(&g), &d), want, "{:?} {d:?}", g.edges());
            seen[match want {
                Ok(()) => 0,
                Err(FormationError::ImpossibleTriangle { .. }) => 1,
                Err(FormationError::DegenerateTriangle { .. }) => 2,
                Err(_) => 3,
            }] += 1;
        }
        // Every answer is common, so the comparison means something.
        assert!(seen.iter().all(|&s| s >= 10), "{seen:?}");
    }
}
