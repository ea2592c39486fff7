//! The workload `scripts/profile.sh` measures under callgrind: VSB-30-3 flown `K` times from
//! launch to last burnout (`ascent K`), or the first `N` runs of its Monte Carlo, flown one
//! after the other on this thread as a batch worker flies them (`mc N`). Prints the
//! right-hand-side evaluations it took, so instructions per RHS = (instructions(K) − instructions(0)) / evaluations(K).

use std::path::Path;
use vsb::mc::apply::{changes_of, perturb_into};
use vsb::mc::batch::{draw_inputs, DEFAULT_SEED};
use vsb::sim::{FlightBuffers, FlyOptions, Simulation, Until};
use vsb::Mission;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (what, n) = match args.as_slice() {
        [w, n] => (w.as_str(), n.parse::<u64>().expect("a count")),
        _ => {
            eprintln!("usage: profile ascent|mc COUNT");
            std::process::exit(2);
        }
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/vsb30-3.toml");
    let mission = Mission::load(&path).expect("mission");
    let opts = FlyOptions {
        until: Until::Burnout,
        ..FlyOptions::default()
    };
    let mut rhs = 0u64;
    match what {
        "ascent" => {
            let sim = Simulation::new(mission);
            for _ in 0..n {
                rhs += sim.fly(&opts).expect("flight").stats.rhs_evaluations;
            }
        }
        "mc" => {
            // As a batch worker flies plain runs (`vsb::mc::batch::RunScratch::run`): each
            // run's draws written into one reused dispersed mission, rebuilt in place and
            // flown into reused buffers.
            let mut sim = Simulation::new(mission.clone());
            let mut buf = FlightBuffers::new();
            let disps = mission.dispersions();
            for i in 0..n {
                let Ok(inputs) = draw_inputs(&mission, disps, DEFAULT_SEED, i) else {
                    continue;
                };
                if perturb_into(&mut sim.mission, &mission, changes_of(disps, &inputs)).is_ok() {
                    sim.rebuild();
                    if let Ok(f) = sim.fly_into(&opts, &mut buf) {
                        rhs += f.stats.rhs_evaluations;
                    }
                }
            }
        }
        _ => {
            eprintln!("usage: profile ascent|mc COUNT");
            std::process::exit(2);
        }
    }
    println!("rhs_evaluations {rhs}");
}
