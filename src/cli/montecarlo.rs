//! `vsb montecarlo`: dispersed batches (summary, per-run CSV, figures) and single-run replay.

use super::{is_stdout, load_mission, parse_int, refuse_two_stdouts, COOPERATIVE, INTERRUPTED};
use std::io::Write as _;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use vsb::error::{Error, Result};
use vsb::mc::batch::{BatchAccumulator, RunRecord};
use vsb::mc::records::{Precision, RunsCsv};
use vsb::mc::shard::{Manifest, ShardSpec};
use vsb::output::report::{self, RunJson};
use vsb::output::{write_atomic, AtomicFile};
use vsb::sim::{FlyOptions, Formulation, Simulation};
use vsb::Mission;

/// The default Monte Carlo mission, compiled in so `vsb montecarlo` works from any directory:
/// the same file as `missions/vsb30-3.toml`.
pub const EMBEDDED_MISSION: &str = include_str!("../../missions/vsb30-3.toml");
/// How the embedded mission is named in reports.
pub const EMBEDDED_MISSION_NAME: &str = "missions/vsb30-3.toml (embedded)";

/// Runs of a study when `-n` is not given.
pub const DEFAULT_RUNS: u64 = 1000;

/// The most runs `vsb montecarlo -n` accepts (10⁸: a batch's records stay within a few GB).
pub const MAX_RUNS: u64 = 100_000_000;

/// The most lanes `--lanes` accepts (`vsb::mc::lanes::MAX_LANES`; a `u8`, so that the flag
/// does not grow [`MonteCarloArgs`] past clippy's `large_enum_variant` in `Command`).
pub const LANES_MAX: u64 = 64;
#[cfg(feature = "lanes")]
const _: () = assert!(LANES_MAX as usize == vsb::mc::lanes::MAX_LANES);

/// `vsb montecarlo`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct MonteCarloArgs {
    /// `merge DIR...`: the summary of shards flown with `--shard`/`--runs` and `--out`.
    #[command(subcommand)]
    pub command: Option<McCommand>,
    /// Mission file (default: the embedded VSB-30-3, identical to missions/vsb30-3.toml).
    #[arg(value_name = "MISSION")]
    pub mission_file: Option<PathBuf>,
    /// Mission file (same as the positional argument).
    #[arg(long = "mission", value_name = "FILE", conflicts_with = "mission_file")]
    pub mission: Option<PathBuf>,
    /// Number of runs N of the study, 1 to 100000000 (10⁸; default 1000).
    #[arg(short = 'n', value_name = "N", allow_negative_numbers = true,
          value_parser = |s: &str| parse_int("-n", s, 1, MAX_RUNS))]
    pub n: Option<u64>,
    /// `--runs N`: the same as `-n N`. `--runs A..B`: fly only the runs A to B − 1 of the
    /// N-run study (with `-n N`), e.g. as one task of a cluster job.
    #[arg(long = "runs", value_name = "N|A..B", allow_negative_numbers = true,
          value_parser = parse_runs)]
    pub runs: Option<RunsArg>,
    /// Fly shard K of M (0-based: 0/M … (M−1)/M; the runs ⌊K·N/M⌋ to ⌊(K+1)·N/M⌋ − 1), or
    /// `auto`: K (and M) from the scheduler's environment — SLURM_ARRAY_TASK_ID (−
    /// SLURM_ARRAY_TASK_MIN, of SLURM_ARRAY_TASK_COUNT), JOB_COMPLETION_INDEX (Kubernetes
    /// Indexed Job, with --shards), AWS_BATCH_JOB_ARRAY_INDEX (with AWS_BATCH_JOB_ARRAY_SIZE
    /// or --shards).
    #[arg(long, value_name = "K/M|auto", value_parser = vsb::mc::shard::parse_shard)]
    pub shard: Option<vsb::mc::shard::ShardSpec>,
    /// The number of shards M for `--shard auto` where the scheduler does not say it.
    #[arg(long, value_name = "M", requires = "shard",
          value_parser = |s: &str| parse_int("--shards", s, 1, MAX_RUNS))]
    pub shards: Option<u64>,
    /// Write the shard to directory DIR: its exact per-run records (records.csv, or
    /// records.parquet with --format parquet), the mission
    /// it flew (mission.toml) and, last, its manifest (shard.json). A DIR whose manifest
    /// matches is left as it is (the shard is done); one without a manifest is flown again.
    /// Merge shard directories with `vsb montecarlo merge DIR...`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Seed of the batch (run i uses ChaCha8 stream i under it), 0 to 2⁶⁴ − 1.
    #[arg(long, default_value_t = vsb::mc::batch::DEFAULT_SEED, allow_negative_numbers = true,
          value_parser = |s: &str| parse_int("--seed", s, 0, u64::MAX))]
    pub seed: u64,
    /// Worker threads, 1 to 4096 (default: all cores).
    #[arg(long, value_name = "T", allow_negative_numbers = true,
          value_parser = |s: &str| parse_int("--threads", s, 1, 4096).map(|t| t as usize))]
    pub threads: Option<usize>,
    /// Lanes (an experiment; needs the `lanes` feature): each worker flies K runs at a time,
    /// interleaved once per right-hand-side evaluation, 1 to 64. The same records, but slower
    /// today (×1.45 at K = 2: README "Lanes (experiment)").
    #[arg(long, value_name = "K", allow_negative_numbers = true,
          value_parser = |s: &str| parse_int("--lanes", s, 1, LANES_MAX).map(|k| k as u8))]
    pub lanes: Option<u8>,
    /// Replay run I alone: print its dispersed inputs and its full `vsb run` report.
    #[arg(long, value_name = "I", allow_negative_numbers = true,
          value_parser = |s: &str| parse_int("--run", s, 0, u64::MAX))]
    pub run: Option<u64>,
    /// Print one JSON object instead of the readable summary.
    #[arg(long)]
    pub json: bool,
    /// Write one CSV row per run to FILE (`-`: to stdout, in place of the summary).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the per-run records to FILE in --format: `csv` is the --csv file, `parquet` typed
    /// columns (exact doubles; needs the `parquet` feature). Without --format, a FILE ending
    /// in .parquet is Parquet, any other CSV.
    #[arg(long, value_name = "FILE")]
    pub records: Option<PathBuf>,
    /// Format of the per-run records of --records FILE and of a shard's --out DIR
    /// (records.csv or records.parquet; default csv). --csv is always CSV.
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<RecordsFormat>,
    /// Orbit threshold on the osculating perigee altitude, km (default: the mission's, 150).
    #[arg(long, value_name = "KM", allow_negative_numbers = true)]
    pub min_perigee_km: Option<f64>,
    /// Write SVG figures to this directory: perigee and apogee histograms, perigee–apogee
    /// scatter with the orbit threshold, burnout speed vs flight-path angle.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// In-flight guidance: each dispersed run re-solves its own last-stage ignition delay for
    /// φ = 0 at burnout (as the SS-520-5 computed its upper-stage ignition time on board),
    /// with perfect knowledge of its own dispersed state.
    #[arg(long)]
    pub guided: bool,
    /// Dispersion statistics: confidence, Sobol study, impacts, maps, sample size.
    #[command(flatten)]
    pub stats: super::mc_stats::StatsArgs,
}

