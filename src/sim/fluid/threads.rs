//! How the passes spread over threads. Every pass is a kernel over tasks (a chunk of contiguous
//! slots, or a chunk's pair block), run in task order on one thread or on rayon's pool; results
//! come back in task order, so a threaded run is bit-identical to a single-threaded one.

use super::simd::Lanes;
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

/// How a pass runs: on which threads, with which vector instructions. Neither changes a bit of
/// the results.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Exec {
    /// One thread or rayon's pool.
    pub threads: Threads,
    /// The vector instructions.
    pub lanes: Lanes,
}

/// Runs `f(index, task)` over `tasks` and returns the results in task order, so anything summed
/// from them is summed in the same order on any number of threads. Each task runs built with the
/// lanes' encodings ([`Lanes::run`]): `f` should be `#[inline(always)]` to be built into them.
pub fn map_tasks<T: Send, R: Send>(
    exec: Exec,
    tasks: impl IntoIterator<Item = T>,
    f: impl Fn(usize, T) -> R + Sync,
) -> Vec<R> {
    let lanes = exec.lanes;
    let run = |(k, t): (usize, T)| {
        lanes.run(
            #[inline(always)]
            || f(k, t),
        )
    };
    match exec.threads {
        Threads::Single => tasks.into_iter().enumerate().map(run).collect(),
        Threads::Rayon => tasks.into_iter().collect::<Vec<T>>().into_par_iter().enumerate().map(run).collect(),
    }
}

/// Runs `f(first_slot, chunk)` over [`CHUNK`]-slot chunks of `a`; results in chunk order.
pub fn map_chunks<A: Send, R: Send>(exec: Exec, a: &mut [A], f: impl Fn(usize, &mut [A]) -> R + Sync) -> Vec<R> {
    map_tasks(
        exec,
        a.chunks_mut(CHUNK),
        #[inline(always)]
        |c, a| f(c * CHUNK, a),
    )
}

/// Runs `f(first_slot, a_chunk, b_chunk)` over matching chunks of two equal-length slices;
/// results in chunk order.
pub fn map_chunks2<A: Send, B: Send, R: Send>(
    exec: Exec,
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut [A], &mut [B]) -> R + Sync,
) -> Vec<R> {
    debug_assert_eq!(a.len(), b.len());
    map_tasks(
        exec,
        a.chunks_mut(CHUNK).zip(b.chunks_mut(CHUNK)),
        #[inline(always)]
        |c, (a, b)| f(c * CHUNK, a, b),
    )
}

/// [`map_chunks2`] for passes that return nothing.
pub fn for_chunks2<A: Send, B: Send>(
    exec: Exec,
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(usize, &mut [A], &mut [B]) + Sync,
) {
    map_chunks2(exec, a, b, f);
}
