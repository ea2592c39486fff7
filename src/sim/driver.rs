//! The flight driver: a small state machine over integration arcs.
//!
//! A [`Run`] owns the integration state, the discrete configuration (which engine burns, which
//! stage is the lowest, which side of the transonic band, what the steering commands) and a
//! [`Recorder`]. Its loop is: apply the timeline marks due now ([`Run::apply_marks`]), stop if
//! the stop rule says so, fly one arc to the next mark ([`Run::fly_arc`]), and react to what
//! ended it ([`Run::on_stop`]): an event (impact, apogee, perigee, a band edge, rail exit) or the
//! arc's end (which may be the end of the hold). Arcs never straddle a discontinuity.

use super::dynamics::{Models, Phase};
use super::events::{Edge, EventKind, Mark, SteeringChange, Watch};
use super::flight::{
    Apsis, ApsisKind, Budget, EndReason, FlightBuffers, FlightCore, GroundPoint, Snapshot,
    SpentLists,
};
use super::recorder::{angle_of_attack, dynamic_pressure, q_mach, Peak, Recorder, RecorderLists};
use super::state::{Form, FreeY, HoldY, LaunchAngles, NF, NH};
use super::{
    FlyOptions, Simulation, Until, BAND_HYSTERESIS_MACH, BAND_HYSTERESIS_S, MAX_BAND_SWITCHES,
    MAX_COAST_S, MIN_LIFTOFF_SPEED_M_S,
};
use crate::consts::R_EARTH_M;
use crate::error::{Error, FlightError, Result};
use crate::mission::Departure;
use crate::models::geodesy::Figure;
use crate::models::steering::{local_direction, Command, Frame, HeldAttitude, Law, TimeFrom};
use crate::numerics::integrate::{
    integrate_with, Dense, Direction, Events, IntegrationError, Outcome, Settings, Stats, Step,
    Stop, System, MAX_EVENTS,
};
use crate::vehicle::SequenceEvent;
use nalgebra::{SVector, Vector3};
use std::marker::PhantomData;

/// The two integration states: held launch or free flight.
#[derive(Clone, Copy)]
pub(super) enum Y {
    Hold(HoldY),
    Free(FreeY),
}

/// The transonic band's state: the side the vehicle is on and the hysteresis of the last
/// crossing (right after crossing an edge, crossing it back needs an overshoot of
/// [`BAND_HYSTERESIS_MACH`] for [`BAND_HYSTERESIS_S`], so a vehicle whose thrust balances drag at
/// an edge cannot chatter between the two Cd values).
#[derive(Clone, Copy)]
pub(super) struct Band {
    /// The Cd jumps' Mach numbers (low, high), if the drag model has them.
    pub edges: Option<(f64, f64)>,
    /// Inside the band.
    pub inside: bool,
    last: Option<(Edge, bool, f64)>,
    switches: usize,
}

impl Band {
    /// The band of `models`' drag, at Mach number `mach0`.
    pub fn new(models: &Models, mach0: f64) -> Band {
        let edges = models.drag.mach_jumps();
        Band {
            edges,
            inside: edges.is_some() && models.drag.in_band(mach0),
            last: None,
            switches: 0,
        }
    }

    /// The effective Mach number of `edge` at time `t` (with hysteresis).
    #[inline]
    pub fn edge_at(&self, edge: Edge, t: f64) -> f64 {
        let (lo, hi) = self.edges.unwrap_or((f64::NAN, f64::NAN));
        let base = match edge {
            Edge::Low => lo,
            Edge::High => hi,
        };
        match self.last {
            Some((e, rising, tc)) if e == edge && t < tc + BAND_HYSTERESIS_S => {
                base + if rising {
                    -BAND_HYSTERESIS_MACH
                } else {
                    BAND_HYSTERESIS_MACH
                }
            }
            _ => base,
        }
    }

    /// Crosses `edge` at `t`: switches side and returns the edge's event, or `None` after
    /// [`MAX_BAND_SWITCHES`] crossings (a degenerate flight).
    pub fn cross(&mut self, edge: Edge, t: f64) -> Option<EventKind> {
        // Rising through the low edge enters the band; rising through the high edge leaves it.
        let rising = (edge == Edge::Low) != self.inside;
        self.last = Some((edge, rising, t));
        self.switches += 1;
        if self.switches > MAX_BAND_SWITCHES {
            return None;
        }
        self.inside = !self.inside;
        let (lo, hi) = self.edges.unwrap_or((f64::NAN, f64::NAN));
        Some(EventKind::MachEdge {
            edge,
            mach: if edge == Edge::Low { lo } else { hi },
        })
    }
}

/// Reads one scalar of a state (its radius, its distance along the launcher), m.
pub(super) type Reader<const N: usize> = fn(&SVector<f64, N>) -> f64;