/// `--runs`: a number of runs (as `-n`) or a range of run indices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RunsArg {
    /// `--runs N`.
    Count(u64),
    /// `--runs A..B`.
    Range(std::ops::Range<u64>),
}

fn parse_runs(s: &str) -> std::result::Result<RunsArg, String> {
    if s.contains("..") {
        vsb::mc::shard::parse_range(s).map(RunsArg::Range)
    } else {
        parse_int("--runs", s, 1, MAX_RUNS).map(RunsArg::Count)
    }
}

/// `vsb montecarlo` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum McCommand {
    /// Merge shard directories into the study's summary (and --csv, --plot).
    ///
    /// Checks that the directories (`--out` of `--shard`/`--runs`) are of one study and cover
    /// its runs exactly once, then prints the study's summary — the same as one machine
    /// flying it (but `wall_time_s` and `threads`). Exit 2 on a gap or overlap, with the
    /// command that flies each missing shard.
    Merge(MergeArgs),
}

/// `vsb montecarlo merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard directories (each with its shard.json), in any order.
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Print one JSON object instead of the readable summary.
    #[arg(long)]
    pub json: bool,
    /// Write the merged per-run CSV (as `vsb montecarlo --csv`) to FILE (`-`: to stdout, in
    /// place of the summary).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write the merged per-run records to FILE in --format (as `vsb montecarlo --records`;
    /// the shards' records may be CSV or Parquet).
    #[arg(long, value_name = "FILE")]
    pub records: Option<PathBuf>,
    /// Format of --records FILE: csv or parquet (default: parquet for a .parquet FILE, else
    /// csv).
    #[arg(long, value_name = "FORMAT", requires = "records")]
    pub format: Option<RecordsFormat>,
    /// Write the study's SVG figures to this directory (as `vsb montecarlo --plot`).
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Report every interval and bound at confidence C (strictly between 0 and 1) instead of
    /// the one the shards were flown at (their manifests' `confidence`); exact, as the records
    /// are kept.
    #[arg(long, value_name = "C", value_parser = |s: &str| super::mc_stats::parse_probability("--confidence", s))]
    pub confidence: Option<f64>,
    /// Write the impact footprint as GeoJSON to FILE (as `vsb montecarlo --geojson`; a study
    /// whose shards flew impacts).
    #[arg(long, value_name = "FILE")]
    pub geojson: Option<PathBuf>,
    /// Write the impact footprint as KML to FILE (as `vsb montecarlo --kml`).
    #[arg(long, value_name = "FILE")]
    pub kml: Option<PathBuf>,
}

