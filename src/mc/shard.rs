//! Shards of a Monte Carlo study: which contiguous range of run indices this process flies
//! ([`ShardSpec`], from `--shard K/M`, `--runs A..B` or a cluster scheduler's environment), and
//! the manifest a finished shard leaves beside its records ([`Manifest`], `shard.json`).
//!
//! Shards are **0-based**: of M shards, K runs from 0 to M − 1 (as Kubernetes'
//! `JOB_COMPLETION_INDEX` and AWS Batch's `AWS_BATCH_JOB_ARRAY_INDEX` count; a Slurm array's
//! `SLURM_ARRAY_TASK_ID` is taken relative to `SLURM_ARRAY_TASK_MIN`, so `--array=1-8` works
//! too). Shard K of M of an N-run study is the runs `⌊K·N/M⌋ .. ⌊(K+1)·N/M⌋`. Run i draws from
//! the same `(seed, i)` stream in any shard, so the shards' records concatenate to the
//! single-machine records.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The manifest's file name in a shard directory, written last (by rename) when the shard is
/// complete.
pub const MANIFEST: &str = "shard.json";
/// The exact per-run record file of a shard ([`crate::mc::records::Precision::Exact`]).
pub const RECORDS: &str = "records.csv";
/// The copy of the mission text a shard flew (what [`Manifest::mission_sha256`] hashes), so a
/// merge can rebuild the summary without the original file.
pub const MISSION_COPY: &str = "mission.toml";
/// The manifest format this vsb writes and reads.
pub const FORMAT: &str = "vsb-montecarlo-shard/1";

/// What `--shard` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShardSpec {
    /// `--shard K/M`: shard K (0-based) of M.
    Index {
        /// Shard index, 0 ≤ K < M.
        k: u64,
        /// Number of shards.
        m: u64,
    },
    /// `--shard auto`: the index (and count) from the scheduler's environment.
    Auto,
}

/// Parses `--shard` (`K/M` or `auto`), refusing a 1-based `M/M` with the 0-based advice.
pub fn parse_shard(s: &str) -> std::result::Result<ShardSpec, String> {
    let t = s.trim();
    if t == "auto" {
        return Ok(ShardSpec::Auto);
    }
    let usage = || {
        format!("--shard must be K/M (shard K of M, 0-based: 0/M … (M−1)/M) or auto (got {s:?})")
    };
    let (k, m) = t.split_once('/').ok_or_else(usage)?;
    let k: u64 = k.trim().parse().map_err(|_| usage())?;
    let m: u64 = m.trim().parse().map_err(|_| usage())?;
    if m == 0 {
        return Err(format!("--shard {s}: M must be at least 1"));
    }
    if k >= m {
        return Err(format!(
            "--shard {s}: shards are 0-based, K in [0, {m}) — the last of {m} shards is {}/{m}{}",
            m - 1,
            if k == m {
                " (1-based numbering is refused so no shard is flown twice or never)"
            } else {
                ""
            }
        ));
    }
    Ok(ShardSpec::Index { k, m })
}

/// Parses `--runs A..B` (the runs A to B − 1).
pub fn parse_range(s: &str) -> std::result::Result<Range<u64>, String> {
    let usage =
        || format!("--runs must be N (the number of runs) or A..B, runs A to B − 1 (got {s:?})");
    let (a, b) = s.trim().split_once("..").ok_or_else(usage)?;
    let a: u64 = a.trim().parse().map_err(|_| usage())?;
    let b: u64 = b.trim().parse().map_err(|_| usage())?;
    if a >= b {
        return Err(format!("--runs {s}: empty range (A must be < B)"));
    }
    Ok(a..b)
}

/// The runs of shard `k` of `m` of an `n`-run study: `⌊k·n/m⌋ .. ⌊(k+1)·n/m⌋`.
pub fn shard_range(n: u64, k: u64, m: u64) -> Range<u64> {
    let at = |j: u64| (u128::from(j) * u128::from(n) / u128::from(m)) as u64;
    at(k)..at(k + 1)
}

/// A shard index resolved from the environment, and where it came from (for messages).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AutoShard {
    /// Shard index, 0-based.
    pub k: u64,
    /// Number of shards.
    pub m: u64,
    /// The variables read, e.g. `SLURM_ARRAY_TASK_ID=3 (SLURM_ARRAY_TASK_MIN=1)`.
    pub source: String,
}

