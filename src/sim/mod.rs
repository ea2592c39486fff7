//! Flight simulation: the sequence of integration arcs, restarted at every discontinuity
//! (ignition, burnout, separation, end of the launch hold, the Cd jumps at the transonic band's
//! edges, steering-programme changes), with apogee and impact located as events on the dense
//! output; then every spent stage flown to its impact.
//!
//! Where to look:
//! * [`dynamics`]: the equations of motion (forces, steering command, wind);
//! * [`state`]: named views of the integration states, the two formulations' conversions;
//! * [`events`]: the typed events ([`EventKind`]), timeline marks and watched crossings;
//! * `driver`: the state machine that strings arcs together;
//! * `recorder`: samples, extrema and apsides kept while flying;
//! * `spent`: jettisoned stages to impact;
//! * [`flight`]: what a flight returns.

mod driver;
pub mod dynamics;
pub mod events;
pub mod flight;
mod recorder;
mod spent;
pub mod state;
#[cfg(test)]
mod tests;

pub use events::EventKind;
pub use flight::{
    great_circle_m, Apsis, ApsisKind, Budget, EndReason, Flight, FlightBuffers, FlightCore,
    FlightEvent, GroundPoint, Revolution, Sample, Snapshot, SpentFate, SpentStage,
};
pub use state::{LaunchAngles, Losses};

use crate::consts::R_EARTH_M;
use crate::error::{Error, Result};
use crate::mission::Mission;
use crate::models::geodesy::Figure;
use crate::models::steering::{Law, TimeFrom};
use crate::vehicle::SequenceEvent;
use driver::Run;
use dynamics::Models;
use events::Mark;
use nalgebra::Vector3;
use state::{Cart, Sph};

/// Which equations of motion to integrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Formulation {
    /// Inertial Cartesian position and velocity (singularity-free; the default).
    #[default]
    Cartesian,
    /// The thesis's spherical equations (singular at v = 0, vertical flight and the poles).
    Spherical,
}

/// How far to fly.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Until {
    /// Impact for a suborbital flight; the first apogee after last burnout for an orbital one.
    #[default]
    Auto,
    /// Altitude 0 (capped at [`MAX_COAST_S`] after last burnout).
    Impact,
    /// The first apogee after last burnout.
    Apogee,
    /// Last burnout.
    Burnout,
    /// A time since liftoff, s.
    Time(f64),
}

impl Until {
    /// Reads `impact`, `apogee`, `burnout` or a positive time such as `600`, `600s`, `45min`,
    /// `2h`, `1d` (the `vsb run --until` forms); `None` for anything else.
    pub fn parse(s: &str) -> Option<Until> {
        let t = s.trim();
        match t {
            "impact" => return Some(Until::Impact),
            "apogee" => return Some(Until::Apogee),
            "burnout" => return Some(Until::Burnout),
            _ => {}
        }
        let split = t
            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '+'))
            .unwrap_or(t.len());
        let (num, unit) = t.split_at(split);
        let factor = match unit {
            "" | "s" => 1.0,
            "min" => 60.0,
            "h" => 3600.0,
            "d" => 86_400.0,
            _ => return None,
        };
        match num.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Some(Until::Time(x * factor)),
            _ => None,
        }
    }
}

/// Longest flight after last burnout when waiting for an impact that may never come, s (1 day).
pub const MAX_COAST_S: f64 = 86_400.0;

/// Options of one flight.
#[derive(Clone, Copy, Debug, Default)]
pub struct FlyOptions {
    /// Equations of motion.
    pub formulation: Formulation,
    /// Where to stop.
    pub until: Until,
    /// Record a trajectory sample every this many seconds (plus one at each event).
    pub sample_dt_s: Option<f64>,
    /// Track maximum dynamic pressure, Mach number and angle of attack (a few extra model
    /// evaluations a step).
    pub track_extrema: bool,
    /// Fly every jettisoned stage to its impact after the flight ([`Flight::spent_stages`]).
    pub spent_stages: bool,
}

/// A mission ready to fly: models built once, immutable, shareable across threads. A worker
/// that flies many variants of one mission can keep one `Simulation`, change its `mission` in
/// place and [`Simulation::rebuild`] it, which reuses its storage.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The mission.
    pub mission: Mission,
    /// Its models.
    pub models: Models,
    /// Ignition time of each stage, s.
    pub ignition_times_s: Vec<f64>,
    marks: Vec<(f64, Mark)>,
}