/// The format of per-run records (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RecordsFormat {
    /// CSV: `--csv`'s file, or a shard's exact records.csv.
    Csv,
    /// Apache Parquet: typed columns, exact doubles (the `parquet` cargo feature).
    Parquet,
}

impl RecordsFormat {
    /// The format of `--records FILE` under `--format` (`given`): the given one, else
    /// Parquet for a `.parquet` FILE and CSV otherwise. Parquet from a vsb built without it,
    /// or to stdout, is an error.
    fn of_file(given: Option<RecordsFormat>, file: &std::path::Path) -> Result<RecordsFormat> {
        if file.as_os_str() == "-" {
            return Err(Error::Invalid(
                "--records takes a file, not - (for CSV on stdout use --csv -)".into(),
            ));
        }
        let f = given.unwrap_or(if vsb::mc::parquet::is_parquet_path(file) {
            RecordsFormat::Parquet
        } else {
            RecordsFormat::Csv
        });
        f.check(&format!("--records {}", file.display()))?;
        Ok(f)
    }

    /// Parquet asked of a vsb built without it (`what`: the options that asked) is an error.
    fn check(self, what: &str) -> Result<()> {
        if self == RecordsFormat::Parquet && !vsb::mc::parquet::AVAILABLE {
            return Err(vsb::mc::parquet::unavailable(&format!(
                "{what} (--format parquet)"
            )));
        }
        Ok(())
    }
}

/// Per-run records in either format, written row by row (boxed: one per output file).
enum RecordsOut {
    Csv(Box<RunsCsv<std::io::BufWriter<AtomicFile>>>),
    Parquet(Box<vsb::mc::parquet::RunsParquet<std::io::BufWriter<AtomicFile>>>),
}

impl RecordsOut {
    /// Starts the records of `m` at `path` in `format` (`precision`: of a CSV).
    fn create(
        m: &Mission,
        path: &std::path::Path,
        format: RecordsFormat,
        precision: Precision,
        min_perigee_km: f64,
        impact_objects: usize,
    ) -> Result<RecordsOut> {
        if format == RecordsFormat::Parquet && !vsb::mc::parquet::AVAILABLE {
            // Before creating the file: no temporary for an output that cannot be written.
            return Err(vsb::mc::parquet::unavailable(&path.display().to_string()));
        }
        let w = std::io::BufWriter::with_capacity(WRITE_BUFFER, AtomicFile::create(path)?);
        Ok(match format {
            RecordsFormat::Csv => RecordsOut::Csv(Box::new(
                RunsCsv::with_impacts(w, m, min_perigee_km, precision, impact_objects)?.named(path),
            )),
            RecordsFormat::Parquet => {
                RecordsOut::Parquet(Box::new(vsb::mc::parquet::RunsParquet::with_impacts(
                    w,
                    m,
                    min_perigee_km,
                    path,
                    if precision == Precision::Exact {
                        impact_objects
                    } else {
                        0
                    },
                )?))
            }
        })
    }

    fn row(&mut self, r: &RunRecord) -> Result<()> {
        match self {
            RecordsOut::Csv(w) => w.row(r),
            RecordsOut::Parquet(w) => w.row(r),
        }
    }

    /// Finishes the file and renames it into place.
    fn commit(self) -> Result<()> {
        commit(match self {
            RecordsOut::Csv(w) => (*w).finish()?,
            RecordsOut::Parquet(w) => (*w).finish()?,
        })
    }
}

/// Size of the write buffer of each per-run file.
const WRITE_BUFFER: usize = 1 << 16;

/// Where the user's `--csv` goes.
enum CsvOut {
    File(std::io::BufWriter<AtomicFile>),
    Stdout(std::io::BufWriter<std::io::Stdout>),
}

impl std::io::Write for CsvOut {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            CsvOut::File(w) => w.write(buf),
            CsvOut::Stdout(w) => w.write(buf),
        }
    }
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match self {
            CsvOut::File(w) => w.write_all(buf),
            CsvOut::Stdout(w) => w.write_all(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            CsvOut::File(w) => w.flush(),
            CsvOut::Stdout(w) => w.flush(),
        }
    }
}

/// Flushes a buffered temporary file and renames it into place.
fn commit(w: std::io::BufWriter<AtomicFile>) -> Result<()> {
    match w.into_inner() {
        Ok(f) => f.commit(),
        Err(e) => {
            let (err, w) = e.into_parts();
            Err(w.get_ref().io_error(err))
        }
    }
}

