//! Insertion tuning: the last stage's ignition delay (and, optionally, the launch elevation)
//! that meets a condition at last burnout, found by bracketing and Brent's methods instead of
//! the thesis's trial and error (`docs/model.md` §8–§9; the thesis lists "an algorithm that is not
//! trial and error" as future work).
//!
//! Every evaluation flies the mission to last burnout ([`Until::Burnout`]). A flight that ends
//! before last burnout is *infeasible* ([`FlightError::NoLiftoff`],
//! [`FlightError::ImpactBeforeBurnout`], [`FlightError::TimeLimitBeforeBurnout`]): root
//! searches treat it as a wall and bisect toward it, minimisations treat it as +∞. A broken
//! flight ([`FlightError::Integration`], [`FlightError::TransonicChatter`]) and input errors
//! are not infeasibility and stop the search with their own message. The feasible set between
//! two feasible points is assumed to be feasible. No solution is a [`TuneError`]; in the
//! nested elevation search an elevation whose delay has no solution is itself infeasible.
//!
//! # Method, per [`Rule`] (no grid of guesses anywhere)
//! - **Flight-path angle 0** (relative, the thesis's φ, or inertial): an outward search from the
//!   starting delay (the mission's value unless [`Options::start_delay_s`]) with steps of
//!   [`DELAY_STEP_S`] doubling each time, always continuing on the side whose last |φ| is the
//!   smaller, stops at the first sign change between neighbouring feasible points; Brent–Dekker
//!   then solves φ = 0 on that bracket to [`DELAY_XTOL_S`].
//! - **Maximal perigee**: a downhill walk from the start (doubling steps) until the perigee falls
//!   again brackets the maximum; Brent's minimisation of −perigee finishes it to
//!   [`DELAY_MIN_XTOL_S`].
//! - **Target perigee**: the maximal perigee first. A target above it has no solution (the error
//!   says how high the perigee can go); otherwise the target is met on both sides of the
//!   maximum (igniting earlier burns out climbing, later descending): the search expands from the
//!   maximum toward the starting delay's side first and solves the root there.
//! - **Target apogee**: the mirror image: the osculating apogee is lowest near a horizontal
//!   burnout, so the minimal apogee comes first, then a root beside it. The apogee is also low
//!   on the suborbital branches (a steep or a falling burnout), so its minimum is searched from
//!   the maximal perigee's delay (found first, as above), not from the start. The root is taken
//!   on −1/r_apogee = −(1 − e)/(r_p (1 + e)), which is continuous through an unbound orbit.
//!
//! With [`Options::also_elevation`] the search is nested 1-D in 1-D: for each launch elevation
//! the delay is solved as above (warm-started from the previous elevation's solution), and the
//! elevation is then chosen by the same 1-D machinery, in degrees with steps of
//! [`ELEVATION_STEP_DEG`] within [[`ELEVATION_MIN_DEG`], 90°]:
//! - φ = 0 rules: inner φ = 0, outer *maximal perigee* over elevation;
//! - maximal perigee: inner and outer maximal perigee (a maximum over both);
//! - target perigee: inner φ = 0, outer perigee = target (beside the maximum, as above);
//! - target apogee: inner φ = 0, outer apogee = target (outward root search from the mission's
//!   elevation).
//!
//! The functions here do no I/O and hold no shared state: [`solve_ignition_delay`] can be called
//! from many threads at once (Monte Carlo re-solves each dispersed run's own delay).

use std::cell::{Cell, RefCell};

use crate::consts::R_EARTH_M;
use crate::error::{Error, FlightError, Result, TuneError};
use crate::mission::Mission;
use crate::numerics::bracket::{
    bracket_sign_change, feasible_start, solve_bracket, solve_min, solve_target, Axis, Extremum,
    Memo, Target,
};
use crate::orbit::Elements;
use crate::sim::{Flight, FlightBuffers, FlyOptions, Formulation, Simulation, Until};

pub mod free;

/// First step of the outward searches in ignition delay, s.
pub const DELAY_STEP_S: f64 = 2.0;
/// Root tolerance in ignition delay, s (φ changes by ~0.5°/s near the VSB-30-3 solution, so
/// this is far below any physical meaning; it costs only a few extra flights).
pub const DELAY_XTOL_S: f64 = 1e-8;
/// Minimisation tolerance in ignition delay, s (the perigee is flat at its maximum).
pub const DELAY_MIN_XTOL_S: f64 = 1e-4;
/// How close to the edge of the feasible delays (impact before burnout) a search goes, s.
pub const DELAY_EDGE_TOL_S: f64 = 1e-3;
/// Default upper bound of the ignition delay, s.
pub const DEFAULT_MAX_DELAY_S: f64 = 3600.0;
/// First step of the outward searches in launch elevation, degrees.
pub const ELEVATION_STEP_DEG: f64 = 1.0;
/// Lowest launch elevation tried, degrees (the mission file requires > 0).
pub const ELEVATION_MIN_DEG: f64 = 0.5;
/// Root tolerance in launch elevation, degrees.
pub const ELEVATION_XTOL_DEG: f64 = 1e-7;
/// Minimisation tolerance in launch elevation, degrees.
pub const ELEVATION_MIN_XTOL_DEG: f64 = 1e-4;

