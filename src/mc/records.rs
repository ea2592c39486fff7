//! Per-run record files: the user-facing per-run CSV (`vsb montecarlo --csv`, inputs at 9
//! decimals and outputs at 6) and the exact record file of a shard (`records.csv`, every f64
//! in its shortest round-trip decimal form, so reading it back gives the same bits), both
//! written one row at a time ([`RunsCsv`]); [`read_records`] reads an exact file back.

use crate::error::{Error, ErrorKind, Result};
use crate::mc::batch::{RunFailure, RunOutput, RunRecord};
use crate::mc::stats::ellipse::{Impacts, MAX_IMPACT_OBJECTS};
use crate::mission::Mission;
use std::fmt::Write as _;
use std::io::Write;

/// How a [`RunsCsv`] prints numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// `vsb montecarlo --csv`: inputs `{:.9}`, outputs `{:.6}`, no `error_kind` column.
    Report,
    /// A shard's `records.csv`: every f64 as Rust's `{}` (the shortest decimal that parses
    /// back to the same f64; `inf`, `NaN`), plus an `error_kind` column
    /// ([`ErrorKind::name`]) so a failure reads back with its kind.
    Exact,
}

/// The output columns after the run index and the dispersed inputs.
const OUTPUT_COLUMNS: [&str; 5] = [
    "perigee_altitude_km",
    "apogee_altitude_km",
    "burnout_speed_inertial_m_s",
    "burnout_flight_path_angle_deg",
    "solved_ignition_delay_s",
];

/// The header of a record file of `dispersions` in `precision`.
pub fn header(dispersions: &[String], precision: Precision) -> Vec<String> {
    let mut h: Vec<String> = vec!["run".into()];
    h.extend(dispersions.iter().cloned());
    h.extend(OUTPUT_COLUMNS.map(String::from));
    h.push("outcome".into());
    if precision == Precision::Exact {
        h.push("error_kind".into());
    }
    h.push("error".into());
    h
}

/// The impact columns of an exact record file flying `objects` impact slots (slot 0 the
/// flight itself, slot k stage k): per object its impact latitude and longitude, rad (every
/// bit, as the statistics read them), and its great-circle range from the site, km (for the
/// reader; recomputed, not read back). Cells are empty where the object did not come down.
pub fn impact_header(objects: usize) -> Vec<String> {
    (0..objects)
        .flat_map(|k| {
            let name = if k == 0 {
                "payload".to_string()
            } else {
                format!("stage{k}")
            };
            [
                format!("{name}_impact_latitude_rad"),
                format!("{name}_impact_longitude_rad"),
                format!("{name}_impact_range_km"),
            ]
        })
        .collect()
}

/// The impact slots a shard of `m` records when it flies impacts: the flight itself and
/// every stage (a stage k jettisoned lands in slot k; the last one after payload
/// separation), at most [`MAX_IMPACT_OBJECTS`].
pub fn impact_objects(m: &Mission) -> usize {
    (m.vehicle().stages().len() + 1).min(MAX_IMPACT_OBJECTS)
}

/// A per-run CSV written row by row (header first), in run-index order as the rows are given.
pub struct RunsCsv<W: Write> {
    w: csv::Writer<W>,
    inputs: usize,
    /// Impact slots written after the other columns (exact files of impact studies only).
    impact_objects: usize,
    /// Launch site (latitude, longitude), rad: the origin of the impact ranges.
    site_rad: (f64, f64),
    min_perigee_km: f64,
    precision: Precision,
    field: String,
    /// The output's name in errors.
    path: String,
}

fn enc(e: csv::Error) -> Error {
    Error::Encode(format!("CSV encoding failed: {e}"))
}

impl<W: Write> RunsCsv<W> {
    /// Starts the CSV of `m`'s dispersions on `w` (writes the header); a run is an orbit when
    /// its perigee ≥ `min_perigee_km`.
    pub fn new(w: W, m: &Mission, min_perigee_km: f64, precision: Precision) -> Result<Self> {
        Self::with_impacts(w, m, min_perigee_km, precision, 0)
    }