/// Below this cos(elevation) the spherical formulation refuses a launch (≈ 89.99°).
pub const SPHERICAL_MIN_COS_ELEVATION: f64 = 1e-4;

/// Speed along the launcher below which the vehicle is taken as never having left it, m/s
/// (the same floor as `mission::MIN_INITIAL_SPEED_M_S`).
pub const MIN_LIFTOFF_SPEED_M_S: f64 = crate::mission::MIN_INITIAL_SPEED_M_S;

/// Overshoot of a transonic-band edge needed to cross it back soon after crossing it, Mach.
pub const BAND_HYSTERESIS_MACH: f64 = 0.01;
/// How long after an edge crossing that overshoot is required, s. Nominal flights cross each
/// edge once each way, far apart, so they never see it.
pub const BAND_HYSTERESIS_S: f64 = 1.0;
/// Band-edge crossings after which a flight is declared degenerate.
pub const MAX_BAND_SWITCHES: usize = 10_000;

impl Simulation {
    /// Builds the models of a validated mission.
    pub fn new(mission: Mission) -> Simulation {
        let models = Models {
            atmosphere: mission.atmosphere_model(),
            gravity: mission.gravity,
            drag: mission.drag.clone(),
            omega_rad_s: mission.earth_rotation_rad_s,
            wind: mission.wind.clone(),
            figure: mission.figure,
        };
        let mut sim = Simulation {
            mission,
            models,
            ignition_times_s: Vec::new(),
            marks: Vec::new(),
        };
        sim.rebuild_timeline();
        sim
    }

    /// Brings the models, ignition times and timeline up to date with `self.mission` after it
    /// was changed in place: the same state as `Simulation::new(self.mission)`, without
    /// allocating once the vectors have grown (the drag and wind models are copied only when
    /// they differ beyond the Cd scale, e.g. a dispersed wind).
    pub fn rebuild(&mut self) {
        let m = &self.mission;
        let models = &mut self.models;
        if !m.atmosphere_model_is(&models.atmosphere) {
            models.atmosphere = m.atmosphere_model();
        }
        models.gravity = m.gravity;
        models.drag.cd_scale = m.drag.cd_scale;
        if models.drag != m.drag {
            models.drag.clone_from(&m.drag);
        }
        models.omega_rad_s = m.earth_rotation_rad_s;
        if models.wind != m.wind {
            models.wind.clone_from(&m.wind);
        }
        models.figure = m.figure;
        self.rebuild_timeline();
    }

    /// Ignition times and marks of `self.mission`, in place.
    fn rebuild_timeline(&mut self) {
        self.mission
            .vehicle
            .ignition_times_into(&mut self.ignition_times_s);
        marks_into(&self.mission, &self.ignition_times_s, &mut self.marks);
    }

    /// Flies the mission.
    pub fn fly(&self, opts: &FlyOptions) -> Result<Flight> {
        let mut buf = FlightBuffers::for_stages(self.mission.vehicle.stages.len());
        let core = self.fly_into(opts, &mut buf)?;
        Ok(buf.into_flight(core))
    }

    /// Flies the mission with its lists in `buf` (emptied first): the flight of
    /// [`Simulation::fly`], bit for bit, whose events (unnamed), trajectory rows, apsides and
    /// spent stages stay in `buf` ([`FlightBuffers::spent_stages`],
    /// [`FlightBuffers::into_flight`]). A caller that flies many flights into one `buf` (a
    /// Monte Carlo worker) allocates nothing once it has grown; only an error builds its
    /// message.
    pub fn fly_into(&self, opts: &FlyOptions, buf: &mut FlightBuffers) -> Result<FlightCore> {
        if opts.formulation == Formulation::Spherical
            && self.mission.elevation_rad.cos() < SPHERICAL_MIN_COS_ELEVATION
        {
            return Err(Error::Invalid(format!(
                "{}: the spherical equations divide by cos φ, so they cannot fly a vertical \
                 launch (elevation {:.6}°): use the Cartesian formulation",
                self.mission.name,
                self.mission.elevation_rad.to_degrees()
            )));
        }
        if opts.formulation == Formulation::Spherical {
            let m = &self.mission;
            let steered = m
                .vehicle
                .stages
                .iter()
                .position(|s| !s.steering.is_gravity_turn());
            if steered.is_some() || !m.wind.is_calm() {
                let what = match steered {
                    Some(k) => format!("stage {}'s steering programme", k + 1),
                    None => "the wind".to_string(),
                };
                return Err(Error::Invalid(format!(
                    "{}: the spherical equations fly the thesis's gravity turn in still air; \
                     {what} needs the Cartesian formulation",
                    m.name
                )));
            }
        }
        if let Until::Time(ts) = opts.until {
            let last_burnout = self
                .marks
                .iter()
                .filter(|(_, e)| matches!(e, Mark::Sequence(SequenceEvent::Burnout(_))))
                .map(|(t, _)| *t)
                .fold(0.0, f64::max);
            if ts < last_burnout {
                return Err(Error::Invalid(format!(
                    "{}: --until {ts} s ends before the last stage's burnout at t = \
                     {last_burnout:.3} s; fly at least to burnout (the report is built on it)",
                    self.mission.name
                )));
            }
        }
        match opts.formulation {
            Formulation::Cartesian => Run::<Cart>::start(self, opts, buf)?.fly(),
            Formulation::Spherical => Run::<Sph>::start(self, opts, buf)?.fly(),
        }
    }

