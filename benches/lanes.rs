//! Micro-experiment: the ceiling of flying several runs per core at a time. The real
//! right-hand side of the free Cartesian gravity turn (VSB-30-3, first stage burning, low in
//! the atmosphere, the states of `benches/rhs.rs`) evaluated as K independent dependent
//! chains, K = 1, 2, 4, 8, interleaved in one loop body: each lane's next input is a state of
//! the climb plus its own previous derivative scaled by a tiny factor, so no evaluation can
//! start before the previous one of its lane has finished (as an RK stage waits on the one
//! before) and none can be hoisted, while the K lanes are independent of each other and the
//! core may overlap them. Time per element = time per RHS evaluation; K = 1 is the latency,
//! the largest K what the core's throughput allows to any lanes design that switches lanes
//! between evaluations (README "Lanes (experiment)").

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;
use std::path::Path;
use vsb::models::steering::Command;
use vsb::numerics::integrate::System;
use vsb::sim::dynamics::{CartesianFree, Phase};
use vsb::sim::state::FreeY;
use vsb::{Mission, Simulation};

/// States of the climb the lanes walk through.
const STATES: usize = 64;
/// Evaluations per lane per iteration.
const STEPS: usize = 256;
/// How far apart (in states) two lanes start in the climb, so they see different inputs.
const LANE_OFFSET: usize = 17;

/// `STEPS` evaluations on each of `K` lanes, interleaved; returns the last derivatives.
#[inline(never)]
fn chains<const K: usize>(
    sys: &CartesianFree<'_>,
    states: &[(f64, FreeY)],
    eps: f64,
) -> [FreeY; K] {
    let mut d = [FreeY::zeros(); K];
    for step in 0..STEPS {
        for (j, dj) in d.iter_mut().enumerate() {
            let (t, y) = &states[(step + j * LANE_OFFSET) % STATES];
            // The feedback: exact no-op on the values (ε·ẏ is far below an ulp of r, v and m),
            // but a true data dependency the core must wait for.
            let input = y + *dj * eps;
            *dj = sys.derivs(*t, &input);
        }
    }
    d
}

fn lanes(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/vsb30-3.toml");
    let sim = Simulation::new(Mission::load(&path).expect("mission"));
    let veh = sim.mission.vehicle();
    let (area_m2, length_m) = veh.aero_shape(Some(0));
    let phase = Phase {
        burning: Some((veh.stages()[0].engine(), 0.0)),
        exit_area_m2: veh.stages()[0].nozzle_exit_area_m2(),
        area_m2,
        length_m,
        transonic: false,
        cd_fixed: None,
        launch: sim.launch_angles(),
        held: false,
        plain: true,
        steer: Command::AlongAir,
    };
    let r0 = sim.site_position();
    let up = r0 / r0.norm();
    let dir = sim.launch_angles().direction(&r0);
    let m0 = veh.liftoff_mass_kg();
    // A climb as in benches/rhs.rs: 0.2 s apart, 0 → 12.6 km, 300 → 930 m/s.
    let states: Vec<(f64, FreeY)> = (0..STATES)
        .map(|i| {
            let t = 0.5 + 0.2 * i as f64;
            let r = r0 + up * (200.0 * i as f64);
            let v = dir * (300.0 + 10.0 * i as f64);
            let mut y = FreeY::zeros();
            y.fixed_rows_mut::<3>(0).copy_from(&r);
            y.fixed_rows_mut::<3>(3).copy_from(&v);
            y[6] = m0 - 20.0 * i as f64;
            (t, y)
        })
        .collect();
    let sys = CartesianFree {
        models: &sim.models,
        phase,
    };
    let mut g = c.benchmark_group("lanes: RHS of VSB-30-3 stage 1 as K dependent chains");
    macro_rules! k {
        ($k:literal) => {
            g.throughput(Throughput::Elements(($k * STEPS) as u64));
            g.bench_function(BenchmarkId::new("K", $k), |b| {
                b.iter(|| black_box(chains::<$k>(&sys, black_box(&states), black_box(1e-20))))
            });
        };
    }
    k!(1);
    k!(2);
    k!(4);
    k!(8);
    g.finish();
}

/// The cost of one lane switch alone (feature `lanes`): a coroutine that suspends at the bottom
/// of `depth` nested calls and returns through them, resumed `SWITCHES` times per iteration,
/// against the same nested calls without the suspension. If a switch cost only its
/// instructions, the difference would not grow with the depth; returns that the return-stack
/// buffer mispredicts after a stack switch make it grow by about one misprediction per frame.
#[cfg(feature = "lanes")]
fn switch_cost(c: &mut Criterion) {
    use corosensei::{Coroutine, CoroutineResult, Yielder};
    const SWITCHES: u64 = 1000;
    #[inline(never)]
    fn nest(y: Option<&Yielder<(), ()>>, depth: u32) -> u32 {
        if depth == 0 {
            if let Some(y) = y {
                y.suspend(());
            }
            return black_box(1);
        }
        black_box(nest(y, depth - 1)) + 1
    }
    let mut g = c.benchmark_group("lanes: one switch (suspend + resume)");
    g.throughput(Throughput::Elements(SWITCHES));
    for depth in [0u32, 4, 8, 16] {
        g.bench_function(BenchmarkId::new("switch at depth", depth), |b| {
            let mut co = Coroutine::new(move |y: &Yielder<(), ()>, ()| loop {
                nest(Some(y), black_box(depth));
            });
            b.iter(|| {
                for _ in 0..SWITCHES {
                    if let CoroutineResult::Return(()) = co.resume(()) {
                        unreachable!("the lane loops forever");
                    }
                }
            })
        });
        g.bench_function(BenchmarkId::new("calls alone at depth", depth), |b| {
            b.iter(|| {
                for _ in 0..SWITCHES {
                    black_box(nest(None, black_box(depth)));
                }
            })
        });
    }
    g.finish();
}

#[cfg(feature = "lanes")]
criterion_group!(benches, lanes, switch_cost);
#[cfg(not(feature = "lanes"))]
criterion_group!(benches, lanes);
criterion_main!(benches);
