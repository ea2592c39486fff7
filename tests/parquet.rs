//! Parquet per-run records (`--format parquet`, `--records FILE.parquet`; the `parquet`
//! feature): read back with the parquet crate's own record reader (its row API, not the
//! column reader vsb merges with) and compared cell by cell with the CSV of the same study.
//! Built without the feature, the same options are an exit-2 error saying how to build it.
//!
//! Run with `cargo test --features parquet --test parquet`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn vsb(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vsb"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// missions/vsb30-3.toml with a first-stage thrust dispersion wide enough that some runs do
/// not lift off (as tests/failure_reasons.rs), so failed rows with null outputs, an error kind
/// and a message interleave with successes.
fn failing_mission(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/missions/vsb30-3.toml"
    ))
    .unwrap();
    let wide = text.replacen(
        "thrust_scale = { dist = \"normal\", sigma = 0.02 }",
        "thrust_scale = { dist = \"uniform\", min = -0.9, max = 0.0 }",
        1,
    );
    assert_ne!(wide, text, "the first stage's thrust dispersion moved");
    let p = dir.join("wide.toml");
    std::fs::write(&p, wide).unwrap();
    p
}

#[cfg(feature = "parquet")]
mod with_feature {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    /// A Parquet file's rows as the parquet crate's row reader gives them: column names and,
    /// per row, each cell.
    fn rows(p: &Path) -> (Vec<String>, Vec<Vec<Field>>, Vec<i64>) {
        let r = SerializedFileReader::new(std::fs::File::open(p).unwrap()).unwrap();
        let names = r
            .metadata()
            .file_metadata()
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect();
        let groups = r
            .metadata()
            .row_groups()
            .iter()
            .map(|g| g.num_rows())
            .collect();
        let rows = r
            .get_row_iter(None)
            .unwrap()
            .map(|row| {
                row.unwrap()
                    .into_columns()
                    .into_iter()
                    .map(|(_, f)| f)
                    .collect()
            })
            .collect();
        (names, rows, groups)
    }

