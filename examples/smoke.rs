use vsb::mission::Mission;
use vsb::sim::{FlyOptions, Formulation, Simulation, Until};
fn main() {
    for f in std::env::args().skip(1) {
        let m = Mission::load(std::path::Path::new(&f)).unwrap();
        let sim = Simulation::new(m);
        for form in [Formulation::Cartesian, Formulation::Spherical] {
            let t0 = std::time::Instant::now();
            let fl = sim.fly(&FlyOptions { formulation: form, until: Until::Auto, sample_dt_s: None, track_extrema: true }).unwrap();
            let el = fl.elements;
            println!("{f} {form:?} {:?}: bo t={:.2} alt={:.3}km vi={:.3} vr={:.3} fpa={:.4} peri={:.3} apo={:.3} maxalt={:.3} q={:.2}kPa@{:.2} M={:.3} stats={:?} end={:?} {:?}",
                t0.elapsed(), fl.burnout.t, fl.burnout.altitude_m()/1e3, fl.burnout.v_inertial.norm(), fl.burnout.v_relative.norm(), fl.burnout.flight_path_angle_rad().to_degrees(),
                el.perigee_altitude_m()/1e3, el.apogee_altitude_m()/1e3, fl.max_altitude.0/1e3, fl.max_dynamic_pressure.0/1e3, fl.max_dynamic_pressure.1, fl.max_mach.0, fl.stats, fl.end_reason, fl.budget);
            println!("  closure {:.6}", fl.budget.closure_error_m_s());
            if form == Formulation::Cartesian { for e in &fl.events { println!("   {:8.3} {:20} {:9.3} km {:9.3}", e.state.t, e.name, e.state.altitude_m()/1e3, e.state.v_inertial.norm()); } }
        }
    }
}
