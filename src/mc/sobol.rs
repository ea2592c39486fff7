//! Flying a Saltelli design for the Sobol indices (`vsb montecarlo --sobol`).
//!
//! Row j of matrix A is run j of the ordinary batch (its inputs [`draw_inputs`]`(seed, j)`),
//! row j of B is run N + j's draw, and A_B⁽ⁱ⁾ is A with column i from B: N (k + 2) flights for
//! k inputs, of which the batch itself flies the N of A. Every flight's inputs are a function
//! of (seed, row, column) alone, so the indices are the same at any thread count.

use crate::error::{Error, Result};
use crate::mc::apply::apply;
use crate::mc::batch::{draw_inputs, fly_dispersed, RunOptions, RunOutput, RunRecord};
use crate::mc::stats::ellipse::MAX_IMPACT_OBJECTS;
use crate::mc::stats::sobol::{sobol_indices, ResultSobol};
use crate::mc::stats::study::{impact_range_key, RESULTS};
use crate::mission::Mission;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// Added to the study seed to seed the bootstrap of result r (+ r): a stream no run uses.
pub const BOOTSTRAP_SEED_OFFSET: u64 = 0x5A17_E111_B007_0000;

/// The values of every Sobol result of one flight (NaN where it failed or did not impact).
fn values(m: &Mission, o: &std::result::Result<RunOutput, String>, impacts: &[usize]) -> Vec<f64> {
    let (lat0, lon0) = (m.latitude_rad, m.longitude_rad);
    match o {
        Ok(o) => RESULTS
            .iter()
            .map(|(_, f)| f(o))
            .chain(impacts.iter().map(|&k| {
                o.impacts.0[k].map_or(f64::NAN, |(la, lo)| {
                    crate::sim::great_circle_m(lat0, lon0, la, lo) / 1e3
                })
            }))
            .collect(),
        Err(_) => vec![f64::NAN; RESULTS.len() + impacts.len()],
    }
}

/// Flies the B and A_B⁽ⁱ⁾ rows of the design whose A rows are `a` (the batch's records, runs
/// 0..N in order) and returns the Sobol indices of every result, with bootstrap intervals at
/// `confidence`. `progress` is called once per flight; `cancel` stops early
/// ([`Error::Interrupted`]).
#[allow(clippy::too_many_arguments)]
pub fn sobol_study(
    m: &Mission,
    a: &[RunRecord],
    seed: u64,
    threads: usize,
    guided: bool,
    o: &RunOptions,
    confidence: f64,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<BTreeMap<String, ResultSobol>> {
    let k = m.dispersions.len();
    let n = a.len() as u64;
    if k == 0 {
        return Err(Error::Invalid(
            "--sobol: the mission declares no dispersions, so there is no input to rank".into(),
        ));
    }
    if n < 3 {
        return Err(Error::Invalid(format!(
            "--sobol needs at least 3 rows (-n 3 or more; got {n})"
        )));
    }
    let impacts: Vec<usize> = (0..MAX_IMPACT_OBJECTS)
        .filter(|&s| {
            a.iter()
                .any(|r| r.result.as_ref().is_ok_and(|o| o.impacts.0[s].is_some()))
        })
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Invalid(format!("--threads {threads}: {e}")))?;
    let disps = &m.dispersions;
    // The guided runs' warm start solved once, as the batch of rows A did.
    let o = &o.guided_for(m, guided);
    // Flat index t = c·N + j: c = 0 is B's row j, c = 1 + i is A_B⁽ⁱ⁾'s row j.
    let flown: Vec<Option<Vec<f64>>> = pool.install(|| {
        (0..(k as u64 + 1) * n)
            .into_par_iter()
            .map(|t| {
                if cancel.load(Ordering::Relaxed) {
                    return None;
                }
                let (c, j) = (t / n, t % n);
                let out = (|| {
                    let b = draw_inputs(m, disps, seed, n + j)?;
                    let x = if c == 0 {
                        b
                    } else {
                        let mut x = draw_inputs(m, disps, seed, j)?;
                        x[c as usize - 1] = b[c as usize - 1];
                        x
                    };
                    let dm = apply(m, disps, &x)?;
                    fly_dispersed(m, dm, guided, o).map_err(|e| e.message)
                })();
                progress();
                Some(values(m, &out, &impacts))
            })
            .collect()
    });
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Interrupted);
    }
    let flown: Vec<Vec<f64>> = flown.into_iter().flatten().collect();
    let fa: Vec<Vec<f64>> = a
        .iter()
        .map(|r| values(m, &r.result.clone().map_err(|e| e.message), &impacts))
        .collect();
    let names: Vec<String> = disps.iter().map(|d| d.name.clone()).collect();
    let keys: Vec<String> = RESULTS
        .iter()
        .map(|(key, _)| key.to_string())
        .chain(impacts.iter().map(|&s| impact_range_key(s)))
        .collect();
    let nu = n as usize;
    let mut out = BTreeMap::new();
    for (r, key) in keys.iter().enumerate() {
        let col_a: Vec<f64> = fa.iter().map(|v| v[r]).collect();
        let col_b: Vec<f64> = flown[..nu].iter().map(|v| v[r]).collect();
        let col_ab: Vec<Vec<f64>> = (0..k)
            .map(|i| {
                flown[(i + 1) * nu..(i + 2) * nu]
                    .iter()
                    .map(|v| v[r])
                    .collect()
            })
            .collect();
        let bseed = seed
            .wrapping_add(BOOTSTRAP_SEED_OFFSET)
            .wrapping_add(r as u64);
        if let Some(s) = sobol_indices(&names, &col_a, &col_b, &col_ab, confidence, bseed) {
            out.insert(key.clone(), s);
        }
    }
    Ok(out)
}
