//! Adaptive Dormand–Prince 5(4) integration with dense output and event location.
//!
//! This module knows nothing of rockets: it integrates any [`System`] of fixed size `N`, held on
//! the stack as an `SVector<f64, N>`, from `t0` to `t_end` or to the first crossing of one of the
//! given [`Event`] functions, located by Brent's method on the 4th-order continuous extension
//! (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.6, the `DOPRI5` coefficients). Callers restart
//! integration after each event, so no step ever straddles a discontinuity they declare.
//!
//! The loop allocates nothing: the stages, the error estimate and the dense-output coefficients
//! are stack arrays.

use nalgebra::SVector;

use super::brent::{self, NoBracket, RootOptions, Side};

/// A first-order ODE system `dy/dt = f(t, y)` of fixed dimension `N`.
pub trait System<const N: usize> {
    /// The derivative at `(t, y)`.
    fn derivs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;
}

/// Error-control and step-size settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Relative tolerance on each component.
    pub rtol: f64,
    /// Absolute tolerance on each component (in the component's own unit).
    pub atol: f64,
    /// Largest step allowed, in the unit of t.
    pub h_max: f64,
    /// Smallest step allowed before giving up with [`IntegrationError::StepSizeUnderflow`].
    pub h_min: f64,
    /// Most steps (accepted plus rejected) one call may take.
    pub max_steps: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            rtol: 1e-9,
            atol: 1e-9,
            h_max: f64::INFINITY,
            h_min: 1e-10,
            max_steps: 1_000_000,
        }
    }
}

/// Work counters, accumulated over calls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Steps whose error estimate passed.
    pub steps_accepted: u64,
    /// Steps retried with a smaller size.
    pub steps_rejected: u64,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.rhs_evaluations += o.rhs_evaluations;
        self.steps_accepted += o.steps_accepted;
        self.steps_rejected += o.steps_rejected;
    }
}

/// Which sign changes of an event function count as a crossing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// From negative to positive.
    Rising,
    /// From positive to negative.
    Falling,
    /// Either way.
    Either,
}

/// Most event slots one integration may watch.
pub const MAX_EVENTS: usize = 8;

/// The event functions an integration watches: slots `0..count()`, each a scalar function
/// `g_i(t, y)` whose zero crossing in `direction(i)` stops integration.
///
/// A static interface, so that the integrator's calls inline: after each accepted step it
/// asks for all slots at once ([`Events::eval_all`], where slots that share work — a Mach
/// number, a snapshot — compute it once), and the root finder asks for the crossing slot alone
/// ([`Events::eval`]). Both must give the same bits for a slot at the same `(t, y)`: the
/// functions are pure. A slot that is switched off may read a constant (never a crossing).
///
/// Implemented by a slice of [`Event`] closures and by `()` (no events).
pub trait Events<const N: usize> {
    /// Number of slots, at most [`MAX_EVENTS`].
    fn count(&self) -> usize;
    /// The crossings of slot `i` that count.
    fn direction(&self, i: usize) -> Direction;
    /// Slot `i`'s value at `(t, y)`.
    fn eval(&self, i: usize, t: f64, y: &SVector<f64, N>) -> f64;
    /// Every slot's value at `(t, y)` into `g[..count()]`; the same bits as [`Events::eval`].
    fn eval_all(&self, t: f64, y: &SVector<f64, N>, g: &mut [f64; MAX_EVENTS]) {
        for (i, gi) in g.iter_mut().enumerate().take(self.count()) {
            *gi = self.eval(i, t, y);
        }
    }
}

/// No events.
impl<const N: usize> Events<N> for () {
    #[inline]
    fn count(&self) -> usize {
        0
    }
    fn direction(&self, _i: usize) -> Direction {
        Direction::Either
    }
    fn eval(&self, _i: usize, _t: f64, _y: &SVector<f64, N>) -> f64 {
        unreachable!("no event slots")
    }
    #[inline]
    fn eval_all(&self, _t: f64, _y: &SVector<f64, N>, _g: &mut [f64; MAX_EVENTS]) {}
}

/// An event as a closure: a scalar function `g(t, y)` whose zero crossing in `direction`
/// stops integration. A slice of them is an [`Events`] (called through `dyn`; for a hot loop,
/// implement [`Events`] on a type of its own).
pub struct Event<'a, const N: usize> {
    /// The event function.
    pub g: &'a dyn Fn(f64, &SVector<f64, N>) -> f64,
    /// The crossings that count.
    pub direction: Direction,
}