/// What the tuned ignition delay must achieve at last burnout.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Flight-path angle of the Earth-relative velocity (the thesis's φ) equal to 0.
    FlightPathAngle,
    /// Flight-path angle of the inertial velocity equal to 0.
    FlightPathAngleInertial,
    /// Maximal osculating perigee altitude.
    MaxPerigee,
    /// Osculating perigee altitude equal to this, m.
    PerigeeAltitude(f64),
    /// Osculating apogee altitude equal to this, m.
    ApogeeAltitude(f64),
}

impl Rule {
    /// Reads a target as `vsb tune --target` takes it: `fpa`, `fpa-inertial`, `max-perigee`,
    /// `perigee-km=X` or `apogee-km=X` (X an altitude in km above −6000); `None` otherwise.
    pub fn parse(s: &str) -> Option<Rule> {
        let km = |v: &str| match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x > -6000.0 => Some(x * 1e3),
            _ => None,
        };
        let t = s.trim();
        match t {
            "fpa" => return Some(Rule::FlightPathAngle),
            "fpa-inertial" => return Some(Rule::FlightPathAngleInertial),
            "max-perigee" => return Some(Rule::MaxPerigee),
            _ => {}
        }
        if let Some(v) = t.strip_prefix("perigee-km=") {
            return km(v).map(Rule::PerigeeAltitude);
        }
        t.strip_prefix("apogee-km=")
            .and_then(km)
            .map(Rule::ApogeeAltitude)
    }

    /// A short description for reports, e.g. "relative flight-path angle 0 at last burnout".
    pub fn describe(&self) -> String {
        match self {
            Rule::FlightPathAngle => "relative flight-path angle φ = 0 at last burnout".into(),
            Rule::FlightPathAngleInertial => {
                "inertial flight-path angle = 0 at last burnout".into()
            }
            Rule::MaxPerigee => "maximal osculating perigee at last burnout".into(),
            Rule::PerigeeAltitude(h) => {
                format!("osculating perigee {:.3} km at last burnout", h / 1e3)
            }
            Rule::ApogeeAltitude(h) => {
                format!("osculating apogee {:.3} km at last burnout", h / 1e3)
            }
        }
    }

    fn validate(&self) -> Result<()> {
        match *self {
            Rule::PerigeeAltitude(h) | Rule::ApogeeAltitude(h)
                if !(h.is_finite() && h > -R_EARTH_M) =>
            {
                Err(Error::Invalid(format!(
                    "tune: the target altitude must be finite and above the Earth's centre \
                     (> {:.3} km) (got {} km)",
                    -R_EARTH_M / 1e3,
                    h / 1e3
                )))
            }
            _ => Ok(()),
        }
    }
}

/// How to search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Also tune the launch elevation (nested 1-D/1-D search, see the module docs).
    pub also_elevation: bool,
    /// Starting ignition delay, s (default: the mission's value).
    pub start_delay_s: Option<f64>,
    /// Largest ignition delay considered, s.
    pub max_delay_s: f64,
    /// Equations of motion of every flight.
    pub formulation: Formulation,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            also_elevation: false,
            start_delay_s: None,
            max_delay_s: DEFAULT_MAX_DELAY_S,
            formulation: Formulation::Cartesian,
        }
    }
}

/// A solved insertion.
#[derive(Clone, Debug)]
pub struct Tuned {
    /// The rule solved.
    pub rule: Rule,
    /// Index (0-based) of the stage whose ignition delay was tuned: the last one.
    pub stage_index: usize,
    /// Solved ignition delay of the last stage after the previous separation, s.
    pub ignition_delay_s: f64,
    /// The mission's own ignition delay of that stage, s.
    pub nominal_ignition_delay_s: f64,
    /// Solved launch elevation, degrees (`None` unless it was tuned).
    pub elevation_deg: Option<f64>,
    /// The mission's launch elevation, degrees.
    pub nominal_elevation_deg: f64,
    /// Relative flight-path angle at last burnout, degrees.
    pub flight_path_angle_deg: f64,
    /// Inertial flight-path angle at last burnout, degrees.
    pub flight_path_angle_inertial_deg: f64,
    /// Osculating elements at last burnout.
    pub elements: Elements,
    /// The flight to last burnout at the solution.
    pub flight: Flight,
    /// Flights evaluated by the whole search (including the last one).
    pub evaluations: usize,
    /// The mission with the solved value(s) substituted.
    pub mission: Mission,
}

/// Solves the last stage's ignition delay for `rule` with default [`Options`] (start from the
/// mission's value, elevation fixed). No I/O, no shared state: safe to call from many threads.
pub fn solve_ignition_delay(mission: &Mission, rule: &Rule) -> Result<Tuned> {
    tune(mission, rule, &Options::default())
}

