//! The range rules ([`Rule`], [`limits`]) shared by the file validation, the checked setters
//! and the Monte Carlo, and the [`Check`] that collects every violation of a file.

use super::file::Numbers;
use super::MIN_INITIAL_SPEED_M_S;

/// A range rule on one value. The file validation, the checked setters
/// ([`Mission::with_integrator`](super::Mission::with_integrator), …) and the Monte Carlo's dispersed values all use the same
/// rules (see [`limits`]), so a value is accepted or refused the same way wherever it comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    /// Any finite number.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// In [lo, hi].
    Closed(f64, f64),
    /// In (lo, hi).
    Open(f64, f64),
    /// In (lo, hi].
    HalfOpen(f64, f64),
    /// ≥ the bound, shown with the unit.
    AtLeast(f64, &'static str),
}

/// A bound as shown in messages: plain decimals, exponent form for very small or large ones
/// (`1e-14`, not `0.00000000000001`).
pub(crate) fn show_bound(x: f64) -> String {
    if x != 0.0 && x.is_finite() && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

impl Rule {
    /// Whether `x` satisfies the rule.
    pub fn holds(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Rule::Finite => true,
                Rule::Positive => x > 0.0,
                Rule::NonNegative => x >= 0.0,
                Rule::Closed(lo, hi) => x >= lo && x <= hi,
                Rule::Open(lo, hi) => x > lo && x < hi,
                Rule::HalfOpen(lo, hi) => x > lo && x <= hi,
                Rule::AtLeast(lo, _) => x >= lo,
            }
    }

    /// The interval the rule allows, its ends open or closed as the rule says (only the
    /// ends' values: used to tell how often a dispersed draw leaves it).
    pub fn interval(self) -> (f64, f64) {
        let inf = f64::INFINITY;
        match self {
            Rule::Finite => (-inf, inf),
            Rule::Positive | Rule::NonNegative => (0.0, inf),
            Rule::Closed(lo, hi) | Rule::Open(lo, hi) | Rule::HalfOpen(lo, hi) => (lo, hi),
            Rule::AtLeast(lo, _) => (lo, inf),
        }
    }

    /// What the rule demands, e.g. `must be in (0, 90]`.
    pub fn describe(self) -> String {
        let b = show_bound;
        match self {
            Rule::Finite => "must be a finite number".into(),
            Rule::Positive => "must be > 0".into(),
            Rule::NonNegative => "must be ≥ 0".into(),
            Rule::Closed(lo, hi) => format!("must be in [{}, {}]", b(lo), b(hi)),
            Rule::Open(lo, hi) => format!("must be in ({}, {})", b(lo), b(hi)),
            Rule::HalfOpen(lo, hi) => format!("must be in ({}, {}]", b(lo), b(hi)),
            Rule::AtLeast(lo, unit) => format!("must be ≥ {}{unit}", b(lo)),
        }
    }

    /// `Ok(x)`, or `"{key} must … (got x)"`.
    pub fn check(self, key: &str, x: f64) -> std::result::Result<f64, String> {
        if self.holds(x) {
            Ok(x)
        } else {
            Err(format!("{key} {} (got {})", self.describe(), show_bound(x)))
        }
    }
}