/// `--shard auto`: the shard from the first scheduler whose index variable is set — Slurm
/// (`SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN`, divided by `SLURM_ARRAY_TASK_STEP`; count
/// `SLURM_ARRAY_TASK_COUNT` or `--shards`), a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX`;
/// count `--shards`), AWS Batch (`AWS_BATCH_JOB_ARRAY_INDEX`; count
/// `AWS_BATCH_JOB_ARRAY_SIZE` or `--shards`). `env` reads a variable (`std::env::var` in the
/// CLI). Every failure is an [`Error::Invalid`] naming the variables.
pub fn resolve_auto(
    shards: Option<u64>,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<AutoShard> {
    let int = |name: &str| -> Result<Option<u64>> {
        match env(name) {
            None => Ok(None),
            Some(v) => v.trim().parse::<u64>().map(Some).map_err(|_| {
                Error::Invalid(format!(
                    "--shard auto: {name}={v:?} is not a non-negative integer"
                ))
            }),
        }
    };
    let count = |var: Option<(&str, Option<u64>)>, source: &str| -> Result<u64> {
        match (var, shards) {
            (Some((name, Some(c))), Some(s)) if c != s => Err(Error::Invalid(format!(
                "--shard auto: {name}={c} but --shards {s}: give one or make them agree"
            ))),
            (Some((_, Some(c))), _) => Ok(c),
            (_, Some(s)) => Ok(s),
            (var, None) => Err(Error::Invalid(format!(
                "--shard auto: {source} gives the shard index but not the number of shards: \
                 add --shards M{}",
                var.map_or(String::new(), |(n, _)| format!(" (or set {n})"))
            ))),
        }
    };
    let (k, m, source) = if let Some(id) = int("SLURM_ARRAY_TASK_ID")? {
        let min = int("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = int("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
        if id < min || (id - min) % step != 0 {
            return Err(Error::Invalid(format!(
                "--shard auto: SLURM_ARRAY_TASK_ID={id} is not SLURM_ARRAY_TASK_MIN={min} plus a \
                 multiple of the step {step}"
            )));
        }
        let source = format!("SLURM_ARRAY_TASK_ID={id} (SLURM_ARRAY_TASK_MIN={min})");
        let m = count(
            Some(("SLURM_ARRAY_TASK_COUNT", int("SLURM_ARRAY_TASK_COUNT")?)),
            &source,
        )?;
        ((id - min) / step, m, source)
    } else if let Some(i) = int("JOB_COMPLETION_INDEX")? {
        let source = format!("JOB_COMPLETION_INDEX={i}");
        (i, count(None, &source)?, source)
    } else if let Some(i) = int("AWS_BATCH_JOB_ARRAY_INDEX")? {
        let source = format!("AWS_BATCH_JOB_ARRAY_INDEX={i}");
        let m = count(
            Some(("AWS_BATCH_JOB_ARRAY_SIZE", int("AWS_BATCH_JOB_ARRAY_SIZE")?)),
            &source,
        )?;
        (i, m, source)
    } else {
        return Err(Error::Invalid(
            "--shard auto: no scheduler index in the environment (SLURM_ARRAY_TASK_ID, \
             JOB_COMPLETION_INDEX, AWS_BATCH_JOB_ARRAY_INDEX are all unset); give --shard K/M \
             (0-based) or --runs A..B"
                .into(),
        ));
    };
    if m == 0 || k >= m {
        return Err(Error::Invalid(format!(
            "--shard auto: {source} gives shard {k} of {m}, outside 0..{m} (a contiguous array \
             of M tasks gives 0 … M−1)"
        )));
    }
    Ok(AutoShard { k, m, source })
}

fn default_confidence() -> f64 {
    crate::mc::stats::binomial::DEFAULT_CONFIDENCE
}

/// The manifest of a finished shard (`shard.json`): what was flown, so a rerun can tell it is
/// done and a merge can check that the shards belong to one study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT`].
    pub format: String,
    /// The vsb version that flew the shard (`CARGO_PKG_VERSION`).
    pub vsb_version: String,
    /// Mission name.
    pub mission: String,
    /// The mission file as given (or the embedded mission's name).
    pub mission_file: String,
    /// SHA-256 of the mission text (lower-case hex), as copied to [`MISSION_COPY`].
    pub mission_sha256: String,
    /// Seed of the study.
    pub seed: u64,
    /// Runs in the whole study, N.
    pub runs_total: u64,
    /// First run of this shard.
    pub first_run: u64,
    /// One past the last run of this shard.
    pub end_run: u64,
    /// `[K, M]` when flown as `--shard` (0-based), `None` for `--runs A..B`.
    pub shard: Option<[u64; 2]>,
    /// Whether each run re-solved its last-stage ignition delay (`--guided`).
    pub guided: bool,
    /// The orbit threshold on the perigee altitude, km.
    pub min_perigee_km_for_orbit: f64,
    /// The confidence of the study's intervals and bounds (`--confidence`), which a merge
    /// reports at unless `merge --confidence` overrides it (absent from manifests of older
    /// vsb: the default).
    #[serde(default = "default_confidence")]
    pub confidence: f64,
    /// Impact slots the record file carries ([`crate::mc::records::impact_header`]; 0 when
    /// the study flies no impacts).
    #[serde(default)]
    pub impact_objects: usize,
    /// Declared dispersions (the record file's input columns), in order.
    pub dispersions: Vec<String>,
    /// The record file's name in the directory ([`RECORDS`]).
    pub records: String,
    /// Runs that failed in this shard.
    pub failed_runs: u64,
    /// Worker threads the shard used.
    pub threads: usize,
    /// Wall time of the shard, s.
    pub wall_time_s: f64,
}

impl Manifest {
    /// Whether `other` describes the same shard of the same study: the same records (all but
    /// the threads, the wall time and the failure count, which follow from the rest, and the
    /// confidence, which only the summary reads).
    pub fn same_shard(&self, other: &Manifest) -> bool {
        self.format == other.format
            && self.vsb_version == other.vsb_version
            && self.mission_sha256 == other.mission_sha256
            && self.seed == other.seed
            && self.runs_total == other.runs_total
            && self.first_run == other.first_run
            && self.end_run == other.end_run
            && self.guided == other.guided
            && self.min_perigee_km_for_orbit.to_bits() == other.min_perigee_km_for_orbit.to_bits()
            && self.impact_objects == other.impact_objects
            && self.dispersions == other.dispersions
    }

    /// Reads `DIR/shard.json` (`None` when it does not exist).
    pub fn read(dir: &std::path::Path) -> Result<Option<Manifest>> {
        let p = dir.join(MANIFEST);
        let text = match std::fs::read_to_string(&p) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => {
                return Err(Error::Io {
                    path: p.display().to_string(),
                    source: e,
                })
            }
        };
        let m: Manifest = serde_json::from_str(&text).map_err(|e| {
            Error::Invalid(format!("{}: not a vsb shard manifest: {e}", p.display()))
        })?;
        if m.format != FORMAT {
            return Err(Error::Invalid(format!(
                "{}: format {:?}, this vsb reads {FORMAT:?}",
                p.display(),
                m.format
            )));
        }
        Ok(Some(m))
    }
}

