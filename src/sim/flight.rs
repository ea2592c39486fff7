//! What a flight returns: snapshots, events, trajectory samples, the ΔV budget, apsides,
//! spent stages and their impact points.

use super::events::EventKind;
use super::state::{fpa, Losses};
use crate::consts::{MU_EARTH_M3_S2, R_EARTH_M};
use crate::models::geodesy::Figure;
use crate::numerics::integrate::Stats;
use crate::orbit::Elements;
use crate::sim::dynamics::local_frame;
use nalgebra::Vector3;

/// The kinematic state at one instant, inertial frame, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// Time since liftoff, s.
    pub t: f64,
    /// Position, m.
    pub r: Vector3<f64>,
    /// Inertial velocity, m/s.
    pub v_inertial: Vector3<f64>,
    /// Velocity relative to the rotating Earth (and air), m/s.
    pub v_relative: Vector3<f64>,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Gravity, drag and steering loss integrals, m/s.
    pub losses: Losses,
    /// Angle the Earth has turned since liftoff, ω t, rad.
    pub earth_angle_rad: f64,
    /// The figure its altitude and latitude are measured on.
    pub figure: Figure,
}

impl Snapshot {
    /// Altitude over the figure (the sphere of radius R_E, or the WGS-84 ellipsoid), m.
    pub fn altitude_m(&self) -> f64 {
        match self.figure {
            Figure::Sphere => self.r.norm() - R_EARTH_M,
            f => f.altitude_m(self.r.norm(), self.r.z),
        }
    }
    /// Latitude, rad: geocentric on the sphere, geodetic on WGS-84.
    pub fn latitude_rad(&self) -> f64 {
        match self.figure {
            Figure::Sphere => (self.r.z / self.r.norm()).asin(),
            f => f.latitude_rad(&self.r),
        }
    }
    /// Earth-fixed longitude in (−π, π], rad.
    pub fn longitude_rad(&self) -> f64 {
        let l = self.r.y.atan2(self.r.x) - self.earth_angle_rad;
        (l + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
    }
    /// Flight-path angle of the relative velocity above the local horizontal, rad; NaN at rest
    /// relative to the Earth, where it is undefined.
    pub fn flight_path_angle_rad(&self) -> f64 {
        fpa(&self.r, &self.v_relative)
    }
    /// Flight-path angle of the inertial velocity, rad.
    pub fn flight_path_angle_inertial_rad(&self) -> f64 {
        fpa(&self.r, &self.v_inertial)
    }
    /// Azimuth of the relative velocity from north toward east, rad in [0, 2π).
    pub fn azimuth_rad(&self) -> f64 {
        let (_, east, north) = local_frame(&self.r);
        self.v_relative
            .dot(&east)
            .atan2(self.v_relative.dot(&north))
            .rem_euclid(2.0 * std::f64::consts::PI)
    }
    /// Osculating elements.
    pub fn elements(&self) -> Elements {
        Elements::from_state(&self.r, &self.v_inertial, MU_EARTH_M3_S2)
    }
}

/// A named event of the flight.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightEvent {
    /// What happened: `liftoff`, `end of hold`, `rail exit`, `stage 2 ignition`,
    /// `stage 1 burnout`, `stage 1 separation`, `payload separation`, `Mach 0.85`, `apogee`, …
    pub name: String,
    /// The same, typed.
    pub kind: EventKind,
    /// State then.
    pub state: Snapshot,
}

/// One row of the recorded trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// State.
    pub state: Snapshot,
    /// Thrust, N.
    pub thrust_n: f64,
    /// Drag, N.
    pub drag_n: f64,
    /// Mach number.
    pub mach: f64,
    /// Knudsen number.
    pub knudsen: f64,
    /// Dynamic pressure, Pa.
    pub dynamic_pressure_pa: f64,
    /// Angle between the thrust axis and the air-relative velocity, rad (NaN where either is
    /// undefined: at rest in still air).
    pub angle_of_attack_rad: f64,
    /// The event at this row, if any.
    pub event: Option<String>,
}

/// ΔV budget to last burnout, m/s (thesis eqs 4.8–4.16; losses taken along the inertial
/// velocity so that the budget closes exactly, see [`dynamics`](super::dynamics)).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Budget {
    /// Σ v_e ln(m_ignition / m_burnout) over the burns flown.
    pub ideal_m_s: f64,
    /// ∫ −v̂_I·g dt.
    pub gravity_loss_m_s: f64,
    /// ∫ (D/m) v̂_I·û dt.
    pub drag_loss_m_s: f64,
    /// Thrust not along the inertial velocity, and the launcher's guiding force.
    pub steering_loss_m_s: f64,
    /// ω r cos δ at the launch site (eq 4.8).
    pub earth_rotation_gain_m_s: f64,
    /// |v_I| at liftoff.
    pub initial_inertial_speed_m_s: f64,
    /// |v_I| at last burnout.
    pub final_inertial_speed_m_s: f64,
}

