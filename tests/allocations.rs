//! Heap allocations of a Monte Carlo run on a batch worker's path (issue 13: none per run
//! beyond its output record), and that reusing a worker's scratch leaks nothing from one run
//! into the next.
//!
//! The allocator below counts, per thread, every allocation made on that thread, so the tests
//! of this binary running side by side do not see each other's.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use vsb::mc::batch::{
    run_batch_with, run_one_with, Batch, RunOptions, RunRecord, RunScratch, DEFAULT_SEED,
};
use vsb::Mission;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note_allocation() {
    // `try_with`: a thread being torn down has no counter left (and is not measured).
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note_allocation();
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: `p` came from `alloc` or `realloc` above with layout `l`.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        note_allocation();
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread by `f`.
fn allocations<T>(f: impl FnOnce() -> T) -> (T, u64) {
    let a0 = ALLOCATIONS.with(Cell::get);
    let r = f();
    (r, ALLOCATIONS.with(Cell::get) - a0)
}

fn load(name: &str) -> Mission {
    Mission::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions")
            .join(name),
    )
    .expect("mission")
}

/// Runs `runs` of `m` flown one after the other on one reused scratch (as one batch worker
/// flies them) after `warm` warm-up runs: the allocations they made, and how many failed.
fn steady_state(m: &Mission, guided: bool, warm: u64, runs: u64) -> (u64, usize) {
    let o = RunOptions::default().guided_for(m, guided);
    let mut scratch = RunScratch::new(m);
    for i in 0..warm {
        std::hint::black_box(scratch.run(m, DEFAULT_SEED, i, guided, &o));
    }
    let (failed, n) = allocations(|| {
        (warm..warm + runs)
            .filter(|&i| {
                let r = scratch.run(m, DEFAULT_SEED, i, guided, &o);
                std::hint::black_box(r).result.is_err()
            })
            .count()
    });
    (n, failed)
}

/// A plain run of the VSB-30-3 on a worker's reused scratch allocates exactly what its record
/// needs: one allocation, the `Vec<f64>` of its dispersed inputs (its outputs are inline in
/// the record). Everything else — the dispersed mission, the simulation's models and
/// timeline, the flight's state and lists — is rewritten in place. Bound: 1 per run, exact
/// (no tolerance: an allocation is counted or not), and asserted as an equality so that a
/// counter that missed allocations would fail too.
#[test]
fn plain_run_allocates_only_its_record() {
    let m = load("vsb30-3.toml");
    assert!(!m.dispersions().is_empty());
    let runs = 50;
    let (n, failed) = steady_state(&m, false, 10, runs);
    assert_eq!(failed, 0, "every run of this stretch flies");
    // Exactly: fewer would mean the counter missed the records' own allocations.
    assert_eq!(
        n,
        runs,
        "{n} allocations in {runs} plain runs, not one per record ({:.2} per run)",
        n as f64 / runs as f64
    );
}

/// A guided run adds the guidance's warm-started solve (two or three trial flights on the
/// scratch's guidance model): still only its record's inputs for these runs (none of them
/// falls back to the full search, which builds its own missions).
#[test]
fn guided_run_allocates_only_its_record() {
    let m = load("vsb30-3.toml");
    let runs = 12;
    let (n, failed) = steady_state(&m, true, 4, runs);
    assert_eq!(failed, 0);
    assert_eq!(
        n,
        runs,
        "{n} allocations in {runs} guided runs, not one per record ({:.2} per run)",
        n as f64 / runs as f64
    );
}

/// The elevation dispersion of the missions below, and one wide enough that about a quarter of
/// the runs leave the elevation's valid range (0°, 90°] (73° ± 30° 1σ: P(> 90°) ≈ 0.28) and
/// fail out of range between good ones.
const ELEVATION: (&str, &str) = (
    "elevation_deg = { dist = \"normal\", sigma = 0.2 }",
    "elevation_deg = { dist = \"normal\", sigma = 30.0 }",
);
/// The same through the wind speed scale (1 ± 1.5 1σ: P(≤ 0) ≈ 0.25).
const WIND_SCALE: (&str, &str) = (
    "wind_speed_scale = { dist = \"normal\", sigma = 0.3 }",
    "wind_speed_scale = { dist = \"normal\", sigma = 1.5 }",
);

