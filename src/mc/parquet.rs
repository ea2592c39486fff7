//! Per-run records as Apache Parquet (`--format parquet`, the `parquet` cargo feature): the
//! same columns as a shard's exact record file ([`crate::mc::records::header`] with
//! [`Precision::Exact`]) — the run index as `INT64` (logical `UINT64`), every dispersed input
//! and every output as `DOUBLE` (null where the CSV leaves the cell empty: a failed run's
//! outputs, an unguided run's solved delay, a failed draw's inputs), `outcome`, `error_kind`
//! and `error` as `UTF8` strings (`error_kind` and `error` null for a run that did not fail).
//! A shard of a study that flies impact points has the exact CSV's impact columns after
//! those ([`crate::mc::records::impact_header`]: per object its impact latitude, longitude, rad,
//! and range, km, as `DOUBLE`, null where the object did not come down). The doubles are the
//! bits vsb computed, so a Parquet file reads back to the same records as the exact CSV.
//!
//! Rows are written in row groups of [`ROW_GROUP_RUNS`] runs (the chunk the batch streams in),
//! so memory stays bounded at any N; the file is uncompressed (the crate is built without
//! codecs: DuckDB, polars, pandas/pyarrow read it as it is).
//!
//! Built without the feature, [`RunsParquet::new`] and [`read_records`] are the exit-2 error
//! [`unavailable`] saying how to build it; [`RunsParquet`] cannot then be constructed.

use crate::error::{Error, Result};
use crate::mc::batch::RunRecord;
#[cfg(feature = "parquet")]
use crate::mc::records::{header, impact_header, Precision};
use crate::mission::Mission;
use std::io::Write;
use std::path::Path;

/// A shard's record file name when its records are Parquet (CSV: [`crate::mc::shard::RECORDS`]).
pub const RECORDS: &str = "records.parquet";

/// Runs per row group: the 2048-run chunks a batch streams in.
pub const ROW_GROUP_RUNS: usize = 2048;

/// Whether this vsb was built with the `parquet` feature.
pub const AVAILABLE: bool = cfg!(feature = "parquet");

/// The error for Parquet asked of a vsb built without it (`what`: the option or file that
/// asked), an [`Error::Invalid`] (exit 2) saying how to build it.
pub fn unavailable(what: &str) -> Error {
    Error::Invalid(format!(
        "{what}: this vsb was built without Parquet support; build it with the `parquet` \
         feature: `cargo install --path . --features parquet` or `cargo run --release \
         --features parquet -- montecarlo …`"
    ))
}

/// Whether `path` names a Parquet file by its extension (`.parquet`, any case).
pub fn is_parquet_path(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
}

#[cfg(feature = "parquet")]
mod imp {
    use super::*;
    use crate::error::ErrorKind;
    use crate::mc::batch::{RunFailure, RunOutput};
    use crate::mc::stats::ellipse::{Impacts, MAX_IMPACT_OBJECTS};
    use parquet::basic::{ConvertedType, LogicalType, Repetition, Type as Physical};
    use parquet::column::reader::get_typed_column_reader;
    use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::errors::ParquetError;
    use parquet::file::properties::WriterProperties;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::{ColumnPath, Type};
    use std::sync::Arc;

    /// The outputs after the inputs (5 doubles), then `outcome`, `error_kind`, `error`.
    const OUTPUTS: usize = 5;