/// The rules of the values that can be changed after validation (checked setters,
/// dispersions), each stated once.
pub mod limits {
    use super::{Rule, MIN_INITIAL_SPEED_M_S};
    /// `launch.elevation_deg`, degrees.
    pub const ELEVATION_DEG: Rule = Rule::HalfOpen(0.0, 90.0);
    /// `launch.azimuth_deg`, degrees.
    pub const AZIMUTH_DEG: Rule = Rule::Finite;
    /// `launch.hold_time_s`, s (a zero hold would leave the thrust direction undefined; a
    /// launcher holds a vehicle for seconds, so more than a minute is a mistake).
    pub const HOLD_TIME_S: Rule = Rule::HalfOpen(0.0, 60.0);
    /// `launch.rail_length_m`, m (launch rails and towers are metres to tens of metres).
    pub const RAIL_LENGTH_M: Rule = Rule::HalfOpen(0.0, 1000.0);
    /// `launch.initial_speed_m_s`, m/s.
    /// (An air launch starts at 0.2–0.3 km/s; 10 km/s is already beyond orbital speed.)
    pub const INITIAL_SPEED_M_S: Rule = Rule::Closed(MIN_INITIAL_SPEED_M_S, 10_000.0);
    /// `integrator.rtol`.
    pub const RTOL: Rule = Rule::Closed(1e-14, 1e-2);
    /// `integrator.atol`.
    pub const ATOL: Rule = Rule::Closed(1e-14, 1e3);
    /// A stage's `isp_s`, s.
    pub const ISP_S: Rule = Rule::Closed(1.0, 1000.0);
    /// A stage's propellant and structural masses, the payload and a stage's lift-off mass,
    /// kg (a Saturn V weighed 2.9e6 kg).
    pub const MASS_KG: Rule = Rule::HalfOpen(0.0, 1e7);
    /// A stage's `ignition_delay_s`, s (and 0 for the first stage): at most a day.
    pub const IGNITION_DELAY_S: Rule = Rule::Closed(0.0, 86_400.0);
    /// A stage's `separation_delay_s` and the payload's, s: at most a day.
    pub const SEPARATION_DELAY_S: Rule = Rule::Closed(0.0, 86_400.0);
    /// A stage's `burn_time_s` and a thrust curve's last time, s: at most a day.
    pub const BURN_TIME_S: Rule = Rule::HalfOpen(0.0, 86_400.0);
    /// A thrust curve's values, N (in any unit: only the shape matters, but finite).
    pub const THRUST_SHAPE: Rule = Rule::Closed(0.0, 1e12);
    /// A diameter (stage, payload), m (the largest launchers are 10 m across).
    pub const DIAMETER_M: Rule = Rule::HalfOpen(0.0, 20.0);
    /// A drag reference area, m².
    pub const AREA_M2: Rule = Rule::HalfOpen(0.0, 400.0);
    /// A stage's `nozzle_exit_area_m2`, m² (0: no ambient-pressure term; the largest nozzles,
    /// the F-1's, are 10 m² at the exit).
    pub const NOZZLE_EXIT_AREA_M2: Rule = Rule::Closed(0.0, 400.0);
    /// `integrator.max_step_s`, s: below 1 ms a flight needs ~10⁶ steps and a batch hours.
    pub const MAX_STEP_S: Rule = Rule::AtLeast(1e-3, " s");
    /// Scale factors (thrust, Cd, wind speed): a dispersed factor outside (0, 10] is an
    /// out-of-range run, not a flight through a wall of air (a σ of 9e18 once hung a batch).
    pub const SCALE: Rule = Rule::HalfOpen(0.0, 10.0);
    /// Steering biases (degrees) and time shifts (s), wind direction bias (degrees).
    pub const BIAS: Rule = Rule::Finite;
    /// The least mass per unit of drag reference area of a body vsb flies alone (a spent
    /// stage's structure, the separated payload), kg/m². Rocket bodies are 10²–10⁴ kg/m² (the
    /// VSB-30's S31 case: 240 kg on 0.24 m², 1000 kg/m²; a 1U CubeSat: 1.3 kg on 0.01 m²,
    /// 130 kg/m²); 1 kg/m² is a sheet of plywood (0.6–1.5 kg/m² at 1–2 mm). Below it a body
    /// drifts down at centimetres per second, which is not a ballistic problem: a 1e-7 kg
    /// structure once took the integrator's 10⁶ steps to fall (fuzz finding, docs/fuzzing.md).
    pub const MIN_AREAL_MASS_KG_M2: f64 = 1.0;
}

/// Whether a body of `mass_kg` on `area_m2` passes [`areal_mass_ok`] (no message built).
pub fn areal_mass_holds(mass_kg: f64, area_m2: f64) -> bool {
    // Non-finite masses and bad areas have their own messages.
    mass_kg / area_m2 >= limits::MIN_AREAL_MASS_KG_M2 || !(mass_kg.is_finite() && area_m2 > 0.0)
}

/// The areal-mass rule ([`limits::MIN_AREAL_MASS_KG_M2`]) of a body of `mass_kg` on `area_m2`,
/// named by `what` (e.g. `"stage 2: structural_mass_kg"`).
pub fn areal_mass_ok(what: &str, mass_kg: f64, area_m2: f64) -> Result<(), String> {
    if areal_mass_holds(mass_kg, area_m2) {
        return Ok(());
    }
    let areal = mass_kg / area_m2;
    Err(format!(
        "{what} of {} kg on a reference area of {} m² is {} kg/m²: a body flown alone needs at \
         least {} kg/m² (lighter than any rocket body; below it the fall is a drift, not a \
         ballistic flight)",
        show_bound(mass_kg),
        show_bound(area_m2),
        show_bound(areal),
        limits::MIN_AREAL_MASS_KG_M2
    ))
}

