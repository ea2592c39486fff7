//! The dispersion-statistics flags of `vsb montecarlo` (confidence, Sobol study, impacts and
//! their GeoJSON/KML maps, sample-size guidance) and the outputs they add.

use super::parse_int;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vsb::error::{Error, Result};
use vsb::mc::batch::{McSummary, RunRecord};
use vsb::mc::stats::binomial::runs_needed;
use vsb::mc::stats::ellipse::{Impacts, MAX_IMPACT_OBJECTS};
use vsb::mc::stats::order::runs_for_bound;
use vsb::output::geo::Footprint;
use vsb::output::write_atomic;
use vsb::sim::{FlyOptions, Simulation, Until};
use vsb::Mission;

/// A probability strictly between 0 and 1 (`--confidence`, `--runs-needed`).
pub fn parse_probability(name: &str, s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v < 1.0 => Ok(v),
        _ => Err(format!(
            "{name} must be a probability strictly between 0 and 1, e.g. 0.95 (got {s})"
        )),
    }
}

/// The statistics flags of `vsb montecarlo`.
#[derive(Debug, Clone, clap::Args)]
pub struct StatsArgs {
    /// Confidence level of every interval and bound, strictly between 0 and 1.
    #[arg(long, value_name = "C", default_value_t = vsb::mc::stats::binomial::DEFAULT_CONFIDENCE,
          value_parser = |s: &str| parse_probability("--confidence", s))]
    pub confidence: f64,
    /// Variance-based sensitivity: fly the Saltelli design (N·(k+2) flights for k dispersed
    /// inputs, N = -n) and report first-order and total Sobol indices with bootstrap intervals.
    #[arg(long)]
    pub sobol: bool,
    /// Fly every spent stage, and a payload whose arc meets the ground, to its impact and
    /// report impact ellipses (automatic for a suborbital mission; costs time on an orbital one).
    #[arg(long)]
    pub impacts: bool,
    /// Write the impact footprint as GeoJSON to FILE (implies --impacts).
    #[arg(long, value_name = "FILE")]
    pub geojson: Option<PathBuf>,
    /// Write the impact footprint as KML to FILE (implies --impacts).
    #[arg(long, value_name = "FILE")]
    pub kml: Option<PathBuf>,
    /// Print the runs needed to demonstrate success probability P at --confidence (with at
    /// most --allowed-failures failures) and fly nothing.
    #[arg(long, value_name = "P", value_parser = |s: &str| parse_probability("--runs-needed", s))]
    pub runs_needed: Option<f64>,
    /// Failures allowed by --runs-needed, 0 to 1000000.
    #[arg(long, value_name = "K", default_value_t = 0, requires = "runs_needed",
          value_parser = |s: &str| parse_int("--allowed-failures", s, 0, 1_000_000))]
    pub allowed_failures: u64,
}

impl StatsArgs {
    /// Whether impacts were asked for (by `--impacts`, `--geojson` or `--kml`).
    pub fn wants_impacts(&self) -> bool {
        self.impacts || self.geojson.is_some() || self.kml.is_some()
    }
}

/// Refuses, before anything is flown, a `--sobol` study that cannot be made: no dispersed
/// input, or fewer than 3 rows.
pub fn check(a: &StatsArgs, m: &Mission, runs: u64) -> Result<()> {
    if a.sobol && m.dispersions().is_empty() {
        return Err(Error::Invalid(
            "--sobol: the mission declares no dispersions, so there is no input to rank".into(),
        ));
    }
    if a.sobol && runs < 3 {
        return Err(Error::Invalid(format!(
            "--sobol needs at least 3 rows (-n 3 or more; got {runs})"
        )));
    }
    Ok(())
}