/// Tolerance of the warm-started guided solve ([`solve_ignition_delay_warm`]) on the
/// estimated error of the ignition delay it returns, s. The osculating perigee and apogee of a
/// dispersed VSB-30-3 move by up to 75 km per second of delay at its solution (measured, README
/// "Benchmarks"), so 1e-4 s is ≲ 8 m of orbit and 5e-5° of φ: a few per cent of the narrowest
/// half-width of a percentile's 95 % confidence interval in a 10⁴-run guided study (0.25 km,
/// the perigee's 95th percentile), and a thousandth of what the last stage's own 0.1 s
/// sequencer dispersion does.
pub const DELAY_WARM_XTOL_S: f64 = 1e-4;
/// Most flights the warm-started solve flies before it falls back to the full search.
pub const WARM_MAX_FLIGHTS: usize = 5;
/// Half-step of the central differences giving the nominal dφ/d(delay) and d²φ/d(delay)², s
/// (of the order of the first Newton step of a dispersed run).
pub const WARM_DIFF_STEP_S: f64 = 1.0;
/// Safety factor on the secant's error estimate |C|·|e₀|·|e₁| with C = φ''/(2φ') taken from
/// the nominal (the dispersed VSB-30-3 runs' own C, measured from their third secant step,
/// lies within ×1.6 of it).
pub const WARM_ERROR_SAFETY: f64 = 2.0;

/// Where a dispersed run's guidance solve starts ([`solve_ignition_delay_warm`]): the nominal
/// mission's φ = 0 ignition delay, the slope of φ (relative flight-path angle at last burnout)
/// in that delay there and its curvature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmStart {
    /// The nominal φ = 0 ignition delay of the last stage, s.
    pub delay_s: f64,
    /// dφ/d(delay) at it, rad/s (central difference, [`WARM_DIFF_STEP_S`]).
    pub slope_rad_per_s: f64,
    /// d²φ/d(delay)² at it, rad/s² (second difference, [`WARM_DIFF_STEP_S`]).
    pub curvature_rad_per_s2: f64,
}

impl WarmStart {
    /// Solves `m` (the nominal mission) for φ = 0 ([`solve_ignition_delay`]) and measures the
    /// slope and curvature there (two more flights). An error when the nominal has no solution
    /// or a flight beside it does not reach burnout.
    pub fn nominal(m: &Mission) -> Result<WarmStart> {
        let t = solve_ignition_delay(m, &Rule::FlightPathAngle)?;
        let d = t.ignition_delay_s;
        let h = WARM_DIFF_STEP_S.min(d);
        let mut trial = Simulation::new(m.clone());
        let mut buf = FlightBuffers::new();
        let mut phi = |x: f64| -> Result<f64> {
            phi_at(&mut trial, &mut buf, t.stage_index, x)?.ok_or_else(|| {
                warm_err(
                    m,
                    format!("the flight at {x} s beside the nominal solution {d} s"),
                )
            })
        };
        let (lo, mid, hi) = (
            phi(d - h)?,
            t.flight.burnout.flight_path_angle_rad(),
            phi(d + h)?,
        );
        let slope = (hi - lo) / (2.0 * h);
        let curvature = (hi - 2.0 * mid + lo) / (h * h);
        if !(slope.is_finite() && slope != 0.0 && curvature.is_finite()) {
            return Err(warm_err(
                m,
                format!("no usable slope of φ at the nominal solution {d} s ({slope} rad/s)"),
            ));
        }
        Ok(WarmStart {
            delay_s: d,
            slope_rad_per_s: slope,
            curvature_rad_per_s2: curvature,
        })
    }
}

fn warm_err(m: &Mission, what: String) -> Error {
    TuneError::Unreachable(format!(
        "{}: no warm start for the guidance: {what}",
        m.name
    ))
    .into()
}

/// φ (relative flight-path angle at last burnout, rad) of `sim`'s mission with stage `k`'s
/// ignition delay set to `d` (in place: `sim` is a scratch, rebuilt for it, and flown into
/// `buf`, so a trial allocates nothing); `None` when the flight ends before last burnout.
fn phi_at(sim: &mut Simulation, buf: &mut FlightBuffers, k: usize, d: f64) -> Result<Option<f64>> {
    sim.mission.set_ignition_delay(k, d)?;
    sim.rebuild();
    let f = feasible(sim.fly_into(&burnout_options(Formulation::Cartesian), buf))?;
    Ok(f.map(|f| f.burnout.flight_path_angle_rad()))
}

/// The last stage's φ = 0 ignition delay of `mission` (a guided run's model), started from a
/// nearby solution `w` (the nominal's): one Newton step with the nominal slope, then secant
/// steps, each a flight, until the secant's error estimate (×[`WARM_ERROR_SAFETY`], with the
/// nominal curvature) of its next point is at most [`DELAY_WARM_XTOL_S`] — that point is
/// returned, unflown; two flights for almost every dispersed VSB-30-3. Any flight that fails
/// or ends before burnout, a secant slope not within a factor 4 of the nominal's, or no
/// convergence within [`WARM_MAX_FLIGHTS`] flights falls back to the full search
/// ([`solve_ignition_delay`]), so every mission that solves there solves here.
pub fn solve_ignition_delay_warm(mission: &Mission, w: &WarmStart) -> Result<WarmSolved> {
    let mut sim = Simulation::new(mission.clone());
    solve_ignition_delay_warm_in(&mut sim, w, &mut FlightBuffers::new())
}