impl<const N: usize> Events<N> for [Event<'_, N>] {
    fn count(&self) -> usize {
        self.len()
    }
    fn direction(&self, i: usize) -> Direction {
        self[i].direction
    }
    fn eval(&self, i: usize, t: f64, y: &SVector<f64, N>) -> f64 {
        (self[i].g)(t, y)
    }
}

/// Why a call to [`integrate`] returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// Reached `t_end`.
    End,
    /// The event slot with this index crossed zero.
    Event(usize),
}

/// Where integration ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome<const N: usize> {
    /// Why it stopped.
    pub stop: Stop,
    /// The time reached: `t_end`, or the event time. For an event it is the upper end of the
    /// final root bracket, so the event function already has its post-crossing sign there and a
    /// restart from this state does not see the same crossing again.
    pub t: f64,
    /// The state at `t`.
    pub y: SVector<f64, N>,
    /// The last accepted step size, a good first guess for a restart.
    pub h_last: f64,
}

/// A numerical failure, with where it happened.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum IntegrationError {
    /// The step size fell below `Settings::h_min`.
    #[error("step size fell below {h_min:e} at t = {t}")]
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
        /// The limit.
        h_min: f64,
    },
    /// The state or its derivative became NaN or infinite.
    #[error("the state became non-finite at t = {t}")]
    NonFinite {
        /// Time reached.
        t: f64,
    },
    /// `Settings::max_steps` were taken without reaching the end.
    #[error("{max_steps} steps taken without reaching the end, at t = {t}")]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The limit.
        max_steps: u64,
    },
}

/// One accepted step with its dense output: a 4th-order interpolant valid on `[t0, t1]`.
#[derive(Clone, Copy, Debug)]
pub struct Step<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// End of the step, or of its part before an event.
    pub t1: f64,
    /// State at `t0`.
    pub y0: SVector<f64, N>,
    /// State at `t1`.
    pub y1: SVector<f64, N>,
    /// Size of the step the interpolant was built on (≥ `t1 - t0`).
    h: f64,
    /// Whether the interpolant's coefficients below were built ([`Dense`]).
    dense: bool,
    r2: SVector<f64, N>,
    r3: SVector<f64, N>,
    r4: SVector<f64, N>,
    r5: SVector<f64, N>,
}

impl<const N: usize> Step<N> {
    /// The interpolated state at `t` (meant for `t0 ≤ t ≤ t1`).
    ///
    /// # Panics
    /// On a step integrated with [`Dense::AtEvents`] that no event ended: its observer
    /// promised to read only the ends (`t0`, `t1`, `y0`, `y1`).
    pub fn at(&self, t: f64) -> SVector<f64, N> {
        assert!(
            self.dense,
            "Step::at on a step without dense output (integrated with Dense::AtEvents)"
        );
        let s = (t - self.t0) / self.h;
        let s1 = 1.0 - s;
        self.y0 + (self.r2 + (self.r3 + (self.r4 + self.r5 * s1) * s) * s1) * s
    }
}

// Dormand–Prince 5(4) tableau (Dormand & Prince 1980; Hairer et al., Table II.5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer's DOPRI5, subroutine CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Step-size controller: safety factor and the bounds on one change of h.
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
/// Errors below which the controller's factor `SAFETY · err^(−1/5)` is clamped to FAC_MAX, and
/// at or above which it is clamped to FAC_MIN, so that `powf` need not be called: exact, since
/// 0.9 · (5·10⁻⁶)^(−1/5) = 10.34 > FAC_MAX and 0.9 · 2000^(−1/5) = 0.197 < FAC_MIN, margins
/// (3 % and 1.6 %) that no rounding of `powf` or of the product comes near.
const ERR_FAC_MAX: f64 = 5e-6;
const ERR_FAC_MIN: f64 = 2000.0;
/// Absolute tolerance of the event-time root finder, relative to the step size.
const EVENT_TOL_REL: f64 = 1e-13;

fn all_finite<const N: usize>(y: &SVector<f64, N>) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// A first step size guess (Hairer et al., §II.4, "starting step size").
fn initial_step<S: System<N>, const N: usize>(
    sys: &S,
    t0: f64,
    y0: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    span: f64,
    set: &Settings,
    stats: &mut Stats,
) -> f64 {
    let sc = y0.map(|v| set.atol + set.rtol * v.abs());
    let d0 = y0.component_div(&sc).norm() / (N as f64).sqrt();
    let d1 = f0.component_div(&sc).norm() / (N as f64).sqrt();
    let h0 = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    let h0 = h0.min(span).min(set.h_max);
    let y1 = y0 + f0 * h0;
    let f1 = sys.derivs(t0 + h0, &y1);
    stats.rhs_evaluations += 1;
    let d2 = (f1 - f0).component_div(&sc).norm() / (N as f64).sqrt() / h0;
    let h1 = if d1.max(d2) <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / d1.max(d2)).powf(0.2)
    };
    (100.0 * h0).min(h1).min(span).min(set.h_max)
}

