//! Axis ticks at round numbers: steps of 1, 2 or 5 × 10ᵏ.

/// The limits of one axis and its tick values, in data units.
#[derive(Clone, Debug, PartialEq)]
pub struct Ticks {
    /// Lower axis limit.
    pub lo: f64,
    /// Upper axis limit.
    pub hi: f64,
    /// Distance between ticks.
    pub step: f64,
    /// Tick values in `[lo, hi]`, ascending, each a whole multiple of `step`.
    pub values: Vec<f64>,
    /// Decimals that print every tick exactly (0 for steps ≥ 1).
    pub decimals: usize,
}

/// Relative slack when deciding whether a value sits on a multiple of the step.
const SLACK: f64 = 1e-9;

/// The round step (1, 2 or 5 × 10ᵏ) nearest `raw > 0` on a log scale, with its exponent k.
fn round_step(raw: f64) -> (f64, i32) {
    let mut k = raw.log10().floor() as i32;
    let f = raw / 10f64.powi(k);
    // Geometric midpoints between 1, 2, 5 and 10.
    let m = if f < std::f64::consts::SQRT_2 {
        1.0
    } else if f < 10f64.sqrt() {
        2.0
    } else if f < 50f64.sqrt() {
        5.0
    } else {
        k += 1;
        1.0
    };
    (m * 10f64.powi(k), k)
}

impl Ticks {
    /// About `target` ticks (at least 2) covering `[min, max]`. With `snap`, the limits move out
    /// to the nearest ticks so the frame starts and ends on a labelled number; without it they
    /// stay at `min` and `max`. A degenerate or non-finite range is widened to something finite.
    pub fn new(min: f64, max: f64, target: usize, snap: bool) -> Ticks {
        let (mut min, mut max) = if min.is_finite() && max.is_finite() && min <= max {
            (min, max)
        } else {
            (0.0, 1.0)
        };
        let scale = min.abs().max(max.abs());
        if max - min <= scale * 1e-12 {
            let d = if scale > 0.0 { scale * 0.1 } else { 1.0 };
            min -= d;
            max += d;
        }
        let (step, k) = round_step((max - min) / target.max(2) as f64);
        let (lo, hi) = if snap {
            (
                (min / step + SLACK).floor() * step,
                (max / step - SLACK).ceil() * step,
            )
        } else {
            (min, max)
        };
        let first = (lo / step - SLACK).ceil() as i64;
        let last = (hi / step + SLACK).floor() as i64;
        let values = (first..=last)
            .map(|i| {
                let v = i as f64 * step;
                if v.abs() < step * SLACK {
                    0.0
                } else {
                    v
                }
            })
            .collect();
        Ticks {
            lo,
            hi,
            step,
            values,
            decimals: (-k).max(0) as usize,
        }
    }

    /// A tick value as printed on the axis (typographic minus sign).
    pub fn label(&self, v: f64) -> String {
        let s = format!("{:.*}", self.decimals, v);
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().any(|c| c.is_ascii_digit() && c != '0') => {
                format!("\u{2212}{rest}")
            }
            Some(rest) => rest.to_string(),
            None => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn flight_time_axis_snaps_to_round_numbers() {
        let t = Ticks::new(0.0, 3159.2, 7, true);
        assert!((t.step - 500.0).abs() < 1e-9, "{t:?}");
        assert!(close(
            &t.values,
            &[0.0, 500.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0, 3500.0]
        ));
        assert!(t.lo.abs() < 1e-12 && (t.hi - 3500.0).abs() < 1e-9);
        assert_eq!(t.label(1500.0), "1500");
    }

    #[test]
    fn fractional_and_negative_ticks_print_exactly() {
        let t = Ticks::new(-0.27, 0.33, 6, true);
        assert!((t.step - 0.1).abs() < 1e-12, "{t:?}");
        let labels: Vec<String> = t.values.iter().map(|v| t.label(*v)).collect();
        assert_eq!(
            labels,
            [
                "\u{2212}0.3",
                "\u{2212}0.2",
                "\u{2212}0.1",
                "0.0",
                "0.1",
                "0.2",
                "0.3",
                "0.4"
            ]
        );
    }

    #[test]
    fn unsnapped_limits_keep_the_range_and_ticks_stay_inside() {
        let t = Ticks::new(-47.3, 12.9, 6, false);
        assert!((t.lo + 47.3).abs() < 1e-12 && (t.hi - 12.9).abs() < 1e-12);
        assert!(
            close(&t.values, &[-40.0, -30.0, -20.0, -10.0, 0.0, 10.0]),
            "{t:?}"
        );
    }

    #[test]
    fn degenerate_and_non_finite_ranges_widen() {
        let t = Ticks::new(5.0, 5.0, 5, true);
        assert!(t.lo < 5.0 && t.hi > 5.0 && !t.values.is_empty());
        let t = Ticks::new(f64::NAN, 1.0, 5, true);
        assert!(t.lo.is_finite() && t.hi.is_finite());
        let t = Ticks::new(0.0, 0.0, 5, true);
        assert!(t.lo < 0.0 && t.hi > 0.0);
    }
}