/// [`solve_ignition_delay_warm`] of `sim`'s mission, its trial flights flown by `sim` itself
/// (its last stage's delay changed in place, then restored) into `buf`: what a Monte Carlo
/// worker calls with its scratch, so the warm iteration allocates nothing (the full search it
/// may fall back to does).
pub fn solve_ignition_delay_warm_in(
    sim: &mut Simulation,
    w: &WarmStart,
    buf: &mut FlightBuffers,
) -> Result<WarmSolved> {
    let flights = Cell::new(0);
    let k = sim.mission.vehicle.stages.len().saturating_sub(1);
    let d0 = sim.mission.vehicle.stages[k].ignition_delay_s;
    let found = warm_secant(sim, buf, w, &flights);
    // The mission's own delay back (the full search starts from it).
    sim.mission.vehicle.stages[k].ignition_delay_s = d0;
    sim.rebuild();
    match found {
        Some(d) => Ok(WarmSolved {
            ignition_delay_s: d,
            flights: flights.get(),
            fell_back: false,
        }),
        None => {
            let t = solve_ignition_delay(&sim.mission, &Rule::FlightPathAngle)?;
            Ok(WarmSolved {
                ignition_delay_s: t.ignition_delay_s,
                flights: flights.get() + t.evaluations,
                fell_back: true,
            })
        }
    }
}

/// What [`solve_ignition_delay_warm`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmSolved {
    /// The φ = 0 ignition delay of the last stage, s.
    pub ignition_delay_s: f64,
    /// Flights flown (the warm iteration's and, after a fall-back, the full search's).
    pub flights: usize,
    /// Whether the warm iteration gave up and the full search solved it.
    pub fell_back: bool,
}

/// The secant iteration of [`solve_ignition_delay_warm`]; `None` to fall back.
fn warm_secant(
    sim: &mut Simulation,
    buf: &mut FlightBuffers,
    w: &WarmStart,
    flights: &Cell<usize>,
) -> Option<f64> {
    let n = sim.mission.vehicle.stages.len();
    if n < 2 || !(w.delay_s.is_finite() && w.slope_rad_per_s.is_finite()) {
        return None;
    }
    let k = n - 1;
    let valid = |x: f64| x.is_finite() && (0.0..=DEFAULT_MAX_DELAY_S).contains(&x);
    let mut phi = |x: f64| {
        flights.set(flights.get() + 1);
        phi_at(sim, buf, k, x).ok().flatten()
    };
    let (mut x0, mut f0) = (w.delay_s, phi(w.delay_s)?);
    if f0 == 0.0 {
        return Some(x0);
    }
    let mut x1 = x0 - f0 / w.slope_rad_per_s;
    for _ in 1..WARM_MAX_FLIGHTS {
        if !valid(x1) || x1.to_bits() == x0.to_bits() {
            return None;
        }
        let f1 = phi(x1)?;
        if f1 == 0.0 {
            return Some(x1);
        }
        let s = (f1 - f0) / (x1 - x0);
        let ratio = s / w.slope_rad_per_s;
        if !(0.25..=4.0).contains(&ratio) {
            return None;
        }
        let x2 = x1 - f1 / s;
        // The secant's error: e₂ ≈ C·e₀·e₁, C = φ''/(2φ'), with e₀ ≈ x1 − x0 and e₁ ≈ x2 − x1.
        let c = (w.curvature_rad_per_s2 / (2.0 * w.slope_rad_per_s)).abs();
        let estimate = WARM_ERROR_SAFETY * c * (x1 - x0).abs() * (x2 - x1).abs();
        // Accepted in the superlinear regime only: the step shrank at least tenfold.
        if estimate <= DELAY_WARM_XTOL_S && (x2 - x1).abs() <= 0.1 * (x1 - x0).abs() {
            return valid(x2).then_some(x2);
        }
        (x0, f0, x1) = (x1, f1, x2);
    }
    None
}

/// Solves the last stage's ignition delay (and the launch elevation if asked) for `rule`.
///
/// Errors: [`Error::Invalid`] for a mission with a single stage or options out of range;
/// [`Error::Tune`] when no solution exists (the message says what was reachable);
/// [`Error::Flight`] with [`FlightError::Integration`] or [`FlightError::TransonicChatter`]
/// when a flight is broken (never reported as "no solution").
pub fn tune(mission: &Mission, rule: &Rule, opts: &Options) -> Result<Tuned> {
    rule.validate()?;
    let n = mission.vehicle.stages.len();
    if n < 2 {
        return Err(Error::Invalid(format!(
            "{}: tuning needs at least two stages (the first ignites at liftoff; only a later \
             stage's ignition delay can be tuned)",
            mission.name
        )));
    }
    let k = n - 1;
    let nominal_delay = mission.vehicle.stages[k].ignition_delay_s;
    if !(opts.max_delay_s.is_finite() && opts.max_delay_s > 0.0) {
        return Err(Error::Invalid(format!(
            "tune: the largest ignition delay must be > 0 s (got {})",
            opts.max_delay_s
        )));
    }
    let start = opts.start_delay_s.unwrap_or(nominal_delay);
    if !(start.is_finite() && (0.0..=opts.max_delay_s).contains(&start)) {
        return Err(Error::Invalid(format!(
            "tune: the starting ignition delay must be in [0, {}] s (got {start})",
            opts.max_delay_s
        )));
    }
    let ctx = Ctx {
        mission,
        stage: k,
        formulation: opts.formulation,
        count: Cell::new(0),
        delay_axis: Axis {
            lo: 0.0,
            hi: opts.max_delay_s,
            step: DELAY_STEP_S,
            edge_tol: DELAY_EDGE_TOL_S,
            root_xtol: DELAY_XTOL_S,
            min_xtol: DELAY_MIN_XTOL_S,
        },
    };
    let nominal_elevation_deg = mission.elevation_rad.to_degrees();
    let (delay, elevation, flight) = if opts.also_elevation {
        let (e, d, f) = ctx.solve_with_elevation(rule, start, nominal_elevation_deg)?;
        (d, Some(e), f)
    } else {
        let (d, f) = ctx.solve_delay(rule, start, nominal_elevation_deg)?;
        (d, None, f)
    };
    let mut tuned_mission = mission.clone().with_ignition_delay(k, delay)?;
    if let Some(e) = elevation {
        tuned_mission = tuned_mission.with_elevation_deg(e)?;
    }
    Ok(Tuned {
        rule: *rule,
        stage_index: k,
        ignition_delay_s: delay,
        nominal_ignition_delay_s: nominal_delay,
        elevation_deg: elevation,
        nominal_elevation_deg,
        flight_path_angle_deg: flight.burnout.flight_path_angle_rad().to_degrees(),
        flight_path_angle_inertial_deg: flight
            .burnout
            .flight_path_angle_inertial_rad()
            .to_degrees(),
        elements: flight.elements,
        flight,
        evaluations: ctx.count.get(),
        mission: tuned_mission,
    })
}

