//! Distribution-free statistics of one result: percentiles with order-statistic confidence
//! bounds, skewness, and the runs that produced the extremes.
//!
//! For a continuous quantity with q-quantile ξ_q and sorted sample x₍₁₎ ≤ … ≤ x₍ₙ₎, the number
//! of runs below ξ_q is Binomial(n, q), so P(x₍ᵣ₎ ≤ ξ_q) = P(Bin(n, q) ≥ r) and
//! P(x₍ₛ₎ ≥ ξ_q) = P(Bin(n, q) ≤ s − 1) whatever the distribution (e.g. David & Nagaraja,
//! *Order Statistics*, 3rd ed., §7.1). The lower bound is the largest r, the upper the smallest
//! s, that reach the confidence; when even x₍₁₎ or x₍ₙ₎ does not, no bound exists at that N
//! (each side of a 95 % interval holds 97.5 %, so an upper bound on the 99.865 % point needs
//! N ≥ ln 0.025 / ln 0.99865 ≈ 2731 runs; see [`runs_for_bound`]).

use super::binomial::binomial_cdf;
use super::quantile_sorted;
use serde::Serialize;

/// The percentiles reported with bounds, %: the "3σ" tails 0.135 % and 99.865 % (Φ(∓3)),
/// 5 %, the median and 95 %.
pub const BOUNDED_PERCENTILES: [f64; 5] = [0.135, 5.0, 50.0, 95.0, 99.865];

/// One percentile with its distribution-free confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PercentileBound {
    /// Which percentile, % (e.g. 99.865).
    pub percent: f64,
    /// Its estimate (type-7 interpolation between order statistics).
    pub estimate: f64,
    /// An order statistic below the percentile with probability ≥ (1 + confidence)/2;
    /// `None` (absent from the JSON) when N is too small for one to exist.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lower: Option<f64>,
    /// An order statistic above the percentile with probability ≥ (1 + confidence)/2;
    /// `None` (absent from the JSON) when N is too small for one to exist.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upper: Option<f64>,
}

/// Distribution-free statistics of one result over the successful runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Distribution {
    /// Runs with a finite value.
    pub runs: u64,
    /// Adjusted Fisher–Pearson skewness G₁ = √(n(n−1))/(n−2) · m₃/m₂^{3/2} (`None` below 3
    /// runs or with no spread).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skewness: Option<f64>,
    /// The run that gave the smallest value (replay with `--run I`).
    pub min_run: u64,
    /// The run that gave the largest value.
    pub max_run: u64,
    /// Confidence of each two-sided interval [lower, upper] (each side at (1 + c)/2).
    pub confidence: f64,
    /// [`BOUNDED_PERCENTILES`] with their intervals.
    pub percentiles: Vec<PercentileBound>,
}

/// The 1-based rank r of the largest order statistic x₍ᵣ₎ that lies at or below the
/// `q`-quantile with probability ≥ `confidence` among `n` runs, if any.
pub fn lower_rank(n: u64, q: f64, confidence: f64) -> Option<u64> {
    // P(x₍ᵣ₎ ≤ ξ) = 1 − P(Bin ≤ r − 1): decreasing in r.
    let ok = |r: u64| 1.0 - binomial_cdf(r - 1, n, q) >= confidence;
    if n == 0 || !ok(1) {
        return None;
    }
    let (mut lo, mut hi) = (1u64, n + 1); // ok(lo), !ok(hi) (r = n + 1 never holds)
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(lo)
}

