//! Which input matters, in the linear and the monotone picture: Spearman rank correlation
//! and standardized regression coefficients (SRC) with the regression's R².
//!
//! SRC_i is the least-squares coefficient of input i when every input and the result are
//! scaled to zero mean and unit standard deviation; for a linear model with independent inputs
//! SRC_i² is the share of the result's variance due to input i and Σ SRC_i² = R². A low R²
//! says the linear picture is poor (look at the Spearman coefficients or the Sobol indices).

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::collections::BTreeMap;

/// One input's sensitivity coefficients for one result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InputSensitivity {
    /// Spearman rank correlation with the result (`None` if either is constant).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spearman: Option<f64>,
    /// Standardized regression coefficient (`None` if the input is constant).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub src: Option<f64>,
}

/// The sensitivities of one result to every dispersed input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResultSensitivity {
    /// Runs used (those with a finite result).
    pub runs: u64,
    /// Coefficient of determination of the linear regression on all inputs (`None` when it
    /// cannot be fitted: fewer runs than inputs + 2, a constant result, or collinear inputs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub r_squared: Option<f64>,
    /// Per input, by its CSV column name.
    pub inputs: BTreeMap<String, InputSensitivity>,
}

/// Mid-ranks (1-based; ties share the mean of their ranks).
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]).then(a.cmp(&b)));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]].total_cmp(&v[idx[i]]).is_eq() {
            j += 1;
        }
        let mid = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = mid;
        }
        i = j + 1;
    }
    r
}

/// Pearson correlation of `x` and `y` (`None` if either has no spread).
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    if x.len() < 2 {
        return None;
    }
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        let (dx, dy) = (a - mx, b - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx <= 0.0 || syy <= 0.0 {
        return None;
    }
    Some(sxy / (sxx * syy).sqrt())
}

/// Spearman rank correlation of `x` and `y`.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    pearson(&ranks(x), &ranks(y))
}

/// Standardized regression coefficients of `y` on the columns `x[i]` (each the same length
/// as `y`) and the fit's R²; a constant column gets `None` and is left out of the fit.
pub fn src(x: &[Vec<f64>], y: &[f64]) -> (Vec<Option<f64>>, Option<f64>) {
    let n = y.len();
    let stats = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / n as f64;
        let s = (v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
        (m, s)
    };
    let mut out = vec![None; x.len()];
    if n < 2 {
        return (out, None);
    }
    let (my, sy) = stats(y);
    let used: Vec<(usize, f64, f64)> = x
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let (m, s) = stats(c);
            (i, m, s)
        })
        .filter(|&(_, _, s)| s > 0.0 && s.is_finite())
        .collect();
    let k = used.len();
    if sy.is_nan() || sy <= 0.0 || k == 0 || n < k + 2 {
        return (out, None);
    }
    // Normal equations on standardized variables: (ZᵀZ) β = Zᵀ ỹ.
    let mut ztz = DMatrix::<f64>::zeros(k, k);
    let mut zty = DVector::<f64>::zeros(k);
    let mut z = vec![0.0; k];
    for r in 0..n {
        for (a, &(i, m, s)) in used.iter().enumerate() {
            z[a] = (x[i][r] - m) / s;
        }
        let yr = (y[r] - my) / sy;
        for a in 0..k {
            zty[a] += z[a] * yr;
            for b in a..k {
                ztz[(a, b)] += z[a] * z[b];
            }
        }
    }
    for a in 0..k {
        for b in 0..a {
            ztz[(a, b)] = ztz[(b, a)];
        }
    }
    let Some(chol) = ztz.cholesky() else {
        return (out, None);
    };
    let beta = chol.solve(&zty);
    // R² = 1 − SS_res/SS_tot; on standardized data SS_tot = n − 1 and SS_res = SS_tot − βᵀZᵀỹ.
    let r2 = beta.dot(&zty) / (n as f64 - 1.0);
    for (a, &(i, _, _)) in used.iter().enumerate() {
        out[i] = Some(beta[a]);
    }
    (out, Some(r2.clamp(0.0, 1.0)))
}

/// The sensitivities of result `y` (one value per run, non-finite values and their runs left
/// out) to the inputs `x[i][run]` named `names[i]`.
pub fn sensitivity(names: &[String], x: &[Vec<f64>], y: &[f64]) -> ResultSensitivity {
    sensitivity_ranked(names, x, None, y)
}

/// [`sensitivity`] given the inputs' [`ranks`] over all runs (`x_ranks[i]` of `x[i]`), used
/// as they are when every run is kept (a batch ranks its inputs once for all its results).
pub fn sensitivity_ranked(
    names: &[String],
    x: &[Vec<f64>],
    x_ranks: Option<&[Vec<f64>]>,
    y: &[f64],
) -> ResultSensitivity {
    let keep: Vec<usize> = (0..y.len())
        .filter(|&r| y[r].is_finite() && x.iter().all(|c| c[r].is_finite()))
        .collect();
    let all = keep.len() == y.len();
    let yk: Vec<f64> = keep.iter().map(|&r| y[r]).collect();
    // Every run kept (the usual case): the inputs as given, not a copy.
    let xk: std::borrow::Cow<'_, [Vec<f64>]> = if all {
        std::borrow::Cow::Borrowed(x)
    } else {
        x.iter()
            .map(|c| keep.iter().map(|&r| c[r]).collect())
            .collect()
    };
    let (srcs, r_squared) = src(&xk, &yk);
    let ry = ranks(&yk);
    let inputs = names
        .iter()
        .enumerate()
        .zip(srcs)
        .map(|((i, name), s)| {
            let rho = match x_ranks {
                Some(rk) if all => pearson(&rk[i], &ry),
                _ => pearson(&ranks(&xk[i]), &ry),
            };
            (
                name.clone(),
                InputSensitivity {
                    spearman: rho,
                    src: s,
                },
            )
        })
        .collect();
    ResultSensitivity {
        runs: keep.len() as u64,
        r_squared,
        inputs,
    }
}