/// Which accepted steps get their dense output (the interpolant's coefficients, ~18 N
/// flops a step): the event location always needs it; an observer may not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dense {
    /// Every step the observer sees can be interpolated ([`Step::at`]).
    Always,
    /// Only a step an event ends: the observer reads the others' ends only.
    AtEvents,
}

/// Integrates `sys` from `(t0, y0)` towards `t_end > t0`, stopping early at the first event
/// crossing. `h_guess` (e.g. the previous call's `h_last`) skips the starting-step heuristic.
/// `observer` sees every accepted step (with its dense output) up to the stopping point; it is
/// called with the step truncated at an event.
#[allow(clippy::too_many_arguments)]
pub fn integrate<S, F, const N: usize>(
    sys: &S,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    h_guess: Option<f64>,
    set: &Settings,
    events: &[Event<'_, N>],
    stats: &mut Stats,
    observer: F,
) -> Result<Outcome<N>, IntegrationError>
where
    S: System<N>,
    F: FnMut(&Step<N>),
{
    integrate_with(
        sys,
        t0,
        y0,
        t_end,
        h_guess,
        set,
        events,
        stats,
        Dense::Always,
        observer,
    )
}

/// [`integrate`] with the steps' dense output built as `dense` says. The arithmetic of the
/// steps, their sizes and the events are the same either way.
#[allow(clippy::too_many_arguments)]
pub fn integrate_with<S, E, F, const N: usize>(
    sys: &S,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    h_guess: Option<f64>,
    set: &Settings,
    events: &E,
    stats: &mut Stats,
    dense: Dense,
    mut observer: F,
) -> Result<Outcome<N>, IntegrationError>
where
    S: System<N>,
    E: Events<N> + ?Sized,
    F: FnMut(&Step<N>),
{
    let n_events = events.count();
    assert!(n_events <= MAX_EVENTS, "at most {MAX_EVENTS} events");
    if t_end <= t0 {
        return Ok(Outcome {
            stop: Stop::End,
            t: t0,
            y: y0,
            h_last: h_guess.unwrap_or(0.0),
        });
    }
    let mut t = t0;
    let mut y = y0;
    let mut k1 = sys.derivs(t, &y);
    stats.rhs_evaluations += 1;
    if !all_finite(&y) || !all_finite(&k1) {
        return Err(IntegrationError::NonFinite { t });
    }
    let mut h = match h_guess {
        Some(h) if h > 0.0 => h.max(set.h_min).min(set.h_max),
        _ => initial_step(sys, t, &y, &k1, t_end - t, set, stats),
    };
    // Last nonzero sign of each event function: a crossing needs an established sign first.
    let mut g_prev = [0.0f64; MAX_EVENTS];
    events.eval_all(t, &y, &mut g_prev);
    let mut g_new = [0.0f64; MAX_EVENTS];
    // The crossings each slot counts (none past `count()`).
    let mut rising = [false; MAX_EVENTS];
    let mut falling = [false; MAX_EVENTS];
    for i in 0..n_events {
        (rising[i], falling[i]) = match events.direction(i) {
            Direction::Rising => (true, false),
            Direction::Falling => (false, true),
            Direction::Either => (true, true),
        };
    }
    // The accepted step the observer sees, its dense coefficients overwritten when built (not
    // zeroed on every step: `dense` says whether they belong to it).
    let mut step = Step {
        t0: t,
        t1: t,
        h: 0.0,
        y0: y,
        y1: y,
        dense: false,
        r2: SVector::zeros(),
        r3: SVector::zeros(),
        r4: SVector::zeros(),
        r5: SVector::zeros(),
    };
    let mut steps: u64 = 0;
    let mut last_rejected = false;
    loop {
        if steps >= set.max_steps {
            return Err(IntegrationError::TooManySteps {
                t,
                max_steps: set.max_steps,
            });
        }
        steps += 1;
        let remaining = t_end - t;
        let last = h >= remaining * (1.0 - 1e-12);
        // The size the controller wants, kept for the caller's next arc: the last step may be
        // truncated to a sliver that would be a poor (even sub-h_min) first guess.
        let h_wanted = h;
        if last {
            h = remaining;
        }
        if h < set.h_min && !last {
            return Err(IntegrationError::StepSizeUnderflow {
                t,
                h_min: set.h_min,
            });
        }
        let k2 = sys.derivs(t + C2 * h, &(y + k1 * (A21 * h)));
        let k3 = sys.derivs(t + C3 * h, &(y + (k1 * A31 + k2 * A32) * h));
        let k4 = sys.derivs(t + C4 * h, &(y + (k1 * A41 + k2 * A42 + k3 * A43) * h));
        let k5 = sys.derivs(
            t + C5 * h,
            &(y + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
        );
        let k6 = sys.derivs(
            t + h,
            &(y + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
        );
        let y_new = y + (k1 * A71 + k3 * A73 + k4 * A74 + k5 * A75 + k6 * A76) * h;
        let t_new = if last { t_end } else { t + h };
        let k7 = sys.derivs(t_new, &y_new);
        stats.rhs_evaluations += 6;
        let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
        let mut acc = 0.0;
        for i in 0..N {
            // max(|y|, |y_new|) as a plain comparison (one `maxpd`, where f64::max also
            // handles a NaN): they differ only for a NaN in y_new (y is finite), and such a
            // step is rejected below by `all_finite(&y_new)` whatever `err` is.
            let (a, b) = (y[i].abs(), y_new[i].abs());
            let sc = set.atol + set.rtol * if a > b { a } else { b };
            acc += (err_vec[i] / sc).powi(2);
        }
        let err = (acc / N as f64).sqrt();
        if !err.is_finite() || !all_finite(&y_new) {
            // Retry smaller: a NaN from a too-long trial step is not yet a failure.
            stats.steps_rejected += 1;
            h *= FAC_MIN;
            last_rejected = true;
            if h < set.h_min {
                return Err(IntegrationError::NonFinite { t });
            }
            continue;
        }
        if err > 1.0 {
            stats.steps_rejected += 1;
            h *= if err >= ERR_FAC_MIN {
                FAC_MIN
            } else {
                (SAFETY * err.powf(-0.2)).max(FAC_MIN)
            };
            last_rejected = true;
            continue;
        }
        stats.steps_accepted += 1;
        // The interpolant's coefficients (Hairer's CONTD5), built when asked for or when an
        // event needs them: the same expressions either way.
        let build_dense = |step: &mut Step<N>| {
            let ydiff = y_new - y;
            let bspl = k1 * h - ydiff;
            step.r2 = ydiff;
            step.r3 = bspl;
            step.r4 = ydiff - k7 * h - bspl;
            step.r5 = (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h;
            step.dense = true;
        };
        step.t0 = t;
        step.t1 = t_new;
        step.h = t_new - t;
        step.y0 = y;
        step.y1 = y_new;
        step.dense = false;
        if dense == Dense::Always {
            build_dense(&mut step);
        }
        // Event detection on this step: first which slots crossed (no branch per slot), then,
        // only if one did, their times in slot order; the earliest crossing wins.
        events.eval_all(t_new, &y_new, &mut g_new);
        // Bit i: slot i crossed. Over all MAX_EVENTS slots, so that the loop has a fixed length
        // and no branch (the slots past `count()` neither rise nor fall, and their g stays 0).
        let mut crossed = 0u32;
        let mut g_next = [0.0f64; MAX_EVENTS];
        for i in 0..MAX_EVENTS {
            let (g0, g1) = (g_prev[i], g_new[i]);
            let c =
                (rising[i] & (g0 < 0.0) & (g1 >= 0.0)) | (falling[i] & (g0 > 0.0) & (g1 <= 0.0));
            crossed |= u32::from(c) << i;
            g_next[i] = if g1 != 0.0 { g1 } else { g0 };
        }
        let mut first: Option<(usize, f64)> = None;
        if crossed != 0 {
            if !step.dense {
                build_dense(&mut step);
            }
            for i in (0..n_events).filter(|&i| crossed & (1 << i) != 0) {
                let tc = locate(&step, events, i, g_prev[i], g_new[i]);
                if first.is_none_or(|(_, tf)| tc < tf) {
                    first = Some((i, tc));
                }
            }
        }
        g_prev = g_next;
        if let Some((i, tc)) = first {
            let yc = step.at(tc);
            step.t1 = tc;
            step.y1 = yc;
            observer(&step);
            return Ok(Outcome {
                stop: Stop::Event(i),
                t: tc,
                y: yc,
                h_last: h,
            });
        }
        observer(&step);
        if last {
            return Ok(Outcome {
                stop: Stop::End,
                t: t_end,
                y: y_new,
                h_last: h_wanted.max(h),
            });
        }
        // Next step size (I-controller; no growth right after a rejection).
        let mut fac = if err > ERR_FAC_MAX {
            SAFETY * err.powf(-0.2)
        } else {
            FAC_MAX
        };
        fac = fac.clamp(FAC_MIN, FAC_MAX);
        if last_rejected {
            fac = fac.min(1.0);
        }
        last_rejected = false;
        h = (h * fac).min(set.h_max);
        t = t_new;
        y = y_new;
        k1 = k7;
    }
}

/// Brent's method on the dense output for the crossing of slot `i` inside `step`; returns the
/// upper end of the final bracket (post-crossing side, [`Side::SignOfB`]).
fn locate<E: Events<N> + ?Sized, const N: usize>(
    step: &Step<N>,
    events: &E,
    i: usize,
    g0: f64,
    g1: f64,
) -> f64 {
    let g = |t: f64| Ok::<f64, NoBracket>(events.eval(i, t, &step.at(t)));
    // A fixed absolute tolerance on the half-width of the bracket.
    let tol = EVENT_TOL_REL * step.h.max(1e-300) + 1e-15 * step.t0.abs();
    let opts = RootOptions {
        xtol: 2.0 * tol,
        rtol: 0.0,
        max_iter: 100,
        side: Side::SignOfB,
    };
    // The caller saw a sign change between g0 and g1 (or g1 = 0), so there is a bracket; were
    // there none, the end of the step is the post-crossing side.
    brent::root_in(g, (step.t0, g0), (step.t1, g1), &opts).unwrap_or(step.t1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SVector, Vector1};

    struct Decay {
        k: f64,
    }
    impl System<1> for Decay {
        fn derivs(&self, _t: f64, y: &Vector1<f64>) -> Vector1<f64> {
            Vector1::new(-self.k * y[0])
        }
    }

    /// Two-body problem, μ = 1, state [x, y, vx, vy].
    struct Kepler;
    impl System<4> for Kepler {
        fn derivs(&self, _t: f64, s: &SVector<f64, 4>) -> SVector<f64, 4> {
            let r3 = (s[0] * s[0] + s[1] * s[1]).powf(1.5);
            SVector::<f64, 4>::new(s[2], s[3], -s[0] / r3, -s[1] / r3)
        }
    }

    struct Oscillator;
    impl System<2> for Oscillator {
        fn derivs(&self, _t: f64, s: &SVector<f64, 2>) -> SVector<f64, 2> {
            SVector::<f64, 2>::new(s[1], -s[0])
        }
    }

    fn settings(rtol: f64, atol: f64) -> Settings {
        Settings {
            rtol,
            atol,
            ..Settings::default()
        }
    }

    #[test]
    fn analytic_exponential_decay_end_and_dense_output() {
        // Oracle: y(t) = exp(-k t) exactly.
        let sys = Decay { k: 0.7 };
        let mut stats = Stats::default();
        let mut worst_dense: f64 = 0.0;
        let out = integrate(
            &sys,
            0.0,
            Vector1::new(1.0),
            10.0,
            None,
            &settings(1e-10, 1e-14),
            &[],
            &mut stats,
            |st: &Step<1>| {
                for j in 1..4 {
                    let t = st.t0 + (st.t1 - st.t0) * j as f64 / 4.0;
                    let rel = (st.at(t)[0] - (-0.7 * t).exp()).abs() / (-0.7 * t).exp();
                    worst_dense = worst_dense.max(rel);
                }
            },
        )
        .unwrap();
        let exact = (-7.0f64).exp();
        // Global error of a 5th-order method at rtol 1e-10 stays within ~100 × rtol.
        assert!(
            ((out.y[0] - exact) / exact).abs() < 1e-8,
            "end {}",
            out.y[0]
        );
        // The 4th-order interpolant is one order less accurate than the steps: allow 1e-7.
        assert!(
            worst_dense < 1e-7,
            "dense output rel. error {worst_dense:e}"
        );
        assert_eq!(out.stop, Stop::End);
        assert_eq!(
            stats.rhs_evaluations,
            2 + 6 * (stats.steps_accepted + stats.steps_rejected)
        );
    }

    #[test]
    fn analytic_kepler_ten_orbits_conserves_energy_and_momentum() {
        // Oracle: energy −1/(2a) and angular momentum sqrt(a(1−e²)) are constants of motion.
        // Ellipse a = 1, e = 0.5, starting at periapsis r = 0.5 with speed sqrt((1+e)/(1−e)).
        let e: f64 = 0.5;
        let y0 = SVector::<f64, 4>::new(1.0 - e, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt());
        let energy = |s: &SVector<f64, 4>| {
            0.5 * (s[2] * s[2] + s[3] * s[3]) - 1.0 / (s[0] * s[0] + s[1] * s[1]).sqrt()
        };
        let momentum = |s: &SVector<f64, 4>| s[0] * s[3] - s[1] * s[2];
        let period = 2.0 * std::f64::consts::PI;
        let mut stats = Stats::default();
        // No events as `()`, no dense output: the static path with nothing to watch.
        let out = integrate_with(
            &Kepler,
            0.0,
            y0,
            10.0 * period,
            None,
            &settings(1e-11, 1e-13),
            &(),
            &mut stats,
            Dense::AtEvents,
            |_: &Step<4>| {},
        )
        .unwrap();
        let de = ((energy(&out.y) - energy(&y0)) / energy(&y0)).abs();
        let dh = ((momentum(&out.y) - momentum(&y0)) / momentum(&y0)).abs();
        // DP5 is not symplectic: drift grows ~linearly; at rtol 1e-11 over 10 orbits it must stay
        // below 1e-9 relative (≈ 100 × rtol, the global-error allowance used throughout).
        assert!(de < 1e-9, "energy drift {de:e}");
        assert!(dh < 1e-9, "angular momentum drift {dh:e}");
        // After exactly 10 periods the body is back at periapsis.
        assert!((out.y[0] - (1.0 - e)).abs() < 1e-7 && out.y[1].abs() < 1e-7);
    }

    #[test]
    fn analytic_event_time_on_dense_output() {
        // Oracle: x = cos t crosses zero downward at t = π/2 and upward at 3π/2.
        let falling = |_t: f64, s: &SVector<f64, 2>| s[0];
        let ev = [Event {
            g: &falling,
            direction: Direction::Falling,
        }];
        let mut stats = Stats::default();
        let set = settings(1e-10, 1e-12);
        let y0 = SVector::<f64, 2>::new(1.0, 0.0);
        let out = integrate(
            &Oscillator,
            0.0,
            y0,
            10.0,
            None,
            &set,
            &ev,
            &mut stats,
            |_| {},
        )
        .unwrap();
        assert_eq!(out.stop, Stop::Event(0));
        // Event time error is set by the interpolant (≈ 1e-9 at this rtol), not by step size.
        assert!(
            (out.t - std::f64::consts::FRAC_PI_2).abs() < 1e-8,
            "t = {}",
            out.t
        );
        // Post-crossing side: g is already negative (or zero) at the returned time.
        assert!(out.y[0] <= 0.0);
        // A restart does not see the same crossing again; the rising one comes next.
        let rising = |_t: f64, s: &SVector<f64, 2>| s[0];
        let ev2 = [
            Event {
                g: &falling,
                direction: Direction::Falling,
            },
            Event {
                g: &rising,
                direction: Direction::Rising,
            },
        ];
        let out2 = integrate(
            &Oscillator,
            out.t,
            out.y,
            10.0,
            Some(out.h_last),
            &set,
            &ev2,
            &mut stats,
            |_| {},
        )
        .unwrap();
        assert_eq!(out2.stop, Stop::Event(1));
        assert!(
            (out2.t - 1.5 * std::f64::consts::PI).abs() < 1e-8,
            "t = {}",
            out2.t
        );
    }

    #[test]
    fn rejects_nonfinite_and_reports_time() {
        // y' = 1/(1 − t) blows up at t = 1: the integrator must fail, not return a number.
        struct Blow;
        impl System<1> for Blow {
            fn derivs(&self, t: f64, _y: &Vector1<f64>) -> Vector1<f64> {
                Vector1::new(1.0 / (1.0 - t))
            }
        }
        let mut stats = Stats::default();
        let r = integrate(
            &Blow,
            0.0,
            Vector1::new(0.0),
            2.0,
            None,
            &settings(1e-9, 1e-9),
            &[],
            &mut stats,
            |_| {},
        );
        match r {
            Err(IntegrationError::StepSizeUnderflow { t, .. })
            | Err(IntegrationError::NonFinite { t }) => assert!((t - 1.0).abs() < 1e-3),
            other => panic!("expected a failure near t = 1, got {other:?}"),
        }
    }

    #[test]
    fn analytic_earliest_of_two_events_in_one_step_wins() {
        // Oracle: x = cos t crosses 0.5 at t = π/3 and 0 at t = π/2; with a step large enough
        // to hold both (h_max = 10, loose tolerance), the earlier one must be reported.
        let half = |_t: f64, s: &SVector<f64, 2>| s[0] - 0.5;
        let zero = |_t: f64, s: &SVector<f64, 2>| s[0];
        let ev = [
            Event {
                g: &zero,
                direction: Direction::Either,
            },
            Event {
                g: &half,
                direction: Direction::Either,
            },
        ];
        let mut stats = Stats::default();
        let out = integrate(
            &Oscillator,
            0.0,
            SVector::<f64, 2>::new(1.0, 0.0),
            10.0,
            Some(3.0),
            &settings(1e-3, 1e-3),
            &ev,
            &mut stats,
            |_| {},
        )
        .unwrap();
        assert_eq!(out.stop, Stop::Event(1));
        // Loose tolerance: the interpolant's error at rtol 1e-3 bounds the event time.
        assert!(
            (out.t - std::f64::consts::FRAC_PI_3).abs() < 1e-2,
            "t = {}",
            out.t
        );
    }

    #[test]
    fn analytic_event_zero_at_start_is_not_a_crossing() {
        // Oracle: x = sin t starts exactly at 0 and rises; a "rising" event on x must not fire
        // at t = 0 (no sign has been established yet) — the next rising crossing is at 2π.
        let x = |_t: f64, s: &SVector<f64, 2>| s[0];
        let ev = [Event {
            g: &x,
            direction: Direction::Rising,
        }];
        let mut stats = Stats::default();
        let out = integrate(
            &Oscillator,
            0.0,
            SVector::<f64, 2>::new(0.0, 1.0),
            10.0,
            None,
            &settings(1e-10, 1e-12),
            &ev,
            &mut stats,
            |_| {},
        )
        .unwrap();
        assert_eq!(out.stop, Stop::Event(0));
        assert!(
            (out.t - 2.0 * std::f64::consts::PI).abs() < 1e-8,
            "t = {}",
            out.t
        );
    }

    #[test]
    fn dense_at_events_only_changes_nothing_but_the_interpolant() {
        // Oracle: Dense::Always (the reference path, checked against cos t above). Building
        // the interpolant only for the step an event ends must give the same bits: the same
        // event time and state, the same step count, the same steps' ends.
        let falling = |_t: f64, s: &SVector<f64, 2>| s[0] - 0.3;
        let ev = [Event {
            g: &falling,
            direction: Direction::Falling,
        }];
        let set = settings(1e-10, 1e-12);
        let y0 = SVector::<f64, 2>::new(1.0, 0.0);
        let run = |dense: Dense| {
            let mut stats = Stats::default();
            let mut ends = Vec::new();
            let out = integrate_with(
                &Oscillator,
                0.0,
                y0,
                10.0,
                None,
                &set,
                &ev[..],
                &mut stats,
                dense,
                |st: &Step<2>| ends.push((st.t1.to_bits(), st.y1.map(f64::to_bits))),
            )
            .unwrap();
            (out, stats, ends)
        };
        let (a, sa, ea) = run(Dense::Always);
        let (b, sb, eb) = run(Dense::AtEvents);
        assert_eq!(a.stop, Stop::Event(0));
        assert_eq!(a.t.to_bits(), b.t.to_bits());
        assert_eq!(a.y.map(f64::to_bits), b.y.map(f64::to_bits));
        assert_eq!((sa, ea), (sb, eb));
        // The event is at arccos 0.3 (the interpolant's accuracy at this rtol: 1e-8).
        assert!((b.t - 0.3f64.acos()).abs() < 1e-8, "t = {}", b.t);
    }

    /// Two events on x = cos t sharing one evaluation of x in `eval_all`, as a type of its own.
    struct CosEvents;
    impl Events<2> for CosEvents {
        fn count(&self) -> usize {
            2
        }
        fn direction(&self, i: usize) -> Direction {
            [Direction::Falling, Direction::Either][i]
        }
        fn eval(&self, i: usize, _t: f64, y: &SVector<f64, 2>) -> f64 {
            [y[0] - 0.3, y[0] + 0.5][i]
        }
        fn eval_all(&self, _t: f64, y: &SVector<f64, 2>, g: &mut [f64; MAX_EVENTS]) {
            let x = y[0];
            g[0] = x - 0.3;
            g[1] = x + 0.5;
        }
    }

    #[test]
    fn static_events_match_closure_events_bit_for_bit() {
        // Oracle: x = cos t falls through 0.3 at arccos 0.3 and through −0.5 at 2π/3; the
        // slice-of-closures path (checked against cos t above) must give the same bits as a
        // static implementation of the same functions, first and second crossing alike.
        let a = |_t: f64, s: &SVector<f64, 2>| s[0] - 0.3;
        let b = |_t: f64, s: &SVector<f64, 2>| s[0] + 0.5;
        let closures = [
            Event {
                g: &a,
                direction: Direction::Falling,
            },
            Event {
                g: &b,
                direction: Direction::Either,
            },
        ];
        // Two arcs: to the first crossing, then on from it to the second.
        fn fly<E: Events<2> + ?Sized>(events: &E) -> [Outcome<2>; 2] {
            let set = settings(1e-10, 1e-12);
            let mut stats = Stats::default();
            let mut arc = |t0, y0, h| {
                integrate_with(
                    &Oscillator,
                    t0,
                    y0,
                    10.0,
                    Some(h),
                    &set,
                    events,
                    &mut stats,
                    Dense::AtEvents,
                    |_| {},
                )
                .unwrap()
            };
            let first = arc(0.0, SVector::<f64, 2>::new(1.0, 0.0), 0.1);
            let second = arc(first.t, first.y, first.h_last);
            [first, second]
        }
        let by_closures = fly(&closures[..]);
        let by_type = fly(&CosEvents);
        for (x, y) in by_closures.iter().zip(&by_type) {
            assert_eq!(x.stop, y.stop);
            assert_eq!(x.t.to_bits(), y.t.to_bits());
            assert_eq!(x.y.map(f64::to_bits), y.y.map(f64::to_bits));
        }
        let [first, second] = by_type;
        assert_eq!((first.stop, second.stop), (Stop::Event(0), Stop::Event(1)));
        // The interpolant's accuracy at this rtol: 1e-8 on the event time.
        assert!((first.t - 0.3f64.acos()).abs() < 1e-8, "t = {}", first.t);
        assert!(
            (second.t - 2.0 * std::f64::consts::FRAC_PI_3).abs() < 1e-8,
            "t = {}",
            second.t
        );
    }

    #[test]
    fn controller_shortcuts_give_the_clamped_factor_exactly() {
        // Oracle: the controller's formula itself, clamped as the loop clamps it. Below
        // ERR_FAC_MAX the factor is FAC_MAX and from ERR_FAC_MIN up FAC_MIN, so skipping `powf`
        // there changes no bit; swept over the whole ranges the shortcuts cover (to the
        // smallest subnormal and the largest finite error).
        let mut err = ERR_FAC_MAX;
        while err > 0.0 {
            let fac = (SAFETY * err.powf(-0.2)).clamp(FAC_MIN, FAC_MAX);
            assert_eq!(fac.to_bits(), FAC_MAX.to_bits(), "err = {err:e}");
            err = if err > 1e-300 { err * 0.93 } else { err * 0.5 };
        }
        let mut err = ERR_FAC_MIN;
        while err.is_finite() {
            let fac = (SAFETY * err.powf(-0.2)).max(FAC_MIN);
            assert_eq!(fac.to_bits(), FAC_MIN.to_bits(), "err = {err:e}");
            err *= 1.07;
        }
        // And the thresholds are not vacuous: just outside them the formula is unclamped.
        assert!(SAFETY * (2.0 * ERR_FAC_MAX).powf(-0.2) < FAC_MAX);
        assert!(SAFETY * (0.5 * ERR_FAC_MIN).powf(-0.2) > FAC_MIN);
    }

    #[test]
    fn too_many_steps_is_an_error() {
        // Oracle: the contract of Settings::max_steps.
        let mut stats = Stats::default();
        let set = Settings {
            max_steps: 5,
            ..settings(1e-12, 1e-14)
        };
        let r = integrate(
            &Kepler,
            0.0,
            SVector::<f64, 4>::new(1.0, 0.0, 0.0, 1.0),
            100.0,
            None,
            &set,
            &[],
            &mut stats,
            |_| {},
        );
        assert!(
            matches!(r, Err(IntegrationError::TooManySteps { max_steps: 5, .. })),
            "{r:?}"
        );
    }
}