/// What an integration arc watches, besides the band edges (always on).
pub(super) struct ArcSpec<'a, const N: usize, Sn> {
    /// Models.
    pub models: &'a Models,
    /// Integrator settings.
    pub settings: &'a Settings,
    /// The transonic band.
    pub band: &'a Band,
    /// State → snapshot.
    pub snap: &'a Sn,
    /// State → radius, m.
    pub radius: Reader<N>,
    /// Impact (altitude falling through zero).
    pub impact: bool,
    /// Apogee (radial speed falling through zero).
    pub apogee: bool,
    /// Perigee (radial speed rising through zero).
    pub perigee: bool,
    /// Rail exit: distance along the launcher and the rail length, m.
    pub rail: Option<(Reader<N>, f64)>,
    /// Whether the observer interpolates inside steps (samples, peak tracking) or reads
    /// their ends only.
    pub dense: Dense,
}

/// Integrates one arc from `(t0, y0)` to `t_end` or the first watched crossing; returns which.
#[allow(clippy::too_many_arguments)]
pub(super) fn run_arc<const N: usize, S, Sn, Ob>(
    spec: &ArcSpec<'_, N, Sn>,
    sys: &S,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    h_guess: Option<f64>,
    stats: &mut Stats,
    observer: Ob,
) -> std::result::Result<(Option<Watch>, Outcome<N>), IntegrationError>
where
    S: System<N>,
    Sn: Fn(f64, &SVector<f64, N>) -> Snapshot,
    Ob: FnMut(&Step<N>),
{
    /// The arc's watched functions, one slot per [`Watch`] in `SLOTS` order (the order
    /// simultaneous crossings are reported in); a slot not watched reads a constant.
    struct ArcEvents<'e, const M: usize, Sn> {
        models: &'e Models,
        band: &'e Band,
        snap: &'e Sn,
        radius: Reader<M>,
        on: [bool; 6],
        rail: (Reader<M>, f64),
        /// Some watched slot reads the snapshot.
        need_snap: bool,
        /// Some watched slot reads the snapshot's altitude (Mach, impact over the ellipsoid).
        need_alt: bool,
    }
    const SLOTS: [(Watch, Direction); 6] = [
        (Watch::Impact, Direction::Falling),
        (Watch::Apogee, Direction::Falling),
        (Watch::MachLow, Direction::Either),
        (Watch::MachHigh, Direction::Either),
        (Watch::RailExit, Direction::Rising),
        (Watch::Perigee, Direction::Rising),
    ];
    const IMPACT: usize = 0;
    const APOGEE: usize = 1;
    const MACH_LOW: usize = 2;
    const MACH_HIGH: usize = 3;
    const RAIL: usize = 4;
    const PERIGEE: usize = 5;
    /// The value of a slot not watched: constant, so it never crosses.
    const OFF: f64 = 1.0;
    impl<const M: usize, Sn: Fn(f64, &SVector<f64, M>) -> Snapshot> ArcEvents<'_, M, Sn> {
        /// Altitude: over the sphere the radius alone gives it (cheap); over the ellipsoid the
        /// geodetic height of the snapshot (`alt`).
        #[inline(always)]
        fn impact(&self, y: &SVector<f64, M>, alt: impl FnOnce() -> f64) -> f64 {
            match self.models.figure {
                Figure::Sphere => (self.radius)(y) - R_EARTH_M,
                Figure::Wgs84 => alt(),
            }
        }
        /// Radial inertial speed × radius.
        #[inline(always)]
        fn radial(s: &Snapshot) -> f64 {
            s.r.dot(&s.v_inertial)
        }
        /// The Mach number at snapshot `s` of altitude `alt_m`: only the speed of sound is
        /// evaluated, not the whole atmosphere.
        #[inline(always)]
        fn mach(&self, s: &Snapshot, alt_m: f64) -> f64 {
            self.models.air_velocity(&s.r, &s.v_relative).norm()
                / self.models.atmosphere.speed_of_sound_m_s(alt_m)
        }
        #[inline(always)]
        fn rail(&self, y: &SVector<f64, M>) -> f64 {
            (self.rail.0)(y) - self.rail.1
        }
    }
    impl<const M: usize, Sn: Fn(f64, &SVector<f64, M>) -> Snapshot> Events<M> for ArcEvents<'_, M, Sn> {
        #[inline(always)]
        fn count(&self) -> usize {
            SLOTS.len()
        }
        #[inline(always)]
        fn direction(&self, i: usize) -> Direction {
            SLOTS[i].1
        }
        #[inline]
        fn eval(&self, i: usize, t: f64, y: &SVector<f64, M>) -> f64 {
            if !self.on[i] {
                return OFF;
            }
            match i {
                IMPACT => self.impact(y, || (self.snap)(t, y).altitude_m()),
                APOGEE | PERIGEE => Self::radial(&(self.snap)(t, y)),
                MACH_LOW | MACH_HIGH => {
                    let s = (self.snap)(t, y);
                    let edge = if i == MACH_LOW { Edge::Low } else { Edge::High };
                    self.mach(&s, s.altitude_m()) - self.band.edge_at(edge, t)
                }
                _ => self.rail(y),
            }
        }
        /// One snapshot, one altitude and one Mach number for all slots (pure functions of
        /// `(t, y)`: the same bits as [`Events::eval`] slot by slot).
        #[inline(always)]
        fn eval_all(&self, t: f64, y: &SVector<f64, M>, g: &mut [f64; MAX_EVENTS]) {
            let on = &self.on;
            *g = [OFF; MAX_EVENTS];
            if on[RAIL] {
                g[RAIL] = self.rail(y);
            }
            if !self.need_snap {
                if on[IMPACT] {
                    g[IMPACT] = self.impact(y, || unreachable!("impact over the sphere"));
                }
                return;
            }
            let s = (self.snap)(t, y);
            let alt_m = if self.need_alt {
                s.altitude_m()
            } else {
                f64::NAN
            };
            if on[IMPACT] {
                g[IMPACT] = self.impact(y, || alt_m);
            }
            if on[APOGEE] || on[PERIGEE] {
                let radial = Self::radial(&s);
                if on[APOGEE] {
                    g[APOGEE] = radial;
                }
                if on[PERIGEE] {
                    g[PERIGEE] = radial;
                }
            }
            if on[MACH_LOW] {
                // Both edges together (the band has both or neither).
                let mach = self.mach(&s, alt_m);
                g[MACH_LOW] = mach - self.band.edge_at(Edge::Low, t);
                g[MACH_HIGH] = mach - self.band.edge_at(Edge::High, t);
            }
        }
    }

    let band = spec.band.edges.is_some();
    let wgs84 = spec.models.figure == Figure::Wgs84;
    let on = [
        spec.impact,
        spec.apogee,
        band,
        band,
        spec.rail.is_some(),
        spec.perigee,
    ];
    let events = ArcEvents {
        models: spec.models,
        band: spec.band,
        snap: spec.snap,
        radius: spec.radius,
        on,
        rail: spec.rail.unwrap_or((|_| 0.0, f64::INFINITY)),
        need_snap: spec.apogee || spec.perigee || band || (spec.impact && wgs84),
        need_alt: band || (spec.impact && wgs84),
    };
    let out = integrate_with(
        sys,
        t0,
        y0,
        t_end,
        h_guess,
        spec.settings,
        &events,
        stats,
        spec.dense,
        observer,
    )?;
    let watch = match out.stop {
        Stop::Event(i) => Some(SLOTS[i].0),
        Stop::End => None,
    };
    Ok((watch, out))
}