/// `--runs-needed`: the answer as text or JSON.
pub fn runs_needed_answer(a: &StatsArgs, json: bool) -> Result<Option<String>> {
    let Some(p) = a.runs_needed else {
        return Ok(None);
    };
    let k = a.allowed_failures;
    let n = runs_needed(p, a.confidence, k).ok_or_else(|| {
        Error::Invalid(format!(
            "--runs-needed {p}: more than 10¹⁵ runs would be needed at confidence {}",
            a.confidence
        ))
    })?;
    if json {
        let v = serde_json::json!({"runs_needed": n, "probability": p,
                                   "confidence": a.confidence, "allowed_failures": k});
        return Ok(Some(
            serde_json::to_string_pretty(&v).map_err(|e| Error::Encode(e.to_string()))? + "\n",
        ));
    }
    Ok(Some(format!(
        "{n} runs with at most {k} failure{} demonstrate a success probability ≥ {p} at {} % \
         confidence (exact binomial)\n",
        if k == 1 { "" } else { "s" },
        a.confidence * 100.0
    )))
}

/// Longitude wrapped into [−180°, 180°).
fn wrap_deg(x: f64) -> f64 {
    (x + 180.0).rem_euclid(360.0) - 180.0
}

/// The footprint of a study: impacts, ellipses, site and the nominal ground track (flown
/// again with samples every 2 s, to impact or to the first apogee).
pub fn footprint(m: &Mission, records: &[RunRecord], s: &McSummary) -> Result<Footprint> {
    let mut impacts = Vec::new();
    for k in 0..MAX_IMPACT_OBJECTS {
        for r in records {
            if let Some((la, lo)) = r.result.as_ref().ok().and_then(|o| o.impacts.0[k]) {
                impacts.push((
                    Impacts::object_name(k),
                    r.index,
                    wrap_deg(lo.to_degrees()),
                    la.to_degrees(),
                ));
            }
        }
    }
    let f = Simulation::new(m.clone()).fly(&FlyOptions {
        until: Until::Auto,
        sample_dt_s: Some(2.0),
        ..FlyOptions::default()
    })?;
    let track_deg = f
        .samples
        .iter()
        .map(|x| {
            (
                wrap_deg(x.state.longitude_rad().to_degrees()),
                x.state.latitude_rad().to_degrees(),
            )
        })
        .collect();
    Ok(Footprint {
        title: format!("{}, {} runs", s.mission, s.runs),
        site_deg: (
            wrap_deg(m.longitude_rad().to_degrees()),
            m.latitude_rad().to_degrees(),
        ),
        track_deg,
        impacts,
        ellipses: s.impact_ellipses.clone(),
    })
}

/// Writes what the flags ask for after a batch: GeoJSON, KML, and with `plot` the footprint
/// and tornado figures.
pub fn write_outputs(
    a: &StatsArgs,
    m: &Mission,
    records: &[RunRecord],
    s: &McSummary,
    plot: Option<&Path>,
) -> Result<()> {
    let has_impacts = !s.impact_ellipses.is_empty();
    if a.geojson.is_some() || a.kml.is_some() || (plot.is_some() && has_impacts) {
        let fp = footprint(m, records, s)?;
        if let Some(p) = &a.geojson {
            write_atomic(p, vsb::output::geo::geojson(&fp).as_bytes())?;
        }
        if let Some(p) = &a.kml {
            write_atomic(p, vsb::output::geo::kml(&fp).as_bytes())?;
        }
        if let (Some(dir), false) = (plot, fp.impacts.is_empty()) {
            vsb::plot::footprint_figure(&dir.join("mc_footprint.svg"), &fp)?;
        }
    }
    if let (Some(dir), Some(sobol)) = (plot, &s.sobol) {
        for (key, r) in sobol {
            vsb::plot::tornado_figure(
                &dir.join(format!("mc_tornado_{key}.svg")),
                &format!("{}, Sobol N = {}: {key}", s.mission, s.runs),
                r,
            )?;
        }
    }
    Ok(())
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("—".to_string(), |v| format!("{v:.3}"))
}

