//! The statistics of a dispersion study: sample summaries (here), binomial confidence
//! ([`binomial`]), distribution-free percentile bounds ([`order`]), linear and rank
//! sensitivities ([`sensitivity`]), Sobol indices ([`sobol`]) and impact ellipses
//! ([`ellipse`]); [`study`] computes them all from a batch's ordered run records, so a
//! sharded study merged gives the same numbers.

pub mod binomial;
pub mod ellipse;
pub mod order;
pub mod sensitivity;
pub mod sobol;
pub mod study;

pub use binomial::wilson_interval;

use serde::Serialize;

/// Summary of a sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Arithmetic mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// 1st percentile.
    pub p01: f64,
    /// 5th percentile.
    pub p05: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest value.
    pub max: f64,
}

/// The `q`-quantile (0 ≤ q ≤ 1) of sorted data by linear interpolation between order
/// statistics (Hyndman & Fan type 7, the default of R and NumPy).
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * q;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Summary of the finite values of `xs` (`None` when there are none).
pub fn summarize(xs: &[f64]) -> Option<Summary> {
    summarize_sorted(&finite_sorted(xs))
}

/// The finite values of `xs`, sorted ascending (by [`f64::total_cmp`]): the one copy (8 B a
/// value) that [`summarize_sorted`] and [`order::distribution_sorted`] both read.
pub fn finite_sorted(xs: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    // Unstable is enough: values equal under total_cmp have the same bits.
    v.sort_unstable_by(f64::total_cmp);
    v
}

/// [`summarize`] of values already finite and sorted ascending ([`finite_sorted`]); the sums
/// run in sorted order.
pub fn summarize_sorted(v: &[f64]) -> Option<Summary> {
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Some(Summary {
        mean,
        std: var.sqrt(),
        min: v[0],
        p01: quantile_sorted(v, 0.01),
        p05: quantile_sorted(v, 0.05),
        p50: quantile_sorted(v, 0.50),
        p95: quantile_sorted(v, 0.95),
        p99: quantile_sorted(v, 0.99),
        max: v[v.len() - 1],
    })
}

/// Two-sided 95 % normal quantile z(0.975).
pub const Z_95: f64 = 1.959_963_984_540_054;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_quantiles_of_1_to_101() {
        // Oracle: for 1, 2, …, 101 the type-7 q-quantile is 1 + 100 q exactly.
        let v: Vec<f64> = (1..=101).map(f64::from).collect();
        let s = summarize(&v).unwrap();
        assert!((s.p01 - 2.0).abs() < 1e-12 && (s.p50 - 51.0).abs() < 1e-12);
        assert!((s.p95 - 96.0).abs() < 1e-12 && (s.p99 - 100.0).abs() < 1e-12);
        assert!((s.mean - 51.0).abs() < 1e-12);
        // Variance of 1..=N with n − 1: N(N+1)/12 = 101·102/12 = 858.5.
        assert!((s.std - 858.5f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn xval_wilson_interval() {
        // Oracle: Wilson (1927) / Newcombe (1998) worked example: 81 of 263 gives
        // 0.2553 to 0.3662 at 95 %.
        let (lo, hi) = wilson_interval(81, 263, Z_95);
        assert!(
            (lo - 0.2553).abs() < 1e-4 && (hi - 0.3662).abs() < 1e-4,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_interval(0, 100, Z_95);
        assert!(lo.abs() < 1e-12 && (hi - 0.036_995).abs() < 1e-5, "{hi}");
    }
}