/// Mission `name` with the dispersion `wide.0` widened to `wide.1`.
fn with_failures(name: &str, wide: (&str, &str)) -> Mission {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("missions")
        .join(name);
    let text = std::fs::read_to_string(&path).expect("mission text");
    assert!(text.contains(wide.0), "{name} declares {}", wide.0);
    Mission::parse(&text.replace(wide.0, wide.1), Some(&path)).expect("mission")
}

/// The records of a batch on one thread (one scratch reused for every run, in index order)
/// and on two, against `run_one_with` (a fresh scratch per run), compared in full (`{:?}`, so
/// a NaN or an infinite apogee compares as itself).
fn batch_matches_run_one(m: &Mission, o: &RunOptions, guided: bool, runs: u64) -> Vec<RunRecord> {
    let o = o.guided_for(m, guided);
    let alone: Vec<RunRecord> = (0..runs)
        .map(|i| run_one_with(m, DEFAULT_SEED, i, guided, &o))
        .collect();
    for threads in [1, 2] {
        let b = Batch {
            runs,
            seed: DEFAULT_SEED,
            threads,
            guided,
        };
        let batch = run_batch_with(m, &b, &o, &|| {}, &AtomicBool::new(false)).expect("batch");
        assert_eq!(batch.len(), alone.len());
        for (a, b) in alone.iter().zip(&batch) {
            assert_eq!(
                format!("{a:?}"),
                format!("{b:?}"),
                "{}: run {} differs in a batch on {threads} thread(s)",
                m.name(),
                a.index
            );
        }
    }
    alone
}

/// Missions whose runs differ a lot from one to the next: an attitude table with a dispersed
/// pitch bias and a rail (VSB-30-3 pitch), thrust tables rebuilt per run and a pitch kick with
/// spent stages flown to impact (TEXUS 42), a dispersed wind table (VSB-30 wind) — each with
/// runs failing out of range between good ones.
#[test]
fn reused_scratch_gives_each_run_its_own_record() {
    for (name, wide, impacts) in [
        ("vsb30-3-pitch.toml", ELEVATION, false),
        ("flights/v02-texus42.toml", ELEVATION, true),
        ("vsb30-wind.toml", WIND_SCALE, true),
    ] {
        let m = with_failures(name, wide);
        let o = RunOptions::for_mission(&m, impacts).expect("options");
        let records = batch_matches_run_one(&m, &o, false, 24);
        let failed = |r: &RunRecord| {
            r.result
                .as_ref()
                .is_err_and(|e| e.message.contains("after dispersion"))
        };
        // The check is only worth something if failures sit between successes.
        let between = records
            .windows(3)
            .any(|w| w[0].result.is_ok() && failed(&w[1]) && w[2].result.is_ok());
        assert!(between, "{name}: no out-of-range run between two good ones");
        if impacts {
            assert!(
                records
                    .iter()
                    .filter_map(|r| r.result.as_ref().ok())
                    .any(|r| r.impacts.0.iter().skip(1).any(Option::is_some)),
                "{name}: spent stages were flown"
            );
        }
    }
}

/// The same for guided runs: the guidance model and its trial flights are reused too.
#[test]
fn reused_guidance_model_gives_each_run_its_own_record() {
    let m = with_failures("vsb30-3.toml", ELEVATION);
    let records = batch_matches_run_one(&m, &RunOptions::default(), true, 8);
    assert!(records.iter().any(|r| r.result.is_err()));
    assert!(records
        .iter()
        .filter_map(|r| r.result.as_ref().ok())
        .all(|r| r.solved_ignition_delay_s.is_some()));
}