/// Where the per-run records of a batch go as they are flown — the user's `--csv` (a file
/// through a temporary, or stdout), the user's `--records` (CSV or Parquet) and a shard's exact
/// `records.csv` or `records.parquet` — and the accumulator of the summary.
struct Sinks {
    csv: Option<RunsCsv<CsvOut>>,
    user: Option<RecordsOut>,
    records: Option<RecordsOut>,
    acc: BatchAccumulator,
}

impl Sinks {
    /// `impact_objects`: the impact slots of the shard records (0: no impacts flown).
    fn new(
        m: &Mission,
        csv: &Option<PathBuf>,
        user: Option<(&std::path::Path, RecordsFormat)>,
        records: Option<(&std::path::Path, RecordsFormat)>,
        min_perigee_km: f64,
        impact_objects: usize,
    ) -> Result<Sinks> {
        let csv = match csv {
            None => None,
            Some(p) => {
                let w = if p.as_os_str() == "-" {
                    CsvOut::Stdout(std::io::BufWriter::with_capacity(
                        WRITE_BUFFER,
                        std::io::stdout(),
                    ))
                } else {
                    CsvOut::File(std::io::BufWriter::with_capacity(
                        WRITE_BUFFER,
                        AtomicFile::create(p)?,
                    ))
                };
                Some(RunsCsv::new(w, m, min_perigee_km, Precision::Report)?.named(p))
            }
        };
        let user = user
            .map(|(p, f)| RecordsOut::create(m, p, f, Precision::Report, min_perigee_km, 0))
            .transpose()?;
        let records = records
            .map(|(p, f)| {
                RecordsOut::create(m, p, f, Precision::Exact, min_perigee_km, impact_objects)
            })
            .transpose()?;
        Ok(Sinks {
            csv,
            user,
            records,
            acc: BatchAccumulator::new(min_perigee_km),
        })
    }

    fn push(&mut self, r: RunRecord) -> Result<()> {
        self.acc.push(&r);
        if let Some(w) = &mut self.records {
            w.row(&r)?;
        }
        if let Some(w) = &mut self.user {
            w.row(&r)?;
        }
        if let Some(w) = &mut self.csv {
            w.row(&r)?;
        }
        Ok(())
    }

    /// Flushes the per-run outputs, renames the files into place, and hands back the
    /// accumulator. Dropped instead (an error, an interrupt), the temporaries are removed.
    fn finish(self) -> Result<BatchAccumulator> {
        if let Some(w) = self.records {
            w.commit()?;
        }
        if let Some(w) = self.user {
            w.commit()?;
        }
        match self.csv.map(RunsCsv::finish).transpose()? {
            Some(CsvOut::File(w)) => commit(w)?,
            Some(CsvOut::Stdout(mut w)) => w.flush().map_err(|e| Error::Io {
                path: "stdout".into(),
                source: e,
            })?,
            None => {}
        }
        Ok(self.acc)
    }
}

/// Whether `e` is a write to a closed pipe (`vsb montecarlo --csv - | head`): not an error.
fn broken_pipe(e: &Error) -> bool {
    matches!(e, Error::Io { source, .. } if source.kind() == std::io::ErrorKind::BrokenPipe)
}

/// The summary, figures and stdout of a finished batch or merge.
struct Finish<'a> {
    shown: &'a str,
    mission: &'a Mission,
    batch: vsb::mc::batch::Batch,
    json: bool,
    csv_to_stdout: bool,
    plot: &'a Option<PathBuf>,
    /// The statistics options (confidence, maps) and the Sobol indices (`--sobol`).
    stats: &'a super::mc_stats::StatsArgs,
    sobol: Option<std::collections::BTreeMap<String, vsb::mc::stats::sobol::ResultSobol>>,
}

impl Finish<'_> {
    fn output(self, acc: BatchAccumulator, start: std::time::Instant) -> Result<String> {
        let mut summary = acc.summary_at(self.mission, &self.batch, self.stats.confidence);
        summary.sobol = self.sobol;
        summary.wall_time_s = start.elapsed().as_secs_f64();
        let succeeded = acc.runs() - acc.failed_runs();
        if let (Some(dir), 0) = (self.plot, succeeded) {
            // A study in which every run failed is still a result (the summary says why);
            // there is only nothing to draw.
            eprintln!(
                "warning: --plot {}: none of the {} runs succeeded, so there is nothing to \
                 draw: no figures written (the summary lists why the runs failed)",
                dir.display(),
                acc.runs()
            );
        } else if let Some(dir) = self.plot {
            let title = format!("{}, {} runs", self.mission.name(), acc.runs());
            vsb::plot::montecarlo_figures(dir, &acc.plot_data(title))?;
        }
        // The maps draw the impact points the accumulator kept (the runs that came down).
        super::mc_stats::write_outputs(
            self.stats,
            self.mission,
            &acc.impact_records(),
            &summary,
            self.plot.as_deref(),
        )?;
        if self.csv_to_stdout {
            // `--csv -`: the per-run CSV went to stdout, in place of the summary.
            return Ok(String::new());
        }
        if self.json {
            return Ok(serde_json::to_string_pretty(&summary)
                .map_err(|e| Error::Encode(e.to_string()))?
                + "\n");
        }
        Ok(report::montecarlo_text(self.shown, self.mission, &summary)
            + &super::mc_stats::text(&summary))
    }
}

