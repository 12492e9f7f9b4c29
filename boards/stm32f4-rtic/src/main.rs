//! The paper's human-in-the-loop formation on an STM32F411 under RTIC 2.
//!
//! | task | runs on | priority | does |
//! |---|---|---|---|
//! | `tick` | TIM2 update, 1 kHz | 3 | newest readings in, `Hitl::tick_into`, command out |
//! | `sensors` | TIM3 update, 1 kHz | 2 | reads the (simulated) encoders into the reading queues |
//! | `actuator` | spawned by `tick` | 2 | applies the command to the (simulated) drives |
//! | `report` | SysTick monotonic, 1 Hz | 1 | prints the counters over defmt-rtt |
//!
//! The tick preempts everything else and owns the loop, its state and its
//! output as task-local statics: nothing else can touch them, so nothing
//! locks them. Readings and commands pass through `heapless::spsc` queues
//! (lock-free, one producer and one consumer each); the counters are the
//! one resource shared with lower priorities, locked by the reporter for
//! the copy of a few words.

#![no_std]
#![no_main]

mod config;
mod plant;
mod stats;

use defmt_rtt as _;
use panic_probe as _;

rtic_monotonics::systick_monotonic!(Mono, 1_000);

/// Core clock (Hz): the Black Pill's 25 MHz crystal through the PLL.
const SYSCLK_HZ: u32 = 100_000_000;
/// Cycles per tick period.
const PERIOD_CYCLES: u32 = SYSCLK_HZ / 1_000;
/// Queue slots: `heapless::spsc::Queue<_, N>` holds `N − 1` items.
const SLOTS: usize = 4;

#[rtic::app(device = stm32f4xx_hal::pac, peripherals = true, dispatchers = [USART6, SPI5])]
mod app {
    use cortex_m::peripheral::DWT;
    use heapless::spsc::{Consumer, Producer, Queue};
    use hitl_formation::prelude::*;
    use rtic_monotonics::systick::prelude::*;
    use stm32f4xx_hal::pac::{TIM2, TIM3};
    use stm32f4xx_hal::prelude::*;
    use stm32f4xx_hal::timer::{CounterHz, Event, Flag};

    use super::{Mono, PERIOD_CYCLES, SLOTS, SYSCLK_HZ};
    use crate::config::{self, Loop, LoopOutput, LoopState};
    use crate::plant::{Command, FollowerSample, MasterSample, Plant};
    use crate::stats::Stats;

    #[shared]
    struct Shared {
        stats: Stats,
        plant: Plant,
    }

    #[local]
    struct Local {
        tick_timer: CounterHz<TIM2>,
        hitl: Loop,
        state: LoopState,
        out: LoopOutput,
        master_rx: Consumer<'static, MasterSample>,
        follower_rx: Consumer<'static, FollowerSample>,
        command_tx: Producer<'static, Command>,
        sensor_timer: CounterHz<TIM3>,
        master_tx: Producer<'static, MasterSample>,
        follower_tx: Producer<'static, FollowerSample>,
        command_rx: Consumer<'static, Command>,
    }

