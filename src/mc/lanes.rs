//! Lanes (an experiment, feature `lanes`): several Monte Carlo runs flown interleaved on one
//! worker thread, so that one run's latency-bound right-hand-side chain (radius → altitude →
//! atmosphere layer, `ln_1p`, `exp` → density → drag → acceleration) can overlap another's in
//! the core's instruction window.
//!
//! Each lane is a stackful coroutine ([`corosensei`]) that runs the unchanged one-run path
//! ([`run_one_with`]); it hands the thread to the next lane once per right-hand-side
//! evaluation, at [`switch`] (called from [`crate::sim::dynamics::Models::loads`]). A lane
//! whose run is done takes the next run index of its chunk. Nothing is shared between the
//! lanes' flights, so every record is bit-identical to the one-at-a-time path by
//! construction (and `tests/lanes.rs` checks it); the records come back in run-index order.
//! That holds while the one-run path keeps no per-thread state across a right-hand-side
//! evaluation: a thread-local workspace reused from run to run would be shared by the lanes
//! of a thread, and would need one per lane.
//!
//! What it reached is in README "Lanes (experiment)".

use crate::error::{Error, Result};
use crate::mc::batch::{run_one_with, Batch, RunOptions, RunRecord};
use crate::mission::Mission;
use corosensei::stack::DefaultStack;
use corosensei::{Coroutine, CoroutineResult, Yielder};
use rayon::prelude::*;
use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicBool, Ordering};

/// What [`run_chunk_laned_with`] flew.
#[derive(Debug, Clone)]
pub struct Laned {
    /// The records in the order of the indices (`None`: not flown, the batch was cancelled).
    pub records: Vec<Option<RunRecord>>,
    /// Lane switches: how many times a lane handed the thread on (once per right-hand-side
    /// evaluation, [`switch`]).
    pub switches: u64,
}

/// The largest number of lanes per thread: `--lanes` 1 to this.
pub const MAX_LANES: usize = 64;

/// Stack of one lane, bytes: what a rayon worker thread (Rust's default thread stack) gives a
/// run on the one-at-a-time path, so a lane can go as deep. Mapped lazily: a lane touches a few
/// pages of it.
const LANE_STACK_BYTES: usize = 2 * 1024 * 1024;

/// How many runs one task of [`run_stream_laned`] flies on its lanes, per lane: enough that the
/// lanes stay full most of the task (they run out together only at its end), few enough that a
/// chunk of [`crate::mc::batch::STREAM_CHUNK`] runs still splits into tasks for every thread.
const RUNS_PER_LANE_PER_TASK: usize = 16;

type LaneYielder = Yielder<(), ()>;

thread_local! {
    /// The yielder of the lane running on this thread, null outside lanes.
    static CURRENT: Cell<*const LaneYielder> = const { Cell::new(std::ptr::null()) };
}

/// The lane switch point: inside a lane, hands the thread to the next lane and returns when
/// this lane's turn comes again; outside lanes, does nothing. Called once per right-hand-side
/// evaluation. The check is inline; the switch itself is out of line, so that outside lanes the
/// caller pays one thread-local load and a branch.
#[inline]
pub fn switch() {
    let y = CURRENT.with(Cell::get);
    if !y.is_null() {
        suspend(y);
    }
}

/// Suspends the lane whose yielder is `y` (non-null, the current lane's).
#[cold]
#[inline(never)]
fn suspend(y: *const LaneYielder) {
    // SAFETY: `CURRENT` is non-null only while a lane of `run_chunk_laned_with` runs on this
    // thread, and then it is that lane's own yielder (set by the lane when it starts and again
    // each time it resumes, cleared by the scheduler whenever a lane suspends or ends), which
    // lives on the lane's stack for as long as the lane runs.
    unsafe { (*y).suspend(()) };
    CURRENT.with(|c| c.set(y));
}