/// The lines the statistics add to the readable summary (a dozen or so for the default study).
pub fn text(s: &McSummary) -> String {
    let mut o = String::new();
    let op = &s.orbit_probability;
    let c = op.confidence * 100.0;
    let _ = writeln!(
        o,
        "\norbit probability {:.4} ({} of {}): Wilson {c} % [{:.4}, {:.4}], Clopper–Pearson [{:.4}, {:.4}]; \
         ≥ {:.4} with {c} % confidence (one-sided)",
        op.estimate, op.orbits, op.runs, op.wilson[0], op.wilson[1], op.clopper_pearson[0],
        op.clopper_pearson[1], op.lower_bound
    );
    let _ = writeln!(
        o,
        "\n{:<34} {:>30} {:>30} {:>7} {:>9} {:>9}",
        format!("3σ tails [bounds at {c} %]"),
        "0.135 %",
        "99.865 %",
        "skew",
        "min run",
        "max run"
    );
    let mut missing = false;
    for (key, d) in &s.distribution {
        let (lo, hi) = (&d.percentiles[0], &d.percentiles[d.percentiles.len() - 1]);
        missing |= lo.lower.is_none() || hi.upper.is_none();
        let _ = writeln!(
            o,
            "{key:<34} {:>30} {:>30} {:>7} {:>9} {:>9}",
            format!(
                "{:.3} [{}, {}]",
                lo.estimate,
                fmt_opt(lo.lower),
                fmt_opt(lo.upper)
            ),
            format!(
                "{:.3} [{}, {}]",
                hi.estimate,
                fmt_opt(hi.lower),
                fmt_opt(hi.upper)
            ),
            d.skewness.map_or("—".into(), |g| format!("{g:.2}")),
            d.min_run,
            d.max_run
        );
    }
    if missing {
        let _ = writeln!(
            o,
            "  — : too few runs for a distribution-free bound on a 3σ tail (needs N ≥ {})",
            runs_for_bound(0.998_65, 0.5 * (1.0 + op.confidence))
        );
    }
    if !s.sensitivity.is_empty() {
        let _ = writeln!(
            o,
            "\nlargest standardized regression coefficients (Spearman):"
        );
        for (key, r) in &s.sensitivity {
            let mut v: Vec<(&String, f64, Option<f64>)> = r
                .inputs
                .iter()
                .filter_map(|(n, x)| x.src.map(|c| (n, c, x.spearman)))
                .collect();
            v.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then(a.0.cmp(b.0)));
            let top: Vec<String> = v
                .iter()
                .take(3)
                .map(|(n, c, sp)| {
                    format!(
                        "{n} {c:+.2} ({})",
                        sp.map_or("—".into(), |x| format!("{x:+.2}"))
                    )
                })
                .collect();
            let _ = writeln!(
                o,
                "  {key:<32} R² {:<5} {}",
                r.r_squared.map_or("—".into(), |x| format!("{x:.2}")),
                top.join(", ")
            );
        }
    }
    if let Some(sobol) = &s.sobol {
        let _ = writeln!(
            o,
            "\nSobol total index [first order] ({c} % bootstrap intervals in the JSON):"
        );
        for (key, r) in sobol {
            let mut v: Vec<_> = r.inputs.iter().collect();
            v.sort_by(|a, b| b.1.total.total_cmp(&a.1.total).then(a.0.cmp(b.0)));
            let top: Vec<String> = v
                .iter()
                .take(3)
                .map(|(n, x)| format!("{n} {:.2} [{:.2}]", x.total, x.first_order))
                .collect();
            let _ = writeln!(o, "  {key:<32} {}", top.join(", "));
        }
    }
    if !s.impact_ellipses.is_empty() {
        let _ = writeln!(
            o,
            "\n{:<10} {:>7} {:>21} {:>10} {:>25} {:>10} {:>10}",
            "impacts",
            "runs",
            "mean lat, lon [°]",
            "range [km]",
            "99 % ellipse a × b [km]",
            "az [°]",
            "max [km]"
        );
        for e in &s.impact_ellipses {
            let l = e.ellipses.last();
            let _ = writeln!(
                o,
                "{:<10} {:>7} {:>21} {:>10.2} {:>25} {:>10} {:>10.2}",
                e.object,
                e.impacts,
                format!("{:.4}, {:.4}", e.mean_latitude_deg, e.mean_longitude_deg),
                e.mean_range_km,
                l.map_or("—".into(), |l| format!(
                    "{:.2} × {:.2}",
                    l.semi_major_km, l.semi_minor_km
                )),
                l.map_or("—".into(), |l| format!(
                    "{:.1}",
                    l.orientation_deg_from_north
                )),
                e.max_distance_km
            );
        }
    }
    o
}
