//! `vsb tune`: the last stage's ignition delay (and optionally the launch elevation) that meets
//! a condition at last burnout — or, with `--free`, any numeric mission key(s) — a thin front
//! end over [`vsb::tune`] and [`vsb::tune::free`].

use std::fmt::Write as _;
use std::path::PathBuf;
use vsb::error::{Error, Result};
use vsb::output::report::{tune_json, OrbitJson, RunJson, StateJson, TuneJson};
use vsb::output::write_atomic;
use vsb::sim::Formulation;
use vsb::tune::free::{self, Free, FreeTuned};
use vsb::tune::{self, Options, Rule, Tuned};

/// `vsb tune`.
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// Mission file (TOML).
    pub mission: PathBuf,
    /// What to achieve at last burnout: `fpa` (relative flight-path angle 0, the thesis's
    /// rule), `fpa-inertial`, `max-perigee`, `perigee-km=X` or `apogee-km=X` (osculating).
    #[arg(long, default_value = "fpa", value_name = "RULE")]
    pub target: String,
    /// Also tune the launch elevation: with fpa the elevation that maximises the perigee, with
    /// max-perigee the joint maximum, with perigee-km/apogee-km the elevation that meets the
    /// target while the delay keeps φ = 0.
    #[arg(long, conflicts_with = "free")]
    pub also_elevation: bool,
    /// Solve this mission key instead of the last stage's ignition delay:
    /// `KEY[,KEY...][=LO..HI]`, e.g. `launch.elevation_deg=60..90`; keys joined by commas take
    /// one value (`stage[1].steering.pitch_deg,stage[2].steering.pitch_deg`). Every trial value
    /// is written into the mission text and validated as a file; values the file's rules refuse
    /// are walls of the search. Give it twice for two keys: the second then solves
    /// `--inner-target` at every trial of the first, which solves `--target`.
    #[arg(long, value_name = "KEY=LO..HI")]
    pub free: Vec<String>,
    /// With two `--free` keys: what the second must achieve (same rules as `--target`).
    #[arg(long, value_name = "RULE", requires = "free")]
    pub inner_target: Option<String>,
    /// Write the tuned mission file here (the original text with the solved value(s)
    /// substituted, comments kept).
    #[arg(long, value_name = "FILE")]
    pub write: Option<PathBuf>,
    /// Print one JSON object instead of the readable report.
    #[arg(long)]
    pub json: bool,
}

/// Parses `--target`.
pub fn parse_target(s: &str) -> Result<Rule> {
    vsb::tune::Rule::parse(s).ok_or_else(|| {
        Error::Invalid(format!(
            "--target: expected fpa, fpa-inertial, max-perigee, perigee-km=X or apogee-km=X \
             with X an altitude in km (got {s:?})"
        ))
    })
}

/// Rounds away −0.000000-style negative zeros for display.
fn z(x: f64, decimals: i32) -> f64 {
    if x.abs() < 0.5 * 10f64.powi(-decimals) {
        0.0
    } else {
        x
    }
}
/// The last-burnout lines shared by both tune reports: the state, the flight-path angles
/// (relative, inertial; degrees), the osculating orbit and the outcome against the threshold.
fn burnout_text(
    o: &mut String,
    burnout: &StateJson,
    fpa_deg: (f64, f64),
    orbit: &OrbitJson,
    outcome: &str,
    orbit_threshold_m: f64,
) {
    let b = burnout;
    let _ = writeln!(
        o,
        "\nlast burnout (t = {:.3} s): altitude {:.3} km, speed {:.3} m/s inertial, {:.3} m/s relative",
        b.time_s, b.altitude_km, b.speed_inertial_m_s, b.speed_relative_m_s
    );
    let _ = writeln!(
        o,
        "  flight-path angle {:.6}° relative, {:.6}° inertial",
        z(fpa_deg.0, 6),
        z(fpa_deg.1, 6)
    );
    let _ = writeln!(o, "\nosculating orbit at last burnout: {}", orbit.summary());
    let _ = writeln!(
        o,
        "outcome: {} (orbit threshold {:.1} km)",
        outcome,
        orbit_threshold_m / 1e3
    );
}