    /// [`RunsCsv::new`] with the impact points of `impact_objects` slots after the other
    /// columns ([`impact_header`]; only an exact file carries them, a report CSV ignores it).
    pub fn with_impacts(
        w: W,
        m: &Mission,
        min_perigee_km: f64,
        precision: Precision,
        impact_objects: usize,
    ) -> Result<Self> {
        let impact_objects = if precision == Precision::Exact {
            impact_objects.min(MAX_IMPACT_OBJECTS)
        } else {
            0
        };
        let names: Vec<String> = m.dispersions().iter().map(|d| d.name.clone()).collect();
        let mut w = csv::Writer::from_writer(w);
        let mut h = header(&names, precision);
        h.extend(impact_header(impact_objects));
        w.write_record(h).map_err(enc)?;
        Ok(RunsCsv {
            w,
            inputs: names.len(),
            impact_objects,
            site_rad: (m.latitude_rad, m.longitude_rad),
            min_perigee_km,
            precision,
            field: String::with_capacity(32),
            path: "the per-run CSV".into(),
        })
    }

    /// Names the output in write errors (default "the per-run CSV").
    pub fn named(mut self, path: &std::path::Path) -> Self {
        self.path = path.display().to_string();
        self
    }

    /// A CSV error as an [`Error`]: a failed write keeps its I/O error and names the output.
    fn err(&self, e: csv::Error) -> Error {
        match e.into_kind() {
            csv::ErrorKind::Io(source) => Error::Io {
                path: self.path.clone(),
                source,
            },
            k => Error::Encode(format!("CSV encoding failed: {k:?}")),
        }
    }

    fn number(&mut self, x: f64, decimals: usize) -> Result<()> {
        self.field.clear();
        let _ = match self.precision {
            Precision::Exact => write!(self.field, "{x}"),
            Precision::Report => write!(self.field, "{x:.decimals$}"),
        };
        self.w.write_field(&self.field).map_err(|e| self.err(e))
    }

    fn text(&mut self, s: &str) -> Result<()> {
        self.w.write_field(s).map_err(|e| self.err(e))
    }

    /// Writes one run's row.
    pub fn row(&mut self, r: &RunRecord) -> Result<()> {
        self.field.clear();
        let _ = write!(self.field, "{}", r.index);
        self.w.write_field(&self.field).map_err(|e| self.err(e))?;
        for k in 0..self.inputs {
            match r.inputs.get(k) {
                Some(&x) => self.number(x, 9)?,
                None => self.text("")?,
            }
        }
        match &r.result {
            Ok(o) => {
                self.number(o.perigee_altitude_km, 6)?;
                if self.precision == Precision::Report && !o.apogee_altitude_km.is_finite() {
                    // As the CSV always printed an unbound (or undefined) apogee.
                    self.text("inf")?;
                } else {
                    self.number(o.apogee_altitude_km, 6)?;
                }
                self.number(o.burnout_speed_inertial_m_s, 6)?;
                self.number(o.burnout_flight_path_angle_deg, 6)?;
                match o.solved_ignition_delay_s {
                    Some(d) => self.number(d, 6)?,
                    None => self.text("")?,
                }
                let orbit = o.perigee_altitude_km >= self.min_perigee_km;
                self.text(if orbit { "orbit" } else { "suborbital" })?;
                if self.precision == Precision::Exact {
                    self.text("")?;
                }
                self.text("")?;
            }
            Err(e) => {
                for _ in 0..OUTPUT_COLUMNS.len() {
                    self.text("")?;
                }
                self.text("failed")?;
                if self.precision == Precision::Exact {
                    self.text(e.kind.name())?;
                }
                self.text(&e.message)?;
            }
        }
        for k in 0..self.impact_objects {
            match r.result.as_ref().ok().and_then(|o| o.impacts.0[k]) {
                Some((la, lo)) => {
                    let (lat0, lon0) = self.site_rad;
                    self.number(la, 0)?;
                    self.number(lo, 0)?;
                    self.number(crate::sim::great_circle_m(lat0, lon0, la, lo) / 1e3, 0)?;
                }
                None => {
                    for _ in 0..3 {
                        self.text("")?;
                    }
                }
            }
        }
        self.w.write_record(None::<&[u8]>).map_err(|e| self.err(e))
    }