    /// The schema of the records of `dispersions` with the impact points of `objects` slots.
    fn schema(dispersions: &[String], objects: usize) -> std::result::Result<Type, ParquetError> {
        let names = header(dispersions, Precision::Exact);
        let mut fields = Vec::with_capacity(names.len());
        fields.push(Arc::new(
            Type::primitive_type_builder(&names[0], Physical::INT64)
                .with_repetition(Repetition::REQUIRED)
                .with_logical_type(Some(LogicalType::integer(64, false)))
                .build()?,
        ));
        for name in &names[1..=dispersions.len() + OUTPUTS] {
            fields.push(Arc::new(
                Type::primitive_type_builder(name, Physical::DOUBLE)
                    .with_repetition(Repetition::OPTIONAL)
                    .build()?,
            ));
        }
        for (k, name) in names[dispersions.len() + OUTPUTS + 1..].iter().enumerate() {
            // `outcome` always set; `error_kind`, `error` only for failures.
            let repetition = if k == 0 {
                Repetition::REQUIRED
            } else {
                Repetition::OPTIONAL
            };
            fields.push(Arc::new(
                Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
                    .with_repetition(repetition)
                    .with_logical_type(Some(LogicalType::String))
                    .with_converted_type(ConvertedType::UTF8)
                    .build()?,
            ));
        }
        for name in impact_header(objects) {
            fields.push(Arc::new(
                Type::primitive_type_builder(&name, Physical::DOUBLE)
                    .with_repetition(Repetition::OPTIONAL)
                    .build()?,
            ));
        }
        Type::group_type_builder("vsb_montecarlo_runs")
            .with_fields(fields)
            .build()
    }

    /// One nullable DOUBLE column of a row group being gathered.
    #[derive(Default)]
    struct Doubles {
        values: Vec<f64>,
        defs: Vec<i16>,
    }

    impl Doubles {
        fn push(&mut self, x: Option<f64>) {
            match x {
                Some(x) => {
                    self.values.push(x);
                    self.defs.push(1);
                }
                None => self.defs.push(0),
            }
        }
        fn clear(&mut self) {
            self.values.clear();
            self.defs.clear();
        }
    }

    /// One UTF8 column of a row group being gathered.
    #[derive(Default)]
    struct Strings {
        values: Vec<ByteArray>,
        defs: Vec<i16>,
    }

    impl Strings {
        fn push(&mut self, s: Option<&str>) {
            match s {
                Some(s) => {
                    self.values.push(ByteArray::from(s));
                    self.defs.push(1);
                }
                None => self.defs.push(0),
            }
        }
        fn clear(&mut self) {
            self.values.clear();
            self.defs.clear();
        }
    }

    /// Per-run records written as Parquet, row by row in the order given, a row group every
    /// [`ROW_GROUP_RUNS`] rows; [`RunsParquet::finish`] writes the footer.
    pub struct RunsParquet<W: Write + Send> {
        w: SerializedFileWriter<W>,
        min_perigee_km: f64,
        run: Vec<i64>,
        /// The inputs, then the outputs.
        doubles: Vec<Doubles>,
        outcome: Vec<ByteArray>,
        kind: Strings,
        error: Strings,
        /// Per impact slot its latitude, longitude and range columns.
        impacts: Vec<Doubles>,
        /// Launch site (latitude, longitude), rad: the origin of the impact ranges.
        site_rad: (f64, f64),
        rows: usize,
        /// The output's name in errors.
        path: String,
    }

    /// A Parquet error as an [`Error`]: an I/O failure keeps its error and names `path`.
    fn err(path: &str, e: ParquetError) -> Error {
        if let ParquetError::External(inner) = e {
            return match inner.downcast::<std::io::Error>() {
                Ok(io) => Error::Io {
                    path: path.to_string(),
                    source: *io,
                },
                Err(other) => Error::Encode(format!("{path}: Parquet encoding failed: {other}")),
            };
        }
        Error::Encode(format!("{path}: Parquet encoding failed: {e}"))
    }

    impl<W: Write + Send> RunsParquet<W> {
        /// Starts the Parquet records of `m`'s dispersions on `w` (`path` names it in errors);
        /// a run is an orbit when its perigee ≥ `min_perigee_km`.
        pub fn new(w: W, m: &Mission, min_perigee_km: f64, path: &Path) -> Result<Self> {
            Self::with_impacts(w, m, min_perigee_km, path, 0)
        }

