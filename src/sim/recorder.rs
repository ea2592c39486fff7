//! What a flight keeps while it flies: the events, the trajectory samples, the extrema (highest
//! altitude; maximum dynamic pressure, Mach number and angle of attack over the powered ascent)
//! and the apsides after last burnout.

use super::dynamics::{Models, Phase};
use super::events::EventKind;
use super::flight::{Apsis, FlightEvent, Sample, Snapshot};
use crate::numerics::integrate::Step;
use nalgebra::SVector;

/// A running maximum: (value, time in s).
pub(super) type Extremum = (f64, f64);

/// The recorder of one flight. Its lists live in storage the caller owns ([`RecorderLists`]),
/// so a flight flown into reused buffers ([`super::FlightBuffers`]) allocates nothing once they
/// have grown to its size.
pub(super) struct Recorder<'b> {
    /// Events in time order. Their names are left empty here and written when a
    /// [`super::Flight`] is built ([`super::FlightBuffers`]): the lean Monte Carlo path never
    /// reads them.
    pub events: &'b mut Vec<FlightEvent>,
    /// Trajectory rows.
    pub samples: &'b mut Vec<Sample>,
    /// Sampling interval, s (`None`: no samples).
    pub sample_dt_s: Option<f64>,
    /// Time of the next sample, s.
    pub next_sample_s: f64,
    /// Highest altitude, m.
    pub max_alt: Extremum,
    /// Maximum dynamic pressure, Pa.
    pub q: Extremum,
    /// Maximum Mach number.
    pub mach: Extremum,
    /// Maximum angle of attack, rad.
    pub aoa: Extremum,
    /// Maximum product of dynamic pressure and angle of attack, Pa·rad.
    pub q_alpha: Extremum,
    /// Apsides after last burnout.
    pub apsides: &'b mut Vec<Apsis>,
    /// Altitude at the end of the last accepted step (for error messages), m.
    pub last_alt_m: f64,
}

/// The storage a [`Recorder`] writes into: events, trajectory rows, apsides.
pub(super) struct RecorderLists<'b> {
    pub events: &'b mut Vec<FlightEvent>,
    pub samples: &'b mut Vec<Sample>,
    pub apsides: &'b mut Vec<Apsis>,
}

impl<'b> Recorder<'b> {
    /// A recorder over `lists` (emptied), with room for `rows` samples and `events` events
    /// (reserved up front so the observer does not grow the vectors while integrating; a
    /// reused list that is already large enough is not touched).
    pub fn new(
        lists: RecorderLists<'b>,
        sample_dt_s: Option<f64>,
        rows: usize,
        events: usize,
        alt0_m: f64,
    ) -> Self {
        let RecorderLists {
            events: ev,
            samples,
            apsides,
        } = lists;
        ev.clear();
        if ev.capacity() < events {
            // Empty: a fresh vector is the cheaper way to the room.
            *ev = Vec::with_capacity(events);
        }
        samples.clear();
        if sample_dt_s.is_some() {
            samples.reserve(rows);
        }
        apsides.clear();
        Recorder {
            events: ev,
            samples,
            sample_dt_s,
            next_sample_s: 0.0,
            max_alt: (alt0_m, 0.0),
            q: (0.0, 0.0),
            mach: (0.0, 0.0),
            aoa: (0.0, 0.0),
            q_alpha: (0.0, 0.0),
            apsides,
            last_alt_m: alt0_m,
        }
    }

    /// Records an event (and its trajectory row when sampling).
    pub fn event(&mut self, models: &Models, ph: &Phase<'_>, kind: EventKind, s: Snapshot) {
        if self.sample_dt_s.is_some() {
            self.samples
                .push(sample(models, ph, &s, Some(kind.to_string())));
        }
        self.events.push(FlightEvent {
            // Named when a `Flight` is built (`FlightBuffers::into_flight`).
            name: String::new(),
            kind,
            state: s,
        });
    }

    /// Samples due within an accepted step.
    #[inline]
    pub fn samples_in<const N: usize>(
        &mut self,
        models: &Models,
        ph: &Phase<'_>,
        st: &Step<N>,
        snap: &impl Fn(f64, &SVector<f64, N>) -> Snapshot,
    ) {
        if let Some(dt) = self.sample_dt_s {
            while self.next_sample_s <= st.t1 {
                if self.next_sample_s >= st.t0 {
                    let s = snap(self.next_sample_s, &st.at(self.next_sample_s));
                    self.samples.push(sample(models, ph, &s, None));
                }
                self.next_sample_s += dt;
            }
        }
    }

    /// Sees angle of attack `a` (rad) at dynamic pressure `q` (Pa) at time `t`.
    #[inline]
    pub fn angle_of_attack(&mut self, a: f64, q: f64, t: f64) {
        if a > self.aoa.0 {
            self.aoa = (a, t);
        }
        if q * a > self.q_alpha.0 {
            self.q_alpha = (q * a, t);
        }
    }

