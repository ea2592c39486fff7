//! Lanes (feature `lanes`): runs flown K at a time interleaved on one thread give the records
//! of the one-at-a-time path, bit for bit. The expected records come from an independent path,
//! `mc::batch::run_one_with` (no coroutines, no switching), flown for the same indices; they
//! are compared through their `Debug` text, which writes every f64 in its shortest round-trip
//! form (so equal text = equal bits, −0.0 and NaN included) and every failure's message.
//! Without the feature, only the CLI test runs: `--lanes` is then refused, exit 2.
#[cfg(feature = "lanes")]
mod laned {
    use std::path::Path;
    use std::sync::atomic::AtomicBool;
    use vsb::mc::batch::{
        run_one_with, run_stream_with, Batch, RunOptions, RunRecord, DEFAULT_SEED,
    };
    use vsb::mc::lanes::{
        check_lanes, run_chunk_laned, run_chunk_laned_with, run_stream_laned, MAX_LANES,
    };
    use vsb::Mission;

    fn vsb30() -> Mission {
        Mission::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("missions/vsb30-3.toml"))
            .expect("mission")
    }

    fn text(records: &[RunRecord]) -> Vec<String> {
        records.iter().map(|r| format!("{r:?}")).collect()
    }

    /// Runs `indices` laned at K = 2 and 4 and one at a time (the latter after, on the same thread:
    /// the lanes must have left no lane switch behind), and compares.
    fn same_as_one_at_a_time(m: &Mission, o: &RunOptions, guided: bool, indices: &[u64]) {
        let laned: Vec<(usize, Vec<RunRecord>)> = [2, 4]
            .iter()
            .map(|&k| {
                let r = run_chunk_laned(m, DEFAULT_SEED, indices, guided, o, k).expect("lanes");
                (k, r)
            })
            .collect();
        let one: Vec<RunRecord> = indices
            .iter()
            .map(|&i| run_one_with(m, DEFAULT_SEED, i, guided, o))
            .collect();
        assert!(one.iter().filter(|r| r.result.is_ok()).count() > indices.len() / 2);
        for (k, r) in laned {
            assert_eq!(r.len(), one.len(), "K = {k}");
            for (a, b) in text(&r).iter().zip(text(&one)) {
                assert_eq!(*a, b, "K = {k}, guided = {guided}");
            }
        }
    }

    #[test]
    fn plain_runs_laned_equal_one_at_a_time() {
        let m = vsb30();
        // What `vsb montecarlo` flies for this mission: to impact, with the spent stages (it is
        // suborbital), so the lanes switch inside every kind of flight segment.
        let o = RunOptions::for_mission(&m, false).expect("options");
        let indices: Vec<u64> = (0..200).collect();
        same_as_one_at_a_time(&m, &o, false, &indices);
    }

    #[test]
    fn guided_runs_laned_equal_one_at_a_time() {
        let m = vsb30();
        let o = RunOptions::for_mission(&m, false)
            .expect("options")
            .guided_for(&m, true);
        let indices: Vec<u64> = (0..200).collect();
        same_as_one_at_a_time(&m, &o, true, &indices);
    }

    #[test]
    fn records_come_back_in_the_order_of_the_indices() {
        let m = vsb30();
        let o = RunOptions::default();
        // Not contiguous, not sorted, fewer runs than lanes at the end of a task.
        let indices: Vec<u64> = vec![17, 3, 250, 4, 9000, 0, 1];
        let r = run_chunk_laned(&m, DEFAULT_SEED, &indices, false, &o, 4).expect("lanes");
        assert_eq!(r.iter().map(|r| r.index).collect::<Vec<_>>(), indices);
        same_as_one_at_a_time(&m, &o, false, &indices);
    }

    #[test]
    fn a_laned_stream_gives_the_batch_records_in_order_across_a_chunk() {
        let m = vsb30();
        let o = RunOptions::default();
        let b = Batch {
            runs: 2100,
            seed: DEFAULT_SEED,
            threads: 2,
            guided: false,
        };
        let never = AtomicBool::new(false);
        // 2100 runs: one chunk of STREAM_CHUNK = 2048 and a second one of 52.
        let mut laned = Vec::new();
        run_stream_laned(&m, &b, &o, 0..b.runs, 4, &|| {}, &never, &mut |r| {
            laned.push(r);
            Ok(())
        })
        .expect("laned stream");
        let mut plain = Vec::new();
        run_stream_with(&m, &b, &o, 0..b.runs, &|| {}, &never, &mut |r| {
            plain.push(r);
            Ok(())
        })
        .expect("stream");
        assert_eq!(laned.len(), 2100);
        assert_eq!(text(&laned), text(&plain));
    }

    #[test]
    fn the_lanes_really_interleave() {
        // Without switches the equality tests above would hold trivially. Each run of the VSB-30-3
        // takes several hundred right-hand-side evaluations (741 for the nominal ascent to last
        // burnout, README "Benchmarks"), each one a switch, and with two lanes the runs overlap:
        // the first one to finish is not necessarily the first one started, but both have
        // switched many times before either ends.
        let m = vsb30();
        let b = Batch {
            runs: 4,
            seed: DEFAULT_SEED,
            threads: 1,
            guided: false,
        };
        let never = AtomicBool::new(false);
        let l = run_chunk_laned_with(
            &m,
            &b,
            &RunOptions::default(),
            &[0, 1, 2, 3],
            2,
            &|| {},
            &never,
        )
        .expect("lanes");
        assert_eq!(l.records.iter().flatten().count(), 4);
        assert!(l.switches > 4 * 500, "{} switches", l.switches);
        // Cancelled before the start: no run flown, no switch.
        let cancel = AtomicBool::new(true);
        let l = run_chunk_laned_with(&m, &b, &RunOptions::default(), &[0, 1], 2, &|| {}, &cancel)
            .expect("lanes");
        assert!(l.records.iter().all(Option::is_none) && l.switches == 0);
    }

    #[test]
    fn lanes_out_of_range_are_refused() {
        for k in [0, MAX_LANES + 1] {
            let e = check_lanes(k).expect_err("out of range");
            assert!(e.to_string().contains("--lanes"), "{e}");
        }
        assert!(check_lanes(1).is_ok() && check_lanes(MAX_LANES).is_ok());
        let m = vsb30();
        assert!(run_chunk_laned(&m, DEFAULT_SEED, &[0], false, &RunOptions::default(), 0).is_err());
    }
}

/// `vsb montecarlo --lanes K`: with the feature, the CSV of the runs is byte for byte the one
/// without `--lanes` (the one-at-a-time path, an independent method); without it, exit 2 and a
/// message naming the feature.
#[test]
fn montecarlo_lanes_flag() {
    let exe = env!("CARGO_BIN_EXE_vsb");
    let dir = tempfile::tempdir().expect("tempdir");
    let csv = |name: &str, extra: &[&str]| {
        let path = dir.path().join(name);
        let out = std::process::Command::new(exe)
            .args(["montecarlo", "-n", "60", "--threads", "2", "--csv"])
            .arg(&path)
            .args(extra)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("vsb runs");
        (out, path)
    };
    let (out, path) = csv("laned.csv", &["--lanes", "3"]);
    if cfg!(feature = "lanes") {
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let (plain, plain_path) = csv("plain.csv", &[]);
        assert!(plain.status.success());
        let a = std::fs::read(path).expect("laned csv");
        assert_eq!(a, std::fs::read(plain_path).expect("plain csv"));
        assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), 61);
    } else {
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("--lanes") && err.contains("`lanes` feature"),
            "{err}"
        );
        assert!(!path.exists(), "no output written");
    }
}