/// The 1-based rank s of the smallest order statistic x₍ₛ₎ that lies at or above the
/// `q`-quantile with probability ≥ `confidence` among `n` runs, if any.
pub fn upper_rank(n: u64, q: f64, confidence: f64) -> Option<u64> {
    // P(x₍ₛ₎ ≥ ξ) = P(Bin ≤ s − 1): increasing in s.
    let ok = |s: u64| binomial_cdf(s - 1, n, q) >= confidence;
    if n == 0 || !ok(n) {
        return None;
    }
    let (mut lo, mut hi) = (0u64, n); // !ok(lo) (s = 0 never holds), ok(hi)
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if ok(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(hi)
}

/// Adjusted Fisher–Pearson sample skewness of `v` (see [`Distribution::skewness`]).
pub fn skewness(v: &[f64]) -> Option<f64> {
    let n = v.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let mean = v.iter().sum::<f64>() / nf;
    let (m2, m3) = v.iter().fold((0.0, 0.0), |(a, b), x| {
        let d = x - mean;
        (a + d * d, b + d * d * d)
    });
    let (m2, m3) = (m2 / nf, m3 / nf);
    if m2 <= 0.0 {
        return None;
    }
    Some((nf * (nf - 1.0)).sqrt() / (nf - 2.0) * m3 / m2.powf(1.5))
}

/// The statistics of `(run, value)` pairs (non-finite values left out; `None` if none is
/// left), with intervals at `confidence`. The extremes name the smallest run index that
/// produced them.
pub fn distribution(values: &[(u64, f64)], confidence: f64) -> Option<Distribution> {
    let (min_run, max_run) = extreme_runs(values.iter().copied())?;
    let xs: Vec<f64> = values.iter().map(|p| p.1).collect();
    distribution_sorted(&super::finite_sorted(&xs), min_run, max_run, confidence)
}

/// The smallest run index holding the smallest finite value and the smallest holding the
/// largest, in one pass over `(run, value)` pairs in any order (`None` without a finite
/// value): what a sort of the pairs by (value, run) would put first and first among the
/// largest, without storing the pairs.
pub fn extreme_runs(values: impl Iterator<Item = (u64, f64)>) -> Option<(u64, u64)> {
    use std::cmp::Ordering::{Equal, Greater, Less};
    let mut ext: Option<((u64, f64), (u64, f64))> = None;
    for (i, x) in values.filter(|p| p.1.is_finite()) {
        match &mut ext {
            None => ext = Some(((i, x), (i, x))),
            Some((lo, hi)) => {
                match x.total_cmp(&lo.1) {
                    Less => *lo = (i, x),
                    Equal if i < lo.0 => lo.0 = i,
                    _ => {}
                }
                match x.total_cmp(&hi.1) {
                    Greater => *hi = (i, x),
                    Equal if i < hi.0 => hi.0 = i,
                    _ => {}
                }
            }
        }
    }
    ext.map(|(lo, hi)| (lo.0, hi.0))
}

/// [`distribution`] of finite values sorted ascending ([`super::finite_sorted`]) whose
/// extremes came from the runs `min_run` and `max_run` ([`extreme_runs`]).
pub fn distribution_sorted(
    xs: &[f64],
    min_run: u64,
    max_run: u64,
    confidence: f64,
) -> Option<Distribution> {
    if xs.is_empty() {
        return None;
    }
    let n = xs.len() as u64;
    let side = 0.5 * (1.0 + confidence);
    let percentiles = BOUNDED_PERCENTILES
        .iter()
        .map(|&percent| (percent, percent / 100.0))
        .map(|(percent, q)| PercentileBound {
            percent,
            estimate: quantile_sorted(xs, q),
            lower: lower_rank(n, q, side).map(|r| xs[r as usize - 1]),
            upper: upper_rank(n, q, side).map(|s| xs[s as usize - 1]),
        })
        .collect();
    Some(Distribution {
        runs: n,
        skewness: skewness(xs),
        min_run,
        max_run,
        confidence,
        percentiles,
    })
}

/// The fewest runs for which an upper bound on the `q`-quantile (or a lower bound on the
/// (1 − q)-quantile) exists at `confidence` a side: the smallest n with 1 − qⁿ ≥ confidence.
pub fn runs_for_bound(q: f64, confidence: f64) -> u64 {
    ((1.0 - confidence).ln() / q.ln()).ceil() as u64
}