/// Collects every range violation so one run reports them all.
pub(super) struct Check {
    pub(super) errors: Vec<String>,
}

impl Check {
    /// No errors yet.
    pub(super) fn new() -> Check {
        Check { errors: Vec::new() }
    }
    /// `Err` with every error so far (the file `shown` names them), or `Ok` if there is none.
    pub(super) fn finish(&mut self, shown: &std::path::Path) -> crate::error::Result<()> {
        if self.errors.is_empty() {
            Ok(())
        } else {
            Err(crate::error::Error::input_issues(
                shown,
                std::mem::take(&mut self.errors),
            ))
        }
    }
    pub(super) fn rule(&mut self, key: &str, x: f64, r: Rule) {
        if let Err(e) = r.check(key, x) {
            self.errors.push(e);
        }
    }
    pub(super) fn finite(&mut self, key: &str, x: f64) {
        self.rule(key, x, Rule::Finite);
    }
    pub(super) fn positive(&mut self, key: &str, x: f64) {
        self.rule(key, x, Rule::Positive);
    }
    pub(super) fn non_negative(&mut self, key: &str, x: f64) {
        self.rule(key, x, Rule::NonNegative);
    }
    pub(super) fn range(&mut self, key: &str, x: f64, lo: f64, hi: f64) {
        self.rule(key, x, Rule::Closed(lo, hi));
    }
    pub(super) fn open(&mut self, key: &str, x: f64, lo: f64, hi: f64) {
        self.rule(key, x, Rule::Open(lo, hi));
    }
    pub(super) fn half_open(&mut self, key: &str, x: f64, lo: f64, hi: f64) {
        self.rule(key, x, Rule::HalfOpen(lo, hi));
    }
}

/// The ignition-delay rule of stage `k` (0-based): ≥ 0, and 0 for the first stage.
pub(super) fn ignition_delay_ok(k: usize, x: f64) -> std::result::Result<(), String> {
    // Named for a message only (a guided Monte Carlo run sets delays without allocating).
    let key = || format!("stage {}: ignition_delay_s", k + 1);
    if k == 0 && x.abs() > 0.0 {
        return Err(format!(
            "{} must be 0 for the first stage (it ignites at liftoff, t = 0) (got {x})",
            key()
        ));
    }
    if limits::IGNITION_DELAY_S.holds(x) {
        return Ok(());
    }
    limits::IGNITION_DELAY_S.check(&key(), x).map(|_| ())
}

/// Refuses the keys of `given` (name, present) that `allowed` does not list.
pub(super) fn foreign_keys(
    v: &mut Check,
    prefix: &str,
    chosen: &str,
    allowed: &[&str],
    given: &[(&str, bool)],
) {
    for (k, present) in given {
        if *present && !allowed.contains(k) {
            let takes = if allowed.is_empty() {
                "takes no other keys".to_string()
            } else {
                format!("takes {}", allowed.join(", "))
            };
            v.errors.push(format!(
                "{prefix}.{k} does not apply to {chosen} (it {takes}); remove it"
            ));
        }
    }
}

/// One number of a [`Numbers`] key; `what` says which model or law needs it.
pub(super) fn one_number(v: &mut Check, key: &str, x: &Option<Numbers>, what: &str) -> Option<f64> {
    match x {
        Some(Numbers::One(x)) => Some(*x),
        Some(Numbers::List(_)) => {
            v.errors
                .push(format!("{key} must be one number with {what} (got a list)"));
            None
        }
        None => None,
    }
}

/// The list of a [`Numbers`] key; `what` says which model or law needs it.
pub(super) fn number_list(
    v: &mut Check,
    key: &str,
    x: &Option<Numbers>,
    what: &str,
) -> Option<Vec<f64>> {
    match x {
        Some(Numbers::List(l)) => Some(l.clone()),
        Some(Numbers::One(_)) => {
            v.errors.push(format!(
                "{key} must be a list of numbers, one per row, with {what} (got one number)"
            ));
            None
        }
        None => None,
    }
}