    #[init(local = [
        masters: Queue<MasterSample, SLOTS> = Queue::new(),
        followers: Queue<FollowerSample, SLOTS> = Queue::new(),
        commands: Queue<Command, SLOTS> = Queue::new(),
    ])]
    fn init(cx: init::Context) -> (Shared, Local) {
        let mut core = cx.core;
        let dp = cx.device;
        let clocks = dp
            .RCC
            .constrain()
            .cfgr
            .use_hse(25.MHz())
            .sysclk(SYSCLK_HZ.Hz())
            .freeze();
        core.DCB.enable_trace();
        core.DWT.enable_cycle_counter();
        Mono::start(core.SYST, SYSCLK_HZ);

        // Built and certified once, before any interrupt runs; a refused
        // configuration never starts the loop.
        let hitl = match config::paper_loop() {
            Ok(h) => h,
            Err(e) => {
                defmt::error!("the loop was refused: {}", defmt::Display2Format(&e));
                loop {
                    cortex_m::asm::wfi();
                }
            }
        };
        let state = hitl.new_state();

        let (master_tx, master_rx) = cx.local.masters.split();
        let (follower_tx, follower_rx) = cx.local.followers.split();
        let (command_tx, command_rx) = cx.local.commands.split();

        let mut sensor_timer = dp.TIM3.counter_hz(&clocks);
        let mut tick_timer = dp.TIM2.counter_hz(&clocks);
        for started in [sensor_timer.start(1.kHz()), tick_timer.start(1.kHz())] {
            if started.is_err() {
                defmt::error!("a 1 kHz timer could not be set up");
            }
        }
        sensor_timer.listen(Event::Update);
        tick_timer.listen(Event::Update);
        report::spawn().ok();
        defmt::info!("HITL loop at 1 kHz, {} cycles per period", PERIOD_CYCLES);

        let shared = Shared {
            stats: Stats::default(),
            plant: Plant::new(),
        };
        let local = Local {
            tick_timer,
            hitl,
            state,
            out: LoopOutput::new(),
            master_rx,
            follower_rx,
            command_tx,
            sensor_timer,
            master_tx,
            follower_tx,
            command_rx,
        };
        (shared, local)
    }

    /// The control period: the newest readings (with their age in ticks
    /// when none came), one tick of the loop, the command to the actuator.
    #[task(
        binds = TIM2,
        priority = 3,
        shared = [stats],
        local = [
            tick_timer, hitl, state, out, master_rx, follower_rx, command_tx,
            master: Option<MasterSample> = None, master_age: u32 = 0,
            follower: Option<FollowerSample> = None, follower_age: u32 = 0,
            last_start: Option<u32> = None,
        ]
    )]
    fn tick(mut cx: tick::Context) {
        let start = DWT::cycle_count();
        let l = cx.local;
        l.tick_timer.clear_flags(Flag::Update);

        let fresh_master = newest(l.master_rx, l.master, l.master_age);
        newest(l.follower_rx, l.follower, l.follower_age);
        // Nothing to run on before the first samples of both.
        let (Some(m), Some(f)) = (*l.master, *l.follower) else {
            return;
        };
        let reading = |q| FollowerReading {
            q,
            qd: None,
            age: *l.follower_age,
        };
        let followers = [reading(f.q[0]), reading(f.q[1])];
        let input = HitlInput {
            q_master: m.q,
            qd_master: m.qd,
            master_age: *l.master_age,
            followers: &followers,
        };
        l.hitl.tick_into(l.state, &input, l.out);
        let command = Command {
            follower_rates: [l.out.follower_rates[1], l.out.follower_rates[2]],
            torque: l.out.torque,
        };
        let queued = l.command_tx.enqueue(command).is_ok();
        actuator::spawn().ok();

        let end = DWT::cycle_count();
        let overran = l.tick_timer.flags().contains(Flag::Update);
        // The first tick has no previous start: one period, by definition.
        let since_last = l
            .last_start
            .map_or(PERIOD_CYCLES, |t| start.wrapping_sub(t));
        *l.last_start = Some(start);
        let out = &*l.out;
        cx.shared.stats.lock(|s| {
            s.record(out);
            s.time(since_last, end.wrapping_sub(start), PERIOD_CYCLES, overran);
            s.master_late += u32::from(!fresh_master);
            s.command_dropped += u32::from(!queued);
        });
    }

    /// The newest item of `rx` into `last` (age 0); with none, `last` is
    /// kept and its `age` grows. `true` when an item came.
    fn newest<T: Copy>(rx: &mut Consumer<'static, T>, last: &mut Option<T>, age: &mut u32) -> bool {
        let mut fresh = false;
        while let Some(x) = rx.dequeue() {
            *last = Some(x);
            fresh = true;
        }
        *age = if fresh { 0 } else { age.saturating_add(1) };
        fresh
    }

    /// The encoders, sampled at 1 kHz on their own timer (as a bus driver
    /// would deliver them), below the tick's priority.
    #[task(binds = TIM3, priority = 2, shared = [plant, stats], local = [sensor_timer, master_tx, follower_tx])]
    fn sensors(mut cx: sensors::Context) {
        cx.local.sensor_timer.clear_flags(Flag::Update);
        let (m, f) = cx.shared.plant.lock(|p| p.sample());
        let dropped = u32::from(cx.local.master_tx.enqueue(m).is_err())
            + u32::from(cx.local.follower_tx.enqueue(f).is_err());
        if dropped > 0 {
            cx.shared.stats.lock(|s| s.sensor_dropped += dropped);
        }
    }

    /// The drives: every queued command, in order.
    #[task(priority = 2, shared = [plant], local = [command_rx])]
    async fn actuator(mut cx: actuator::Context) {
        while let Some(c) = cx.local.command_rx.dequeue() {
            cx.shared.plant.lock(|p| p.apply(&c));
        }
    }

    /// Once a second, the counters since start-up.
    #[task(priority = 1, shared = [stats])]
    async fn report(mut cx: report::Context) {
        loop {
            Mono::delay(1.secs()).await;
            let s = cx.shared.stats.lock(|s| *s);
            defmt::info!(
                "ticks={} overruns={} missed={} max_tick_us={} faults={} held={} jumped={} impedance={}",
                s.ticks,
                s.overruns,
                s.missed,
                s.max_tick_cycles / (SYSCLK_HZ / 1_000_000),
                s.faults,
                s.held,
                s.jumped,
                s.impedance
            );
            defmt::info!(
                "master_late={} sensor_dropped={} command_dropped={}",
                s.master_late,
                s.sensor_dropped,
                s.command_dropped
            );
        }
    }

    /// Sleeps between interrupts (background work would go here, below
    /// every task).
    #[idle]
    fn idle(_: idle::Context) -> ! {
        loop {
            cortex_m::asm::wfi();
        }
    }
}
