//! Monte Carlo beyond one machine (issue 11): a study flown as M separate processes — each
//! given its shard the way Slurm, Kubernetes, AWS Batch or GNU parallel give it — and merged
//! equals the study flown by one process, byte for byte (`--csv`) and field for field
//! (`--json`, but `wall_time_s` and `threads`); a killed shard is simply flown again; a gap or
//! an overlap is refused with the ranges named and the commands that fly the missing runs.
//!
//! Oracle throughout: the single-process study (`vsb montecarlo -n N --seed S --json --csv`),
//! an independent path (one batch, no shard files, no merge) whose per-run records are those of
//! the `(seed, i)` streams; a shard set must reproduce it exactly.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SCHEDULER_VARS: [&str; 9] = [
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_MAX",
    "SLURM_ARRAY_TASK_COUNT",
    "SLURM_ARRAY_TASK_STEP",
    "JOB_COMPLETION_INDEX",
    "AWS_BATCH_JOB_ARRAY_INDEX",
    "AWS_BATCH_JOB_ARRAY_SIZE",
    "SLURM_ARRAY_JOB_ID",
];

/// `vsb ARGS` with no scheduler variable but those in `env`.
fn vsb_env(args: &[&str], env: &[(&str, String)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vsb"));
    c.args(args);
    for v in SCHEDULER_VARS {
        c.env_remove(v);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

fn vsb(args: &[&str]) -> Output {
    vsb_env(args, &[])
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The summary JSON without the two fields that describe the machine, not the study.
fn study_json(stdout: &[u8]) -> serde_json::Value {
    let mut j: serde_json::Value = serde_json::from_slice(stdout).unwrap();
    let o = j.as_object_mut().unwrap();
    assert!(o.remove("wall_time_s").is_some() && o.remove("threads").is_some());
    j
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The single-process study: its JSON and its per-run CSV.
fn single(dir: &Path, n: &str, seed: &str) -> (serde_json::Value, Vec<u8>) {
    let csv = dir.join("single.csv");
    let o = vsb(&[
        "montecarlo",
        "-n",
        n,
        "--seed",
        seed,
        "--json",
        "--csv",
        s(&csv),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    (study_json(&o.stdout), std::fs::read(csv).unwrap())
}

/// Merges `dirs`, expecting success: its JSON and merged CSV.
fn merge(dir: &Path, dirs: &[PathBuf]) -> (serde_json::Value, Vec<u8>) {
    let csv = dir.join("merged.csv");
    let mut args = vec!["montecarlo", "merge"];
    args.extend(dirs.iter().map(|d| s(d)));
    args.extend(["--json", "--csv", s(&csv)]);
    let o = vsb(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    (study_json(&o.stdout), std::fs::read(csv).unwrap())
}

#[test]
fn each_scheduler_s_shards_merge_to_the_single_process_study() {
    let d = tempfile::tempdir().unwrap();
    let (n, seed, m) = ("900", "11", 3u64);
    let (j1, csv1) = single(d.path(), n, seed);
    assert_eq!(j1["runs"], 900);
    // How each scheduler tells task k of 3 who it is (its documented variables).
    type Env = Vec<(&'static str, String)>;
    type Task = Box<dyn Fn(u64) -> (Vec<String>, Env)>;
    let schedulers: Vec<(&str, Task)> = vec![
        (
            // `sbatch --array=1-3`: ids from 1, SLURM_ARRAY_TASK_MIN says so.
            "slurm",
            Box::new(|k| {
                (
                    vec!["--shard".into(), "auto".into()],
                    vec![
                        ("SLURM_ARRAY_JOB_ID", "4242".into()),
                        ("SLURM_ARRAY_TASK_ID", (k + 1).to_string()),
                        ("SLURM_ARRAY_TASK_MIN", "1".into()),
                        ("SLURM_ARRAY_TASK_MAX", "3".into()),
                        ("SLURM_ARRAY_TASK_COUNT", "3".into()),
                    ],
                )
            }),
        ),
        (
            // An Indexed Job with completions: 3: the index only, the count from --shards.
            "kubernetes",
            Box::new(|k| {
                (
                    vec![
                        "--shard".into(),
                        "auto".into(),
                        "--shards".into(),
                        "3".into(),
                    ],
                    vec![("JOB_COMPLETION_INDEX", k.to_string())],
                )
            }),
        ),
        (
            "aws-batch",
            Box::new(|k| {
                (
                    vec!["--shard".into(), "auto".into()],
                    vec![
                        ("AWS_BATCH_JOB_ARRAY_INDEX", k.to_string()),
                        ("AWS_BATCH_JOB_ARRAY_SIZE", "3".into()),
                    ],
                )
            }),
        ),
        (
            // `parallel vsb montecarlo … --shard {}/3 ::: 0 1 2` (HTCondor: $(Process)/3).
            "gnu-parallel",
            Box::new(|k| (vec!["--shard".into(), format!("{k}/3")], vec![])),
        ),
        (
            // Explicit ranges, uneven on purpose.
            "ranges",
            Box::new(|k| {
                let r = ["0..1", "1..500", "500..900"][k as usize];
                (vec!["--runs".into(), r.into()], vec![])
            }),
        ),
    ];
    for (name, task) in &schedulers {
        let mut dirs = Vec::new();
        // Tasks in reverse order: they are independent processes.
        for k in (0..m).rev() {
            let out = d.path().join(format!("{name}-{k}"));
            let (extra, env) = task(k);
            let mut args = vec!["montecarlo", "-n", n, "--seed", seed, "--out", s(&out)];
            args.extend(extra.iter().map(String::as_str));
            if k == 1 {
                args.extend(["--threads", "1"]);
            }
            let o = vsb_env(&args, &env);
            assert!(o.status.success(), "{name} task {k}: {}", stderr(&o));
            assert!(out.join("shard.json").exists(), "{name} task {k}");
            dirs.push(out);
        }
        let (j, csv) = merge(d.path(), &dirs);
        assert_eq!(j, j1, "{name}: merged --json differs from one process");
        assert!(csv == csv1, "{name}: merged --csv differs from one process");
    }
}

#[test]
fn a_killed_shard_leaves_no_manifest_and_is_flown_again() {
    let d = tempfile::tempdir().unwrap();
    let (n, seed) = ("8000", "3");
    let s0 = d.path().join("s0");
    let s1 = d.path().join("s1");
    let o = vsb(&[
        "montecarlo",
        "-n",
        n,
        "--seed",
        seed,
        "--shard",
        "0/2",
        "--out",
        s(&s0),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Shard 1 (4000 runs, a few seconds): SIGKILL once its record file is being written.
    let mut child = Command::new(env!("CARGO_BIN_EXE_vsb"))
        .args([
            "montecarlo",
            "-n",
            n,
            "--seed",
            seed,
            "--shard",
            "1/2",
            "--out",
            s(&s1),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let writing = || {
        std::fs::read_dir(&s1).is_ok_and(|rd| {
            rd.flatten()
                .any(|e| e.file_name().to_string_lossy().starts_with(".records.csv."))
        })
    };
    let t0 = std::time::Instant::now();
    while !writing() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    if status.success() {
        // The shard finished before the kill (a very fast machine): nothing to test here.
        eprintln!("shard finished before SIGKILL; kill/rerun not exercised");
    } else {
        assert!(
            !s1.join("shard.json").exists(),
            "a killed shard has no manifest"
        );
        assert!(
            !s1.join("records.csv").exists(),
            "nor a renamed record file"
        );
        // Merge refuses the unfinished shard and says to rerun it.
        let o = vsb(&["montecarlo", "merge", s(&s0), s(&s1)]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("did not finish") && e.contains("runs 4000..8000 are missing"),
            "{e}"
        );
        // …with the command that flies it again, in its own directory.
        let again = format!("--shard 1/2 --out {}", s(&s1));
        assert!(e.contains(&again), "{e}");
    }
    // Rerun: flies the shard from the start, clears the killed run's temporary file.
    let o = vsb(&[
        "montecarlo",
        "-n",
        n,
        "--seed",
        seed,
        "--shard",
        "1/2",
        "--out",
        s(&s1),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<String> = std::fs::read_dir(&s1)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["mission.toml", "records.csv", "shard.json"]);
    let (j, csv) = merge(d.path(), &[s0.clone(), s1.clone()]);
    let (j1, csv1) = single(d.path(), n, seed);
    assert_eq!(j, j1);
    assert!(csv == csv1, "merged CSV differs from one process");
    // A finished shard is not flown again: same files, same bytes, a message.
    let before = std::fs::read(s1.join("records.csv")).unwrap();
    let mtime = std::fs::metadata(s1.join("shard.json"))
        .unwrap()
        .modified()
        .unwrap();
    let o = vsb(&[
        "montecarlo",
        "-n",
        n,
        "--seed",
        seed,
        "--shard",
        "1/2",
        "--out",
        s(&s1),
    ]);
    assert!(
        o.status.success() && stderr(&o).contains("nothing to do"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(s1.join("records.csv")).unwrap(), before);
    assert_eq!(
        std::fs::metadata(s1.join("shard.json"))
            .unwrap()
            .modified()
            .unwrap(),
        mtime
    );
    // The directory of another study is refused, not overwritten.
    let o = vsb(&[
        "montecarlo",
        "-n",
        n,
        "--seed",
        "4",
        "--shard",
        "1/2",
        "--out",
        s(&s1),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another shard"), "{}", stderr(&o));
    assert_eq!(std::fs::read(s1.join("records.csv")).unwrap(), before);
}

#[test]
fn gaps_and_overlaps_are_named_and_the_printed_command_fills_the_gap() {
    let d = tempfile::tempdir().unwrap();
    let (n, seed) = ("400", "9");
    let dir = |k: u64| d.path().join(format!("part{k}"));
    for k in [0u64, 1, 3] {
        let shard = format!("{k}/4");
        let o = vsb(&[
            "montecarlo",
            "-n",
            n,
            "--seed",
            seed,
            "--shard",
            &shard,
            "--out",
            s(&dir(k)),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // Shard 2 of 4 (runs 200..300) is missing.
    let o = vsb(&["montecarlo", "merge", s(&dir(0)), s(&dir(1)), s(&dir(3))]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("runs 200..300 are missing"), "{e}");
    let cmd = e
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("vsb montecarlo"))
        .unwrap_or_else(|| panic!("no rerun command in: {e}"));
    assert!(
        cmd.contains("--shard 2/4") && cmd.contains(s(&dir(2))),
        "{cmd}"
    );
    // The printed command (paths here need no quoting) flies exactly the missing shard.
    let words: Vec<&str> = cmd.split_whitespace().skip(1).collect();
    let o = vsb(&words);
    assert!(o.status.success(), "{cmd}: {}", stderr(&o));
    let all: Vec<PathBuf> = (0..4).map(dir).collect();
    let (j, csv) = merge(d.path(), &all);
    let (j1, csv1) = single(d.path(), n, seed);
    assert_eq!(j, j1);
    assert!(csv == csv1);
    // The figures too: the same SVG bytes from the merge as from one process.
    let (p1, p2) = (d.path().join("plot1"), d.path().join("plot2"));
    let o = vsb(&["montecarlo", "-n", n, "--seed", seed, "--plot", s(&p1)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut args = vec!["montecarlo", "merge"];
    args.extend(all.iter().map(|p| s(p)));
    args.extend(["--plot", s(&p2)]);
    let o = vsb(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let svgs: Vec<_> = std::fs::read_dir(&p1)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(svgs.len(), 4);
    for f in svgs {
        assert!(
            std::fs::read(p1.join(&f)).unwrap() == std::fs::read(p2.join(&f)).unwrap(),
            "{f:?}"
        );
    }
    // Overlap: a range flown twice is named with its directories.
    let extra = d.path().join("extra");
    let o = vsb(&[
        "montecarlo",
        "-n",
        n,
        "--seed",
        seed,
        "--runs",
        "250..350",
        "--out",
        s(&extra),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut args = vec!["montecarlo", "merge"];
    args.extend(all.iter().map(|p| s(p)));
    args.push(s(&extra));
    let o = vsb(&args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("runs 250..300 are in more than one shard"),
        "{e}"
    );
    assert!(
        e.contains("runs 300..350 are in more than one shard"),
        "{e}"
    );
    assert!(e.contains("extra"), "{e}");
    // Shards of another seed are not of this study.
    let other = d.path().join("other");
    let o = vsb(&[
        "montecarlo",
        "-n",
        n,
        "--seed",
        "10",
        "--shard",
        "2/4",
        "--out",
        s(&other),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = vsb(&[
        "montecarlo",
        "merge",
        s(&dir(0)),
        s(&dir(1)),
        s(&other),
        s(&dir(3)),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("seed 9 vs 10"), "{e}");
}

#[test]
fn bad_shard_options_are_refused_with_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("x");
    for (args, needle) in [
        (vec!["--shard", "3/3"], "0-based"),
        (vec!["--shard", "auto"], "SLURM_ARRAY_TASK_ID"),
        (vec!["--shard", "0/5000"], "more shards than runs"),
        (vec!["--runs", "900..1100"], "runs 0..1000"),
        (vec!["--runs", "5..5"], "empty range"),
        (
            vec!["--shard", "1/3", "--runs", "0..5"],
            "cannot be used with",
        ),
    ] {
        let mut a = vec!["montecarlo", "--out", s(&out)];
        a.extend(args.iter());
        let o = vsb(&a);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.contains(needle) && !e.contains("panicked"),
            "{args:?}: {e}"
        );
    }
    // Kubernetes gives no count: --shards is required, and it says so.
    let o = vsb_env(
        &["montecarlo", "--shard", "auto", "--out", s(&out)],
        &[("JOB_COMPLETION_INDEX", "0".into())],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--shards"), "{}", stderr(&o));
    assert!(!out.exists(), "nothing is written for refused options");
    // A merge of a directory that is not a shard.
    let o = vsb(&["montecarlo", "merge", s(d.path())]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn ctrl_c_during_a_shard_leaves_nothing() {
    // Oracle: issue 4's contract (SIGINT → exit 130, no file left), for a shard directory.
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("s");
    let child = Command::new(env!("CARGO_BIN_EXE_vsb"))
        .args([
            "montecarlo",
            "-n",
            "500000",
            "--shard",
            "0/2",
            "--out",
            s(&out),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !out.exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let k = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{e}");
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

#[test]
fn the_stream_is_in_run_order_across_chunks_and_the_accumulator_lists_the_successes() {
    // Oracle: `run_one(seed, i)`, each run flown alone, for every run of a range that starts
    // off zero and crosses two chunk boundaries; and the successes filtered from the records.
    use std::sync::atomic::AtomicBool;
    use vsb::mc::batch::{run_one, run_stream, Batch, BatchAccumulator, STREAM_CHUNK};
    // The VSB-30 with a thrust dispersion wide enough that some runs fail (as
    // tests/failure_reasons.rs), so successes and failures interleave.
    // Without the file's own dispersion set (as tests/montecarlo.rs), so the thrust scale
    // is the only input.
    let undispersed: String = std::fs::read_to_string("missions/vsb30.toml")
        .unwrap()
        .lines()
        .filter(|l| !(l.contains("dist = ") || l.starts_with('[') && l.contains("dispersions]")))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = undispersed.replacen(
        "diameter_m = 0.557\n",
        "diameter_m = 0.557\n[stage.dispersions]\nthrust_scale = { dist = \"uniform\", min = -0.9, max = 0.0 }\n",
        1,
    );
    let m = vsb::Mission::parse(&text, None).unwrap();
    let b = Batch {
        runs: 10_000,
        seed: 17,
        threads: 2,
        guided: false,
    };
    let runs = 1000..1000 + 2 * STREAM_CHUNK + 100;
    let mut got = Vec::new();
    let mut acc = BatchAccumulator::new(150.0);
    run_stream(
        &m,
        &b,
        runs.clone(),
        &|| {},
        &AtomicBool::new(false),
        &mut |r| {
            acc.push(&r);
            got.push(r);
            Ok(())
        },
    )
    .unwrap();
    assert_eq!(got.len() as u64, runs.end - runs.start);
    for (r, i) in got.iter().zip(runs) {
        assert_eq!(*r, run_one(&m, 17, i, false), "run {i}");
    }
    let expected: Vec<(u64, [f64; 4])> = got
        .iter()
        .filter_map(|r| {
            r.result.as_ref().ok().map(|o| {
                (
                    r.index,
                    [
                        o.perigee_altitude_km,
                        o.apogee_altitude_km,
                        o.burnout_speed_inertial_m_s,
                        o.burnout_flight_path_angle_deg,
                    ],
                )
            })
        })
        .collect();
    let listed: Vec<(u64, [f64; 4])> = acc.successful_runs().collect();
    assert_eq!(listed.len(), expected.len());
    assert!(listed
        .iter()
        .zip(&expected)
        .all(|(a, b)| a.0 == b.0 && a.1.map(f64::to_bits) == b.1.map(f64::to_bits)));
    assert_eq!(acc.failed_runs(), acc.runs() - listed.len() as u64);
    assert!(
        acc.failed_runs() > 100 && listed.len() > 100,
        "{}",
        acc.failed_runs()
    );
}

#[test]
fn a_non_default_orbit_threshold_and_guidance_survive_shard_and_merge() {
    // Oracle: the single-process study with the same options; the threshold is carried
    // through shard.json to the bit (a 1-ulp change would move runs across it and make a
    // rerun look like another study).
    let d = tempfile::tempdir().unwrap();
    let t = "201.23456789012345";
    let base = [
        "montecarlo",
        "-n",
        "40",
        "--seed",
        "2",
        "--min-perigee-km",
        t,
        "--guided",
    ];
    let mut dirs = Vec::new();
    for k in 0..2 {
        let out = d.path().join(format!("g{k}"));
        let shard = format!("{k}/2");
        let mut a = base.to_vec();
        a.extend(["--shard", &shard, "--out", s(&out)]);
        let o = vsb(&a);
        assert!(o.status.success(), "{}", stderr(&o));
        // Rerun: recognised as done.
        let o = vsb(&a);
        assert!(stderr(&o).contains("nothing to do"), "{}", stderr(&o));
        dirs.push(out);
    }
    let (j, csv) = merge(d.path(), &dirs);
    let one = d.path().join("one.csv");
    let mut a = base.to_vec();
    a.extend(["--json", "--csv", s(&one)]);
    let o = vsb(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(j, study_json(&o.stdout));
    assert!(csv == std::fs::read(one).unwrap());
    assert_eq!(j["guided"], true);
    assert_eq!(
        j["min_perigee_km_for_orbit"].as_f64(),
        Some(201.234_567_890_123_45)
    );
}

/// The readable summary without its wall time (the one machine-dependent figure; threads
/// are the same when every process is given `--threads 2`).
fn study_text(stdout: &[u8]) -> String {
    let t = String::from_utf8_lossy(stdout).into_owned();
    t.lines()
        .map(|l| match l.find(", wall time ") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

const SUBORBITAL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/missions/vsb30.toml");

#[test]
fn an_impact_study_shards_and_merges_to_the_single_process_study() {
    // Oracle: the single-process study of the suborbital VSB-30 (every run flown to impact,
    // spent stages too): its text, JSON (but wall_time_s, threads), GeoJSON and KML. The shard
    // records carry each object's impact point to the bit, so the merged impact ellipses,
    // impact-range percentiles and sensitivities are the same numbers.
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let base = [
        "montecarlo",
        SUBORBITAL,
        "-n",
        "61",
        "--seed",
        "9",
        "--threads",
        "2",
    ];
    let mut a = base.to_vec();
    let (g1, k1) = (p.join("one.geojson"), p.join("one.kml"));
    a.extend(["--json", "--geojson", s(&g1), "--kml", s(&k1)]);
    let one = vsb(&a);
    assert!(one.status.success(), "{}", stderr(&one));
    let j1 = study_json(&one.stdout);
    assert!(
        j1["impact_ellipses"]
            .as_array()
            .is_some_and(|e| e.len() >= 2),
        "the study has impact ellipses to compare: {}",
        j1["impact_ellipses"]
    );
    let t1 = vsb(&base);
    assert!(t1.status.success(), "{}", stderr(&t1));
    let mut dirs = Vec::new();
    for k in 0..3 {
        let out = p.join(format!("s{k}"));
        let shard = format!("{k}/3");
        let mut a = base.to_vec();
        a.extend(["--shard", &shard, "--out", s(&out)]);
        let o = vsb(&a);
        assert!(o.status.success(), "shard {k}: {}", stderr(&o));
        let m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("shard.json")).unwrap()).unwrap();
        // VSB-30: two stages, so slots payload, stage 1, stage 2.
        assert_eq!(m["impact_objects"], 3, "{m}");
        let head = std::fs::read_to_string(out.join("records.csv")).unwrap();
        let head = head.lines().next().unwrap().to_string();
        assert!(
            head.ends_with(
                "payload_impact_latitude_rad,payload_impact_longitude_rad,payload_impact_range_km,\
                 stage1_impact_latitude_rad,stage1_impact_longitude_rad,stage1_impact_range_km,\
                 stage2_impact_latitude_rad,stage2_impact_longitude_rad,stage2_impact_range_km"
            ),
            "{head}"
        );
        dirs.push(out);
    }
    let (g2, k2) = (p.join("merged.geojson"), p.join("merged.kml"));
    let mut a = vec!["montecarlo", "merge"];
    a.extend(dirs.iter().map(|d| s(d)));
    a.extend(["--json", "--geojson", s(&g2), "--kml", s(&k2)]);
    let merged = vsb(&a);
    assert!(merged.status.success(), "{}", stderr(&merged));
    assert_eq!(study_json(&merged.stdout), j1);
    assert!(std::fs::read(&g1).unwrap() == std::fs::read(&g2).unwrap());
    assert!(std::fs::read(&k1).unwrap() == std::fs::read(&k2).unwrap());
    let mut a = vec!["montecarlo", "merge"];
    a.extend(dirs.iter().map(|d| s(d)));
    let t2 = vsb(&a);
    assert!(t2.status.success(), "{}", stderr(&t2));
    assert_eq!(study_text(&t2.stdout), study_text(&t1.stdout));
    assert!(study_text(&t1.stdout).contains("impacts"));
}

#[test]
fn the_confidence_travels_in_the_manifest_and_merge_can_override_it() {
    // Oracle: single-process studies at the same confidences (the bounds are order
    // statistics of the same records, so any confidence is exact after the merge).
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    let base = ["montecarlo", "-n", "120", "--seed", "4"];
    let single_at = |c: &str| {
        let mut a = base.to_vec();
        a.extend(["--json", "--confidence", c]);
        let o = vsb(&a);
        assert!(o.status.success(), "{}", stderr(&o));
        study_json(&o.stdout)
    };
    let shard = |k: u64, c: &str, out: &Path| {
        let spec = format!("{k}/2");
        let mut a = base.to_vec();
        a.extend(["--confidence", c, "--shard", &spec, "--out", s(out)]);
        let o = vsb(&a);
        assert!(o.status.success(), "{}", stderr(&o));
        o
    };
    let dirs = [p.join("a0"), p.join("a1")];
    shard(0, "0.9", &dirs[0]);
    shard(1, "0.9", &dirs[1]);
    let merge_json = |extra: &[&str], dirs: &[PathBuf]| {
        let mut a = vec!["montecarlo", "merge"];
        a.extend(dirs.iter().map(|d| s(d)));
        a.push("--json");
        a.extend(extra);
        vsb(&a)
    };
    let o = merge_json(&[], &dirs);
    assert!(o.status.success(), "{}", stderr(&o));
    let j = study_json(&o.stdout);
    assert_eq!(j, single_at("0.9"));
    assert_eq!(j["orbit_probability"]["confidence"], 0.9);
    let o = merge_json(&["--confidence", "0.99"], &dirs);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(study_json(&o.stdout), single_at("0.99"));
    // Shard 1 flown again at another confidence: done (same records), its manifest updated;
    // the merge then refuses the disagreement, naming both directories, unless overridden.
    let again = shard(1, "0.8", &dirs[1]);
    assert!(stderr(&again).contains("now records"), "{}", stderr(&again));
    let o = merge_json(&[], &dirs);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("0.9 in")
            && e.contains("0.8 in")
            && e.contains(s(&dirs[0]))
            && e.contains(s(&dirs[1])),
        "{e}"
    );
    assert!(e.contains("--confidence"), "{e}");
    let o = merge_json(&["--confidence", "0.9"], &dirs);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(study_json(&o.stdout), single_at("0.9"));
    // An out-of-range override is bad input.
    let o = merge_json(&["--confidence", "1.5"], &dirs);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_sobol_study_is_refused_sharding_with_the_reason() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("x");
    let o = vsb(&[
        "montecarlo",
        "-n",
        "30",
        "--sobol",
        "--shard",
        "0/2",
        "--out",
        s(&out),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("--sobol") && e.contains("Saltelli"), "{e}");
    assert!(!out.exists());
}

/// The peak resident set of this process, bytes (Linux `VmHWM`).
fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let l = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = l.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
#[ignore = "memory of a 10⁷-run summary: ~40 s in release; run with --ignored"]
fn the_summary_of_ten_million_runs_fits_in_a_gigabyte() {
    // What `vsb montecarlo -n 10000000` holds beyond the flights (which stream): the
    // accumulator of 10⁷ records and the summary computed from it, with the real mission's
    // dispersions (the sensitivities re-draw their inputs). The records' outputs are
    // synthetic (a flight costs ~80 µs, 10⁷ of them ~15 min of two cores), one in 1000 a
    // failure; only their number matters to the memory. Goal of issue 11: < 1 GB.
    use vsb::mc::batch::{Batch, BatchAccumulator, RunFailure, RunOutput, RunRecord};
    let text = std::fs::read_to_string("missions/vsb30-3.toml").unwrap();
    let m = vsb::Mission::parse(&text, None).unwrap();
    let n: u64 = 10_000_000;
    let b = Batch {
        runs: n,
        seed: 1,
        threads: 2,
        guided: false,
    };
    let mut acc = BatchAccumulator::new(150.0);
    for i in 0..n {
        let x = ((i.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64) / (1u64 << 53) as f64;
        let result = if i % 1000 == 999 {
            Err(RunFailure {
                kind: vsb::error::ErrorKind::NoLiftoff,
                message: "no lift-off".into(),
            })
        } else {
            Ok(RunOutput {
                perigee_altitude_km: 100.0 + 100.0 * x,
                apogee_altitude_km: 300.0 + 50.0 * x * x,
                burnout_speed_inertial_m_s: 7500.0 + x,
                burnout_flight_path_angle_deg: x - 0.5,
                solved_ignition_delay_s: None,
                impacts: Default::default(),
            })
        };
        acc.push(&RunRecord {
            index: i,
            inputs: Vec::new(),
            result,
        });
    }
    let s = acc.summary(&m, &b);
    assert_eq!(s.runs, n);
    assert_eq!(s.failed_runs, n / 1000);
    let peak = peak_rss_bytes().unwrap();
    eprintln!(
        "peak RSS {:.0} MB for {n} runs: {:.1} B/run",
        peak as f64 / 1e6,
        peak as f64 / n as f64
    );
    assert!(peak < 1_000_000_000, "peak RSS {peak} B");
}