/// Flies runs `indices` of `m` (the seed and guidance of `b`, `o` as [`run_one_with`] takes
/// them; `b.runs` and `b.threads` are not used) on this thread, `k` at a time interleaved
/// (lanes switched once per right-hand-side evaluation); returns their records in the order of
/// `indices`, each equal to `run_one_with(m, b.seed, i, b.guided, o)`, and the number of lane
/// switches. `k = 1` is the one-at-a-time path with the switch overhead. `cancel` stops every
/// lane before its next run (the records of the runs not flown are then missing: `None`);
/// `progress` is called once per finished run.
///
/// An error only if `k` is out of 1..=[`MAX_LANES`] or a lane's stack cannot be mapped.
pub fn run_chunk_laned_with(
    m: &Mission,
    b: &Batch,
    o: &RunOptions,
    indices: &[u64],
    k: usize,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Laned> {
    check_lanes(k)?;
    let (seed, guided) = (b.seed, b.guided);
    let next = Cell::new(0usize);
    let mut switches = 0u64;
    let out: RefCell<Vec<Option<RunRecord>>> = RefCell::new(vec![None; indices.len()]);
    let lane = |y: &LaneYielder, ()| {
        CURRENT.with(|c| c.set(y));
        loop {
            let j = next.get();
            if j >= indices.len() || cancel.load(Ordering::Relaxed) {
                return;
            }
            next.set(j + 1);
            let r = run_one_with(m, seed, indices[j], guided, o);
            progress();
            out.borrow_mut()[j] = Some(r);
        }
    };
    {
        // Clears `CURRENT` however the block ends (a lane's panic included).
        struct Outside;
        impl Drop for Outside {
            fn drop(&mut self) {
                CURRENT.with(|c| c.set(std::ptr::null()));
            }
        }
        let _outside = Outside;
        let mut lanes = Vec::with_capacity(k.min(indices.len()));
        for _ in 0..k.min(indices.len()) {
            let stack = DefaultStack::new(LANE_STACK_BYTES).map_err(|e| Error::Io {
                path: "a lane's stack (mmap)".into(),
                source: e,
            })?;
            // SAFETY: every lane borrows `next`, `out`, `indices`, `m`, `o`, `progress` and
            // `cancel`, all of which outlive `lanes`: the coroutines are never forgotten, and
            // they are dropped (run to completion, or unwound on a panic) at the end of this
            // block, before any of what they borrow.
            lanes.push(unsafe { Coroutine::with_stack_unchecked(stack, &lane) });
        }
        // Round robin over the live lanes, a lane leaving when its chunk has no run left.
        while !lanes.is_empty() {
            let mut l = 0;
            while l < lanes.len() {
                let done = matches!(lanes[l].resume(()), CoroutineResult::Return(()));
                CURRENT.with(|c| c.set(std::ptr::null()));
                if done {
                    lanes.swap_remove(l);
                } else {
                    switches += 1;
                    l += 1;
                }
            }
        }
    }
    Ok(Laned {
        records: out.into_inner(),
        switches,
    })
}

/// [`run_chunk_laned_with`] without progress or cancellation: every run of `indices`, its
/// records in that order.
pub fn run_chunk_laned(
    m: &Mission,
    seed: u64,
    indices: &[u64],
    guided: bool,
    o: &RunOptions,
    k: usize,
) -> Result<Vec<RunRecord>> {
    let never = AtomicBool::new(false);
    let b = Batch {
        runs: indices.len() as u64,
        seed,
        threads: 1,
        guided,
    };
    Ok(run_chunk_laned_with(m, &b, o, indices, k, &|| {}, &never)?
        .records
        .into_iter()
        .flatten()
        .collect())
}

/// `k` lanes per thread is 1 to [`MAX_LANES`].
pub fn check_lanes(k: usize) -> Result<()> {
    if (1..=MAX_LANES).contains(&k) {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "--lanes {k}: the lanes per thread are 1 to {MAX_LANES}"
        )))
    }
}

/// [`crate::mc::batch::run_stream_with`] with each worker flying `k` runs at a time
/// ([`run_chunk_laned_with`]): the same records, handed to `sink` in run-index order, a
/// [`crate::mc::batch::STREAM_CHUNK`] at a time, the sink of one chunk running while the next
/// flies; `cancel` and `progress` as there.
#[allow(clippy::too_many_arguments)] // run_stream_with's seven and the lanes
pub fn run_stream_laned(
    m: &Mission,
    b: &Batch,
    o: &RunOptions,
    runs: std::ops::Range<u64>,
    k: usize,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
    sink: &mut (dyn FnMut(RunRecord) -> Result<()> + Send),
) -> Result<()> {
    check_lanes(k)?;
    let o = &o.guided_for(m, b.guided);
    let per_task = (k * RUNS_PER_LANE_PER_TASK) as u64;
    let fly = |chunk: std::ops::Range<u64>| -> Result<Vec<Option<RunRecord>>> {
        let tasks: Vec<Vec<u64>> = (chunk.start..chunk.end)
            .step_by(per_task as usize)
            .map(|s| (s..(s + per_task).min(chunk.end)).collect())
            .collect();
        let flown: Vec<Result<Vec<Option<RunRecord>>>> = tasks
            .par_iter()
            .map(|ix| run_chunk_laned_with(m, b, o, ix, k, progress, cancel).map(|l| l.records))
            .collect();
        let mut all = Vec::with_capacity((chunk.end - chunk.start) as usize);
        for f in flown {
            all.extend(f?);
        }
        Ok(all)
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(b.threads)
        .build()
        .map_err(|e| Error::Invalid(format!("--threads {}: {e}", b.threads)))?;
    pool.install(|| crate::mc::batch::stream_chunks(runs, cancel, sink, fly))
}
