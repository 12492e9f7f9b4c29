//! Formations: the prescribed shape and the distance-based laws that hold it
//! (paper §II, eqs. 6–9; DESIGN §4).
//!
//! A [`Formation`] is a sensing graph with a prescribed distance `d_k > 0`
//! per edge. Its errors, potential and gradient (eqs. 7–8) are the inputs of
//! every formation law.

mod shape;

pub use shape::{Formation, FormationError};
