//! The library's graphs, formations and laws have their capacities in their
//! types (`Graph<N, E>`: at most `N` agents and `E` edges, in fixed
//! storage). Python sizes are known at run time, so the package keeps three
//! capacity tiers and puts each object in the smallest that holds it:
//!
//! | tier | agents `N` | edges `E` |
//! |---|---|---|
//! | small | 16 | 64 |
//! | medium | 128 | 512 |
//! | large | 16,384 | 65,536 |
//!
//! Law (9) stops at the medium tier: its stability certificate keeps
//! `E × E` matrices on the stack (tens of megabytes at `E = 512`,
//! gigabytes beyond).
//!
//! Every object of the tiers is boxed; the large tier's are megabytes, and
//! the library's constructors return them by value, so every construction
//! runs on a thread with a large stack ([`build`]).

use pyo3::prelude::*;

use crate::error::arg;

/// Capacities of the tiers, smallest first: `(N, E)` (the macros below
/// spell them out, in the same order).
pub(crate) const TIERS: [(usize, usize); 3] = [(16, 64), (128, 512), (16384, 65536)];

/// Which tier holds `n` agents and `m` edges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Tier {
    S,
    M,
    L,
}

impl Tier {
    /// The smallest tier holding `n` agents and `m` edges.
    pub(crate) fn of(n: usize, m: usize) -> PyResult<Self> {
        let [s, md, l] = TIERS;
        if n <= s.0 && m <= s.1 {
            Ok(Self::S)
        } else if n <= md.0 && m <= md.1 {
            Ok(Self::M)
        } else if n <= l.0 && m <= l.1 {
            Ok(Self::L)
        } else {
            Err(arg(
                "graph",
                format_args!(
                    "has {n} agents and {m} edges, the package holds at most {} and {}",
                    l.0, l.1
                ),
            ))
        }
    }
}

/// An enum with one boxed variant per tier of a type with capacities
/// `<N, E>` (given as an alias generic over them).
macro_rules! tiered {
    ($(#[$meta:meta])* $name:ident = $alias:ident) => {
        $(#[$meta])*
        pub(crate) enum $name {
            S(Box<$alias<16, 64>>),
            M(Box<$alias<128, 512>>),
            L(Box<$alias<16384, 65536>>),
        }
    };
}
pub(crate) use tiered;

/// `$body` with `$x` bound to the boxed value of whichever tier `$value`
/// is in (of enum `$name`), the same code for each.
macro_rules! each_tier {
    ($name:ident, $value:expr, $x:ident => $body:expr) => {
        match $value {
            $name::S($x) => $body,
            $name::M($x) => $body,
            $name::L($x) => $body,
        }
    };
}
pub(crate) use each_tier;

/// Builds a value of the tiered enum `$to` in tier `$tier` on a
/// [`build`] thread: `$body` (a `Result`) sees the tier's capacities as
/// the constants `$n` and `$e`. Gives `PyResult<Result<$to, _>>`.
macro_rules! in_tier {
    ($py:expr, $tier:expr, $to:ident, <$n:ident, $e:ident> => $body:expr) => {
        match $tier {
            $crate::tier::Tier::S => {
                const $n: usize = 16;
                const $e: usize = 64;
                $crate::tier::build($py, || $body.map(|v| $to::S(Box::new(v))))
            }
            $crate::tier::Tier::M => {
                const $n: usize = 128;
                const $e: usize = 512;
                $crate::tier::build($py, || $body.map(|v| $to::M(Box::new(v))))
            }
            $crate::tier::Tier::L => {
                const $n: usize = 16384;
                const $e: usize = 65536;
                $crate::tier::build($py, || $body.map(|v| $to::L(Box::new(v))))
            }
        }
    };
}
pub(crate) use in_tier;

/// Builds a value of the tiered enum `$to` from one of `$from` in the same
/// tier, on a [`build`] thread: `$body` (a `Result`) sees the boxed value
/// as `$x`. Gives `PyResult<Result<$to, _>>`.
macro_rules! map_tier {
    ($py:expr, $from:ident => $to:ident, $value:expr, $x:ident => $body:expr) => {
        match $value {
            $from::S($x) => $crate::tier::build($py, || $body.map(|v| $to::S(Box::new(v)))),
            $from::M($x) => $crate::tier::build($py, || $body.map(|v| $to::M(Box::new(v)))),
            $from::L($x) => $crate::tier::build($py, || $body.map(|v| $to::L(Box::new(v)))),
        }
    };
}
pub(crate) use map_tier;

/// Runs `f` on a thread with a stack for the large tier's by-value
/// constructors, with the GIL released.
pub(crate) fn build<R: Send>(py: Python<'_>, f: impl FnOnce() -> R + Send) -> PyResult<R> {
    const STACK: usize = 256 << 20;
    py.detach(|| {
        std::thread::scope(|s| {
            std::thread::Builder::new()
                .stack_size(STACK)
                .spawn_scoped(s, f)
                .map_err(|e| arg("stack", e))?
                .join()
                .map_err(|_| arg("construction", "panicked"))
        })
    })
}