        /// [`RunsParquet::new`] with the impact points of `impact_objects` slots after the
        /// other columns, as [`crate::mc::records::RunsCsv::with_impacts`] writes them.
        pub fn with_impacts(
            w: W,
            m: &Mission,
            min_perigee_km: f64,
            path: &Path,
            impact_objects: usize,
        ) -> Result<Self> {
            let impact_objects = impact_objects.min(MAX_IMPACT_OBJECTS);
            let shown = path.display().to_string();
            let names: Vec<String> = m.dispersions().iter().map(|d| d.name.clone()).collect();
            let schema = Arc::new(schema(&names, impact_objects).map_err(|e| err(&shown, e))?);
            let props = Arc::new(
                WriterProperties::builder()
                    .set_created_by(format!("vsb {}", env!("CARGO_PKG_VERSION")))
                    // Dictionaries pay for the few distinct strings, not for unique doubles.
                    .set_dictionary_enabled(false)
                    .set_column_dictionary_enabled(ColumnPath::from("outcome"), true)
                    .set_column_dictionary_enabled(ColumnPath::from("error_kind"), true)
                    .build(),
            );
            let w = SerializedFileWriter::new(w, schema, props).map_err(|e| err(&shown, e))?;
            Ok(RunsParquet {
                w,
                min_perigee_km,
                run: Vec::with_capacity(ROW_GROUP_RUNS),
                doubles: (0..names.len() + OUTPUTS)
                    .map(|_| Doubles::default())
                    .collect(),
                outcome: Vec::with_capacity(ROW_GROUP_RUNS),
                kind: Strings::default(),
                error: Strings::default(),
                impacts: (0..3 * impact_objects)
                    .map(|_| Doubles::default())
                    .collect(),
                site_rad: (m.latitude_rad, m.longitude_rad),
                rows: 0,
                path: shown,
            })
        }

        /// Writes one run's row.
        pub fn row(&mut self, r: &RunRecord) -> Result<()> {
            self.run.push(r.index as i64);
            let n_in = self.doubles.len() - OUTPUTS;
            for k in 0..n_in {
                self.doubles[k].push(r.inputs.get(k).copied());
            }
            let o = &mut self.doubles[n_in..];
            match &r.result {
                Ok(out) => {
                    o[0].push(Some(out.perigee_altitude_km));
                    o[1].push(Some(out.apogee_altitude_km));
                    o[2].push(Some(out.burnout_speed_inertial_m_s));
                    o[3].push(Some(out.burnout_flight_path_angle_deg));
                    o[4].push(out.solved_ignition_delay_s);
                    let orbit = out.perigee_altitude_km >= self.min_perigee_km;
                    self.outcome
                        .push(ByteArray::from(if orbit { "orbit" } else { "suborbital" }));
                    self.kind.push(None);
                    self.error.push(None);
                }
                Err(e) => {
                    for c in o.iter_mut() {
                        c.push(None);
                    }
                    self.outcome.push(ByteArray::from("failed"));
                    self.kind.push(Some(e.kind.name()));
                    self.error.push(Some(&e.message));
                }
            }
            for (k, c) in self.impacts.chunks_exact_mut(3).enumerate() {
                match r.result.as_ref().ok().and_then(|o| o.impacts.0[k]) {
                    Some((la, lo)) => {
                        let (lat0, lon0) = self.site_rad;
                        c[0].push(Some(la));
                        c[1].push(Some(lo));
                        c[2].push(Some(crate::sim::great_circle_m(lat0, lon0, la, lo) / 1e3));
                    }
                    None => c.iter_mut().for_each(|d| d.push(None)),
                }
            }
            self.rows += 1;
            if self.rows == ROW_GROUP_RUNS {
                self.flush_group()?;
            }
            Ok(())
        }

