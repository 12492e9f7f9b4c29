//! The tick, stage by stage: read the master, read the followers, the
//! formation law and the followers' joint rates, the leader's law output
//! at the reference, the haptic force and torques, the reference's step,
//! the diagnostics. The first stage that faults stops the tick, and
//! [`Hitl::tick_into`] gives the safe output.

use nalgebra::{Matrix3, Vector3};

use crate::arm::{Arm3, ArmError};
use crate::formation::{Formation, FormationLaw, LawInput};
use crate::math::{FiniteCheck, Real, all_finite};

use super::diagnostics::formation_errors;
use super::readings::{Hand, Reading, follower_joint_rates, read_follower};
use super::state::{HitlState, Work};
use super::{Hitl, HitlFault, HitlFlags, HitlInput, HitlOutput};

impl<T, L, const N: usize, const E: usize> Hitl<T, L, N, E>
where
    T: Real,
    L: FormationLaw<T, 3> + AsRef<Formation<T, N, E>>,
{
    /// The stages of one tick, in order. Writes every field of `out` but
    /// the readings' flags, which [`Hitl::tick_into`] clears.
    pub(super) fn run_stages(
        &self,
        s: &mut HitlState<T, L::State, N>,
        input: &HitlInput<'_, T>,
        out: &mut HitlOutput<T, N, E>,
    ) -> Result<(), HitlFault> {
        let n = self.followers.len() + 1;
        if input.followers.len() + 1 != n {
            return Err(HitlFault::FollowerCount {
                expected: n - 1,
                got: input.followers.len(),
            });
        }
        let hand = s.read_master(&self.master, &self.params, input, &mut out.positions[0])?;
        s.work.vel[0] = hand.xd;
        self.read_followers(s, input, out, n)?;
        if !s.synced {
            self.resync(s, &hand);
        }
        self.follower_law(s, out, n)?;
        self.follower_rates(s, out)?;
        let u_0 = self.leader_law_at_reference(s, out, n)?;
        let e = self.haptic_feedback(s, &input.q_master, &hand, out)?;
        s.advance_reference(&hand, &u_0, &e, self.params.leak, self.params.period)?;
        out.reference = s.x_m;
        out.potential =
            formation_errors(self.law.as_ref(), &out.positions, &mut out.distance_errors);
        out.flags.fault = None;
        Ok(())
    }

    /// Reads every follower into its position, Jacobian and velocity
    /// estimate, and flags the readings; entries beyond the agents are zero.
    fn read_followers(
        &self,
        s: &mut HitlState<T, L::State, N>,
        input: &HitlInput<'_, T>,
        out: &mut HitlOutput<T, N, E>,
        n: usize,
    ) -> Result<(), HitlFault> {
        let Work { jac, vel, .. } = &mut s.work;
        // Slot 0 is the master's.
        let (x, j) = (out.positions.iter_mut().skip(1), jac.iter_mut().skip(1));
        let (v, m) = (vel.iter_mut().skip(1), s.followers.iter_mut().skip(1));
        let slots = x.zip(j).zip(v.zip(m));
        let agents = self.followers.iter().zip(input.followers).zip(slots);
        for (a, ((arm, r), ((x, j), (v, m)))) in (1..).zip(agents) {
            let reading = read_follower(arm, r, m, &self.params, a, (x, j))?;
            // `a < n ≤ 64`: the bit exists.
            let bit = 1u64 << a;
            if reading != Reading::Used {
                out.flags.stale |= bit;
            }
            if reading == Reading::Jumped {
                out.flags.jumped |= bit;
            }
            let mut replaced = false;
            *v = *j * follower_joint_rates(r, m, reading, &mut replaced);
            if replaced {
                out.flags.rates_replaced |= bit;
            }
        }
        // `n ≤ N` by construction: the tails exist (and are empty at `n = N`).
        let unused = out.positions.get_mut(n..).into_iter().flatten();
        for x in unused.chain(vel.get_mut(n..).into_iter().flatten()) {
            *x = Vector3::zeros();
        }
        Ok(())
    }

    /// Re-starts the coupling at the hand (`x_m = x_h`, fresh filters): on
    /// the first tick, and on the first good tick after a fault.
    fn resync(&self, s: &mut HitlState<T, L::State, N>, hand: &Hand<T>) {
        s.x_m = hand.x;
        s.xd_m = hand.xd;
        s.law_followers = self.law.new_state();
        s.law_reference = self.law.new_state();
        s.impedance.reset();
        s.frozen_for = 0;
        s.synced = true;
    }

    /// The formation law with the leader at the hand, `x_h`: every agent's
    /// task velocity `u_i` (m/s) into the work space.
    fn follower_law(
        &self,
        s: &mut HitlState<T, L::State, N>,
        out: &mut HitlOutput<T, N, E>,
        n: usize,
    ) -> Result<(), HitlFault> {
        let Work { vel, u, .. } = &mut s.work;
        // `n ≤ N` by construction; were it not, the law would refuse the
        // empty slices.
        let x = out.positions.get(..n).unwrap_or_default();
        let v = vel.get(..n).unwrap_or_default();
        let u = u.get_mut(..n).unwrap_or_default();
        let input = LawInput::with_velocities(x, v);
        let report = self
            .law
            .compute(&mut s.law_followers, input, u)
            .map_err(HitlFault::Law)?;
        out.flags.collapsed_edges = report.collapsed_edges;
        Ok(())
    }

    /// The followers' task velocities (speed-limited) and joint-rate
    /// commands; zero for the master's entry, for the followers that hold
    /// and beyond the agents.
    fn follower_rates(
        &self,
        s: &mut HitlState<T, L::State, N>,
        out: &mut HitlOutput<T, N, E>,
    ) -> Result<(), HitlFault> {
        let flags = &mut out.flags;
        (flags.speed_limited, flags.rate_limited, flags.damped) = (0, 0, 0);
        let Work { jac, u, .. } = &s.work;
        let slots = (u.iter().zip(jac.iter()))
            .zip(
                out.task_velocities
                    .iter_mut()
                    .zip(out.follower_rates.iter_mut()),
            )
            .zip(s.followers.iter_mut());
        for (a, (((u_a, j), (task, rate)), m)) in (0usize..).zip(slots) {
            // `a < n ≤ 64` for an agent: the bit exists.
            let arm = a.checked_sub(1).and_then(|k| self.followers.get(k));
            let (t, qd) = match arm {
                Some(arm) if flags.stale & (1 << a) == 0 => {
                    self.follower_rate(arm, u_a, j, 1 << a, flags)?
                }
                _ => (Vector3::zeros(), Vector3::zeros()),
            };
            (*task, *rate, m.last_cmd) = (t, qd, qd);
        }
        Ok(())
    }

    /// One follower's task velocity `u_i` after the speed limit, and its
    /// joint rates from the resolved rate at its Jacobian `j`.
    fn follower_rate(
        &self,
        arm: &Arm3<T>,
        u: &Vector3<T>,
        j: &Matrix3<T>,
        bit: u64,
        flags: &mut HitlFlags,
    ) -> Result<(Vector3<T>, Vector3<T>), HitlFault> {
        let mut u = *u;
        if let Some(limit) = &self.params.speed
            && limit.clamp(&mut u).is_some()
        {
            flags.speed_limited |= bit;
        }
        let (qd, report) = arm
            .resolved_rate_with_jacobian(j, &u, &self.params.rate)
            .map_err(|_: ArmError| HitlFault::Kinematics)?;
        if report.saturated {
            flags.rate_limited |= bit;
        }
        if report.damped {
            flags.damped |= bit;
        }
        Ok((u, qd))
    }

    /// The leader's law output `u_0(x_m)` (m/s) with the leader at the
    /// reference `x_m`, moving at `ẋ_m`, and the followers where they are:
    /// the leader's edges only.
    fn leader_law_at_reference(
        &self,
        s: &mut HitlState<T, L::State, N>,
        out: &HitlOutput<T, N, E>,
        n: usize,
    ) -> Result<Vector3<T>, HitlFault> {
        let Work { vel, u, pos_m, .. } = &mut s.work;
        *pos_m = out.positions;
        pos_m[0] = s.x_m;
        vel[0] = s.xd_m;
        // `n ≤ N` by construction, as in `follower_law`.
        let x = pos_m.get(..n).unwrap_or_default();
        let v = vel.get(..n).unwrap_or_default();
        let input = LawInput::with_velocities(x, v);
        self.law
            .compute_agent(&mut s.law_reference, input, 0, u)
            .map_err(HitlFault::Law)
    }

    /// The impedance law (13) of the error `e = x_m − x_h` (m): the force
    /// `F` (N) that pulls the hand towards `x_m`, and the master's torques
    /// `τ = J_mᵀ F + g(q_m)` (N·m) with the optional gravity compensation.
    /// Returns `e`.
    fn haptic_feedback(
        &self,
        s: &mut HitlState<T, L::State, N>,
        q_m: &Vector3<T>,
        hand: &Hand<T>,
        out: &mut HitlOutput<T, N, E>,
    ) -> Result<Vector3<T>, HitlFault> {
        let e = s.x_m - hand.x;
        let tau_g = match &self.gravity {
            Some(g) => Some(
                g.torques(&self.master, q_m)
                    .map_err(|_| HitlFault::Kinematics)?,
            ),
            None => None,
        };
        let imp = self
            .impedance
            .step(&mut s.impedance, &e, &s.work.jac[0], tau_g.as_ref());
        if let Some(f) = imp.status.fault {
            return Err(HitlFault::Impedance(f));
        }
        out.force = imp.force;
        out.torque = imp.torque;
        out.flags.impedance = imp.status;
        Ok(e)
    }

    /// The safe output of a faulted tick: nothing moves, nothing pushes;
    /// the coupling re-syncs once good readings return.
    #[cold]
    pub(super) fn safe_output(
        &self,
        s: &mut HitlState<T, L::State, N>,
        out: &mut HitlOutput<T, N, E>,
        fault: HitlFault,
    ) {
        let readings = out.flags;
        *out = HitlOutput::new();
        out.reference = s.x_m;
        out.flags = HitlFlags {
            fault: Some(fault),
            stale: readings.stale,
            jumped: readings.jumped,
            rates_replaced: readings.rates_replaced,
            ..HitlFlags::default()
        };
        s.synced = false;
        for m in &mut s.followers {
            m.last_cmd = Vector3::zeros();
        }
    }
}

impl<T: Real, S, const N: usize> HitlState<T, S, N> {
    /// One Euler step (period `T`, s) of the master reference,
    /// `ẋ_m = ẋ_h + u_0(x_m) + k_c (x_h − x_m)` with `e = x_m − x_h` (m)
    /// and the leak `k_c` (1/s). A reference beyond the type's range is a
    /// fault, like an overflowing rate; the state then keeps its last
    /// finite value.
    fn advance_reference(
        &mut self,
        hand: &Hand<T>,
        u_0: &Vector3<T>,
        e: &Vector3<T>,
        leak: T,
        period: T,
    ) -> Result<(), HitlFault> {
        let xd_m = hand.xd + u_0 - e * leak;
        let x_m = self.x_m + xd_m * period;
        let mut check = FiniteCheck::new();
        check.add_all(&xd_m);
        check.add_all(&x_m);
        if !(check.all_finite() || (all_finite(xd_m.as_slice()) && all_finite(x_m.as_slice()))) {
            return Err(HitlFault::ReferenceOverflow);
        }
        self.xd_m = xd_m;
        self.x_m = x_m;
        Ok(())
    }
}
