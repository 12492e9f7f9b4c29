//! What the tick counts and the reporter prints: timing (overruns, missed
//! periods, the longest tick) and the loop's own flags (faults, held and
//! jumped readings), as plain integers.

use crate::config::LoopOutput;

/// Counters since start-up.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    /// Ticks run.
    pub ticks: u32,
    /// Ticks that ended after the next period had begun (the timer's
    /// update flag set again before the tick returned).
    pub overruns: u32,
    /// Periods with no tick: the time from one tick's start to the next
    /// exceeded 1.5 periods, one count per period skipped.
    pub missed: u32,
    /// The longest tick (CPU cycles, from the DWT cycle counter).
    pub max_tick_cycles: u32,
    /// Ticks that gave the safe output (`HitlFlags::fault` set).
    pub faults: u32,
    /// Follower readings held (stale, non-finite or jumped), summed over
    /// followers.
    pub held: u32,
    /// Of those, the readings held for a jump.
    pub jumped: u32,
    /// Ticks with the impedance law limited or faulted.
    pub impedance: u32,
    /// Ticks without a new master sample (the master's age grew).
    pub master_late: u32,
    /// Samples the sensor task could not queue (the tick fell behind).
    pub sensor_dropped: u32,
    /// Commands the tick could not queue (the actuator fell behind).
    pub command_dropped: u32,
}

impl Stats {
    /// Counts the flags of one tick's output.
    pub fn record(&mut self, out: &LoopOutput) {
        let f = &out.flags;
        self.ticks = self.ticks.wrapping_add(1);
        self.faults += u32::from(f.fault.is_some());
        self.held += f.stale.count_ones();
        self.jumped += f.jumped.count_ones();
        self.impedance += u32::from(!f.impedance.is_nominal());
    }

    /// Counts the timing of one tick: `since_last` cycles from the previous
    /// tick's start to this one's, `took` cycles for this tick, `period`
    /// cycles per period; `overran` when the next period began before it
    /// ended.
    pub fn time(&mut self, since_last: u32, took: u32, period: u32, overran: bool) {
        self.overruns += u32::from(overran);
        if since_last > period + period / 2 {
            self.missed += since_last / period - 1;
        }
        self.max_tick_cycles = self.max_tick_cycles.max(took);
    }
}