/// The mission file `original` with the solved value(s) of `tuned` substituted: the last
/// `[[stage]]`'s `ignition_delay_s` and, if tuned, `[launch] elevation_deg`. Everything else —
/// comments, layout, key order — is kept; the substituted values keep their trailing comments,
/// with a note of the previous value appended. Values are written in full precision, so the
/// file flies to the same solution.
pub fn tuned_mission_text(original: &str, tuned: &Tuned) -> Result<String> {
    let mut doc: toml_edit::DocumentMut = original.parse().map_err(|e: toml_edit::TomlError| {
        Error::Invalid(format!(
            "the mission text does not parse as TOML: {}",
            e.to_string().trim_end()
        ))
    })?;
    let why = match tuned.rule {
        Rule::FlightPathAngle => "fpa".to_string(),
        Rule::FlightPathAngleInertial => "fpa-inertial".to_string(),
        Rule::MaxPerigee => "max-perigee".to_string(),
        Rule::PerigeeAltitude(h) => format!("perigee-km={}", h / 1e3),
        Rule::ApogeeAltitude(h) => format!("apogee-km={}", h / 1e3),
    } + if tuned.elevation_deg.is_some() {
        " --also-elevation"
    } else {
        ""
    };
    let stages = doc
        .get_mut("stage")
        .and_then(|s| s.as_array_of_tables_mut())
        .ok_or_else(|| {
            Error::Invalid(
                "the mission text has no [[stage]] tables to rewrite (inline stage arrays are \
                 not rewritten)"
                    .into(),
            )
        })?;
    if stages.len() != tuned.mission.vehicle.stages.len() {
        return Err(Error::Invalid(format!(
            "the mission text has {} [[stage]] tables but the tuned mission has {} stages",
            stages.len(),
            tuned.mission.vehicle.stages.len()
        )));
    }
    let last = stages
        .get_mut(tuned.stage_index)
        .ok_or_else(|| Error::Invalid("no last [[stage]] table".into()))?;
    set_keeping_comment(
        last,
        "ignition_delay_s",
        tuned.ignition_delay_s,
        &format!(
            "vsb tune --target {why}: was {}",
            tuned.nominal_ignition_delay_s
        ),
    )?;
    if let Some(e) = tuned.elevation_deg {
        let launch = doc
            .get_mut("launch")
            .and_then(|l| l.as_table_like_mut())
            .ok_or_else(|| Error::Invalid("the mission text has no [launch] table".into()))?;
        set_keeping_comment(
            launch,
            "elevation_deg",
            e,
            &format!(
                "vsb tune --target {why}: was {}",
                tuned.nominal_elevation_deg
            ),
        )?;
    }
    Ok(doc.to_string())
}

/// Sets `key = x` in `table`, keeping the old value's decoration and appending `note` to its
/// trailing comment (or adding one).
fn set_keeping_comment(
    table: &mut dyn toml_edit::TableLike,
    key: &str,
    x: f64,
    note: &str,
) -> Result<()> {
    let mut value = toml_edit::Value::from(x);
    match table.get_mut(key) {
        Some(item) => {
            let old = item.as_value_mut().ok_or_else(|| {
                Error::Invalid(format!("`{key}` in the mission text is not a value"))
            })?;
            let prefix = old.decor().prefix().and_then(|p| p.as_str()).unwrap_or(" ");
            let suffix = old.decor().suffix().and_then(|s| s.as_str()).unwrap_or("");
            let suffix = if suffix.contains('#') {
                format!("{}; {note}", suffix.trim_end())
            } else {
                format!("  # {note}")
            };
            value.decor_mut().set_prefix(prefix.to_string());
            value.decor_mut().set_suffix(suffix);
            *old = value;
        }
        None => {
            value.decor_mut().set_prefix(" ");
            value.decor_mut().set_suffix(format!("  # {note}"));
            table.insert(key, toml_edit::Item::Value(value));
        }
    }
    Ok(())
}

/// What a search saw, for the no-solution message.
#[derive(Clone, Copy, Debug)]
struct Seen {
    x: (f64, f64),
    v: (f64, f64),
    infeasible: usize,
}