        /// Writes the gathered rows as one row group.
        fn flush_group(&mut self) -> Result<()> {
            if self.rows == 0 {
                return Ok(());
            }
            let path = self.path.clone();
            let e = |x| err(&path, x);
            let mut g = self.w.next_row_group().map_err(e)?;
            let mut c = 0usize;
            while let Some(mut col) = g.next_column().map_err(e)? {
                let n_doubles = self.doubles.len();
                if c == 0 {
                    col.typed::<Int64Type>()
                        .write_batch(&self.run, None, None)
                        .map_err(e)?;
                } else if c <= n_doubles {
                    let d = &self.doubles[c - 1];
                    col.typed::<DoubleType>()
                        .write_batch(&d.values, Some(&d.defs), None)
                        .map_err(e)?;
                } else if c == n_doubles + 1 {
                    col.typed::<ByteArrayType>()
                        .write_batch(&self.outcome, None, None)
                        .map_err(e)?;
                } else if c <= n_doubles + 3 {
                    let s = if c == n_doubles + 2 {
                        &self.kind
                    } else {
                        &self.error
                    };
                    col.typed::<ByteArrayType>()
                        .write_batch(&s.values, Some(&s.defs), None)
                        .map_err(e)?;
                } else {
                    let d = &self.impacts[c - n_doubles - 4];
                    col.typed::<DoubleType>()
                        .write_batch(&d.values, Some(&d.defs), None)
                        .map_err(e)?;
                }
                col.close().map_err(e)?;
                c += 1;
            }
            g.close().map_err(e)?;
            self.run.clear();
            self.doubles.iter_mut().for_each(Doubles::clear);
            self.outcome.clear();
            self.kind.clear();
            self.error.clear();
            self.impacts.iter_mut().for_each(Doubles::clear);
            self.rows = 0;
            Ok(())
        }

        /// Writes the last row group and the footer, and hands back the writer.
        pub fn finish(mut self) -> Result<W> {
            self.flush_group()?;
            let path = self.path;
            let mut w = self.w.into_inner().map_err(|e| err(&path, e))?;
            w.flush().map_err(|e| Error::Io { path, source: e })?;
            Ok(w)
        }
    }