impl Budget {
    /// `initial + ideal − losses − final`: zero up to integration error.
    pub fn closure_error_m_s(&self) -> f64 {
        self.initial_inertial_speed_m_s + self.ideal_m_s
            - self.gravity_loss_m_s
            - self.drag_loss_m_s
            - self.steering_loss_m_s
            - self.final_inertial_speed_m_s
    }
}

/// Perigee or apogee.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ApsisKind {
    /// Radial speed crosses zero upward.
    Perigee,
    /// Radial speed crosses zero downward.
    Apogee,
}

/// An apsis actually flown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Apsis {
    /// Time, s.
    pub t: f64,
    /// Altitude over R_E, m.
    pub altitude_m: f64,
    /// Which.
    pub kind: ApsisKind,
}

/// One revolution: a perigee and the apogee after it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Revolution {
    /// Time of the perigee, s.
    pub time_s: f64,
    /// Perigee altitude, km.
    pub perigee_altitude_km: f64,
    /// Altitude of the following apogee, km.
    pub apogee_altitude_km: f64,
}

impl Flight {
    /// The time a sampled trajectory of this flight spans, s: lift-off to the end, plus each
    /// spent stage from its separation to its impact (or the end of its fall); an orbiting
    /// stage is not sampled. `vsb run` and the Python `fly` size a fine sampling by it before
    /// flying the sampled flight ([`MAX_SAMPLED_ROWS`]).
    pub fn sampled_span_s(&self) -> f64 {
        let t0 = self.events.first().map_or(0.0, |e| e.state.t);
        let mut span = self.end.t - t0;
        for st in &self.spent_stages {
            let end = match &st.fate {
                SpentFate::Impact(g) => g.time_s,
                SpentFate::NoImpact { time_s } => *time_s,
                SpentFate::Orbit { .. } => st.separation.t,
            };
            span += (end - st.separation.t).max(0.0);
        }
        span
    }

    /// Revolutions after last burnout: each perigee with the apogee that follows it
    /// (an incomplete last revolution is left out).
    pub fn revolutions(&self) -> Vec<Revolution> {
        let mut out = Vec::new();
        for (i, a) in self.apsides.iter().enumerate() {
            if a.kind != ApsisKind::Perigee {
                continue;
            }
            if let Some(b) = self.apsides[i + 1..]
                .iter()
                .find(|b| b.kind == ApsisKind::Apogee)
            {
                out.push(Revolution {
                    time_s: a.t,
                    perigee_altitude_km: a.altitude_m / 1e3,
                    apogee_altitude_km: b.altitude_m / 1e3,
                });
            }
        }
        out
    }
}

/// Why the flight stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EndReason {
    /// Altitude reached 0.
    Impact,
    /// First apogee after last burnout.
    Apogee,
    /// Last burnout.
    Burnout,
    /// The requested time.
    Time,
    /// [`MAX_COAST_S`](super::MAX_COAST_S) after last burnout without impact.
    CoastLimit,
}

/// The most trajectory rows (payload and spent stages together) a sampled flight may hold:
/// 10⁷, some 2 GB in memory and 3 GB of CSV. `vsb run --dt` and the Python `fly(dt=…)` refuse
/// a finer sampling before flying it ([`Flight::sampled_span_s`]).
pub const MAX_SAMPLED_ROWS: f64 = 1e7;