impl Seen {
    fn new() -> Self {
        Seen {
            x: (f64::INFINITY, f64::NEG_INFINITY),
            v: (f64::INFINITY, f64::NEG_INFINITY),
            infeasible: 0,
        }
    }
    fn note(&mut self, x: f64, v: Option<f64>) {
        match v {
            Some(v) => {
                self.x = (self.x.0.min(x), self.x.1.max(x));
                self.v = (self.v.0.min(v), self.v.1.max(v));
            }
            None => self.infeasible += 1,
        }
    }
    fn feasible(&self) -> bool {
        self.x.0 <= self.x.1
    }
}

/// |x| < tol, false for NaN.
fn within(x: f64, tol: f64) -> bool {
    x.abs() < tol
}

/// The error for a flight inside a root bracket that impacts although both ends reach last
/// burnout (the search assumes the feasible delays between two feasible ones are feasible).
fn impact_inside(x: f64, (a, b): (f64, f64)) -> Error {
    TuneError::ImpactInsideBracket { x, a, b }.into()
}

/// What one rule measures on a flight.
fn fpa_rad(f: &Flight, inertial: bool) -> f64 {
    if inertial {
        f.burnout.flight_path_angle_inertial_rad()
    } else {
        f.burnout.flight_path_angle_rad()
    }
}

fn perigee_m(f: &Flight) -> f64 {
    f.elements.perigee_altitude_m()
}

/// −1/r_apogee, continuous through e = 1 (an unbound orbit gives ≥ 0, above every bound one).
fn neg_inv_apogee(f: &Flight) -> f64 {
    let el = &f.elements;
    -(1.0 - el.eccentricity) / (el.perigee_radius_m * (1.0 + el.eccentricity))
}

fn neg_inv_radius(altitude_m: f64) -> f64 {
    -1.0 / (R_EARTH_M + altitude_m)
}

fn apogee_km_of_neg_inv(q: f64) -> String {
    if q >= 0.0 {
        "unbound".into()
    } else {
        format!("{:.3} km", (-1.0 / q - R_EARTH_M) / 1e3)
    }
}

/// Flies `m` to last burnout; `None` when the flight ends first (infeasible), an error for a
/// broken flight.
fn fly_to_burnout(m: Mission, formulation: Formulation) -> Result<Option<Flight>> {
    feasible(Simulation::new(m).fly(&burnout_options(formulation)))
}

/// The options of a flight to last burnout, nothing else tracked.
fn burnout_options(formulation: Formulation) -> FlyOptions {
    FlyOptions {
        formulation,
        until: Until::Burnout,
        sample_dt_s: None,
        track_extrema: false,
        spent_stages: false,
    }
}

/// A flight's result as the search sees it: `None` when it ended before last burnout
/// (infeasible), an error for a broken flight.
fn feasible<T>(flight: Result<T>) -> Result<Option<T>> {
    match flight {
        Ok(f) => Ok(Some(f)),
        // Exhaustive on purpose: a new flight failure must be classified here.
        Err(Error::Flight(e)) => match e {
            // Ended before last burnout: this point is infeasible.
            FlightError::NoLiftoff { .. }
            | FlightError::ImpactBeforeBurnout { .. }
            | FlightError::TimeLimitBeforeBurnout { .. } => Ok(None),
            // A broken flight: an error, never "unreachable".
            FlightError::Integration { .. } | FlightError::TransonicChatter { .. } => Err(e.into()),
        },
        Err(e) => Err(e),
    }
}

/// The search's shared context: the base mission and the flight counter.
struct Ctx<'m> {
    mission: &'m Mission,
    stage: usize,
    formulation: Formulation,
    count: Cell<usize>,
    delay_axis: Axis,
}

