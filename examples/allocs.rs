//! Heap allocations per Monte Carlo run, counted by a counting global allocator: the first
//! `N` runs of the dispersed VSB-30-3 (`vsb::mc::batch::run_one_with`, plain and guided as a batch flies them) flown one
//! after the other on this thread. Usage: `cargo run --release --example allocs [N]`.
//!
//! Prints allocations (and bytes) per run, split into the dispersed mission (draw + apply), the
//! simulation's construction, and the flight, plus the whole `run_one` (which also builds the
//! output record).

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use vsb::mc::batch::{dispersed_mission, run_one_with, RunOptions, DEFAULT_SEED};
use vsb::sim::{FlyOptions, Simulation, Until};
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
    let n: u64 = std::env::args()
        .nth(1)
        .map_or(100, |s| s.parse().expect("a count"));
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/vsb30-3.toml");
    let mission = Mission::load(&path).expect("mission");
    let opts = FlyOptions {
        until: Until::Burnout,
        ..FlyOptions::default()
    };
    let (mut dm_a, mut sim_a, mut fly_a) = (0, 0, 0);
    let (mut dm_b, mut sim_b, mut fly_b) = (0, 0, 0);
    for i in 0..n {
        let (dm, a, b) = counted(|| dispersed_mission(&mission, DEFAULT_SEED, i));
        dm_a += a;
        dm_b += b;
        let Ok((inputs, dm)) = dm else { continue };
        let (sim, a, b) = counted(|| Simulation::new(dm));
        sim_a += a;
        sim_b += b;
        let (f, a, b) = counted(|| sim.fly(&opts));
        fly_a += a;
        fly_b += b;
        drop((inputs, f));
    }
    let per = |a: u64, b: u64| {
        format!(
            "{:6.1} allocations {:8.0} bytes",
            a as f64 / n as f64,
            b as f64 / n as f64
        )
    };
    println!("per run over {n} runs:");
    println!("  dispersed mission   {}", per(dm_a, dm_b));
    println!("  Simulation::new     {}", per(sim_a, sim_b));
    println!("  fly to burnout      {}", per(fly_a, fly_b));
    for guided in [false, true] {
        // As a batch flies them: a guided batch solves the nominal warm start once, first.
        let o = RunOptions::default().guided_for(&mission, guided);
        let ((), a, b) = counted(|| {
            for i in 0..n {
                std::hint::black_box(run_one_with(&mission, DEFAULT_SEED, i, guided, &o));
            }
        });
        println!(
            "  run_one{}  {}",
            if guided { ", guided" } else { "         " },
            per(a, b)
        );
    }
}