/// When to stop.
struct StopRule {
    time_s: f64,
    at_apogee: bool,
}

/// Steering state: attitudes captured at events, kicks in progress.
struct Steering<'b> {
    /// Stage k's held attitude, once its event has happened.
    held: &'b mut Vec<Option<Vector3<f64>>>,
    /// Stage k's kick start pitch, while its kick runs, rad.
    kick_pitch0: &'b mut Vec<Option<f64>>,
}

/// A flight in progress. Its per-stage lists and the recorder's live in the
/// [`FlightBuffers`] it is flown into (`'b`), so a reused set allocates nothing.
pub(super) struct Run<'s, 'b, F: Form> {
    sim: &'s Simulation,
    opts: &'s FlyOptions,
    w: f64,
    launch: LaunchAngles,
    t: f64,
    y: Y,
    hold_end: Option<f64>,
    rail: Option<f64>,
    h_guess: Option<f64>,
    stats: Stats,
    mark_i: usize,
    burning: Option<usize>,
    lowest: Option<usize>,
    /// Ignition time (s) and mass (kg) of each stage.
    ignition: &'b mut Vec<(f64, f64)>,
    ideal_m_s: f64,
    /// |v_I| at lift-off, m/s.
    v0_inertial_m_s: f64,
    band: Band,
    steering: Steering<'b>,
    rec: Recorder<'b>,
    burnout: Option<Snapshot>,
    stop: StopRule,
    /// Stage number (0-based), state and dry mass of every separation, for the spent stages.
    separations: &'b mut Vec<(usize, Snapshot, f64)>,
    /// The spent stages flown after the flight, and their recorder's scratch lists.
    spent: &'b mut SpentLists,
    _form: PhantomData<F>,
}