/// Removes what a killed run of a shard left in DIR: the temporaries of its files
/// (`.records.csv.PID.N.tmp`, …), which a signal handler could not (SIGKILL, power loss).
fn remove_stale_temporaries(dir: &std::path::Path) {
    use vsb::mc::shard::{MANIFEST, MISSION_COPY, RECORDS};
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let ours = [RECORDS, vsb::mc::parquet::RECORDS, MISSION_COPY, MANIFEST]
            .iter()
            .any(|f| name.starts_with(&format!(".{f}.")));
        if ours && name.ends_with(".tmp") {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The command line of a study up to its shard options, for the rerun hints of a merge.
fn study_command(m: &Manifest) -> String {
    let mut s = String::from("vsb montecarlo");
    if m.mission_file != EMBEDDED_MISSION_NAME {
        s += " ";
        s += &shell_word(&m.mission_file);
    }
    s += &format!(
        " -n {} --seed {} --min-perigee-km {}",
        m.runs_total, m.seed, m.min_perigee_km_for_orbit
    );
    if m.guided {
        s += " --guided";
    }
    s
}

/// `s` quoted for a POSIX shell when it needs it.
fn shell_word(s: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "-_./=:@%+,".contains(c);
    if !s.is_empty() && s.chars().all(safe) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// `vsb montecarlo merge`: the summary of a set of shard directories.
pub fn run_merge(a: &MergeArgs) -> Result<String> {
    use vsb::mc::merge;
    let start = std::time::Instant::now();
    refuse_two_stdouts(&a.csv, a.json)?;
    let (mut shards, unfinished) = merge::read_shards(&a.dirs)?;
    merge::check(&mut shards, &unfinished, &study_command)?;
    let first = &shards[0].manifest;
    let text = merge::mission_text(&shards[0])?;
    let mission = Mission::parse(&text, Some(std::path::Path::new(&first.mission_file)))?;
    let names: Vec<String> = mission
        .dispersions()
        .iter()
        .map(|d| d.name.clone())
        .collect();
    if names != first.dispersions {
        return Err(Error::Invalid(format!(
            "{}: the mission's dispersions ({}) are not the manifest's ({})",
            shards[0].dir.display(),
            names.join(", "),
            first.dispersions.join(", ")
        )));
    }
    let batch = vsb::mc::batch::Batch {
        runs: first.runs_total,
        seed: first.seed,
        threads: shards.iter().map(|s| s.manifest.threads).max().unwrap_or(1),
        guided: first.guided,
    };
    let min_perigee_km = first.min_perigee_km_for_orbit;
    let user = match &a.records {
        Some(p) => Some((p.as_path(), RecordsFormat::of_file(a.format, p)?)),
        None => None,
    };
    let stats = super::mc_stats::StatsArgs {
        confidence: merge::confidence(&shards, a.confidence)?,
        sobol: false,
        impacts: false,
        geojson: a.geojson.clone(),
        kml: a.kml.clone(),
        runs_needed: None,
        allowed_failures: 0,
    };
    if first.impact_objects == 0 && (a.geojson.is_some() || a.kml.is_some()) {
        return Err(Error::Invalid(format!(
            "--geojson/--kml map impacts, but the shards in {} flew none (fly them with \
             --impacts, or a suborbital mission)",
            shards[0].dir.display()
        )));
    }
    let mut sinks = Sinks::new(&mission, &a.csv, user, None, min_perigee_km, 0)?;
    match merge::for_each_record(&shards, &mut |r| sinks.push(r)) {
        Err(e) if is_stdout(&a.csv) && broken_pipe(&e) => return Ok(String::new()),
        r => r?,
    }
    let acc = match sinks.finish() {
        Err(e) if is_stdout(&a.csv) && broken_pipe(&e) => return Ok(String::new()),
        r => r?,
    };
    Finish {
        shown: &first.mission_file,
        mission: &mission,
        batch,
        json: a.json,
        csv_to_stdout: is_stdout(&a.csv),
        plot: &a.plot,
        stats: &stats,
        sobol: None,
    }
    .output(acc, start)
}

/// `vsb montecarlo`: a batch summary, its per-run CSV and figures, a shard of a study, a merge
/// of shards, or one replayed run.
pub fn run_montecarlo(a: &MonteCarloArgs) -> Result<String> {
    use std::io::IsTerminal;
    use vsb::mc::batch::{dispersed_mission, run_stream_with, Batch};
    if let Some(McCommand::Merge(m)) = &a.command {
        return run_merge(m);
    }
    let start = std::time::Instant::now();
    if let Some(answer) = super::mc_stats::runs_needed_answer(&a.stats, a.json)? {
        return Ok(answer);
    }
    refuse_two_stdouts(&a.csv, a.json)?;
    if a.lanes.is_some() && !cfg!(feature = "lanes") {
        return Err(Error::Invalid(
            "--lanes needs a vsb built with the `lanes` feature (an experiment): `cargo \
             install --path . --features lanes`"
                .into(),
        ));
    }
    let user_records = match &a.records {
        Some(p) => Some((p.as_path(), RecordsFormat::of_file(a.format, p)?)),
        None => None,
    };
    let shard_format = a.format.unwrap_or(RecordsFormat::Csv);
    if a.format.is_some() && a.records.is_none() && a.out.is_none() {
        return Err(Error::Invalid(
            "--format selects the format of --records FILE or of a shard's --out DIR (--csv is \
             always CSV): give one of them"
                .into(),
        ));
    }
    if a.out.is_some() {
        shard_format.check("--out")?;
    }
    let n = match (a.n, &a.runs) {
        (Some(_), Some(RunsArg::Count(_))) => {
            return Err(Error::Invalid(
                "-n N and --runs N are the same option: give one".into(),
            ))
        }
        (Some(n), _) => n,
        (None, Some(RunsArg::Count(n))) => *n,
        (None, _) => DEFAULT_RUNS,
    };
    let range = match (&a.runs, a.shard) {
        (Some(RunsArg::Range(r)), Some(_)) => {
            return Err(Error::Invalid(format!(
                "--runs {}..{} cannot be used with --shard: give the range or the shard",
                r.start, r.end
            )))
        }
        (Some(RunsArg::Range(r)), None) => {
            if r.end > n {
                return Err(Error::Invalid(format!(
                    "--runs {}..{}: the study has runs 0..{n} (-n {n})",
                    r.start, r.end
                )));
            }
            Some((r.clone(), None))
        }
        (_, Some(spec)) => {
            let (k, m) = match spec {
                ShardSpec::Index { k, m } => {
                    if a.shards.is_some_and(|s| s != m) {
                        return Err(Error::Invalid(format!(
                            "--shard {k}/{m} and --shards {}: give one count",
                            a.shards.unwrap_or(0)
                        )));
                    }
                    (k, m)
                }
                ShardSpec::Auto => {
                    let s = vsb::mc::shard::resolve_auto(a.shards, &|v| std::env::var(v).ok())?;
                    (s.k, s.m)
                }
            };
            if m > n {
                return Err(Error::Invalid(format!(
                    "--shard {k}/{m}: more shards than runs (-n {n}); use at most {n} shards"
                )));
            }
            Some((vsb::mc::shard::shard_range(n, k, m), Some([k, m])))
        }
        _ => None,
    };
    if a.run.is_some() && (range.is_some() || a.out.is_some() || a.records.is_some()) {
        return Err(Error::Invalid(
            "--run I replays one run: it takes no --shard, --runs A..B, --out or --records".into(),
        ));
    }
    if a.out.is_some() && is_stdout(&a.out) {
        return Err(Error::Invalid(
            "--out takes a directory (it writes DIR/records.csv, DIR/shard.json), not -".into(),
        ));
    }
    let (mission_path, shown) = match a.mission.as_ref().or(a.mission_file.as_ref()) {
        Some(p) => (Some(p), p.display().to_string()),
        None => (None, EMBEDDED_MISSION_NAME.to_string()),
    };
    let mission = match mission_path {
        Some(p) => load_mission(p)?,
        None => Mission::parse(
            EMBEDDED_MISSION,
            Some(std::path::Path::new(EMBEDDED_MISSION_NAME)),
        )?,
    };
    let min_perigee_km = a
        .min_perigee_km
        .unwrap_or(mission.orbit_threshold_m() / 1e3);
    if !min_perigee_km.is_finite() {
        return Err(Error::Invalid(format!(
            "--min-perigee-km must be a finite altitude in km (got {min_perigee_km})"
        )));
    }
    if a.guided && mission.vehicle().stages().len() < 2 {
        return Err(Error::Invalid(format!(
            "--guided re-solves the last stage's ignition delay, but {shown} has one stage \
             (it ignites at lift-off): fly it without --guided"
        )));
    }
    if let Some(i) = a.run {
        // Replay one run with the full report.
        let (inputs, mut dm) =
            dispersed_mission(&mission, a.seed, i).map_err(|(_, source)| Error::Dispersion {
                run: i,
                seed: a.seed,
                source,
            })?;
        if a.guided {
            dm = vsb::mc::batch::guided_mission(&mission, dm)?.0;
        }
        let mut head = format!("{shown}: run {i} of seed {}\n", a.seed);
        if mission.dispersions().is_empty() {
            head += "no dispersions declared: the run equals the nominal mission\n";
        }
        for (d, v) in mission.dispersions().iter().zip(&inputs) {
            head += &format!(
                "  {:<32} {v:.9} (nominal {:.9})\n",
                d.name,
                vsb::mc::apply::nominal(&mission, d.target)
            );
        }
        let sim = Simulation::new(dm);
        let flight = sim.fly(&FlyOptions {
            track_extrema: true,
            ..FlyOptions::default()
        })?;
        let j = RunJson::new(&sim.mission, &flight, Formulation::Cartesian);
        if a.json {
            let inputs_obj: serde_json::Map<String, serde_json::Value> = mission
                .dispersions()
                .iter()
                .zip(&inputs)
                .map(|(d, v)| (d.name.clone(), serde_json::json!(v)))
                .collect();
            let v =
                serde_json::json!({ "run": i, "seed": a.seed, "inputs": inputs_obj, "flight": j });
            return Ok(serde_json::to_string_pretty(&v)
                .map_err(|e| Error::Encode(e.to_string()))?
                + "\n");
        }
        return Ok(head + "\n" + &report::text(&sim.mission, &flight, &j));
    }
    let threads = match a.threads {
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let batch = Batch {
        runs: n,
        seed: a.seed,
        threads,
        guided: a.guided,
    };
    super::mc_stats::check(&a.stats, &mission, n)?;
    let run_opts = vsb::mc::batch::RunOptions::for_mission(&mission, a.stats.wants_impacts())?;
    // `--sobol` needs every record in memory and flies a second design (N·(k+1) flights)
    // after the batch, whose results the shard records do not carry: it runs on one machine.
    let keep_records = a.stats.sobol;
    if keep_records && (range.is_some() || a.out.is_some()) {
        return Err(Error::Invalid(
            "--sobol cannot be sharded (--shard, --runs A..B, --out): its indices need the \
             N·(k+1) flights of the Saltelli design beside the batch's N runs, which shard \
             records do not carry; run the Sobol study on one machine (it is N·(k+2) flights)"
                .into(),
        ));
    }
    let impact_objects = if run_opts.impacts {
        vsb::mc::records::impact_objects(&mission)
    } else {
        0
    };
    let (runs, shard) = range.unwrap_or((0..n, None));
    // A shard directory: done already (matching manifest), or (re)flown from the start.
    let mut manifest = None;
    if let Some(dir) = &a.out {
        let text = match mission_path {
            Some(p) => std::fs::read_to_string(p).map_err(|e| Error::Io {
                path: p.display().to_string(),
                source: e,
            })?,
            None => EMBEDDED_MISSION.to_string(),
        };
        let m = Manifest {
            format: vsb::mc::shard::FORMAT.into(),
            vsb_version: env!("CARGO_PKG_VERSION").into(),
            mission: mission.name().to_string(),
            mission_file: shown.clone(),
            mission_sha256: vsb::mc::shard::sha256_hex(text.as_bytes()),
            seed: a.seed,
            runs_total: n,
            first_run: runs.start,
            end_run: runs.end,
            shard,
            guided: a.guided,
            min_perigee_km_for_orbit: min_perigee_km,
            confidence: a.stats.confidence,
            impact_objects,
            dispersions: mission
                .dispersions()
                .iter()
                .map(|d| d.name.clone())
                .collect(),
            records: match shard_format {
                RecordsFormat::Csv => vsb::mc::shard::RECORDS,
                RecordsFormat::Parquet => vsb::mc::parquet::RECORDS,
            }
            .into(),
            failed_runs: 0,
            threads,
            wall_time_s: 0.0,
        };
        if let Some(old) = Manifest::read(dir)? {
            if old.same_shard(&m) && old.records != m.records {
                return Err(Error::Invalid(format!(
                    "{}: runs {}..{} of this study are done, with their records in {}, not {}: \
                     give --format {} (or remove the directory to fly the shard again)",
                    dir.display(),
                    m.first_run,
                    m.end_run,
                    old.records,
                    m.records,
                    if old.records == vsb::mc::parquet::RECORDS {
                        "parquet"
                    } else {
                        "csv"
                    }
                )));
            }
            if old.same_shard(&m) && old.confidence.to_bits() != m.confidence.to_bits() {
                // The records do not depend on the confidence: only the manifest changes.
                let new = Manifest {
                    confidence: m.confidence,
                    ..old
                };
                let json =
                    serde_json::to_string_pretty(&new).map_err(|e| Error::Encode(e.to_string()))?;
                write_atomic(
                    &dir.join(vsb::mc::shard::MANIFEST),
                    (json + "\n").as_bytes(),
                )?;
                eprintln!(
                    "{}: runs {}..{} of this study are done; its manifest now records \
                     --confidence {} (the records do not depend on it)",
                    dir.display(),
                    m.first_run,
                    m.end_run,
                    m.confidence
                );
                return Ok(String::new());
            }
            if old.same_shard(&m) {
                eprintln!(
                    "{}: runs {}..{} of this study are done ({} matches); nothing to do",
                    dir.display(),
                    m.first_run,
                    m.end_run,
                    vsb::mc::shard::MANIFEST
                );
                return Ok(String::new());
            }
            return Err(Error::Invalid(format!(
                "{}: holds another shard (runs {}..{} of {} runs, seed {}, mission {} {}): give \
                 another --out or remove it",
                dir.display(),
                old.first_run,
                old.end_run,
                old.runs_total,
                old.seed,
                old.mission_file,
                old.mission_sha256
            )));
        }
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.display().to_string(),
            source: e,
        })?;
        remove_stale_temporaries(dir);
        // A shard killed after its records but before its manifest, last flown in the other
        // format: its records go, so the directory holds one record file.
        let other = if m.records == vsb::mc::shard::RECORDS {
            vsb::mc::parquet::RECORDS
        } else {
            vsb::mc::shard::RECORDS
        };
        let _ = std::fs::remove_file(dir.join(other));
        manifest = Some((m, text));
    }
    let records_path = match &manifest {
        Some((m, _)) => a.out.as_ref().map(|d| d.join(&m.records)),
        None => None,
    };
    let mut sinks = Sinks::new(
        &mission,
        &a.csv,
        user_records,
        records_path.as_deref().map(|p| (p, shard_format)),
        min_perigee_km,
        impact_objects,
    )?;
    let show = std::io::stderr().is_terminal();
    let bar = if show {
        let b = indicatif::ProgressBar::new(runs.end - runs.start);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs, {per_sec}, eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    // A hidden bar still takes a lock per update: skip it entirely off a terminal.
    let tick = || {
        if show {
            bar.inc(1)
        }
    };
    COOPERATIVE.store(true, Ordering::SeqCst);
    let mut kept: Vec<RunRecord> = Vec::new();
    let mut sink = |r: RunRecord| {
        if keep_records {
            kept.push(r.clone());
        }
        sinks.push(r)
    };
    let plain = |sink: &mut (dyn FnMut(RunRecord) -> Result<()> + Send)| {
        run_stream_with(
            &mission,
            &batch,
            &run_opts,
            runs.clone(),
            &tick,
            &INTERRUPTED,
            sink,
        )
    };
    #[cfg(feature = "lanes")]
    let flown = match a.lanes {
        Some(k) => vsb::mc::lanes::run_stream_laned(
            &mission,
            &batch,
            &run_opts,
            runs.clone(),
            usize::from(k),
            &tick,
            &INTERRUPTED,
            &mut sink,
        ),
        None => plain(&mut sink),
    };
    #[cfg(not(feature = "lanes"))]
    let flown = plain(&mut sink);
    let sobol = match (&flown, a.stats.sobol) {
        (Ok(()), true) => Some(vsb::mc::sobol::sobol_study(
            &mission,
            &kept,
            a.seed,
            threads,
            a.guided,
            &run_opts,
            a.stats.confidence,
            &tick,
            &INTERRUPTED,
        )),
        _ => None,
    };
    COOPERATIVE.store(false, Ordering::SeqCst);
    let sobol = sobol.transpose()?;
    bar.finish_and_clear();
    match flown {
        Err(e) if is_stdout(&a.csv) && broken_pipe(&e) => return Ok(String::new()),
        r => r?,
    }
    if INTERRUPTED.load(Ordering::SeqCst) {
        return Err(Error::Interrupted);
    }
    let acc = match sinks.finish() {
        Err(e) if is_stdout(&a.csv) && broken_pipe(&e) => return Ok(String::new()),
        r => r?,
    };
    if let (Some(dir), Some((mut m, text))) = (&a.out, manifest) {
        // The manifest last: a shard without one is not done.
        m.failed_runs = acc.failed_runs();
        m.wall_time_s = start.elapsed().as_secs_f64();
        write_atomic(&dir.join(vsb::mc::shard::MISSION_COPY), text.as_bytes())?;
        let json = serde_json::to_string_pretty(&m).map_err(|e| Error::Encode(e.to_string()))?;
        write_atomic(
            &dir.join(vsb::mc::shard::MANIFEST),
            (json + "\n").as_bytes(),
        )?;
    }
    Finish {
        shown: &shown,
        mission: &mission,
        batch,
        json: a.json,
        csv_to_stdout: is_stdout(&a.csv),
        plot: &a.plot,
        stats: &a.stats,
        sobol,
    }
    .output(acc, start)
}