    /// Raises the highest altitude to `s`'s if above.
    pub fn altitude(&mut self, s: &Snapshot) {
        if s.altitude_m() > self.max_alt.0 {
            self.max_alt = (s.altitude_m(), s.t);
        }
    }
}

/// A trajectory row for state `s` in phase `ph`.
pub(super) fn sample(
    models: &Models,
    ph: &Phase<'_>,
    s: &Snapshot,
    event: Option<String>,
) -> Sample {
    let va = models.air_velocity(&s.r, &s.v_relative).norm();
    let l = models.loads(ph, s.t, s.altitude_m(), va);
    Sample {
        state: *s,
        thrust_n: l.thrust_n,
        drag_n: l.drag_n,
        mach: l.flow.mach,
        knudsen: l.flow.knudsen,
        dynamic_pressure_pa: l.flow.dynamic_pressure_pa,
        angle_of_attack_rad: angle_of_attack(models, ph, s),
        event,
    }
}

/// Angle between the thrust axis and the air-relative velocity, rad: 0 in a gravity turn (and on
/// the launcher in still air), NaN where the air-relative velocity is zero.
pub(super) fn angle_of_attack(models: &Models, ph: &Phase<'_>, s: &Snapshot) -> f64 {
    let v_air = models.air_velocity(&s.r, &s.v_relative);
    let va = v_air.norm();
    if va.is_nan() || va <= 0.0 {
        return f64::NAN;
    }
    if !ph.held && ph.steer.is_along_air() || ph.held && models.wind.is_calm() {
        return 0.0;
    }
    let ua = v_air / va;
    let ut = if ph.held {
        ph.launch.direction(&s.r)
    } else {
        ph.steer.direction(s.t, &s.r, &ua)
    };
    ua.dot(&ut).clamp(-1.0, 1.0).acos()
}

/// Dynamic pressure at snapshot `s`, Pa.
pub(super) fn dynamic_pressure(models: &Models, s: &Snapshot) -> f64 {
    let a = models.atmosphere.at(s.altitude_m());
    let v = models.air_velocity(&s.r, &s.v_relative).norm();
    0.5 * a.density_kg_m3 * v * v
}

/// Dynamic pressure (Pa) and Mach number at `t` on a step's dense output.
pub(super) fn q_mach<const N: usize>(
    models: &Models,
    snap: &impl Fn(f64, &SVector<f64, N>) -> Snapshot,
    st: &Step<N>,
    t: f64,
) -> (f64, f64) {
    let s = snap(t, &st.at(t));
    let a = models.atmosphere.at(s.altitude_m());
    let v = models.air_velocity(&s.r, &s.v_relative).norm();
    (0.5 * a.density_kg_m3 * v * v, v / a.speed_of_sound_m_s)
}

/// The step holding the largest sample of a quantity in one arc, and the step after it: the
/// true maximum lies in one of the two, where golden-section search on the dense output finds it.
pub(super) struct Peak<const N: usize> {
    best: Extremum,
    step: Option<Step<N>>,
    next: Option<Step<N>>,
    want_next: bool,
}

impl<const N: usize> Peak<N> {
    /// A peak search that only reports values above `floor`.
    pub fn new(floor: f64) -> Self {
        Peak {
            best: (floor, 0.0),
            step: None,
            next: None,
            want_next: false,
        }
    }

    /// Sees a step with samples (time, value) of the quantity in it.
    pub fn observe(&mut self, st: &Step<N>, samples: [(f64, f64); 2]) {
        let mut updated = false;
        for (t, v) in samples {
            if v > self.best.0 {
                self.best = (v, t);
                updated = true;
            }
        }
        if updated {
            self.step = Some(*st);
            self.next = None;
            self.want_next = true;
        } else if self.want_next {
            self.next = Some(*st);
            self.want_next = false;
        }
    }

    /// The maximum, refined on the two candidate steps' dense output.
    pub fn refine(&self, f: impl Fn(&Step<N>, f64) -> f64) -> Extremum {
        let mut best = self.best;
        for st in [self.step, self.next].into_iter().flatten() {
            let g = golden_max(&|t| f(&st, t), st.t0, st.t1);
            if g.0 > best.0 {
                best = g;
            }
        }
        best
    }
}

/// Golden-section maximisation of `f` on [a, b] (f unimodal near its maximum there).
fn golden_max(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let (mut a, mut b) = (a, b);
    let mut c = b - INV_PHI * (b - a);
    let mut d = a + INV_PHI * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..60 {
        if (b - a).abs() < 1e-9 * (1.0 + a.abs()) {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - INV_PHI * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + INV_PHI * (b - a);
            fd = f(d);
        }
    }
    let t = 0.5 * (a + b);
    (f(t), t)
}
