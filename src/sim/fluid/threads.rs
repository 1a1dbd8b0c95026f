//! How the passes spread over threads. Every pass is a chunk kernel over contiguous slots, run
//! in slot order on one thread or on rayon's pool; results come back in chunk order, so a
//! threaded run is bit-identical to a single-threaded one.

use rayon::prelude::*;

/// Particles per parallel work item: large enough to amortise scheduling, small enough to balance.
pub const CHUNK: usize = 256;

/// Threads a pass runs on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Threads {
    /// One thread, in slot order (the default in the browser).
    #[cfg_attr(target_arch = "wasm32", default)]
    Single,
    /// rayon's global pool.
    #[cfg_attr(not(target_arch = "wasm32"), default)]
    Rayon,
}

impl Threads {
    /// Rayon when `parallel`, else one thread. In the browser always one thread: a page's
    /// WebAssembly has no threads to give rayon.
    pub fn parallel(parallel: bool) -> Self {
        if parallel && cfg!(not(target_arch = "wasm32")) { Self::Rayon } else { Self::Single }
    }

    /// Runs `f`, whose passes use these threads, on one of the pool's threads: a pass started from
    /// outside the pool hands its work over and sleeps until it is done, and a dozen of those a
    /// substep cost more than the passes' own scheduling.
    pub fn run<R: Send>(self, f: impl FnOnce() -> R + Send) -> R {
        match self {
            Threads::Single => f(),
            Threads::Rayon => rayon::scope(|_| f()),
        }
    }
}

/// Runs `f` compiled with AVX's three-operand encodings where the CPU has them, else as built.
/// They are the same IEEE operations, so the results are the same bits on either path; what goes
/// is the register copies SSE's two-operand forms need, a tenth of the passes' instructions.
/// Checked at run time rather than built for, so the binary still runs on a CPU without AVX.
/// Only code inlined into `f` is built for AVX: closures passed in are `#[inline(always)]`
/// ([`vex!`] writes one).
#[inline(always)]
pub fn run_vex<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, checked just above.
        return unsafe { with_avx(f) };
    }
    f()
}

/// `f()` with AVX enabled, so what inlines into it is built for AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn with_avx<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// Evaluates an expression through [`run_vex`], in an `#[inline(always)]` closure so the
/// expression is built into the AVX path rather than called from it.
macro_rules! vex {
    ($body:expr) => {
        $crate::sim::fluid::threads::run_vex(
            #[inline(always)]
            || $body,
        )
    };
}
pub(crate) use vex;

/// Runs `f(first_slot, chunk)` over chunks of `a` and returns the results in chunk order, so
/// anything summed from them is summed in the same order on any number of threads.
pub fn map_chunks<A: Send, R: Send>(threads: Threads, a: &mut [A], f: impl Fn(usize, &mut [A]) -> R + Sync) -> Vec<R> {
    match threads {
        Threads::Single => a.chunks_mut(CHUNK).enumerate().map(|(c, a)| vex!(f(c * CHUNK, a))).collect(),
        Threads::Rayon => a.par_chunks_mut(CHUNK).enumerate().map(|(c, a)| vex!(f(c * CHUNK, a))).collect(),
    }
}

/// Runs `f(first_slot, a_chunk, b_chunk)` over matching chunks of two equal-length slices and
/// returns the results in chunk order.
pub fn map_chunks2<A: Send, B: Send, R: Send>(
    threads: Threads,
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut [A], &mut [B]) -> R + Sync,
) -> Vec<R> {
    debug_assert_eq!(a.len(), b.len());
    match threads {
        Threads::Single => a
            .chunks_mut(CHUNK)
            .zip(b.chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (a, b))| vex!(f(c * CHUNK, a, b)))
            .collect(),
        Threads::Rayon => a
            .par_chunks_mut(CHUNK)
            .zip(b.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (a, b))| vex!(f(c * CHUNK, a, b)))
            .collect(),
    }
}

/// [`map_chunks2`] for passes that return nothing.
pub fn for_chunks2<A: Send, B: Send>(
    threads: Threads,
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync,
) {
    map_chunks2(threads, a, b, f);
}
