//! Bracketed 1-D solvers used by the design tools (no rocket types in here).
//!
//! - [`root`]: Brent–Dekker root finding on a sign-changing bracket (Brent 1973, ch. 4,
//!   `zeroin`).
//! - [`minimise`]: Brent's parabolic/golden-section minimisation on an interval (Brent 1973,
//!   ch. 5, `localmin`).
//!
//! Both take a fallible objective so that a model refusing a point stops the search with its
//! own error.

use crate::{Error, Result};

/// Maximum number of iterations of either solver; both converge in far fewer (bisection alone
/// needs < 1100 halvings to exhaust an f64 bracket).
const MAX_ITER: usize = 500;

/// Same bits: used where the algorithms test whether two iterates are the very same point.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

/// A root of `f` in `[a, b]`, where `f(a)` and `f(b)` differ in sign (or one is zero), to an
/// absolute tolerance `xtol` in x (plus 2 ulp).
pub(crate) fn root<F>(mut f: F, a: f64, b: f64, xtol: f64) -> Result<f64>
where
    F: FnMut(f64) -> Result<f64>,
{
    let (mut a, mut b) = (a, b);
    let mut fa = f(a)?;
    let mut fb = f(b)?;
    if fa.abs() <= 0.0 {
        return Ok(a);
    }
    if fb.abs() <= 0.0 {
        return Ok(b);
    }
    if (fa > 0.0) == (fb > 0.0) {
        return Err(Error::Numerical(format!(
            "root search: f({a}) = {fa} and f({b}) = {fb} have the same sign (no bracket)"
        )));
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..MAX_ITER {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb.abs() <= 0.0 {
            return Ok(b);
        }
        if e.abs() < tol || fa.abs() <= fb.abs() {
            d = m;
            e = m;
        } else {
            let s = fb / fa;
            let (mut p, mut q) = if same(a, c) {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < 3.0 * m * q - (tol * q).abs() && p < (0.5 * e * q).abs() {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b)?;
    }
    Ok(b)
}

/// The minimum of `f` on `[a, b]` as `(x, f(x))`, to an absolute tolerance `xtol` in x (plus
/// √ε relative). Finds a local minimum; give it an interval that brackets the one you want.
pub(crate) fn minimise<F>(mut f: F, a: f64, b: f64, xtol: f64) -> Result<(f64, f64)>
where
    F: FnMut(f64) -> Result<f64>,
{
    // (3 − √5) / 2, the golden-section fraction.
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    let (mut a, mut b) = (a.min(b), a.max(b));
    let mut x = a + CGOLD * (b - a);
    let (mut w, mut v) = (x, x);
    let mut fx = f(x)?;
    let (mut fw, mut fv) = (fx, fx);
    let mut d: f64 = 0.0;
    let mut e: f64 = 0.0;
    for _ in 0..MAX_ITER {
        let xm = 0.5 * (a + b);
        let tol1 = f64::EPSILON.sqrt() * x.abs() + xtol / 3.0;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            // Parabola through (v, fv), (w, fw), (x, fx).
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            let etemp = e;
            e = d;
            if p.abs() < (0.5 * q * etemp).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u)?;
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || same(w, x) {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || same(v, x) || same(v, w) {
                v = u;
                fv = fu;
            }
        }
    }
    Ok((x, fx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_root_of_cubic() {
        // x³ − 2 = 0 has the root 2^(1/3).
        let x = root(|x| Ok(x * x * x - 2.0), 0.0, 2.0, 1e-14).unwrap();
        assert!((x - 2f64.cbrt()).abs() < 1e-13, "{x}");
    }

    #[test]
    fn analytic_minimum_of_shifted_cosine() {
        // −cos(x − 1) has its minimum at x = 1 on [−1, 2.5].
        let (x, fx) = minimise(|x| Ok(-(x - 1.0).cos()), -1.0, 2.5, 1e-10).unwrap();
        assert!((x - 1.0).abs() < 1e-7, "{x}");
        assert!((fx + 1.0).abs() < 1e-14);
    }

    #[test]
    fn minimum_at_the_interval_end() {
        // A monotone function: the minimiser walks to the bound.
        let (x, _) = minimise(Ok, 3.0, 5.0, 1e-9).unwrap();
        assert!((x - 3.0).abs() < 1e-6, "{x}");
    }

    #[test]
    fn no_bracket_is_an_error() {
        assert!(root(|x| Ok(x * x + 1.0), -1.0, 1.0, 1e-9).is_err());
    }
}
