//! The guided Monte Carlo's warm-started solve (`vsb::tune::solve_ignition_delay_warm`)
//! against the full search it replaces.

use std::path::Path;
use vsb::mc::batch::{dispersed_mission, guidance_model, guided_mission_from, DEFAULT_SEED};
use vsb::sim::{FlyOptions, Simulation, Until};
use vsb::tune::{
    solve_ignition_delay, solve_ignition_delay_warm, Rule, WarmStart, DELAY_WARM_XTOL_S,
};
use vsb::Mission;

fn vsb30() -> Mission {
    Mission::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/vsb30-3.toml")).unwrap()
}

/// φ at last burnout, rad.
fn phi(m: Mission) -> f64 {
    let f = Simulation::new(m)
        .fly(&FlyOptions {
            until: Until::Burnout,
            ..FlyOptions::default()
        })
        .unwrap();
    f.burnout.flight_path_angle_rad()
}

#[test]
fn warm_solve_matches_the_full_search_in_few_flights() {
    // Oracle: an independent method on the same model — the full outward bracketing and
    // Brent–Dekker search (`solve_ignition_delay`, root to 1e-8 s) — per dispersed run of the
    // VSB-30-3. The warm solve must land within its tolerance DELAY_WARM_XTOL_S of it (the
    // accepted secant end is far closer: superlinear convergence), in at most 3 flights for
    // most runs and without falling back for any of these.
    let m = vsb30();
    let w = WarmStart::nominal(&m).unwrap();
    // The nominal slope is a central difference; the definition of the solution checks it.
    assert!(phi(m.clone().with_ignition_delay(2, w.delay_s).unwrap()).abs() < 1e-9);
    let (mut worst, mut flights, mut n) = (0.0f64, 0usize, 0usize);
    for i in 0..200 {
        let Ok((_, dm)) = dispersed_mission(&m, DEFAULT_SEED, i) else {
            continue;
        };
        let model = guidance_model(&m, &dm);
        let Ok(cold) = solve_ignition_delay(&model, &Rule::FlightPathAngle) else {
            continue;
        };
        let warm = solve_ignition_delay_warm(&model, &w).unwrap();
        assert!(!warm.fell_back, "run {i}: {warm:?}");
        let err = (warm.ignition_delay_s - cold.ignition_delay_s).abs();
        worst = worst.max(err);
        assert!(
            err < DELAY_WARM_XTOL_S,
            "run {i}: {warm:?} vs {}",
            cold.ignition_delay_s
        );
        assert!(warm.flights < cold.evaluations, "run {i}");
        flights += warm.flights;
        n += 1;
    }
    assert!(n >= 180, "{n} runs solved");
    let mean = flights as f64 / n as f64;
    println!("warm: worst |Δdelay| {worst:.3e} s, {mean:.2} flights per solve over {n} runs");
    assert!(mean <= 3.0, "{mean} flights per solve");
}

#[test]
fn a_bad_warm_start_falls_back_to_the_full_search() {
    // Oracle: the fall-back is the full search itself, so its answer is the full search's to
    // the bit — for a slope of the wrong sign (the secant disagrees by more than ×4) and for a
    // start that does not reach burnout (a 3000 s coast impacts first).
    let m = vsb30();
    let (_, dm) = dispersed_mission(&m, DEFAULT_SEED, 3).unwrap();
    let model = guidance_model(&m, &dm);
    let cold = solve_ignition_delay(&model, &Rule::FlightPathAngle)
        .unwrap()
        .ignition_delay_s;
    let w = WarmStart::nominal(&m).unwrap();
    for bad in [
        WarmStart {
            slope_rad_per_s: -w.slope_rad_per_s,
            ..w
        },
        WarmStart {
            delay_s: 3000.0,
            ..w
        },
    ] {
        let s = solve_ignition_delay_warm(&model, &bad).unwrap();
        assert!(s.fell_back, "{bad:?}: {s:?}");
        assert_eq!(s.ignition_delay_s.to_bits(), cold.to_bits(), "{bad:?}");
    }
    // And a batch's run is its replay: the warm start solved once or per run gives one answer.
    let (_, a) = guided_mission_from(&m, dm.clone(), Some(&w)).unwrap();
    let (_, b) = vsb::mc::batch::guided_mission(&m, dm).unwrap();
    assert_eq!(a.to_bits(), b.to_bits());
}