    /// Flushes the CSV and hands back the writer.
    pub fn finish(self) -> Result<W> {
        let path = self.path;
        self.w.into_inner().map_err(|e| Error::Io {
            path,
            source: std::io::Error::new(e.error().kind(), e.error().to_string()),
        })
    }
}

/// Reads an exact record file ([`Precision::Exact`]) of `dispersions` and hands each record to
/// `each` in file order, with its impact points when the file has impact columns
/// ([`impact_header`], any number of objects). A header that is not the expected one, a cell
/// that does not parse or a row of the wrong length is an [`Error::Invalid`] naming the file,
/// the line and the column.
pub fn read_records(
    path: &std::path::Path,
    dispersions: &[String],
    each: &mut dyn FnMut(RunRecord) -> Result<()>,
) -> Result<()> {
    let shown = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|e| Error::Io {
        path: shown.clone(),
        source: e,
    })?;
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(std::io::BufReader::with_capacity(1 << 16, file));
    let bad = |line: u64, what: String| Error::Invalid(format!("{shown}, line {line}: {what}"));
    let mut expected = header(dispersions, Precision::Exact);
    let base = expected.len();
    let mut objects = 0usize;
    let mut rec = csv::StringRecord::new();
    let mut line = 0u64;
    let nd = dispersions.len();
    while rd
        .read_record(&mut rec)
        .map_err(|e| bad(line + 1, format!("not CSV: {e}")))?
    {
        line += 1;
        if line == 1 {
            // Impact columns, if any: whole objects after the base columns.
            let extra = rec.len().saturating_sub(base);
            if extra % 3 == 0 && extra / 3 <= MAX_IMPACT_OBJECTS {
                objects = extra / 3;
                expected.extend(impact_header(objects));
            }
            if rec.iter().ne(expected.iter().map(String::as_str)) {
                return Err(bad(
                    1,
                    format!(
                        "the header is not that of this study's records (expected {})",
                        expected.join(",")
                    ),
                ));
            }
            continue;
        }
        if rec.len() != expected.len() {
            return Err(bad(
                line,
                format!("{} columns, expected {}", rec.len(), expected.len()),
            ));
        }
        let num = |c: usize| -> Result<f64> {
            rec[c].parse::<f64>().map_err(|_| {
                bad(
                    line,
                    format!("{}: not a number ({:?})", expected[c], &rec[c]),
                )
            })
        };
        let index = rec[0]
            .parse::<u64>()
            .map_err(|_| bad(line, format!("run: not a run index ({:?})", &rec[0])))?;
        let mut inputs = Vec::with_capacity(nd);
        for c in 1..=nd {
            if rec[c].is_empty() {
                break;
            }
            inputs.push(num(c)?);
        }
        let o = nd + 1;
        let result = match &rec[o + 5] {
            "failed" => {
                let kind = ErrorKind::from_name(&rec[o + 6]).ok_or_else(|| {
                    bad(line, format!("error_kind: unknown kind {:?}", &rec[o + 6]))
                })?;
                Err(RunFailure {
                    kind,
                    message: rec[o + 7].to_string(),
                })
            }
            "orbit" | "suborbital" => Ok(RunOutput {
                perigee_altitude_km: num(o)?,
                apogee_altitude_km: num(o + 1)?,
                burnout_speed_inertial_m_s: num(o + 2)?,
                burnout_flight_path_angle_deg: num(o + 3)?,
                solved_ignition_delay_s: if rec[o + 4].is_empty() {
                    None
                } else {
                    Some(num(o + 4)?)
                },
                impacts: {
                    let mut imp = Impacts::default();
                    for (k, slot) in imp.0.iter_mut().enumerate().take(objects) {
                        let c = base + 3 * k;
                        match (rec[c].is_empty(), rec[c + 1].is_empty()) {
                            (true, true) => {}
                            (false, false) => *slot = Some((num(c)?, num(c + 1)?)),
                            _ => {
                                return Err(bad(
                                    line,
                                    format!(
                                        "{}/{}: a latitude without a longitude",
                                        expected[c],
                                        expected[c + 1]
                                    ),
                                ))
                            }
                        }
                    }
                    imp
                },
            }),
            other => {
                return Err(bad(
                    line,
                    format!("outcome: expected orbit, suborbital or failed (got {other:?})"),
                ))
            }
        };
        each(RunRecord {
            index,
            inputs,
            result,
        })?;
    }
    if line == 0 {
        return Err(bad(1, "empty file (no header)".into()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_reads_back_from_its_name() {
        // Oracle: ErrorKind::name is the inverse mapping.
        for name in [
            "input",
            "no-liftoff",
            "impact-before-burnout",
            "dispersion-out-of-range",
            "interrupted",
        ] {
            assert_eq!(ErrorKind::from_name(name).map(ErrorKind::name), Some(name));
        }
        assert_eq!(ErrorKind::from_name("nonsense"), None);
    }

    #[test]
    fn exact_records_round_trip_every_bit() {
        // Oracle: the records written are the records read (f64 compared by bits), for values
        // whose 9- or 6-decimal forms would not round-trip, infinities, a NaN-free failure
        // with commas and quotes, and a failed draw with no inputs.
        let m = Mission::parse(
            crate::mc::records::tests::MISSION,
            Some(std::path::Path::new("t.toml")),
        )
        .unwrap();
        let names: Vec<String> = m.dispersions().iter().map(|d| d.name.clone()).collect();
        assert!(!names.is_empty());
        let nd = names.len();
        let recs = vec![
            RunRecord {
                index: 7,
                inputs: (0..nd)
                    .map(|k| 0.1 + k as f64 * 1e-17 + 1.0 / 3.0)
                    .collect(),
                result: Ok(RunOutput {
                    perigee_altitude_km: 151.123_456_789_012_34,
                    apogee_altitude_km: f64::INFINITY,
                    burnout_speed_inertial_m_s: 7_800.000_000_000_1,
                    burnout_flight_path_angle_deg: -0.0,
                    solved_ignition_delay_s: Some(f64::MIN_POSITIVE),
                    impacts: Default::default(),
                }),
            },
            RunRecord {
                index: 8,
                inputs: vec![f64::MAX; nd],
                result: Err(RunFailure {
                    kind: ErrorKind::NoLiftoff,
                    message: "thrust 1,2 \"N\" below weight\nsecond line".into(),
                }),
            },
            RunRecord {
                index: 9,
                inputs: Vec::new(),
                result: Err(RunFailure {
                    kind: ErrorKind::DispersionDraw,
                    message: String::new(),
                }),
            },
        ];
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("records.csv");
        let mut w = RunsCsv::new(Vec::new(), &m, 150.0, Precision::Exact).unwrap();
        for r in &recs {
            w.row(r).unwrap();
        }
        std::fs::write(&p, w.finish().unwrap()).unwrap();
        let mut back = Vec::new();
        read_records(&p, &names, &mut |r| {
            back.push(r);
            Ok(())
        })
        .unwrap();
        assert_eq!(back.len(), recs.len());
        let bits = |r: &RunRecord| -> Vec<u64> {
            let mut v: Vec<u64> = r.inputs.iter().map(|x| x.to_bits()).collect();
            if let Ok(o) = &r.result {
                v.extend(
                    [
                        o.perigee_altitude_km,
                        o.apogee_altitude_km,
                        o.burnout_speed_inertial_m_s,
                        o.burnout_flight_path_angle_deg,
                        o.solved_ignition_delay_s.unwrap_or(f64::NAN),
                    ]
                    .map(f64::to_bits),
                );
            }
            v
        };
        for (a, b) in recs.iter().zip(&back) {
            assert_eq!(a.index, b.index);
            assert_eq!(bits(a), bits(b));
            assert_eq!(a.result.as_ref().err(), b.result.as_ref().err());
        }
        // A record file of another dispersion set is refused by its header.
        let err = read_records(&p, &names[1..], &mut |_| Ok(())).unwrap_err();
        assert!(err.to_string().contains("header"), "{err}");
    }

    pub(super) const MISSION: &str = include_str!("../../missions/vsb30-3.toml");
}