    fn csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
        let mut rd = csv::Reader::from_path(p).unwrap();
        let h = rd.headers().unwrap().iter().map(String::from).collect();
        let rows = rd
            .records()
            .map(|r| r.unwrap().iter().map(String::from).collect())
            .collect();
        (h, rows)
    }

    /// Every cell of a Parquet record file against the exact CSV (shortest round-trip
    /// decimals): doubles bit for bit, empty cells as nulls, strings equal. Against a report
    /// CSV, `report` formats the double of column k as that CSV does. Returns the failed rows
    /// seen.
    fn compare(pq: &Path, csv_path: &Path, report: Option<&dyn Fn(usize, f64) -> String>) -> usize {
        let (names, prow, _) = rows(pq);
        let (header, crow) = csv(csv_path);
        assert_eq!(prow.len(), crow.len(), "row counts");
        let mut failed = 0;
        for (i, (p, c)) in prow.iter().zip(&crow).enumerate() {
            // The report CSV has no error_kind column: skip it there.
            let mut cells = c.iter();
            for (k, cell) in p.iter().enumerate() {
                if names[k] == "error_kind" && !header.contains(&names[k]) {
                    continue;
                }
                let text = cells.next().unwrap();
                match cell {
                    Field::ULong(run) => {
                        assert_eq!(k, 0);
                        assert_eq!(run.to_string(), *text, "row {i}");
                    }
                    Field::Double(x) => match report {
                        // Exact CSV: parse and compare the bits.
                        None => {
                            let y: f64 = text
                                .parse()
                                .unwrap_or_else(|_| panic!("row {i} {}: {text:?}", names[k]));
                            assert_eq!(x.to_bits(), y.to_bits(), "row {i} {}", names[k]);
                        }
                        Some(f) => assert_eq!(f(k, *x), *text, "row {i} {}", names[k]),
                    },
                    Field::Str(v) => {
                        if names[k] == "outcome" && v == "failed" {
                            failed += 1;
                        }
                        assert_eq!(v, text, "row {i} {}", names[k]);
                    }
                    Field::Null => assert_eq!(text, "", "row {i} {}", names[k]),
                    other => panic!("row {i} {}: unexpected {other:?}", names[k]),
                }
            }
            assert!(cells.next().is_none(), "row {i}: the CSV has more cells");
        }
        failed
    }

    #[test]
    fn a_shard_s_parquet_records_are_its_csv_records_cell_for_cell() {
        // Oracle: the exact records.csv of the same shard (shortest round-trip decimals, so the
        // parsed doubles are the computed bits), read with the csv crate; the Parquet file
        // read with the parquet crate's row reader. A range crossing row groups, with failures.
        let dir = tempfile::tempdir().unwrap();
        let m = failing_mission(dir.path());
        let (c, p) = (dir.path().join("c"), dir.path().join("p"));
        for (out, fmt) in [(&c, "csv"), (&p, "parquet")] {
            let o = vsb(&[
                "montecarlo",
                s(&m),
                "-n",
                "6000",
                "--seed",
                "11",
                "--runs",
                "1000..5500",
                "--threads",
                "2",
                "--out",
                s(out),
                "--format",
                fmt,
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
        }
        let pq = p.join("records.parquet");
        assert!(!p.join("records.csv").exists() && !c.join("records.parquet").exists());
        let failed = compare(&pq, &c.join("records.csv"), None);
        assert!(
            failed > 100,
            "only {failed} failed runs: widen the dispersion"
        );
        // Typed columns named as the CSV's header; bounded row groups (2048 runs).
        let (names, prow, groups) = rows(&pq);
        let (header, _) = csv(&c.join("records.csv"));
        assert_eq!(names, header);
        assert_eq!(groups, vec![2048, 2048, 4500 - 4096]);
        assert!(matches!(prow[0][0], Field::ULong(1000)));
        // The manifest names the record file (and so its format).
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p.join("shard.json")).unwrap()).unwrap();
        assert_eq!(j["records"], "records.parquet");
    }

    #[test]
    fn records_parquet_matches_the_report_csv_and_merge_reads_either_format() {
        // Oracle: the report CSV (--csv, inputs at 9 decimals and outputs at 6) of the same
        // study: each Parquet double printed that way is the CSV's text; and the single-machine
        // study, whose --csv and --json a merge of CSV and Parquet shards must reproduce.
        let dir = tempfile::tempdir().unwrap();
        let m = failing_mission(dir.path());
        let (a_csv, a_pq) = (dir.path().join("a.csv"), dir.path().join("a.parquet"));
        let one = vsb(&[
            "montecarlo",
            s(&m),
            "-n",
            "3000",
            "--seed",
            "5",
            "--guided",
            "--threads",
            "2",
            "--json",
            "--csv",
            s(&a_csv),
            "--records",
            s(&a_pq),
        ]);
        assert!(one.status.success(), "{}", stderr(&one));
        let (names, _, _) = rows(&a_pq);
        let nd = names.len() - 9; // run, the inputs, 5 outputs, outcome, error_kind, error
        let apogee = nd + 2;
        let report = |k: usize, x: f64| -> String {
            if k == apogee && !x.is_finite() {
                "inf".into()
            } else if k <= nd {
                format!("{x:.9}")
            } else {
                format!("{x:.6}")
            }
        };
        let failed = compare(&a_pq, &a_csv, Some(&report));
        assert!(failed > 50, "{failed}");
        // Same seed, same bytes at any thread count.
        let t1 = dir.path().join("t1.parquet");
        let o = vsb(&[
            "montecarlo",
            s(&m),
            "-n",
            "3000",
            "--seed",
            "5",
            "--guided",
            "--threads",
            "1",
            "--records",
            s(&t1),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(std::fs::read(&t1).unwrap() == std::fs::read(&a_pq).unwrap());
        // Three shards, the middle one as Parquet; merged to CSV and Parquet.
        let mut dirs = Vec::new();
        for k in 0..3 {
            let d = dir.path().join(format!("s{k}"));
            let shard = format!("{k}/3");
            let mut args = vec![
                "montecarlo",
                s(&m),
                "-n",
                "3000",
                "--seed",
                "5",
                "--guided",
                "--shard",
                &shard,
                "--out",
                s(&d),
            ];
            if k == 1 {
                args.extend(["--format", "parquet"]);
            }
            let o = vsb(&args);
            assert!(o.status.success(), "{}", stderr(&o));
            dirs.push(d);
        }
        let (m_csv, m_pq) = (dir.path().join("m.csv"), dir.path().join("m.parquet"));
        let mut args = vec!["montecarlo", "merge"];
        args.extend(dirs.iter().map(|d| s(d)));
        args.extend(["--json", "--csv", s(&m_csv), "--records", s(&m_pq)]);
        let merged = vsb(&args);
        assert!(merged.status.success(), "{}", stderr(&merged));
        assert_eq!(
            std::fs::read(&m_csv).unwrap(),
            std::fs::read(&a_csv).unwrap()
        );
        // The merged Parquet holds the same cells as the single run's.
        let (_, pa, _) = rows(&a_pq);
        let (_, pm, _) = rows(&m_pq);
        assert!(pa == pm, "merged Parquet rows differ");
        let strip = |b: &[u8]| {
            let mut v: serde_json::Value = serde_json::from_slice(b).unwrap();
            let o = v.as_object_mut().unwrap();
            o.remove("wall_time_s");
            o.remove("threads");
            v
        };
        assert_eq!(strip(&merged.stdout), strip(&one.stdout));
    }

    #[test]
    fn an_impact_study_s_parquet_shards_carry_its_impact_points_and_merge_to_the_single_run() {
        // Oracle: the exact records.csv of the same shard (impact columns included), cell for
        // cell; then Parquet shards merged give the single process's summary and GeoJSON.
        let dir = tempfile::tempdir().unwrap();
        let m = concat!(env!("CARGO_MANIFEST_DIR"), "/missions/vsb30.toml");
        let (c, p) = (dir.path().join("c"), dir.path().join("p"));
        for (out, fmt) in [(&c, "csv"), (&p, "parquet")] {
            let o = vsb(&[
                "montecarlo",
                m,
                "-n",
                "600",
                "--seed",
                "3",
                "--runs",
                "0..300",
                "--out",
                s(out),
                "--format",
                fmt,
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
        }
        compare(&p.join("records.parquet"), &c.join("records.csv"), None);
        let (names, _, _) = rows(&p.join("records.parquet"));
        assert!(names.iter().any(|n| n == "payload_impact_latitude_rad"));
        assert!(names.iter().any(|n| n == "stage1_impact_range_km"));
        let q = dir.path().join("q");
        let o = vsb(&[
            "montecarlo",
            m,
            "-n",
            "600",
            "--seed",
            "3",
            "--runs",
            "300..600",
            "--out",
            s(&q),
            "--format",
            "parquet",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let (g1, g2) = (
            dir.path().join("one.geojson"),
            dir.path().join("merged.geojson"),
        );
        let one = vsb(&[
            "montecarlo",
            m,
            "-n",
            "600",
            "--seed",
            "3",
            "--json",
            "--geojson",
            s(&g1),
        ]);
        assert!(one.status.success(), "{}", stderr(&one));
        let merged = vsb(&[
            "montecarlo",
            "merge",
            s(&p),
            s(&q),
            "--json",
            "--geojson",
            s(&g2),
        ]);
        assert!(merged.status.success(), "{}", stderr(&merged));
        let strip = |b: &[u8]| {
            let mut v: serde_json::Value = serde_json::from_slice(b).unwrap();
            let o = v.as_object_mut().unwrap();
            o.remove("wall_time_s");
            o.remove("threads");
            v
        };
        assert_eq!(strip(&merged.stdout), strip(&one.stdout));
        assert!(std::fs::read(&g1).unwrap() == std::fs::read(&g2).unwrap());
    }

    #[test]
    fn parquet_records_round_trip_every_bit_through_vsb_s_reader() {
        // Oracle: the records written are the records read (f64 by bits) for values the
        // report CSV would round, infinities, −0, a subnormal-adjacent value, a failure whose
        // message has commas, quotes and a newline, a failed draw with no inputs, and more
        // rows than one row group.
        use vsb::error::ErrorKind;
        use vsb::mc::batch::{RunFailure, RunOutput, RunRecord};
        let m = vsb::Mission::parse(
            include_str!("../missions/vsb30-3.toml"),
            Some(Path::new("t.toml")),
        )
        .unwrap();
        let names: Vec<String> = m.dispersions().iter().map(|d| d.name.clone()).collect();
        let nd = names.len();
        let mut recs = Vec::new();
        for i in 0..5000u64 {
            recs.push(match i % 3 {
                0 => RunRecord {
                    index: i,
                    inputs: (0..nd)
                        .map(|k| 0.1 + k as f64 * 1e-17 + i as f64 / 3.0)
                        .collect(),
                    result: Ok(RunOutput {
                        perigee_altitude_km: 151.123_456_789_012_34 + i as f64,
                        apogee_altitude_km: if i % 2 == 0 { f64::INFINITY } else { 1e300 },
                        burnout_speed_inertial_m_s: 7_800.000_000_000_1,
                        burnout_flight_path_angle_deg: -0.0,
                        solved_ignition_delay_s: (i % 2 == 0).then_some(f64::MIN_POSITIVE),
                        impacts: Default::default(),
                    }),
                },
                1 => RunRecord {
                    index: i,
                    inputs: vec![f64::MAX; nd],
                    result: Err(RunFailure {
                        kind: ErrorKind::NoLiftoff,
                        message: "thrust 1,2 \"N\" below weight\nsecond line".into(),
                    }),
                },
                _ => RunRecord {
                    index: i,
                    inputs: Vec::new(),
                    result: Err(RunFailure {
                        kind: ErrorKind::DispersionDraw,
                        message: String::new(),
                    }),
                },
            });
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("r.parquet");
        let mut w = vsb::mc::parquet::RunsParquet::new(Vec::new(), &m, 150.0, &p).unwrap();
        for r in &recs {
            w.row(r).unwrap();
        }
        std::fs::write(&p, w.finish().unwrap()).unwrap();
        let mut back = Vec::new();
        vsb::mc::parquet::read_records(&p, &names, &mut |r| {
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
            assert_eq!(bits(a), bits(b), "run {}", a.index);
            assert_eq!(a.result.as_ref().err(), b.result.as_ref().err());
            assert_eq!(
                a.result
                    .as_ref()
                    .map(|o| o.solved_ignition_delay_s.is_some())
                    .ok(),
                b.result
                    .as_ref()
                    .map(|o| o.solved_ignition_delay_s.is_some())
                    .ok()
            );
        }
        // Another study's dispersion set is refused by the columns; a truncated file too.
        let e = vsb::mc::parquet::read_records(&p, &names[1..], &mut |_| Ok(())).unwrap_err();
        assert!(e.to_string().contains("columns"), "{e}");
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        let e = vsb::mc::parquet::read_records(&p, &names, &mut |_| Ok(())).unwrap_err();
        assert!(e.to_string().contains("not a Parquet file"), "{e}");
    }

    #[test]
    fn format_options_are_checked() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("o");
        // --format with nothing to format, Parquet to stdout.
        let o = vsb(&["montecarlo", "-n", "10", "--format", "parquet"]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("--records FILE or of a shard's --out DIR"));
        let o = vsb(&["montecarlo", "-n", "10", "--records", "-"]);
        assert_eq!(o.status.code(), Some(2));
        // A shard done as CSV, asked again as Parquet: named, not silently "done".
        let shard = ["montecarlo", "-n", "20", "--shard", "0/2", "--out", s(&out)];
        assert!(vsb(&shard).status.success());
        let mut again = shard.to_vec();
        again.extend(["--format", "parquet"]);
        let o = vsb(&again);
        assert_eq!(o.status.code(), Some(2));
        assert!(stderr(&o).contains("give --format csv"), "{}", stderr(&o));
        // A truncated Parquet shard: merge refuses it (exit 2) naming the file.
        std::fs::remove_dir_all(&out).unwrap();
        assert!(vsb(&again).status.success());
        let rec = out.join("records.parquet");
        let bytes = std::fs::read(&rec).unwrap();
        std::fs::write(&rec, &bytes[..bytes.len() - 20]).unwrap();
        let other = dir.path().join("o1");
        let o = vsb(&[
            "montecarlo",
            "-n",
            "20",
            "--shard",
            "1/2",
            "--out",
            s(&other),
        ]);
        assert!(o.status.success());
        let o = vsb(&["montecarlo", "merge", s(&out), s(&other)]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("records.parquet"), "{}", stderr(&o));
    }
}

#[cfg(not(feature = "parquet"))]
#[test]
fn without_the_feature_parquet_is_an_exit_2_error_saying_how_to_build_it() {
    let dir = tempfile::tempdir().unwrap();
    let m = failing_mission(dir.path());
    let pq = dir.path().join("r.parquet");
    let out = dir.path().join("s");
    for args in [
        vec!["montecarlo", "-n", "10", "--records", s(&pq)],
        vec![
            "montecarlo",
            "-n",
            "10",
            "--shard",
            "0/1",
            "--out",
            s(&out),
            "--format",
            "parquet",
        ],
        vec![
            "montecarlo",
            s(&m),
            "-n",
            "10",
            "--records",
            s(&pq),
            "--format",
            "parquet",
        ],
    ] {
        let o = vsb(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = stderr(&o);
        assert!(e.contains("--features parquet"), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
    }
    // Nothing written, not even the shard directory's records.
    assert!(!pq.exists());
    assert!(!out.join("records.parquet").exists());
}