/// SHA-256 (FIPS 180-4) of `data`, lower-case hex.
pub fn sha256_hex(data: &[u8]) -> String {
    const K: [u32; 64] = [
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
        0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
        0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
        0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
        0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
        0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
        0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
        0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
        0xc67178f2,
    ];
    let mut h: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
        0x5be0cd19,
    ];
    let mut msg = data.to_vec();
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend_from_slice(&((data.len() as u64).wrapping_mul(8)).to_be_bytes());
    for block in msg.chunks_exact(64) {
        let mut w = [0u32; 64];
        for (t, word) in block.chunks_exact(4).enumerate() {
            w[t] = u32::from_be_bytes([word[0], word[1], word[2], word[3]]);
        }
        for t in 16..64 {
            let s0 = w[t - 15].rotate_right(7) ^ w[t - 15].rotate_right(18) ^ (w[t - 15] >> 3);
            let s1 = w[t - 2].rotate_right(17) ^ w[t - 2].rotate_right(19) ^ (w[t - 2] >> 10);
            w[t] = w[t - 16]
                .wrapping_add(s0)
                .wrapping_add(w[t - 7])
                .wrapping_add(s1);
        }
        let [mut a, mut b, mut c, mut d, mut e, mut f, mut g, mut hh] = h;
        for t in 0..64 {
            let s1 = e.rotate_right(6) ^ e.rotate_right(11) ^ e.rotate_right(25);
            let ch = (e & f) ^ (!e & g);
            let t1 = hh
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[t])
                .wrapping_add(w[t]);
            let s0 = a.rotate_right(2) ^ a.rotate_right(13) ^ a.rotate_right(22);
            let maj = (a & b) ^ (a & c) ^ (b & c);
            let t2 = s0.wrapping_add(maj);
            hh = g;
            g = f;
            f = e;
            e = d.wrapping_add(t1);
            d = c;
            c = b;
            b = a;
            a = t1.wrapping_add(t2);
        }
        for (x, y) in h.iter_mut().zip([a, b, c, d, e, f, g, hh]) {
            *x = x.wrapping_add(y);
        }
    }
    h.iter().map(|x| format!("{x:08x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xval_sha256_fips_180_examples() {
        // Oracle: FIPS 180-2 appendix B.1 and B.2 (one- and two-block messages) and the
        // well-known digest of the empty message.
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b"abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"
        );
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn shard_ranges_tile_the_study() {
        // Oracle: contiguous, disjoint, covering [0, N), sizes differing by at most one.
        for (n, m) in [
            (3000, 3),
            (10, 3),
            (1_000_000, 8),
            (7, 7),
            (u64::MAX / 2, 5),
        ] {
            let mut next = 0;
            for k in 0..m {
                let r = shard_range(n, k, m);
                assert_eq!(r.start, next);
                let len = r.end - r.start;
                assert!(len == n / m || len == n / m + 1, "{n} {m} {k}");
                next = r.end;
            }
            assert_eq!(next, n);
        }
        assert_eq!(shard_range(3000, 1, 3), 1000..2000);
    }

    #[test]
    fn shard_spec_is_0_based_and_refuses_1_based() {
        assert_eq!(parse_shard("2/3"), Ok(ShardSpec::Index { k: 2, m: 3 }));
        assert_eq!(parse_shard("auto"), Ok(ShardSpec::Auto));
        let e = parse_shard("3/3").unwrap_err();
        assert!(e.contains("0-based") && e.contains("2/3"), "{e}");
        assert!(parse_shard("1/0").is_err() && parse_shard("a/b").is_err());
        assert_eq!(parse_range("10..20"), Ok(10..20));
        assert!(parse_range("20..10").is_err() && parse_range("5").is_err());
    }

    #[test]
    fn a_manifest_reads_back_to_the_same_bits() {
        // Oracle: the manifest written is the manifest read, thresholds compared by bits
        // (serde_json's float_roundtrip parsing; its default parser may be 1 ulp off).
        let dir = tempfile::tempdir().unwrap();
        for t in [
            150.0,
            123.456_789_012_345_67,
            -0.1 + 0.2 / 3.0,
            1e-300 * 7.3,
        ] {
            let m = Manifest {
                format: FORMAT.into(),
                vsb_version: "0.1.0".into(),
                mission: "M".into(),
                mission_file: "m.toml".into(),
                mission_sha256: sha256_hex(b"m"),
                seed: u64::MAX,
                runs_total: 100_000_000,
                first_run: 12_500_000,
                end_run: 25_000_000,
                shard: Some([1, 8]),
                guided: true,
                min_perigee_km_for_orbit: t,
                confidence: 0.9,
                impact_objects: 3,
                dispersions: vec!["stage1_isp_s".into()],
                records: RECORDS.into(),
                failed_runs: 3,
                threads: 2,
                wall_time_s: 0.1 + 0.2,
            };
            let json = serde_json::to_string_pretty(&m).unwrap();
            std::fs::write(dir.path().join(MANIFEST), json).unwrap();
            let back = Manifest::read(dir.path()).unwrap().unwrap();
            assert!(back.same_shard(&m), "{t}");
            assert_eq!(back.wall_time_s.to_bits(), m.wall_time_s.to_bits());
            assert_eq!(back.confidence.to_bits(), m.confidence.to_bits());
        }
        assert!(Manifest::read(&dir.path().join("none")).unwrap().is_none());
    }

    fn env_of(vars: &'static [(&'static str, &'static str)]) -> impl Fn(&str) -> Option<String> {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn auto_reads_each_scheduler() {
        // Oracle: the schedulers' documented variables (Slurm job arrays, Kubernetes Indexed
        // Jobs, AWS Batch array jobs).
        let s = resolve_auto(
            None,
            &env_of(&[
                ("SLURM_ARRAY_TASK_ID", "3"),
                ("SLURM_ARRAY_TASK_MIN", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "8"),
            ]),
        )
        .unwrap();
        assert_eq!((s.k, s.m), (2, 8));
        let s = resolve_auto(Some(4), &env_of(&[("JOB_COMPLETION_INDEX", "3")])).unwrap();
        assert_eq!((s.k, s.m), (3, 4));
        let e = resolve_auto(None, &env_of(&[("JOB_COMPLETION_INDEX", "3")])).unwrap_err();
        assert!(e.to_string().contains("--shards"), "{e}");
        let s = resolve_auto(
            None,
            &env_of(&[
                ("AWS_BATCH_JOB_ARRAY_INDEX", "0"),
                ("AWS_BATCH_JOB_ARRAY_SIZE", "2"),
            ]),
        )
        .unwrap();
        assert_eq!((s.k, s.m), (0, 2));
        let e = resolve_auto(Some(3), &env_of(&[])).unwrap_err();
        assert!(e.to_string().contains("SLURM_ARRAY_TASK_ID"), "{e}");
        // Out of range, disagreeing counts.
        assert!(resolve_auto(Some(3), &env_of(&[("JOB_COMPLETION_INDEX", "3")])).is_err());
        assert!(resolve_auto(
            Some(3),
            &env_of(&[
                ("AWS_BATCH_JOB_ARRAY_INDEX", "0"),
                ("AWS_BATCH_JOB_ARRAY_SIZE", "2")
            ])
        )
        .is_err());
    }
}