/// A flown trajectory and its summary.
#[derive(Clone, Debug)]
pub struct Flight {
    /// Events in time order.
    pub events: Vec<FlightEvent>,
    /// State at the last stage's burnout.
    pub burnout: Snapshot,
    /// Osculating elements at last burnout.
    pub elements: Elements,
    /// Highest altitude on the flown trajectory and its time, (m, s).
    pub max_altitude: (f64, f64),
    /// Maximum dynamic pressure and its time, (Pa, s) (zero unless tracked).
    pub max_dynamic_pressure: (f64, f64),
    /// Maximum Mach number and its time (zero unless tracked).
    pub max_mach: (f64, f64),
    /// Largest angle of attack off the launcher up to last burnout and its time, (rad, s) (zero
    /// unless tracked; zero throughout a gravity turn in still air).
    pub max_angle_of_attack: (f64, f64),
    /// Largest product of dynamic pressure and angle of attack over the same span and its
    /// time, (Pa·rad, s): the usual measure of the lateral aerodynamic load.
    pub max_q_alpha: (f64, f64),
    /// ΔV budget to last burnout.
    pub budget: Budget,
    /// Integrator work.
    pub stats: Stats,
    /// Recorded trajectory (empty unless sampling was asked for).
    pub samples: Vec<Sample>,
    /// Actual apsides flown after last burnout (radial speed crossing zero), in time order.
    pub apsides: Vec<Apsis>,
    /// Final state.
    pub end: Snapshot,
    /// Why it stopped.
    pub end_reason: EndReason,
    /// Where the flight itself came down, when it ended by impact.
    pub impact: Option<GroundPoint>,
    /// Every jettisoned stage, flown ballistically from its separation (empty unless
    /// [`super::FlyOptions::spent_stages`] is set).
    pub spent_stages: Vec<SpentStage>,
}

/// A flight's results without its lists: what [`super::Simulation::fly_into`] returns. The
/// events, trajectory rows, apsides and spent stages stay in the [`FlightBuffers`] it was flown
/// into ([`FlightBuffers::spent_stages`]; [`FlightBuffers::into_flight`] makes the whole
/// [`Flight`]). Every field is the [`Flight`] field of the same name.
#[derive(Clone, Copy, Debug)]
pub struct FlightCore {
    /// State at the last stage's burnout.
    pub burnout: Snapshot,
    /// Osculating elements at last burnout.
    pub elements: Elements,
    /// Highest altitude on the flown trajectory and its time, (m, s).
    pub max_altitude: (f64, f64),
    /// Maximum dynamic pressure and its time, (Pa, s) (zero unless tracked).
    pub max_dynamic_pressure: (f64, f64),
    /// Maximum Mach number and its time (zero unless tracked).
    pub max_mach: (f64, f64),
    /// Largest angle of attack off the launcher up to last burnout and its time, (rad, s).
    pub max_angle_of_attack: (f64, f64),
    /// Largest product of dynamic pressure and angle of attack and its time, (Pa·rad, s).
    pub max_q_alpha: (f64, f64),
    /// ΔV budget to last burnout.
    pub budget: Budget,
    /// Integrator work.
    pub stats: Stats,
    /// Final state.
    pub end: Snapshot,
    /// Why it stopped.
    pub end_reason: EndReason,
    /// Where the flight itself came down, when it ended by impact.
    pub impact: Option<GroundPoint>,
}

/// Storage a flight keeps its lists in (per-stage state, separations, events, trajectory rows,
/// apsides, spent stages), reusable from one flight to the next: a Monte Carlo worker flies
/// every run into the same set ([`super::Simulation::fly_into`]), which then allocates nothing
/// once the lists have grown to a flight's size. Each flight empties them first.
#[derive(Debug, Default)]
pub struct FlightBuffers {
    /// Ignition time (s) and mass (kg) of each stage.
    pub(super) ignition: Vec<(f64, f64)>,
    /// Stage k's held attitude, once captured.
    pub(super) held: Vec<Option<Vector3<f64>>>,
    /// Stage k's kick start pitch while its kick runs, rad.
    pub(super) kick_pitch0: Vec<Option<f64>>,
    /// Stage number (0-based), state and dry mass of every separation.
    pub(super) separations: Vec<(usize, Snapshot, f64)>,
    /// Events in time order, unnamed until [`FlightBuffers::into_flight`].
    pub(super) events: Vec<FlightEvent>,
    /// Trajectory rows.
    pub(super) samples: Vec<Sample>,
    /// Apsides after last burnout.
    pub(super) apsides: Vec<Apsis>,
    /// Spent stages and their recorder's scratch lists.
    pub(super) spent: SpentLists,
}

/// The spent stages of a flight and the lists their ballistic flights record into.
#[derive(Debug, Default)]
pub(super) struct SpentLists {
    /// The spent stages flown, in separation order.
    pub stages: Vec<SpentStage>,
    /// Scratch of each spent stage's recorder (its events and apsides are not kept; its
    /// trajectory rows move into the [`SpentStage`]).
    pub lists: ScratchLists,
}

/// A recorder's lists, as scratch.
#[derive(Debug, Default)]
pub(super) struct ScratchLists {
    pub events: Vec<FlightEvent>,
    pub samples: Vec<Sample>,
    pub apsides: Vec<Apsis>,
}