/// The readable report of a solution.
pub fn tune_text(t: &Tuned, j: &TuneJson, elapsed_s: f64) -> String {
    let mut o = String::new();
    let src = t
        .mission
        .source()
        .as_ref()
        .map(|p| format!(" ({})", p.display()))
        .unwrap_or_default();
    let _ = writeln!(o, "{}{src}", j.mission);
    let _ = writeln!(o, "tuned for: {}\n", t.rule.describe());
    let _ = writeln!(
        o,
        "  stage {} ignition delay  {:>12.6} s   (mission file {:.6} s; solved {:+.6} s from it)",
        j.stage,
        j.ignition_delay_s,
        j.nominal_ignition_delay_s,
        j.ignition_delay_s - j.nominal_ignition_delay_s
    );
    match j.elevation_deg {
        Some(e) => {
            let _ = writeln!(
                o,
                "  launch elevation        {:>12.6}°   (mission file {:.6}°; solved {:+.6}° from it)",
                e,
                j.nominal_elevation_deg,
                e - j.nominal_elevation_deg
            );
        }
        None => {
            let _ = writeln!(
                o,
                "  launch elevation        {:>12.6}°   (as in the mission file; --also-elevation tunes it)",
                j.nominal_elevation_deg
            );
        }
    }
    burnout_text(
        &mut o,
        &j.burnout,
        (j.flight_path_angle_deg, j.flight_path_angle_inertial_deg),
        &j.orbit,
        j.outcome,
        t.mission.orbit_threshold_m(),
    );
    let _ = writeln!(
        o,
        "\n{} flights to last burnout evaluated in {:.1} ms",
        j.evaluations,
        elapsed_s * 1e3
    );
    o
}

/// One solved free variable in `vsb tune --free --json`.
#[derive(Debug, serde::Serialize)]
pub struct FreeValueJson {
    /// The mission key(s), comma-joined as given to `--free`.
    pub key: String,
    /// The solved value, in the key's unit.
    pub value: f64,
    /// The mission file's value (absent if the file does not set it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nominal: Option<f64>,
    /// The rule this variable solves.
    pub target: String,
}

/// The `vsb tune --free --json` object.
#[derive(Debug, serde::Serialize)]
pub struct FreeJson {
    /// Mission name.
    pub mission: String,
    /// The solved variables, in the order of `--free`.
    pub free: Vec<FreeValueJson>,
    /// Relative flight-path angle at last burnout, degrees.
    pub flight_path_angle_deg: f64,
    /// Inertial flight-path angle at last burnout, degrees.
    pub flight_path_angle_inertial_deg: f64,
    /// `orbit` when the osculating perigee ≥ the mission's threshold, else `suborbital`.
    pub outcome: &'static str,
    /// State at last burnout.
    pub burnout: StateJson,
    /// Osculating elements at last burnout, as in `vsb run --json`.
    pub orbit: OrbitJson,
    /// Flights to last burnout evaluated by the search.
    pub evaluations: usize,
    /// Trial values the mission file's rules refused.
    pub refused: usize,
}

/// The JSON report of a `--free` solution.
pub fn free_json(t: &FreeTuned, target: &str, inner: Option<&str>) -> FreeJson {
    let run = RunJson::new(&t.mission, &t.flight, Formulation::Cartesian);
    FreeJson {
        mission: t.mission.name().to_string(),
        free: t
            .values
            .iter()
            .enumerate()
            .map(|(k, v)| FreeValueJson {
                key: v.free.name(),
                value: v.value,
                nominal: v.nominal,
                target: if k == 0 { target } else { inner.unwrap_or("") }
                    .trim()
                    .to_string(),
            })
            .collect(),
        flight_path_angle_deg: t.flight_path_angle_deg,
        flight_path_angle_inertial_deg: t.flight_path_angle_inertial_deg,
        outcome: run.outcome,
        burnout: run.burnout,
        orbit: run.orbit,
        evaluations: t.evaluations,
        refused: t.refused,
    }
}

/// The readable report of a `--free` solution.
pub fn free_text(t: &FreeTuned, j: &FreeJson, elapsed_s: f64) -> String {
    let mut o = String::new();
    let src = t
        .mission
        .source()
        .as_ref()
        .map(|p| format!(" ({})", p.display()))
        .unwrap_or_default();
    let _ = writeln!(o, "{}{src}", j.mission);
    let _ = writeln!(o, "tuned for: {}", t.rule.describe());
    if let Some(r) = &t.inner_rule {
        let _ = writeln!(o, "  with {} solving: {}", j.free[1].key, r.describe());
    }
    let _ = writeln!(o);
    for v in &j.free {
        let was = match v.nominal {
            Some(n) => format!("mission file {n}; solved {:+.9} from it", v.value - n),
            None => "not set in the mission file".to_string(),
        };
        let _ = writeln!(o, "  {} = {:.9}   ({was})", v.key, v.value);
    }
    burnout_text(
        &mut o,
        &j.burnout,
        (j.flight_path_angle_deg, j.flight_path_angle_inertial_deg),
        &j.orbit,
        j.outcome,
        t.mission.orbit_threshold_m(),
    );
    let refused = if j.refused > 0 {
        format!(
            " ({} trial values refused by the mission's rules)",
            j.refused
        )
    } else {
        String::new()
    };
    let _ = writeln!(
        o,
        "\n{} flights to last burnout{refused}, wall time {:.3} s",
        j.evaluations, elapsed_s
    );
    o
}

