//! Merging shards ([`crate::mc::shard`]): checks that the shard directories belong to one study
//! and cover its runs `[0, N)` exactly once ([`check`]), then streams their records in
//! run-index order ([`for_each_record`]) into the same accumulator and writers as a
//! single-machine batch, so the merged summary and per-run CSV are the single run's bytes.

use crate::error::{Error, Result};
use crate::mc::batch::RunRecord;
use crate::mc::records::read_records;
use crate::mc::shard::{shard_range, Manifest, MANIFEST, MISSION_COPY};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// One finished shard: its directory and manifest.
#[derive(Debug, Clone)]
pub struct Shard {
    /// The shard directory.
    pub dir: PathBuf,
    /// Its `shard.json`.
    pub manifest: Manifest,
}

/// Reads the manifest of every directory: the finished shards, and the directories without
/// a manifest (a shard killed or still running). What is not a directory is an
/// [`Error::Invalid`].
pub fn read_shards(dirs: &[PathBuf]) -> Result<(Vec<Shard>, Vec<PathBuf>)> {
    let mut done = Vec::new();
    let mut unfinished = Vec::new();
    for d in dirs {
        match Manifest::read(d)? {
            Some(manifest) => done.push(Shard {
                dir: d.clone(),
                manifest,
            }),
            None if d.is_dir() => unfinished.push(d.clone()),
            None => {
                return Err(Error::Invalid(format!(
                    "{}: not a directory (merge takes the shard directories written by --out)",
                    d.display()
                )))
            }
        }
    }
    Ok((done, unfinished))
}

/// How the shards cover `[0, N)`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Coverage {
    /// Runs no shard holds, as maximal ranges.
    pub gaps: Vec<Range<u64>>,
    /// Runs two or more shards hold, as maximal ranges, with the directories holding them.
    pub overlaps: Vec<(Range<u64>, Vec<PathBuf>)>,
}

/// The gaps and overlaps of `shards` over `[0, n)`.
pub fn coverage(n: u64, shards: &[Shard]) -> Coverage {
    // Sweep over the range boundaries: the shards covering each elementary interval.
    let mut cuts: Vec<u64> = vec![0, n];
    for s in shards {
        cuts.push(s.manifest.first_run.min(n));
        cuts.push(s.manifest.end_run.min(n));
    }
    cuts.sort_unstable();
    cuts.dedup();
    let mut c = Coverage::default();
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let holders: Vec<PathBuf> = shards
            .iter()
            .filter(|s| s.manifest.first_run <= a && b <= s.manifest.end_run)
            .map(|s| s.dir.clone())
            .collect();
        match holders.len() {
            0 => match c.gaps.last_mut() {
                Some(g) if g.end == a => g.end = b,
                _ => c.gaps.push(a..b),
            },
            1 => {}
            _ => match c.overlaps.last_mut() {
                Some((r, h)) if r.end == a && *h == holders => r.end = b,
                _ => c.overlaps.push((a..b, holders)),
            },
        }
    }
    c
}

