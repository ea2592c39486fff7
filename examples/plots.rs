//! Flies a mission and writes its SVG figures.
//!
//! `cargo run --release --example plots -- missions/vsb30-3.toml OUTDIR [UNTIL]`
//!
//! UNTIL is `auto` (the default: impact, or the first apogee after an orbital insertion),
//! `burnout` (the ascent only, as the thesis's figures show it), `apogee` or `impact`.

use std::path::PathBuf;
use std::process::ExitCode;

use vsb::plot::flight_figures;
use vsb::{FlyOptions, Mission, Simulation, Until};

/// Trajectory sample spacing of the figures, s.
const SAMPLE_DT_S: f64 = 1.0;

fn run() -> vsb::Result<()> {
    let mut args = std::env::args_os().skip(1);
    let (Some(mission), Some(dir)) = (args.next(), args.next()) else {
        return Err(vsb::Error::Invalid(
            "usage: cargo run --release --example plots -- MISSION.toml OUTDIR [UNTIL]".into(),
        ));
    };
    let until = match args.next().as_ref().and_then(|a| a.to_str()) {
        None | Some("auto") => Until::Auto,
        Some("burnout") => Until::Burnout,
        Some("apogee") => Until::Apogee,
        Some("impact") => Until::Impact,
        Some(other) => {
            return Err(vsb::Error::Invalid(format!(
                "UNTIL: `{other}` is not one of auto, burnout, apogee, impact"
            )))
        }
    };
    let mission = Mission::load(&PathBuf::from(mission))?;
    let flight = Simulation::new(mission.clone()).fly(&FlyOptions {
        sample_dt_s: Some(SAMPLE_DT_S),
        track_extrema: true,
        until,
        ..Default::default()
    })?;
    for path in flight_figures(&flight, &mission, &PathBuf::from(dir))? {
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        println!("{}  {bytes} bytes", path.display());
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(e.exit_code())
        }
    }
}