impl FlightBuffers {
    /// Empty buffers (they grow on the first flight).
    pub fn new() -> Self {
        Self::default()
    }

    /// Buffers with room for the per-stage lists of an `n`-stage vehicle (what one flight
    /// of it needs up front; the event list is reserved by the flight itself).
    pub(super) fn for_stages(n: usize) -> Self {
        FlightBuffers {
            ignition: Vec::with_capacity(n),
            held: Vec::with_capacity(n),
            kick_pitch0: Vec::with_capacity(n),
            separations: Vec::with_capacity(n),
            ..Self::default()
        }
    }

    /// The spent stages of the last flight flown into these buffers (empty unless
    /// [`super::FlyOptions::spent_stages`]).
    pub fn spent_stages(&self) -> &[SpentStage] {
        &self.spent.stages
    }

    /// The whole [`Flight`] of `core`, flown into these buffers: their lists move into it and
    /// the events get their names ([`EventKind`]'s `Display`).
    pub fn into_flight(self, core: FlightCore) -> Flight {
        let FlightBuffers {
            mut events,
            samples,
            apsides,
            spent,
            ..
        } = self;
        for e in &mut events {
            e.name = e.kind.to_string();
        }
        Flight {
            events,
            burnout: core.burnout,
            elements: core.elements,
            max_altitude: core.max_altitude,
            max_dynamic_pressure: core.max_dynamic_pressure,
            max_mach: core.max_mach,
            max_angle_of_attack: core.max_angle_of_attack,
            max_q_alpha: core.max_q_alpha,
            budget: core.budget,
            stats: core.stats,
            samples,
            apsides,
            end: core.end,
            end_reason: core.end_reason,
            impact: core.impact,
            spent_stages: spent.stages,
        }
    }
}

/// A point on the ground: where and when something came down, and how far from the site.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundPoint {
    /// Time since lift-off, s.
    pub time_s: f64,
    /// Latitude, rad (geocentric on the sphere, geodetic on WGS-84).
    pub latitude_rad: f64,
    /// Earth-fixed longitude, rad.
    pub longitude_rad: f64,
    /// Distance from the launch site along the surface, m: the great circle over the sphere
    /// of radius R_E, or the geodesic on WGS-84.
    pub range_m: f64,
}

impl GroundPoint {
    /// The ground point under snapshot `s`, with its range from the site at (`lat0`, `lon0`).
    pub fn under(s: &Snapshot, lat0_rad: f64, lon0_rad: f64) -> GroundPoint {
        let (la, lo) = (s.latitude_rad(), s.longitude_rad());
        GroundPoint {
            time_s: s.t,
            latitude_rad: la,
            longitude_rad: lo,
            range_m: match s.figure {
                Figure::Sphere => great_circle_m(lat0_rad, lon0_rad, la, lo),
                f => f.surface_distance_m(lat0_rad, lon0_rad, la, lo),
            },
        }
    }
}

/// Great-circle distance between two points on the sphere of radius R_E (haversine), m.
pub fn great_circle_m(lat1: f64, lon1: f64, lat2: f64, lon2: f64) -> f64 {
    let h = ((lat2 - lat1) / 2.0).sin().powi(2)
        + lat1.cos() * lat2.cos() * ((lon2 - lon1) / 2.0).sin().powi(2);
    2.0 * R_EARTH_M * h.sqrt().min(1.0).asin()
}

/// What became of a spent stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpentFate {
    /// It came down here.
    Impact(GroundPoint),
    /// Its osculating perigee at separation is above the orbit threshold: it is in orbit and
    /// was not flown.
    Orbit {
        /// Osculating perigee altitude, m.
        perigee_altitude_m: f64,
        /// Osculating apogee altitude, m.
        apogee_altitude_m: f64,
    },
    /// Still flying [`super::MAX_COAST_S`] after separation (a decaying orbit).
    NoImpact {
        /// When the flight was stopped, s since lift-off.
        time_s: f64,
    },
}

/// A jettisoned stage flown ballistically to impact.
#[derive(Clone, Debug, PartialEq)]
pub struct SpentStage {
    /// Stage number, 1-based.
    pub stage: usize,
    /// Its state at separation.
    pub separation: Snapshot,
    /// What became of it.
    pub fate: SpentFate,
    /// Its trajectory (empty unless sampling was asked for).
    pub samples: Vec<Sample>,
}

impl SpentStage {
    /// Its impact point, if it came down.
    pub fn impact(&self) -> Option<GroundPoint> {
        match self.fate {
            SpentFate::Impact(g) => Some(g),
            _ => None,
        }
    }
}