/// The command that reproduces a `--free` solve, for the note `--write` leaves in the file.
fn free_command(args: &TuneArgs, free: &[Free]) -> String {
    let mut c = format!("`vsb tune {}", args.mission.display());
    for f in free {
        let _ = write!(c, " --free '{}'", f.arg());
    }
    let _ = write!(c, " --target {}", args.target.trim());
    if let Some(i) = &args.inner_target {
        let _ = write!(c, " --inner-target {}", i.trim());
    }
    c + "`"
}

/// `vsb tune --free ...`.
fn run_free(args: &TuneArgs, rule: Rule) -> Result<String> {
    let free: Vec<Free> = args
        .free
        .iter()
        .map(|s| Free::parse(s))
        .collect::<Result<_>>()?;
    let inner = args
        .inner_target
        .as_deref()
        .map(|s| {
            parse_target(s).map_err(|e| match e {
                Error::Invalid(m) => Error::Invalid(m.replacen("--target", "--inner-target", 1)),
                e => e,
            })
        })
        .transpose()?;
    // Warnings and file errors exactly as every other command reports them.
    super::load_mission(&args.mission)?;
    let text = std::fs::read_to_string(&args.mission)
        .map_err(|e| Error::input(&args.mission, format!("cannot read the mission file: {e}")))?;
    let started = std::time::Instant::now();
    let tuned = free::solve_free(
        &text,
        Some(&args.mission),
        &free,
        &rule,
        inner.as_ref(),
        Formulation::Cartesian,
    )?;
    let elapsed_s = started.elapsed().as_secs_f64();
    let rewritten = match &args.write {
        Some(_) => Some(
            free::free_mission_text(&text, &tuned, &free_command(args, &free)).map_err(
                |e| match e {
                    Error::Invalid(m) => Error::input(&args.mission, m),
                    e => e,
                },
            )?,
        ),
        None => None,
    };
    let j = free_json(&tuned, &args.target, args.inner_target.as_deref());
    report(args, &j, || free_text(&tuned, &j, elapsed_s), rewritten)
}

/// Runs `vsb tune`, returning what to print on stdout (and writing `--write FILE`).
pub fn run_tune(args: &TuneArgs) -> Result<String> {
    let rule = parse_target(&args.target)?;
    if !args.free.is_empty() {
        return run_free(args, rule);
    }
    let mission = super::load_mission(&args.mission)?;
    let started = std::time::Instant::now();
    let tuned = tune::tune(
        &mission,
        &rule,
        &Options {
            also_elevation: args.also_elevation,
            ..Default::default()
        },
    )?;
    let elapsed_s = started.elapsed().as_secs_f64();
    // Build every output before writing any, so a failure writes nothing.
    let rewritten = match &args.write {
        Some(_) => {
            let text = std::fs::read_to_string(&args.mission).map_err(|e| {
                Error::input(&args.mission, format!("cannot read the mission file: {e}"))
            })?;
            Some(
                tune::tuned_mission_text(&text, &tuned).map_err(|e| match e {
                    Error::Invalid(m) => Error::input(&args.mission, m),
                    e => e,
                })?,
            )
        }
        None => None,
    };
    let j = tune_json(&tuned, &args.target);
    report(args, &j, || tune_text(&tuned, &j, elapsed_s), rewritten)
}

/// What `vsb tune` prints — `j` as JSON with `--json`, else `text()` — after writing the
/// rewritten mission (`--write FILE`), which every output was built before.
fn report<J: serde::Serialize>(
    args: &TuneArgs,
    j: &J,
    text: impl FnOnce() -> String,
    rewritten: Option<String>,
) -> Result<String> {
    let mut out = if args.json {
        serde_json::to_string_pretty(j).map_err(|e| Error::Encode(e.to_string()))? + "\n"
    } else {
        text()
    };
    if let (Some(path), Some(text)) = (&args.write, rewritten) {
        write_atomic(path, text.as_bytes())?;
        if !args.json {
            let _ = writeln!(out, "wrote the tuned mission to {}", path.display());
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_parse() {
        assert_eq!(parse_target("fpa").unwrap(), Rule::FlightPathAngle);
        assert_eq!(
            parse_target("fpa-inertial").unwrap(),
            Rule::FlightPathAngleInertial
        );
        assert_eq!(parse_target("max-perigee").unwrap(), Rule::MaxPerigee);
        assert_eq!(
            parse_target("perigee-km=250").unwrap(),
            Rule::PerigeeAltitude(250e3)
        );
        assert_eq!(
            parse_target("apogee-km=500.5").unwrap(),
            Rule::ApogeeAltitude(500.5e3)
        );
        for bad in [
            "",
            "fpa2",
            "perigee-km=",
            "perigee-km=x",
            "apogee-km=nan",
            "max",
        ] {
            assert!(matches!(parse_target(bad), Err(Error::Invalid(_))), "{bad}");
        }
    }
}