    /// Reads a Parquet record file of `dispersions` (as [`RunsParquet`] writes it) and hands
    /// each record to `each` in file order. A schema that is not this study's, a null where a
    /// value is needed or an unknown outcome or error kind is an [`Error::Invalid`] naming the
    /// file, the row and the column.
    pub fn read_records(
        path: &Path,
        dispersions: &[String],
        each: &mut dyn FnMut(RunRecord) -> Result<()>,
    ) -> Result<()> {
        let shown = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| Error::Io {
            path: shown.clone(),
            source: e,
        })?;
        let bad = |what: String| Error::Invalid(format!("{shown}: {what}"));
        let reader =
            SerializedFileReader::new(file).map_err(|e| bad(format!("not a Parquet file: {e}")))?;
        let descr = reader.metadata().file_metadata().schema_descr();
        // Impact columns, if any: whole objects after the base columns.
        let base = header(dispersions, Precision::Exact).len();
        let extra = descr.num_columns().saturating_sub(base);
        let objects = if extra % 3 == 0 && extra / 3 <= MAX_IMPACT_OBJECTS {
            extra / 3
        } else {
            0
        };
        let expected = schema(dispersions, objects).map_err(|e| err(&shown, e))?;
        let same = descr.num_columns() == expected.get_fields().len()
            && expected.get_fields().iter().enumerate().all(|(i, f)| {
                let c = descr.column(i);
                c.name() == f.name()
                    && c.physical_type() == f.get_physical_type()
                    && c.self_type().get_basic_info().repetition()
                        == f.get_basic_info().repetition()
                    && c.max_rep_level() == 0
            });
        if !same {
            let mut names = header(dispersions, Precision::Exact);
            names.extend(impact_header(objects));
            return Err(bad(format!(
                "the columns are not those of this study's records (expected {})",
                names.join(",")
            )));
        }
        let nd = dispersions.len();
        let n_doubles = nd + OUTPUTS;
        let mut row = 0u64;
        let mut run: Vec<i64> = Vec::new();
        let mut doubles: Vec<(Vec<f64>, Vec<i16>)> = vec![(Vec::new(), Vec::new()); n_doubles];
        let mut strings: Vec<(Vec<ByteArray>, Vec<i16>)> = vec![(Vec::new(), Vec::new()); 3];
        // Per impact slot its latitude and longitude (the range is for readers, not read back).
        let mut impacts: Vec<(Vec<f64>, Vec<i16>)> = vec![(Vec::new(), Vec::new()); 2 * objects];
        let pe = |x: ParquetError| bad(format!("unreadable: {x}"));
        for g in 0..reader.num_row_groups() {
            let group = reader.get_row_group(g).map_err(pe)?;
            let rows = usize::try_from(group.metadata().num_rows())
                .map_err(|_| bad(format!("row group {g}: negative row count")))?;
            let read_all = |c: usize, what: &mut dyn FnMut(usize) -> Result<usize>| {
                let got = what(rows)?;
                if got != rows {
                    return Err(bad(format!(
                        "row group {g}, column {}: {got} rows of {rows}",
                        descr.column(c).name()
                    )));
                }
                Ok(())
            };
            run.clear();
            read_all(0, &mut |rows| {
                let mut r =
                    get_typed_column_reader::<Int64Type>(group.get_column_reader(0).map_err(pe)?);
                Ok(r.read_records(rows, None, None, &mut run).map_err(pe)?.0)
            })?;
            for (k, (v, d)) in doubles.iter_mut().enumerate() {
                v.clear();
                d.clear();
                read_all(k + 1, &mut |rows| {
                    let mut r = get_typed_column_reader::<DoubleType>(
                        group.get_column_reader(k + 1).map_err(pe)?,
                    );
                    Ok(r.read_records(rows, Some(d), None, v).map_err(pe)?.0)
                })?;
            }
            for (k, (v, d)) in strings.iter_mut().enumerate() {
                v.clear();
                d.clear();
                let c = n_doubles + 1 + k;
                read_all(c, &mut |rows| {
                    let mut r = get_typed_column_reader::<ByteArrayType>(
                        group.get_column_reader(c).map_err(pe)?,
                    );
                    Ok(r.read_records(rows, Some(d), None, v).map_err(pe)?.0)
                })?;
            }
            for (k, (v, d)) in impacts.iter_mut().enumerate() {
                v.clear();
                d.clear();
                let c = base + 3 * (k / 2) + k % 2;
                read_all(c, &mut |rows| {
                    let mut r = get_typed_column_reader::<DoubleType>(
                        group.get_column_reader(c).map_err(pe)?,
                    );
                    Ok(r.read_records(rows, Some(d), None, v).map_err(pe)?.0)
                })?;
            }
            // A required column has no definition levels: every row defined.
            let (outcome, _) = &strings[0];
            let mut cursor = vec![0usize; n_doubles];
            let mut icursor = vec![0usize; 2 * objects];
            let mut scursor = [0usize; 2];
            for i in 0..rows {
                row += 1;
                let cell = |k: usize, cursor: &mut [usize]| -> Option<f64> {
                    let (v, d) = &doubles[k];
                    (d[i] == 1).then(|| {
                        let x = v[cursor[k]];
                        cursor[k] += 1;
                        x
                    })
                };
                let text = |k: usize, scursor: &mut [usize; 2]| -> Result<Option<String>> {
                    let (v, d) = &strings[k + 1];
                    if d[i] != 1 {
                        return Ok(None);
                    }
                    let s = v[scursor[k]].as_utf8().map_err(|_| {
                        bad(format!(
                            "row {row}: {}: not UTF-8",
                            descr.column(n_doubles + 2 + k).name()
                        ))
                    })?;
                    scursor[k] += 1;
                    Ok(Some(s.to_string()))
                };
                let mut inputs = Vec::with_capacity(nd);
                let mut ended = false;
                for k in 0..nd {
                    match cell(k, &mut cursor) {
                        Some(x) if !ended => inputs.push(x),
                        _ => ended = true,
                    }
                }
                let outs: Vec<Option<f64>> =
                    (nd..n_doubles).map(|k| cell(k, &mut cursor)).collect();
                let kind = text(0, &mut scursor)?;
                let message = text(1, &mut scursor)?;
                let mut imp = Impacts::default();
                for (k, slot) in imp.0.iter_mut().enumerate().take(objects) {
                    let mut at = |j: usize| -> Option<f64> {
                        let (v, d) = &impacts[j];
                        (d[i] == 1).then(|| {
                            let x = v[icursor[j]];
                            icursor[j] += 1;
                            x
                        })
                    };
                    match (at(2 * k), at(2 * k + 1)) {
                        (None, None) => {}
                        (Some(la), Some(lo)) => *slot = Some((la, lo)),
                        _ => {
                            return Err(bad(format!(
                                "row {row}: {}/{}: a latitude without a longitude",
                                descr.column(base + 3 * k).name(),
                                descr.column(base + 3 * k + 1).name()
                            )))
                        }
                    }
                }
                let need = |k: usize| -> Result<f64> {
                    outs[k].ok_or_else(|| {
                        bad(format!(
                            "row {row}: {}: null in a run that did not fail",
                            descr.column(nd + 1 + k).name()
                        ))
                    })
                };
                let result = match outcome[i].as_utf8().unwrap_or("") {
                    "failed" => {
                        let name = kind.unwrap_or_default();
                        let kind = ErrorKind::from_name(&name).ok_or_else(|| {
                            bad(format!("row {row}: error_kind: unknown kind {name:?}"))
                        })?;
                        Err(RunFailure {
                            kind,
                            message: message.unwrap_or_default(),
                        })
                    }
                    "orbit" | "suborbital" => Ok(RunOutput {
                        perigee_altitude_km: need(0)?,
                        apogee_altitude_km: need(1)?,
                        burnout_speed_inertial_m_s: need(2)?,
                        burnout_flight_path_angle_deg: need(3)?,
                        solved_ignition_delay_s: outs[4],
                        impacts: imp,
                    }),
                    other => {
                        return Err(bad(format!(
                            "row {row}: outcome: expected orbit, suborbital or failed (got \
                             {other:?})"
                        )))
                    }
                };
                let index = u64::try_from(run[i])
                    .map_err(|_| bad(format!("row {row}: run: negative run index")))?;
                each(RunRecord {
                    index,
                    inputs,
                    result,
                })?;
            }
        }
        Ok(())
    }
}