    /// Launch site position at t = 0, inertial frame (= Earth-fixed at t = 0), m: on the
    /// sphere of radius R_E, or at the geodetic latitude and height over WGS-84.
    pub fn site_position(&self) -> Vector3<f64> {
        let m = &self.mission;
        let (la, lo) = (m.latitude_rad, m.longitude_rad);
        match m.figure {
            Figure::Sphere => {
                Vector3::new(la.cos() * lo.cos(), la.cos() * lo.sin(), la.sin())
                    * (R_EARTH_M + m.altitude_m)
            }
            Figure::Wgs84 => Figure::Wgs84.position(la, lo, m.altitude_m),
        }
    }

    /// The launch direction, as the equations of motion hold it: in the geocentric local
    /// frame at the site. On WGS-84 the mission's elevation and azimuth are measured from the
    /// geodetic horizontal and converted here (the frames differ by a rotation of φ − ψ
    /// about east, 0.13° at Esrange; the held direction then stays fixed in the geocentric
    /// frame, which turns by the few metres-per-6378-km of the rail or hold: < 1e-5 rad).
    pub fn launch_angles(&self) -> LaunchAngles {
        let m = &self.mission;
        let (elevation_rad, azimuth_rad) = match m.figure {
            Figure::Sphere => (m.elevation_rad, m.azimuth_rad),
            f => f.geocentric_launch_angles(
                m.latitude_rad,
                m.longitude_rad,
                &self.site_position(),
                m.elevation_rad,
                m.azimuth_rad,
            ),
        };
        LaunchAngles {
            elevation_rad,
            azimuth_rad,
        }
    }
}

/// The flight's timeline, written into `marks` (emptied first): the vehicle's sequence, then
/// the steering programmes' kick starts and ends and table rows inside each stage's window, in
/// time order (simultaneous marks keep that order). The steering times are those of
/// [`crate::models::steering::Steering::breakpoints_s`], computed here without its vector.
fn marks_into(mission: &Mission, ignition_times_s: &[f64], marks: &mut Vec<(f64, Mark)>) {
    let veh = &mission.vehicle;
    let n = veh.stages.len();
    marks.clear();
    veh.each_sequence_event(ignition_times_s, |t, e| marks.push((t, Mark::Sequence(e))));
    let n_seq = marks.len();
    // Stage k steers from the previous separation (lift-off for stage 1) to its own.
    let window = |seq: &[(f64, Mark)], k: usize| {
        let time_of = |ev: SequenceEvent| {
            seq.iter()
                .find(|(_, e)| *e == Mark::Sequence(ev))
                .map(|e| e.0)
        };
        let starts = if k == 0 {
            0.0
        } else {
            time_of(SequenceEvent::Separation(k - 1)).unwrap_or(0.0)
        };
        let ends = time_of(if k + 1 < n {
            SequenceEvent::Separation(k)
        } else {
            SequenceEvent::PayloadSeparation
        })
        .unwrap_or(f64::INFINITY);
        (starts, ends)
    };
    for (k, st) in veh.stages.iter().enumerate() {
        let p = &st.steering;
        match &p.law {
            Law::Table {
                time_from, time_s, ..
            } => {
                let (a, b) = window(&marks[..n_seq], k);
                let t0 = match time_from {
                    TimeFrom::Liftoff => 0.0,
                    TimeFrom::Ignition => ignition_times_s[k],
                } + p.time_shift_s;
                for t in time_s {
                    let t = t0 + t;
                    if t > a && t < b && t > 0.0 {
                        marks.push((t, Mark::TableRow(k)));
                    }
                }
            }
            Law::PitchKick {
                start_s,
                duration_s,
                ..
            } => {
                let t0 = ignition_times_s[k] + start_s + p.time_shift_s;
                marks.push((t0, Mark::KickStart(k)));
                marks.push((t0 + duration_s, Mark::KickEnd(k)));
            }
            Law::GravityTurn | Law::InertialHold { .. } => {}
        }
    }
    // Stable, so simultaneous marks keep their order (its scratch is on the stack for the
    // few dozen marks of a flight).
    marks.sort_by(|a, b| a.0.total_cmp(&b.0));
}