impl<'s, 'b, F: Form> Run<'s, 'b, F> {
    /// The vehicle on the pad (or at its initial speed), its lists in `buf` (emptied first).
    pub fn start(
        sim: &'s Simulation,
        opts: &'s FlyOptions,
        buf: &'b mut FlightBuffers,
    ) -> Result<Self> {
        let m = &sim.mission;
        let n = m.vehicle.stages.len();
        let launch = sim.launch_angles();
        let w = sim.models.omega_rad_s;
        let r0 = sim.site_position();
        let m0 = m.vehicle.liftoff_mass_kg();
        let (y, hold_end, rail) =
            match m.departure {
                Departure::Hold { time_s } if time_s > 0.0 => {
                    (Y::Hold(F::initial_hold(&r0, m0)), Some(time_s), None)
                }
                Departure::Hold { .. } => {
                    // A zero hold starts free from rest: not possible with thrust along v_rel.
                    return Err(Error::input(
                    m.source.as_deref().unwrap_or(std::path::Path::new("<mission>")),
                    "launch.hold_time_s = 0 leaves the thrust direction undefined at rest: use \
                     hold_time_s > 0, departure = \"rail\", or departure = \"speed\"",
                ));
                }
                Departure::Rail { length_m } => {
                    (Y::Hold(F::initial_hold(&r0, m0)), None, Some(length_m))
                }
                Departure::Speed { speed_m_s } => {
                    let v = launch.direction(&r0) * speed_m_s;
                    (Y::Free(F::initial_free(w, &r0, &v, m0)), None, None)
                }
            };
        let s0 = snap::<F>(w, sim.models.figure, &launch, 0.0, &y);
        let a0 = sim.models.atmosphere.at(s0.altitude_m());
        let mach0 = sim.models.air_velocity(&s0.r, &s0.v_relative).norm() / a0.speed_of_sound_m_s;
        // Reserve the recorded trajectory up front (span: the requested time, or the sequence
        // plus a coast estimate).
        let rows = opts.sample_dt_s.map_or(0, |dt| {
            let seq_end = sim.marks.last().map_or(0.0, |e| e.0);
            let span = match opts.until {
                Until::Time(ts) => ts,
                Until::Burnout => seq_end,
                _ => seq_end + 6000.0,
            };
            ((span / dt) as usize).min(10_000_000) + 64
        });
        let FlightBuffers {
            ignition,
            held,
            kick_pitch0,
            separations,
            events,
            samples,
            apsides,
            spent,
        } = buf;
        ignition.clear();
        ignition.resize(n, (0.0, 0.0));
        held.clear();
        held.resize(n, None);
        kick_pitch0.clear();
        kick_pitch0.resize(n, None);
        separations.clear();
        separations.reserve(n);
        spent.stages.clear();
        let lists = RecorderLists {
            events,
            samples,
            apsides,
        };
        Ok(Run {
            sim,
            opts,
            w,
            launch,
            t: 0.0,
            y,
            hold_end,
            rail,
            h_guess: None,
            stats: Stats::default(),
            mark_i: 0,
            burning: None,
            lowest: Some(0),
            ignition,
            ideal_m_s: 0.0,
            v0_inertial_m_s: s0.v_inertial.norm(),
            band: Band::new(&sim.models, mach0),
            steering: Steering { held, kick_pitch0 },
            rec: Recorder::new(lists, opts.sample_dt_s, rows, 4 * n + 8, s0.altitude_m()),
            burnout: None,
            stop: StopRule {
                time_s: match opts.until {
                    Until::Time(ts) => ts,
                    _ => f64::INFINITY,
                },
                at_apogee: false,
            },
            separations,
            spent,
            _form: PhantomData,
        })
    }

    /// Flies to the stop rule's end and returns the flight (its lists stay in the buffers).
    pub fn fly(mut self) -> Result<FlightCore> {
        let end_reason = loop {
            self.apply_marks()?;
            if self.t >= self.stop.time_s {
                break match self.opts.until {
                    Until::Burnout => EndReason::Burnout,
                    Until::Time(_) => {
                        let s = self.snap();
                        self.record(EventKind::TimeLimit, s);
                        EndReason::Time
                    }
                    _ => EndReason::CoastLimit,
                };
            }
            if self.starts_below_ground() {
                // A free arc that starts at or below the ground, going down, would never see
                // its impact cross zero (a launch along the horizon leaves the launcher there).
                let s = self.snap();
                self.record(EventKind::Impact, s);
                break EndReason::Impact;
            }
            let watch = self.fly_arc()?;
            if let Some(end) = self.on_stop(watch)? {
                break end;
            }
        };
        self.finish(end_reason)
    }

    /// Free flight at or below altitude 0 and descending.
    fn starts_below_ground(&self) -> bool {
        if !matches!(self.y, Y::Free(_)) {
            return false;
        }
        let s = self.snap();
        s.altitude_m() <= 0.0 && s.r.dot(&s.v_relative) < 0.0
    }

    fn snap(&self) -> Snapshot {
        snap::<F>(
            self.w,
            self.sim.models.figure,
            &self.launch,
            self.t,
            &self.y,
        )
    }