#[cfg(feature = "parquet")]
pub use imp::{read_records, RunsParquet};

/// Built without the `parquet` feature: a type with no values, so nothing can write through
/// it; [`RunsParquet::new`] is the [`unavailable`] error.
#[cfg(not(feature = "parquet"))]
pub struct RunsParquet<W> {
    never: std::convert::Infallible,
    _w: std::marker::PhantomData<W>,
}

#[cfg(not(feature = "parquet"))]
impl<W: Write + Send> RunsParquet<W> {
    /// Always [`unavailable`] (built without the `parquet` feature).
    pub fn new(_w: W, _m: &Mission, _min_perigee_km: f64, path: &Path) -> Result<Self> {
        Err(unavailable(&path.display().to_string()))
    }

    /// Always [`unavailable`] (built without the `parquet` feature).
    pub fn with_impacts(
        _w: W,
        _m: &Mission,
        _min_perigee_km: f64,
        path: &Path,
        _impact_objects: usize,
    ) -> Result<Self> {
        Err(unavailable(&path.display().to_string()))
    }

    /// Unreachable: no value of this type exists.
    pub fn row(&mut self, _r: &RunRecord) -> Result<()> {
        match self.never {}
    }

    /// Unreachable: no value of this type exists.
    pub fn finish(self) -> Result<W> {
        match self.never {}
    }
}

/// Built without the `parquet` feature: always [`unavailable`].
#[cfg(not(feature = "parquet"))]
pub fn read_records(
    path: &Path,
    _dispersions: &[String],
    _each: &mut dyn FnMut(RunRecord) -> Result<()>,
) -> Result<()> {
    Err(unavailable(&path.display().to_string()))
}
