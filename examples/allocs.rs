//! Heap allocations per Monte Carlo run, counted by a counting global allocator, on the path a
//! batch worker flies: one `vsb::mc::batch::RunScratch` reused for runs `W..W+N` of the
//! dispersed VSB-30-3 after `W` warm-up runs (steady state), plain and guided; and, for
//! reference, `run_one` (a fresh scratch per run: what a replayed `--run I` does). Usage:
//! `cargo run --release --example allocs [N [W]]` (defaults 200 and 20).
//!
//! A run's record holds its dispersed inputs (`RunRecord::inputs`, one `Vec<f64>`): that is
//! the one allocation a plain run needs.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use vsb::mc::batch::{run_one_with, RunOptions, RunScratch, DEFAULT_SEED};
use vsb::Mission;
struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);
static BYTES: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(l.size() as u64, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: `p` came from `alloc` above with layout `l`.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(new as u64, Ordering::Relaxed);
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<T>(f: impl FnOnce() -> T) -> (T, u64, u64) {
    let (a0, b0) = (
        ALLOCS.load(Ordering::Relaxed),
        BYTES.load(Ordering::Relaxed),
    );
    let r = f();
    let (a1, b1) = (
        ALLOCS.load(Ordering::Relaxed),
        BYTES.load(Ordering::Relaxed),
    );
    (r, a1 - a0, b1 - b0)
}

fn main() {
    let mut args = std::env::args()
        .skip(1)
        .map(|s| s.parse::<u64>().expect("a count"));
    let n = args.next().unwrap_or(200);
    let warm = args.next().unwrap_or(20);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/vsb30-3.toml");
    let mission = Mission::load(&path).expect("mission");
    let per = |a: u64, b: u64| {
        format!(
            "{:7.2} allocations {:8.0} bytes",
            a as f64 / n as f64,
            b as f64 / n as f64
        )
    };
    println!("per run over {n} runs (after {warm} warm-up runs for the reused scratch):");
    for guided in [false, true] {
        // As a batch flies them: a guided batch solves the nominal warm start once, first.
        let o = RunOptions::default().guided_for(&mission, guided);
        let mut scratch = RunScratch::new(&mission);
        for i in 0..warm {
            std::hint::black_box(scratch.run(&mission, DEFAULT_SEED, i, guided, &o));
        }
        let (failed, a, b) = counted(|| {
            (warm..warm + n)
                .filter(|&i| {
                    let r = scratch.run(&mission, DEFAULT_SEED, i, guided, &o);
                    std::hint::black_box(r).result.is_err()
                })
                .count()
        });
        let what = if guided { "guided" } else { "plain " };
        println!("  {what} RunScratch::run  {}  ({failed} failed)", per(a, b));
        let ((), a, b) = counted(|| {
            for i in warm..warm + n {
                std::hint::black_box(run_one_with(&mission, DEFAULT_SEED, i, guided, &o));
            }
        });
        println!("  {what} run_one          {}", per(a, b));
    }
}