impl Ctx<'_> {
    /// Flies to last burnout; `None` when the flight ends first (infeasible).
    fn fly(&self, delay_s: f64, elevation_deg: f64) -> Result<Option<Flight>> {
        self.count.set(self.count.get() + 1);
        let m = self
            .mission
            .clone()
            .with_ignition_delay(self.stage, delay_s)?
            .with_elevation_deg(elevation_deg)?;
        fly_to_burnout(m, self.formulation)
    }

    fn no_solution(&self, what: String) -> Error {
        TuneError::Unreachable(format!(
            "{}: no stage-{} ignition delay {what}",
            self.mission.name,
            self.stage + 1
        ))
        .into()
    }

    /// Solves the delay at a fixed elevation: (delay, flight at it).
    fn solve_delay(&self, rule: &Rule, start: f64, elevation_deg: f64) -> Result<(f64, Flight)> {
        let memo: Memo<Flight> = Memo::new();
        let seen = RefCell::new(Seen::new());
        let axis = self.delay_axis;
        let flight_at = |d: f64| memo.get(d, |d| self.fly(d, elevation_deg));
        let measure = |d: f64, m: &dyn Fn(&Flight) -> f64| -> Result<Option<f64>> {
            let v = flight_at(d)?.map(|f| m(&f));
            seen.borrow_mut().note(d, v);
            Ok(v)
        };
        let at_elevation = if (elevation_deg - self.mission.elevation_rad.to_degrees()).abs() > 0.0
        {
            format!(" at launch elevation {elevation_deg:.6}°")
        } else {
            String::new()
        };
        let infeasible_note = |s: &Seen| {
            if s.infeasible > 0 {
                format!(
                    " ({} of the flights tried impacted before last burnout)",
                    s.infeasible
                )
            } else {
                String::new()
            }
        };
        let solved = match *rule {
            Rule::FlightPathAngle | Rule::FlightPathAngleInertial => {
                let inertial = matches!(rule, Rule::FlightPathAngleInertial);
                let mut g = |d: f64| measure(d, &|f: &Flight| fpa_rad(f, inertial));
                let frame = if inertial { "inertial" } else { "relative" };
                let Some((x0, g0, walls)) = feasible_start(&mut g, start, &axis)? else {
                    return Err(self.no_solution(format!(
                        "in [0, {}] s reaches last burnout{at_elevation}",
                        axis.hi
                    )));
                };
                let br = bracket_sign_change(&mut g, (x0, g0), &axis, &[1.0, -1.0], walls)?;
                let Some(br) = br else {
                    let s = *seen.borrow();
                    return Err(self.no_solution(format!(
                        "gives a {frame} flight-path angle of 0 at last burnout{at_elevation}: \
                         over the delays tried, {:.3}–{:.3} s, it stays between {:.4}° and \
                         {:.4}°{}",
                        s.x.0,
                        s.x.1,
                        s.v.0.to_degrees(),
                        s.v.1.to_degrees(),
                        infeasible_note(&s)
                    )));
                };
                let d = solve_bracket(&mut g, br, axis.root_xtol, &impact_inside)?;
                let res = g(d)?.unwrap_or(f64::NAN);
                // A sign change without a root (a jump) would leave a residual.
                if !within(res, 1e-6) {
                    return Err(self.no_solution(format!(
                        "gives a {frame} flight-path angle of 0{at_elevation}: it jumps across 0 \
                         at {d} s (residual {:.3e}°)",
                        res.to_degrees()
                    )));
                }
                d
            }
            Rule::MaxPerigee => {
                let mut f = |d: f64| measure(d, &|f: &Flight| -perigee_m(f));
                match solve_min(&mut f, start, &axis)? {
                    Some(d) => d,
                    None => {
                        return Err(self.no_solution(format!(
                            "in [0, {}] s reaches last burnout{at_elevation}",
                            axis.hi
                        )))
                    }
                }
            }
            Rule::PerigeeAltitude(h) => {
                let mut q = |d: f64| measure(d, &perigee_m);
                match solve_target(
                    &mut q,
                    h,
                    Extremum::Max,
                    (start, start),
                    &axis,
                    &impact_inside,
                )? {
                    Target::Solved(d) => {
                        let res = q(d)?.unwrap_or(f64::NAN) - h;
                        if !within(res, 1.0) {
                            return Err(self.no_solution(format!(
                                "gives a perigee of {:.3} km{at_elevation}: the perigee jumps \
                                 across it at {d} s (residual {res:.3} m)",
                                h / 1e3
                            )));
                        }
                        d
                    }
                    Target::Unreachable(x, q) => {
                        return Err(self.no_solution(format!(
                            "gives an osculating perigee of {:.3} km at last burnout\
                             {at_elevation}: the highest reachable is {:.3} km, at a delay of \
                             {x:.4} s",
                            h / 1e3,
                            q / 1e3
                        )))
                    }
                    Target::NotFound | Target::Infeasible => {
                        let s = *seen.borrow();
                        return Err(self.no_solution(format!(
                            "gives an osculating perigee of {:.3} km at last burnout\
                             {at_elevation}: over the delays tried, {:.3}–{:.3} s, it stays \
                             between {:.3} and {:.3} km{}",
                            h / 1e3,
                            s.x.0,
                            s.x.1,
                            s.v.0 / 1e3,
                            s.v.1 / 1e3,
                            infeasible_note(&s)
                        )));
                    }
                }
            }
            Rule::ApogeeAltitude(h) => {
                // The apogee is also low on the suborbital branches (a near-vertical or a
                // falling burnout): look for its minimum from the insertion, the perigee's
                // maximum, not from an arbitrary start.
                let mut neg_hp = |d: f64| measure(d, &|f: &Flight| -perigee_m(f));
                let from = solve_min(&mut neg_hp, start, &axis)?.unwrap_or(start);
                *seen.borrow_mut() = Seen::new();
                let mut q = |d: f64| measure(d, &neg_inv_apogee);
                let qt = neg_inv_radius(h);
                match solve_target(
                    &mut q,
                    qt,
                    Extremum::Min,
                    (from, start),
                    &axis,
                    &impact_inside,
                )? {
                    Target::Solved(d) => {
                        let res = q(d)?.unwrap_or(f64::NAN) - qt;
                        // 1 m in apogee radius is ≈ 2.2e-14 m⁻¹ in −1/r at 6800 km.
                        if !within(res, 1.0 / (R_EARTH_M + h).powi(2)) {
                            return Err(self.no_solution(format!(
                                "gives an apogee of {:.3} km{at_elevation}: the apogee jumps \
                                 across it at {d} s",
                                h / 1e3
                            )));
                        }
                        d
                    }
                    Target::Unreachable(x, q) => {
                        return Err(self.no_solution(format!(
                            "gives an osculating apogee of {:.3} km at last burnout\
                             {at_elevation}: the lowest reachable is {}, at a delay of {x:.4} s",
                            h / 1e3,
                            apogee_km_of_neg_inv(q)
                        )))
                    }
                    Target::NotFound | Target::Infeasible => {
                        let s = *seen.borrow();
                        return Err(self.no_solution(format!(
                            "gives an osculating apogee of {:.3} km at last burnout\
                             {at_elevation}: over the delays tried, {:.3}–{:.3} s, it stays \
                             between {} and {}{}",
                            h / 1e3,
                            s.x.0,
                            s.x.1,
                            apogee_km_of_neg_inv(s.v.0),
                            apogee_km_of_neg_inv(s.v.1),
                            infeasible_note(&s)
                        )));
                    }
                }
            }
        };
        if !seen.borrow().feasible() {
            return Err(self.no_solution(format!(
                "in [0, {}] s reaches last burnout{at_elevation}",
                axis.hi
            )));
        }
        let flight = flight_at(solved)?.ok_or_else(|| {
            self.no_solution(format!(
                "was found: the solution {solved} s impacts before last burnout"
            ))
        })?;
        Ok((solved, flight))
    }

    /// Solves elevation and delay: (elevation in degrees, delay, flight).
    fn solve_with_elevation(
        &self,
        rule: &Rule,
        start_delay: f64,
        start_elevation: f64,
    ) -> Result<(f64, f64, Flight)> {
        let inner_rule = match rule {
            Rule::FlightPathAngleInertial => Rule::FlightPathAngleInertial,
            Rule::MaxPerigee => Rule::MaxPerigee,
            _ => Rule::FlightPathAngle,
        };
        let axis = Axis {
            lo: ELEVATION_MIN_DEG,
            hi: 90.0,
            step: ELEVATION_STEP_DEG,
            edge_tol: 1e-3,
            root_xtol: ELEVATION_XTOL_DEG,
            min_xtol: ELEVATION_MIN_XTOL_DEG,
        };
        let memo: Memo<(f64, Flight)> = Memo::new();
        let warm = Cell::new(start_delay);
        let seen = RefCell::new(Seen::new());
        let inner = |e: f64| {
            memo.get(e, |e| match self.solve_delay(&inner_rule, warm.get(), e) {
                Ok((d, f)) => {
                    warm.set(d);
                    Ok(Some((d, f)))
                }
                // No delay solves the rule at this elevation: the elevation is infeasible.
                Err(Error::Tune(_)) => Ok(None),
                Err(err) => Err(err),
            })
        };
        let measure = |e: f64, m: &dyn Fn(&Flight) -> f64| -> Result<Option<f64>> {
            let v = inner(e)?.map(|(_, f)| m(&f));
            seen.borrow_mut().note(e, v);
            Ok(v)
        };
        let what = format!("({} for each elevation)", inner_rule.describe());
        let none = |msg: String| -> Error {
            TuneError::Unreachable(format!(
                "{}: no launch elevation and stage-{} ignition delay {msg} {what}",
                self.mission.name,
                self.stage + 1
            ))
            .into()
        };
        let e = match *rule {
            Rule::FlightPathAngle | Rule::FlightPathAngleInertial | Rule::MaxPerigee => {
                let mut f = |e: f64| measure(e, &|f: &Flight| -perigee_m(f));
                solve_min(&mut f, start_elevation, &axis)?.ok_or_else(|| {
                    none(format!(
                        "in [{ELEVATION_MIN_DEG}°, 90°] reaches last burnout"
                    ))
                })?
            }
            Rule::PerigeeAltitude(h) => {
                let mut q = |e: f64| measure(e, &perigee_m);
                let se = start_elevation;
                match solve_target(&mut q, h, Extremum::Max, (se, se), &axis, &impact_inside)? {
                    Target::Solved(e) => e,
                    Target::Unreachable(x, q) => {
                        return Err(none(format!(
                            "gives an osculating perigee of {:.3} km: the highest reachable is \
                             {:.3} km, at an elevation of {x:.4}°",
                            h / 1e3,
                            q / 1e3
                        )))
                    }
                    Target::NotFound | Target::Infeasible => {
                        return Err(none(format!(
                            "gives an osculating perigee of {:.3} km",
                            h / 1e3
                        )))
                    }
                }
            }
            Rule::ApogeeAltitude(h) => {
                let qt = neg_inv_radius(h);
                let mut g = |e: f64| Ok(measure(e, &neg_inv_apogee)?.map(|v| v - qt));
                let br = match feasible_start(&mut g, start_elevation, &axis)? {
                    Some((x0, g0, walls)) => {
                        bracket_sign_change(&mut g, (x0, g0), &axis, &[1.0, -1.0], walls)?
                    }
                    None => None,
                };
                match br {
                    Some(br) => solve_bracket(&mut g, br, axis.root_xtol, &impact_inside)?,
                    None => {
                        let s = *seen.borrow();
                        return Err(none(format!(
                            "gives an osculating apogee of {:.3} km: over the elevations \
                             tried, {:.3}–{:.3}°, it stays between {} and {}",
                            h / 1e3,
                            s.x.0,
                            s.x.1,
                            apogee_km_of_neg_inv(s.v.0),
                            apogee_km_of_neg_inv(s.v.1)
                        )));
                    }
                }
            }
        };
        let (d, f) = inner(e)?.ok_or_else(|| {
            none(format!(
                "was found: the inner solve fails at the solved elevation {e}°"
            ))
        })?;
        Ok((e, d, f))
    }
}