    /// The discrete configuration now, as the equations of motion see it.
    fn phase(&self) -> Phase<'s> {
        let veh = &self.sim.mission.vehicle;
        let (area_m2, length_m) = veh.aero_shape(self.lowest);
        let steer = self.command();
        Phase {
            burning: self
                .burning
                .map(|k| (&veh.stages[k].engine, self.ignition[k].0)),
            exit_area_m2: self
                .burning
                .map_or(0.0, |k| veh.stages[k].nozzle_exit_area_m2),
            area_m2,
            length_m,
            transonic: self.band.inside,
            cd_fixed: if self.lowest.is_none() {
                veh.payload.drag_coefficient
            } else {
                None
            },
            launch: self.launch,
            held: matches!(self.y, Y::Hold(_)),
            plain: steer.is_along_air() && self.sim.models.wind.is_calm(),
            steer,
        }
    }

    /// The thrust-direction command of the lowest stage's programme now.
    fn command(&self) -> Command<'s> {
        let Some(k) = self.lowest else {
            return Command::AlongAir;
        };
        let sim = self.sim;
        let p = &sim.mission.vehicle.stages[k].steering;
        match &p.law {
            Law::GravityTurn => Command::AlongAir,
            Law::Table {
                time_from,
                time_s,
                pitch_rad,
                azimuth_rad,
            } => Command::Table {
                time_s,
                pitch_rad,
                azimuth_rad,
                t0_s: p.time_shift_s
                    + match time_from {
                        TimeFrom::Liftoff => 0.0,
                        TimeFrom::Ignition => sim.ignition_times_s[k],
                    },
                pitch_bias_rad: p.pitch_bias_rad,
                azimuth_bias_rad: p.azimuth_bias_rad,
                frame: Frame::of(sim.models.figure),
            },
            Law::InertialHold { .. } => match self.steering.held[k] {
                Some(u) => Command::Inertial(u),
                None => Command::AlongAir,
            },
            Law::PitchKick {
                start_s,
                duration_s,
                angle_rad,
                azimuth_rad,
            } => match self.steering.kick_pitch0[k] {
                Some(pitch0_rad) => Command::Kick {
                    t0_s: sim.ignition_times_s[k] + start_s + p.time_shift_s,
                    duration_s: *duration_s,
                    pitch0_rad,
                    angle_rad: angle_rad + p.pitch_bias_rad,
                    azimuth_rad: azimuth_rad.unwrap_or(match sim.models.figure {
                        // The launch azimuth in the kick's frame: the geocentric one the
                        // launcher holds on the sphere, the mission's geodetic one on WGS-84.
                        Figure::Sphere => self.launch.azimuth_rad,
                        Figure::Wgs84 => sim.mission.azimuth_rad,
                    }) + p.azimuth_bias_rad,
                    frame: Frame::of(sim.models.figure),
                },
                None => Command::AlongAir,
            },
        }
    }

    fn record(&mut self, kind: EventKind, s: Snapshot) {
        let ph = self.phase();
        self.rec.event(&self.sim.models, &ph, kind, s);
    }

    /// Applies every timeline mark due now.
    fn apply_marks(&mut self) -> Result<()> {
        let marks = &self.sim.marks;
        while self.mark_i < marks.len() && marks[self.mark_i].0 <= self.t + 1e-12 * (1.0 + self.t) {
            let mark = marks[self.mark_i].1;
            self.mark_i += 1;
            match mark {
                Mark::Sequence(ev) => self.apply_sequence(ev)?,
                Mark::KickStart(k) => {
                    let s = self.snap();
                    let v_air = self.sim.models.air_velocity(&s.r, &s.v_relative);
                    // The velocity's pitch in the kick's frame (see `command`).
                    let pitch0 = match self.sim.models.figure {
                        Figure::Sphere if v_air.norm() > 0.0 => super::state::fpa(&s.r, &v_air),
                        Figure::Sphere => self.launch.elevation_rad,
                        Figure::Wgs84 if v_air.norm() > 0.0 => {
                            let (up, _, _) = Frame::Geodetic.axes(&s.r);
                            (v_air.dot(&up) / v_air.norm()).clamp(-1.0, 1.0).asin()
                        }
                        Figure::Wgs84 => self.sim.mission.elevation_rad,
                    };
                    self.steering.kick_pitch0[k] = Some(pitch0);
                    self.record(EventKind::Steering(k, SteeringChange::KickStart), s);
                }
                Mark::KickEnd(k) => {
                    self.steering.kick_pitch0[k] = None;
                    let s = self.snap();
                    self.record(EventKind::Steering(k, SteeringChange::KickEnd), s);
                }
                Mark::TableRow(_) => {}
            }
        }
        Ok(())
    }

    /// Ignition, burnout or separation.
    fn apply_sequence(&mut self, ev: SequenceEvent) -> Result<()> {
        let veh = &self.sim.mission.vehicle;
        let n = veh.stages.len();
        let mut s = self.snap();
        match ev {
            SequenceEvent::Ignition(k) => {
                self.burning = Some(k);
                self.ignition[k] = (self.t, s.mass_kg);
            }
            SequenceEvent::Burnout(k) => {
                if let Y::Hold(yh) = &self.y {
                    if F::hold_speed(yh) < MIN_LIFTOFF_SPEED_M_S {
                        return Err(self.no_liftoff(F::hold_speed(yh), "at stage 1 burnout"));
                    }
                }
                self.burning = None;
                let ve = veh.stages[k].engine.exhaust_velocity_m_s();
                self.ideal_m_s += ve * (self.ignition[k].1 / s.mass_kg).ln();
                if k + 1 == n {
                    self.burnout = Some(s);
                }
            }
            SequenceEvent::Separation(_) | SequenceEvent::PayloadSeparation => {
                let k = match ev {
                    SequenceEvent::Separation(k) => k,
                    _ => n - 1,
                };
                let dm = veh.jettisoned_kg(ev);
                self.separations.push((k, s, dm));
                match &mut self.y {
                    Y::Hold(h) => {
                        let m = s.mass_kg - dm;
                        F::set_mass_hold(h, m)
                    }
                    Y::Free(f) => {
                        let m = F::mass_free(f) - dm;
                        F::set_mass_free(f, m)
                    }
                }
                s.mass_kg -= dm;
                self.lowest = (k + 1 < n).then_some(k + 1);
            }
        }
        self.record(EventKind::of_sequence(ev), s);
        self.capture_holds(ev, &s);
        if matches!(ev, SequenceEvent::Burnout(k) if k + 1 == n) {
            self.set_stop_rule(&s);
        }
        Ok(())
    }

    /// Takes the attitude of every inertial hold that starts at `ev`.
    fn capture_holds(&mut self, ev: SequenceEvent, s: &Snapshot) {
        let sim = self.sim;
        let holds_from = |st: &crate::vehicle::Stage| matches!(&st.steering.law, Law::InertialHold { from, .. } if *from == ev);
        // Most events start no hold: return before the loop, so that the frame's axes below
        // (pure, hence hoistable out of the loop by the optimiser) are not computed for them.
        if !sim.mission.vehicle.stages.iter().any(holds_from) {
            return;
        }
        for (k, st) in sim.mission.vehicle.stages.iter().enumerate() {
            let p = &st.steering;
            let Law::InertialHold { from, attitude } = &p.law else {
                continue;
            };
            if *from != ev {
                continue;
            }
            // Angles (given, or the captured velocity's when biased) in the figure's frame.
            let (up, east, north) = Frame::of(sim.models.figure).axes(&s.r);
            let u = match attitude {
                HeldAttitude::Angles {
                    pitch_rad,
                    azimuth_rad,
                } => local_direction(
                    &up,
                    &east,
                    &north,
                    pitch_rad + p.pitch_bias_rad,
                    azimuth_rad + p.azimuth_bias_rad,
                ),
                HeldAttitude::AirVelocity => {
                    let v_air = sim.models.air_velocity(&s.r, &s.v_relative);
                    let n = v_air.norm();
                    let u = if n > 0.0 {
                        v_air / n
                    } else {
                        self.launch.direction(&s.r)
                    };
                    if p.pitch_bias_rad == 0.0 && p.azimuth_bias_rad == 0.0 {
                        u
                    } else {
                        let pitch = u.dot(&up).clamp(-1.0, 1.0).asin();
                        let az = u.dot(&east).atan2(u.dot(&north));
                        local_direction(
                            &up,
                            &east,
                            &north,
                            pitch + p.pitch_bias_rad,
                            az + p.azimuth_bias_rad,
                        )
                    }
                }
            };
            self.steering.held[k] = Some(u);
            self.record(EventKind::Steering(k, SteeringChange::HoldAttitude), *s);
        }
    }

    /// At last burnout: where the flight will stop.
    fn set_stop_rule(&mut self, s: &Snapshot) {
        let t = self.t;
        let el = s.elements();
        match self.opts.until {
            Until::Burnout => self.stop.time_s = t,
            Until::Auto => {
                if el.perigee_altitude_m() >= self.sim.mission.orbit_threshold_m {
                    self.stop.at_apogee = true;
                    self.stop.time_s = t + el.period_s.min(MAX_COAST_S);
                } else {
                    self.stop.time_s = t + MAX_COAST_S;
                }
            }
            Until::Apogee => {
                self.stop.at_apogee = true;
                self.stop.time_s = t + MAX_COAST_S;
            }
            Until::Impact => self.stop.time_s = t + MAX_COAST_S,
            Until::Time(_) => {}
        }
    }

    /// The end of the next arc: the next mark, the stop time, the end of the hold.
    fn arc_end(&self) -> f64 {
        let t_mark = self
            .sim
            .marks
            .get(self.mark_i)
            .map_or(f64::INFINITY, |e| e.0);
        let mut t_next = t_mark.min(self.stop.time_s);
        if let (Y::Hold(_), Some(he)) = (self.y, self.hold_end) {
            t_next = t_next.min(he);
        }
        if t_next.is_finite() {
            t_next
        } else {
            // Nothing left in the timeline and no stop set: cannot happen (last burnout always
            // sets a stop), but never integrate forever.
            self.t + MAX_COAST_S
        }
    }

    /// Flies one arc; returns the watched crossing that ended it, if any.
    fn fly_arc(&mut self) -> Result<Option<Watch>> {
        let sim = self.sim;
        let models = &sim.models;
        let ph = self.phase();
        let t_end = self.arc_end();
        let (w, launch) = (self.w, self.launch);
        let fig = models.figure;
        let band = self.band;
        // Samples and the load peaks interpolate inside steps (see `Run::integrate`); without
        // them the observer reads the steps' ends only.
        let track = self.opts.track_extrema && self.burnout.is_none();
        let dense = if self.opts.sample_dt_s.is_some() || track {
            Dense::Always
        } else {
            Dense::AtEvents
        };
        let watch = match self.y {
            Y::Hold(yh) => {
                let sn = move |t: f64, y: &HoldY| F::snap_hold(w, fig, t, y, &launch);
                let spec = ArcSpec {
                    models,
                    settings: &sim.mission.integrator,
                    band: &band,
                    snap: &sn,
                    radius: F::radius_hold,
                    // On the launcher the vehicle cannot come down: its altitude only hovers at
                    // the pad's, within rounding, while it waits for thrust.
                    impact: false,
                    apogee: true,
                    perigee: false,
                    rail: self.rail.map(|l| (F::hold_distance as Reader<NH>, l)),
                    dense,
                };
                let (watch, y) =
                    self.integrate::<NH, _, _>(&spec, &F::hold(models, ph), ph, yh, t_end)?;
                self.y = Y::Hold(y);
                watch
            }
            Y::Free(yf) => {
                let sn = move |t: f64, y: &FreeY| F::snap_free(w, fig, t, y);
                let spec = ArcSpec {
                    models,
                    settings: &sim.mission.integrator,
                    band: &band,
                    snap: &sn,
                    radius: F::radius_free,
                    impact: true,
                    apogee: true,
                    // Perigees matter once the vehicle is in its final coast (revolutions).
                    perigee: self.burnout.is_some(),
                    rail: None,
                    dense,
                };
                let (watch, y) =
                    self.integrate::<NF, _, _>(&spec, &F::free(models, ph), ph, yf, t_end)?;
                self.y = Y::Free(y);
                watch
            }
        };
        Ok(watch)
    }

    /// Integrates an arc with the recorder observing it, then refines its peaks.
    fn integrate<const N: usize, S: System<N>, Sn: Fn(f64, &SVector<f64, N>) -> Snapshot>(
        &mut self,
        spec: &ArcSpec<'_, N, Sn>,
        sys: &S,
        ph: Phase<'s>,
        y0: SVector<f64, N>,
        t_end: f64,
    ) -> Result<(Option<Watch>, SVector<f64, N>)> {
        let models = spec.models;
        let sn = spec.snap;
        let s0 = sn(self.t, &y0);
        self.rec.last_alt_m = s0.altitude_m();
        // Loads are reported for the powered ascent: lift-off to last burnout.
        let track = self.opts.track_extrema && self.burnout.is_none();
        // The angle of attack is reported off the launcher (on it, at rest in a wind, it is
        // the wind's direction, not a load); zero in a gravity turn in still air.
        let track_aoa = track && !ph.held && !(ph.steer.is_along_air() && models.wind.is_calm());
        let rec = &mut self.rec;
        if track_aoa {
            // An arc may start with a jump of the command (a kick's end, a hold's start).
            let a = angle_of_attack(models, &ph, &s0);
            rec.angle_of_attack(a, dynamic_pressure(models, &s0), s0.t);
        }
        let mut peak_q = Peak::<N>::new(rec.q.0);
        let mut peak_m = Peak::<N>::new(rec.mach.0);
        let observer = |st: &Step<N>| {
            let s1 = sn(st.t1, &st.y1);
            rec.last_alt_m = s1.altitude_m();
            rec.samples_in(models, &ph, st, sn);
            if track {
                let t_mid = 0.5 * (st.t0 + st.t1);
                let (q1, m1) = q_mach(models, sn, st, st.t1);
                let (qm, mm) = q_mach(models, sn, st, t_mid);
                peak_q.observe(st, [(st.t1, q1), (t_mid, qm)]);
                peak_m.observe(st, [(st.t1, m1), (t_mid, mm)]);
                if track_aoa {
                    rec.angle_of_attack(angle_of_attack(models, &ph, &s1), q1, st.t1);
                }
            }
        };
        let result = run_arc(
            spec,
            sys,
            self.t,
            y0,
            t_end,
            self.h_guess,
            &mut self.stats,
            observer,
        );
        let (watch, out) = match result {
            Ok(x) => x,
            Err(e) => return Err(self.numerical(e)),
        };
        if track {
            let q = peak_q.refine(|st, t| q_mach(models, sn, st, t).0);
            let mm = peak_m.refine(|st, t| q_mach(models, sn, st, t).1);
            if q.0 > self.rec.q.0 {
                self.rec.q = q;
            }
            if mm.0 > self.rec.mach.0 {
                self.rec.mach = mm;
            }
        }
        self.h_guess = Some(out.h_last);
        self.t = out.t;
        Ok((watch, out.y))
    }

    /// Reacts to what ended an arc; returns why the flight ends, if it does.
    fn on_stop(&mut self, watch: Option<Watch>) -> Result<Option<EndReason>> {
        let s = self.snap();
        let t = self.t;
        let mut end = None;
        match watch {
            Some(Watch::Impact) => {
                self.record(EventKind::Impact, s);
                end = Some(EndReason::Impact);
            }
            Some(Watch::Apogee) => {
                self.rec.altitude(&s);
                // After last burnout the apsides go to their own list; the first apogee also
                // stays in the event list.
                let coasting = self.burnout.is_some();
                let first = !self
                    .rec
                    .apsides
                    .iter()
                    .any(|a| a.kind == ApsisKind::Apogee && a.t < t);
                if coasting {
                    self.rec.apsides.push(Apsis {
                        t,
                        altitude_m: s.altitude_m(),
                        kind: ApsisKind::Apogee,
                    });
                }
                if !coasting || first {
                    self.record(EventKind::Apogee, s);
                }
                if self.stop.at_apogee && coasting {
                    end = Some(EndReason::Apogee);
                }
            }
            Some(Watch::Perigee) => self.rec.apsides.push(Apsis {
                t,
                altitude_m: s.altitude_m(),
                kind: ApsisKind::Perigee,
            }),
            Some(edge @ (Watch::MachLow | Watch::MachHigh)) => {
                let edge = if edge == Watch::MachLow {
                    Edge::Low
                } else {
                    Edge::High
                };
                let Some(kind) = self.band.cross(edge, t) else {
                    return Err(band_chatter(&self.sim.mission.name, t, &s));
                };
                self.record(kind, s);
            }
            Some(Watch::RailExit) => {
                if let Y::Hold(yh) = self.y {
                    self.y = Y::Free(F::hold_to_free(self.w, t, &yh, &self.launch));
                }
                self.record(EventKind::RailExit, s);
            }
            None => {
                if let (Y::Hold(yh), Some(he)) = (self.y, self.hold_end) {
                    if t >= he {
                        if F::hold_speed(&yh) < MIN_LIFTOFF_SPEED_M_S {
                            return Err(
                                self.no_liftoff(F::hold_speed(&yh), "at the end of the hold")
                            );
                        }
                        self.y = Y::Free(F::hold_to_free(self.w, t, &yh, &self.launch));
                        self.record(EventKind::EndOfHold, s);
                    }
                }
            }
        }
        if end.is_none() {
            self.rec.altitude(&s);
        }
        Ok(end)
    }

    /// The flight's result.
    fn finish(self, end_reason: EndReason) -> Result<FlightCore> {
        let m = &self.sim.mission;
        let end = self.snap();
        let Some(bo) = self.burnout else {
            let (mission, t_s, altitude_m) = (m.name.clone(), self.t, end.altitude_m());
            return Err(match end_reason {
                EndReason::Impact => FlightError::ImpactBeforeBurnout {
                    mission,
                    t_s,
                    altitude_m,
                },
                _ => FlightError::TimeLimitBeforeBurnout {
                    mission,
                    t_s,
                    altitude_m,
                },
            }
            .into());
        };
        let r0 = self.sim.site_position();
        let budget = Budget {
            ideal_m_s: self.ideal_m_s,
            gravity_loss_m_s: bo.losses.gravity_m_s,
            drag_loss_m_s: bo.losses.drag_m_s,
            steering_loss_m_s: bo.losses.steering_m_s,
            earth_rotation_gain_m_s: match m.figure {
                Figure::Sphere => self.w * r0.norm() * m.latitude_rad.cos(),
                Figure::Wgs84 => self.w * r0.x.hypot(r0.y),
            },
            initial_inertial_speed_m_s: self.v0_inertial_m_s,
            final_inertial_speed_m_s: bo.v_inertial.norm(),
        };
        if self.opts.spent_stages {
            for (k, s, dm) in self.separations.iter() {
                let st = super::spent::fly(self.sim, self.opts, *k, s, *dm, &mut self.spent.lists)?;
                self.spent.stages.push(st);
            }
        }
        let impact = (end_reason == EndReason::Impact)
            .then(|| GroundPoint::under(&end, m.latitude_rad, m.longitude_rad));
        Ok(FlightCore {
            elements: bo.elements(),
            burnout: bo,
            max_altitude: self.rec.max_alt,
            max_dynamic_pressure: self.rec.q,
            max_mach: self.rec.mach,
            max_angle_of_attack: self.rec.aoa,
            max_q_alpha: self.rec.q_alpha,
            budget,
            stats: self.stats,
            end,
            end_reason,
            impact,
        })
    }

    fn no_liftoff(&self, v_m_s: f64, when: &str) -> Error {
        let m = &self.sim.mission;
        let veh = &m.vehicle;
        FlightError::NoLiftoff {
            mission: m.name.clone(),
            when: when.to_string(),
            t_s: self.t,
            speed_m_s: v_m_s,
            thrust_n: veh.stages[0].engine.thrust_n(0.0),
            weight_n: veh.liftoff_mass_kg() * crate::consts::G0_M_S2,
        }
        .into()
    }

    fn numerical(&self, e: IntegrationError) -> Error {
        let hold = if matches!(self.y, Y::Hold(_)) {
            " (held by the launcher)"
        } else {
            ""
        };
        let phase = match self.burning {
            Some(k) => format!("stage {} burn{hold}", k + 1),
            None => format!("coast{hold}"),
        };
        numerical_error(
            &self.sim.mission.name,
            e,
            self.rec.last_alt_m,
            &phase,
            self.sim.mission.integrator.h_max,
        )
    }
}

/// The snapshot of state `y` at `t`.
pub(super) fn snap<F: Form>(w: f64, fig: Figure, launch: &LaunchAngles, t: f64, y: &Y) -> Snapshot {
    match y {
        Y::Hold(h) => F::snap_hold(w, fig, t, h, launch),
        Y::Free(f) => F::snap_free(w, fig, t, f),
    }
}

/// The error of an integration failure during `phase`.
pub(super) fn numerical_error(
    name: &str,
    e: IntegrationError,
    alt_m: f64,
    phase: &str,
    max_step_s: f64,
) -> Error {
    FlightError::Integration {
        flight: name.to_string(),
        advice: crate::error::integration_advice(&e, max_step_s),
        source: e,
        phase: phase.to_string(),
        altitude_m: alt_m,
    }
    .into()
}

/// The error of a flight that keeps crossing the band's edges.
pub(super) fn band_chatter(name: &str, t: f64, s: &Snapshot) -> Error {
    FlightError::TransonicChatter {
        mission: name.to_string(),
        max_switches: MAX_BAND_SWITCHES,
        t_s: t,
        altitude_m: s.altitude_m(),
    }
    .into()
}