/// Quotes `s` for a POSIX shell when it needs it.
fn shell_quote(s: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "-_./=:@%+,".contains(c);
    if !s.is_empty() && s.chars().all(safe) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The commands that fly the runs of `gaps`: one per missing `--shard K/M` when every shard
/// was flown as one of M shards, else one `--runs A..B` per gap. `study` is the command line
/// of the study up to the shard options (`vsb montecarlo MISSION -n N --seed S …`).
pub fn rerun_commands(study: &str, shards: &[Shard], gaps: &[Range<u64>]) -> Vec<String> {
    let Some(first) = shards.first() else {
        return Vec::new();
    };
    let n = first.manifest.runs_total;
    let m = first.manifest.shard.map(|[_, m]| m);
    let same_m = m.is_some() && shards.iter().all(|s| s.manifest.shard.map(|[_, m]| m) == m);
    // Output directories named like the existing ones: `…s3` for shard 3 if shard k lives in
    // `…sk`, else `shard-K-of-M` beside the first.
    let dir_for = |k: u64, m: u64| -> PathBuf {
        for s in shards {
            if let (Some([sk, _]), Some(name)) = (s.manifest.shard, s.dir.file_name()) {
                let name = name.to_string_lossy();
                if let Some(prefix) = name.strip_suffix(&sk.to_string()) {
                    return s.dir.with_file_name(format!("{prefix}{k}"));
                }
            }
        }
        first.dir.with_file_name(format!("shard-{k}-of-{m}"))
    };
    let mut out = Vec::new();
    for g in gaps {
        match m {
            Some(m) if same_m => {
                let ks: Vec<u64> = (0..m)
                    .filter(|&k| {
                        let r = shard_range(n, k, m);
                        r.start < g.end && g.start < r.end
                    })
                    .collect();
                let whole = ks.iter().all(|&k| {
                    let r = shard_range(n, k, m);
                    g.start <= r.start && r.end <= g.end
                });
                if whole {
                    for k in ks {
                        out.push(format!(
                            "{study} --shard {k}/{m} --out {}",
                            shell_quote(&dir_for(k, m).display().to_string())
                        ));
                    }
                    continue;
                }
            }
            _ => {}
        }
        out.push(format!(
            "{study} --runs {}..{} --out {}",
            g.start,
            g.end,
            shell_quote(
                &first
                    .dir
                    .with_file_name(format!("runs-{}-{}", g.start, g.end))
                    .display()
                    .to_string()
            )
        ));
    }
    out
}

/// Checks that `shards` are of one study (format, vsb version, mission hash, seed, N, guided,
/// orbit threshold, dispersion set) and cover `[0, N)` exactly once; sorts them by first run.
/// A mismatch names the two directories and the field; a gap or an overlap names the ranges
/// (and for gaps the commands that fly them, from `study`, see [`rerun_commands`]). All are
/// [`Error::Invalid`] (exit 2).
///
/// `unfinished` are the directories given without a manifest ([`read_shards`]): each is named
/// as a shard that did not finish, and the merge is refused.
pub fn check(
    shards: &mut [Shard],
    unfinished: &[PathBuf],
    study: &dyn Fn(&Manifest) -> String,
) -> Result<()> {
    let not_done = || -> String {
        unfinished
            .iter()
            .map(|d| {
                format!(
                    "\n  {}: no {MANIFEST}: the shard did not finish (killed or still running)",
                    d.display()
                )
            })
            .collect()
    };
    let Some(first) = shards.first().cloned() else {
        return Err(Error::Invalid(format!(
            "merge: no finished shard among the directories given{}",
            not_done()
        )));
    };
    let a = &first.manifest;
    for s in shards.iter() {
        let b = &s.manifest;
        let differ: Option<(&str, String, String)> = if a.vsb_version != b.vsb_version {
            Some(("vsb_version", a.vsb_version.clone(), b.vsb_version.clone()))
        } else if a.mission_sha256 != b.mission_sha256 {
            Some((
                "mission_sha256 (the mission text)",
                format!("{} {}", a.mission_file, a.mission_sha256),
                format!("{} {}", b.mission_file, b.mission_sha256),
            ))
        } else if a.seed != b.seed {
            Some(("seed", a.seed.to_string(), b.seed.to_string()))
        } else if a.runs_total != b.runs_total {
            Some((
                "runs_total (-n)",
                a.runs_total.to_string(),
                b.runs_total.to_string(),
            ))
        } else if a.guided != b.guided {
            Some(("guided", a.guided.to_string(), b.guided.to_string()))
        } else if a.min_perigee_km_for_orbit.to_bits() != b.min_perigee_km_for_orbit.to_bits() {
            Some((
                "min_perigee_km_for_orbit",
                a.min_perigee_km_for_orbit.to_string(),
                b.min_perigee_km_for_orbit.to_string(),
            ))
        } else if a.impact_objects != b.impact_objects {
            Some((
                "impact_objects (impacts flown)",
                a.impact_objects.to_string(),
                b.impact_objects.to_string(),
            ))
        } else if a.dispersions != b.dispersions {
            Some((
                "dispersions",
                a.dispersions.join(","),
                b.dispersions.join(","),
            ))
        } else {
            None
        };
        if let Some((field, x, y)) = differ {
            return Err(Error::Invalid(format!(
                "merge: {} and {} are not shards of one study: {field} {x} vs {y}",
                first.dir.display(),
                s.dir.display()
            )));
        }
        if b.first_run >= b.end_run || b.end_run > b.runs_total {
            return Err(Error::Invalid(format!(
                "{}: runs {}..{} are not inside [0, {})",
                s.dir.join(MANIFEST).display(),
                b.first_run,
                b.end_run,
                b.runs_total
            )));
        }
    }
    shards.sort_by_key(|s| (s.manifest.first_run, s.manifest.end_run));
    let c = coverage(a.runs_total, shards);
    if c.gaps.is_empty() && c.overlaps.is_empty() && unfinished.is_empty() {
        return Ok(());
    }
    let mut msg = if c.gaps.is_empty() && c.overlaps.is_empty() {
        "merge: some directories hold no finished shard (the others cover the study: leave \
         these out)"
            .to_string()
    } else {
        format!(
            "merge: the shards do not cover runs [0, {}) exactly once",
            a.runs_total
        )
    };
    msg += &not_done();
    for (r, dirs) in &c.overlaps {
        let dirs: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        msg += &format!(
            "\n  runs {}..{} are in more than one shard: {}",
            r.start,
            r.end,
            dirs.join(", ")
        );
    }
    for g in &c.gaps {
        msg += &format!("\n  runs {}..{} are missing", g.start, g.end);
    }
    if !c.gaps.is_empty() {
        msg += "\nfly the missing runs with (a killed shard's directory is flown again in place):";
        for cmd in rerun_commands(&study(a), shards, &c.gaps) {
            msg += &format!("\n  {cmd}");
        }
    }
    if !c.overlaps.is_empty() {
        msg += "\nleave out the extra directories (each run once).";
    }
    Err(Error::Invalid(msg))
}

/// The confidence a merge reports at: `over` (`merge --confidence`) when given, else the one
/// every manifest records. Manifests that disagree without `over` are an [`Error::Invalid`]
/// naming the directories of each confidence.
pub fn confidence(shards: &[Shard], over: Option<f64>) -> Result<f64> {
    if let Some(c) = over {
        return Ok(c);
    }
    let mut by: Vec<(u64, Vec<String>)> = Vec::new();
    for s in shards {
        let bits = s.manifest.confidence.to_bits();
        let dir = s.dir.display().to_string();
        match by.iter_mut().find(|(b, _)| *b == bits) {
            Some((_, dirs)) => dirs.push(dir),
            None => by.push((bits, vec![dir])),
        }
    }
    match by.as_slice() {
        [] => Ok(crate::mc::stats::binomial::DEFAULT_CONFIDENCE),
        [(bits, _)] => Ok(f64::from_bits(*bits)),
        _ => Err(Error::Invalid(format!(
            "merge: the shards were flown at different confidences ({}): give merge \
             --confidence C to report at one",
            by.iter()
                .map(|(b, dirs)| format!("{} in {}", f64::from_bits(*b), dirs.join(", ")))
                .collect::<Vec<_>>()
                .join("; ")
        ))),
    }
}

/// The mission text of a checked shard set (its hash verified against the manifest).
pub fn mission_text(s: &Shard) -> Result<String> {
    let p = s.dir.join(MISSION_COPY);
    let text = std::fs::read_to_string(&p).map_err(|e| Error::Io {
        path: p.display().to_string(),
        source: e,
    })?;
    let h = crate::mc::shard::sha256_hex(text.as_bytes());
    if h != s.manifest.mission_sha256 {
        return Err(Error::Invalid(format!(
            "{}: SHA-256 {h} is not the manifest's {}",
            p.display(),
            s.manifest.mission_sha256
        )));
    }
    Ok(text)
}

/// Streams the records of checked, sorted shards ([`check`]) in run-index order, verifying that
/// each record file holds exactly its shard's runs, in order.
pub fn for_each_record(
    shards: &[Shard],
    each: &mut dyn FnMut(RunRecord) -> Result<()>,
) -> Result<()> {
    for s in shards {
        let path: PathBuf = Path::new(&s.dir).join(&s.manifest.records);
        let mut next = s.manifest.first_run;
        let read = match s.manifest.records.as_str() {
            crate::mc::shard::RECORDS => read_records,
            crate::mc::parquet::RECORDS => crate::mc::parquet::read_records,
            other => {
                return Err(Error::Invalid(format!(
                    "{}: records {other:?}: this vsb reads {} or {}",
                    s.dir.join(MANIFEST).display(),
                    crate::mc::shard::RECORDS,
                    crate::mc::parquet::RECORDS
                )))
            }
        };
        read(&path, &s.manifest.dispersions, &mut |r| {
            if r.index != next || next >= s.manifest.end_run {
                return Err(Error::Invalid(format!(
                    "{}: holds run {} where run {next} was expected (runs {}..{}): the record \
                     file does not match its manifest; rerun the shard",
                    path.display(),
                    r.index,
                    s.manifest.first_run,
                    s.manifest.end_run
                )));
            }
            next += 1;
            each(r)
        })?;
        if next != s.manifest.end_run {
            return Err(Error::Invalid(format!(
                "{}: ends at run {next}, its manifest says {}: rerun the shard",
                path.display(),
                s.manifest.end_run
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shard(dir: &str, r: Range<u64>, k: Option<[u64; 2]>) -> Shard {
        Shard {
            dir: PathBuf::from(dir),
            manifest: Manifest {
                format: crate::mc::shard::FORMAT.into(),
                vsb_version: "0".into(),
                mission: "m".into(),
                mission_file: "m.toml".into(),
                mission_sha256: "h".into(),
                seed: 5,
                runs_total: 3000,
                first_run: r.start,
                end_run: r.end,
                shard: k,
                guided: false,
                min_perigee_km_for_orbit: 150.0,
                confidence: 0.95,
                impact_objects: 0,
                dispersions: vec![],
                records: "records.csv".into(),
                failed_runs: 0,
                threads: 1,
                wall_time_s: 0.0,
            },
        }
    }

    #[test]
    fn gaps_and_overlaps_are_named_with_rerun_commands() {
        // Oracle: hand-worked covers of [0, 3000).
        let mut s = vec![
            shard("out/s0", 0..1000, Some([0, 3])),
            shard("out/s2", 2000..3000, Some([2, 3])),
        ];
        let c = coverage(3000, &s);
        assert_eq!(c.gaps, vec![1000..2000]);
        assert!(c.overlaps.is_empty());
        let e = check(&mut s, &[], &|_| "vsb montecarlo -n 3000 --seed 5".into()).unwrap_err();
        let e = e.to_string();
        assert!(e.contains("runs 1000..2000 are missing"), "{e}");
        assert!(
            e.contains("vsb montecarlo -n 3000 --seed 5 --shard 1/3 --out out/s1"),
            "{e}"
        );
        let s = vec![
            shard("a", 0..1500, None),
            shard("b", 1000..2500, None),
            shard("c", 1000..2500, None),
        ];
        let c = coverage(3000, &s);
        assert_eq!(c.gaps, vec![2500..3000]);
        assert_eq!(c.overlaps.len(), 2);
        assert_eq!(c.overlaps[0].0, 1000..1500);
        assert_eq!(c.overlaps[0].1.len(), 3);
        assert_eq!(c.overlaps[1].0, 1500..2500);
        let cmds = rerun_commands("vsb montecarlo", &s, &c.gaps);
        assert_eq!(
            cmds,
            vec!["vsb montecarlo --runs 2500..3000 --out runs-2500-3000"]
        );
    }
}
