//! Micro-benchmark: one right-hand-side evaluation of the equations of motion of VSB-30-3, its
//! first stage burning, low in the atmosphere — the free Cartesian gravity turn (what the
//! Monte Carlo integrates almost all the time) and the held launch (on the launcher). Each
//! iteration evaluates the RHS at 64 states along a climb, so the atmosphere's layer search
//! and the thrust table see varying inputs, and reports the time per evaluation.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use std::path::Path;
use vsb::models::steering::Command;
use vsb::numerics::integrate::System;
use vsb::sim::dynamics::{CartesianFree, CartesianHold, Phase};
use vsb::{Mission, Simulation};

/// States per iteration.
const STATES: usize = 64;

fn rhs(c: &mut Criterion) {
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
    // A climb: 0.2 s apart, 0 → 12.6 km, 300 → 930 m/s along the launch direction.
    let free: Vec<(f64, vsb::sim::state::FreeY)> = (0..STATES)
        .map(|i| {
            let t = 0.5 + 0.2 * i as f64;
            let r = r0 + up * (200.0 * i as f64);
            let v = dir * (300.0 + 10.0 * i as f64);
            let mut y = vsb::sim::state::FreeY::zeros();
            y.fixed_rows_mut::<3>(0).copy_from(&r);
            y.fixed_rows_mut::<3>(3).copy_from(&v);
            y[6] = m0 - 20.0 * i as f64;
            (t, y)
        })
        .collect();
    let hold: Vec<(f64, vsb::sim::state::HoldY)> = (0..STATES)
        .map(|i| {
            let mut y = vsb::sim::state::HoldY::zeros();
            y.fixed_rows_mut::<3>(0)
                .copy_from(&(r0 + dir * (0.1 * i as f64)));
            y[3] = 0.5 * i as f64;
            y[4] = m0;
            (0.01 * i as f64, y)
        })
        .collect();
    let models = &sim.models;
    let mut g = c.benchmark_group("rhs, VSB-30-3 stage 1");
    g.throughput(Throughput::Elements(STATES as u64));
    g.bench_function("Cartesian free (gravity turn)", |b| {
        let sys = CartesianFree { models, phase };
        b.iter(|| {
            for (t, y) in &free {
                black_box(sys.derivs(black_box(*t), black_box(y)));
            }
        })
    });
    g.bench_function("Cartesian held (launcher)", |b| {
        let sys = CartesianHold::new(
            models,
            Phase {
                held: true,
                ..phase
            },
        );
        b.iter(|| {
            for (t, y) in &hold {
                black_box(sys.derivs(black_box(*t), black_box(y)));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, rhs);
criterion_main!(benches);
