//! A formation law behind `hitl_law_f32`/`hitl_law_f64`: law (6) or (9)
//! on caller-owned arrays of positions and velocities.

use hitl_formation::Real;
use hitl_formation::formation::{FormationLaw, LawInput, ModifiedState};
use hitl_formation::nalgebra::Vector3;

use crate::config::{E, Law, N};
use crate::status::{Failure, hitl_status::*};
use crate::{hitl_formation_config, hitl_law_config};

/// A law and its state (law (9)'s filter memory) in caller storage:
/// opaque; its size and alignment are `HITL_LAW_F32_SIZE`/`_ALIGN`
/// (`_F64_` for `double`).
#[allow(non_camel_case_types)]
#[derive(Clone, Debug)]
pub struct hitl_law<T: Real> {
    law: Law<T>,
    state: ModifiedState<T, 3, N, E>,
}

impl<T: Real> hitl_law<T> {
    /// The law of `law` on the formation of `formation`, validated.
    pub(crate) fn new(
        formation: &hitl_formation_config<T>,
        law: &hitl_law_config<T>,
    ) -> Result<Self, Failure> {
        let law = law.build_law(formation.build_formation()?)?;
        Ok(Self {
            law,
            state: ModifiedState::new(),
        })
    }

    /// The law's inputs `u_i` (m/s) at `positions` (m), and `velocities`
    /// (m/s) where law (9) measures `ė`: `3 n` values each, agent `i` at
    /// `3 i`, for the law's `n` agents; `u` holds at least `3 n`.
    pub(crate) fn compute(
        &mut self,
        positions: &[T],
        velocities: Option<&[T]>,
        u: &mut [T],
    ) -> Result<(), Failure> {
        let n = positions.len() / 3;
        if n > N {
            return Err(Failure::new(HITL_ERR_LENGTH, c"n"));
        }
        let x = vectors(positions);
        let v = velocities.map(vectors);
        let x = x.get(..n).unwrap_or_default();
        let input = match &v {
            Some(v) => LawInput::with_velocities(x, v.get(..n).unwrap_or_default()),
            None => LawInput::positions(x),
        };
        let mut out = [Vector3::zeros(); N];
        let buf = out.get_mut(..n).unwrap_or_default();
        let r = match &self.law {
            Law::Gradient(l) => l.compute(&mut (), input, buf),
            Law::Modified(l) => l.compute(&mut self.state, input, buf),
        };
        r.map_err(|e| Failure::library(c"law", e))?;
        for (c, o) in u.chunks_exact_mut(3).zip(out.iter().take(n)) {
            if let [a, b, z] = c {
                (*a, *b, *z) = (o.x, o.y, o.z);
            }
        }
        Ok(())
    }

    /// Restarts law (9)'s filter memory.
    pub(crate) fn reset(&mut self) {
        self.state.reset();
    }
}

/// The first `N` vectors of a flat array (zeros past its end).
fn vectors<T: Real>(flat: &[T]) -> [Vector3<T>; N] {
    let mut v = [Vector3::zeros(); N];
    for (v, c) in v.iter_mut().zip(flat.chunks_exact(3)) {
        if let [a, b, z] = *c {
            *v = Vector3::new(a, b, z);
        }
    }
    v
}