#[cfg(test)]
mod rebuild_tests {
    use super::*;
    use crate::dispersion::Target;

    fn load(name: &str) -> Mission {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("missions")
            .join(name);
        Mission::load(&p).unwrap()
    }

    /// Missions with attitude tables (rows inside and outside their windows), pitch kicks,
    /// thrust tables, a wind table and every departure.
    const MISSIONS: [&str; 5] = [
        "vsb30-3.toml",
        "vsb30-3-pitch.toml",
        "vsb30-wind.toml",
        "flights/v02-texus42.toml",
        "flights/v08-maser11.toml",
    ];

    /// The steering marks computed in place are `Steering::breakpoints_s`'s (the vector it
    /// returns), kept inside the stage's window for a table, as the timeline needs them.
    #[test]
    fn steering_marks_are_the_breakpoints() {
        for name in MISSIONS {
            let sim = Simulation::new(load(name));
            let veh = &sim.mission.vehicle;
            let seq = veh.timeline();
            let at = |e: SequenceEvent| seq.iter().find(|x| x.1 == e).map(|x| x.0);
            let n = veh.stages.len();
            for (k, st) in veh.stages.iter().enumerate() {
                let bp = st.steering.breakpoints_s(sim.ignition_times_s[k]);
                let ours: Vec<f64> = sim
                    .marks
                    .iter()
                    .filter(|(_, m)| {
                        matches!(m, Mark::TableRow(j) | Mark::KickStart(j) | Mark::KickEnd(j) if *j == k)
                    })
                    .map(|m| m.0)
                    .collect();
                let expected: Vec<f64> = match st.steering.law {
                    Law::Table { .. } => {
                        let a = if k == 0 {
                            0.0
                        } else {
                            at(SequenceEvent::Separation(k - 1)).unwrap()
                        };
                        let b = at(if k + 1 < n {
                            SequenceEvent::Separation(k)
                        } else {
                            SequenceEvent::PayloadSeparation
                        })
                        .unwrap();
                        bp.into_iter()
                            .filter(|&t| t > a && t < b && t > 0.0)
                            .collect()
                    }
                    _ => bp,
                };
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&ours), bits(&expected), "{name} stage {}", k + 1);
            }
        }
    }

    /// A simulation rebuilt in place after its mission changed is the one `Simulation::new`
    /// builds for the changed mission (every field, `{:?}`), and back again.
    #[test]
    fn rebuild_is_new() {
        for name in MISSIONS {
            let m = load(name);
            let changes: Vec<(Target, f64)> = m
                .dispersions
                .iter()
                .map(|d| {
                    let x = crate::mc::apply::nominal(&m, d.target);
                    // A value a dispersion could give: 1 % off (0.5° for angles, 0.1 s).
                    let dx = match d.target {
                        Target::IgnitionDelay(_) | Target::SeparationDelay(_) => 0.1,
                        _ if x == 0.0 => 0.5,
                        _ => 0.01 * x,
                    };
                    (d.target, x + dx)
                })
                .collect();
            let dm = crate::mc::apply::perturbed(&m, &changes).unwrap();
            let mut sim = Simulation::new(m.clone());
            sim.mission = dm.clone();
            sim.rebuild();
            assert_eq!(
                format!("{sim:?}"),
                format!("{:?}", Simulation::new(dm)),
                "{name}"
            );
            sim.mission = m.clone();
            sim.rebuild();
            assert_eq!(
                format!("{sim:?}"),
                format!("{:?}", Simulation::new(m)),
                "{name}"
            );
        }
    }
}
