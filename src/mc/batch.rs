//! Monte Carlo dispersion analysis: thousands of dispersed copies of a mission flown in
//! parallel, each to its last burnout (the osculating orbit is taken there).
//!
//! Run `i` draws its inputs from its own ChaCha8 stream `(seed, i)`, so the results do not
//! depend on the thread count and any run can be replayed alone. A run that fails keeps its
//! reason and its kind ([`RunFailure`]); the batch goes on, and the summary counts failures by
//! kind.
//!
//! The batch streams ([`run_stream`]): records reach a sink in run-index order, a chunk of
//! [`STREAM_CHUNK`] runs at a time, and the summary is folded from them by a
//! [`BatchAccumulator`] that keeps only what the exact statistics need, so memory does not
//! grow with the records. [`run_batch`] and [`summarize_batch`] are the same path collected
//! into a `Vec`, for callers that want every record.

use crate::dispersion::Dispersion;
use crate::error::{DispersionError, Error, ErrorKind, Result};
use crate::mc::apply::{
    apply, changes_of, copy_variant, copy_variant_stage, nominal, perturb_into,
};
use crate::mc::stats::binomial::{OrbitProbability, DEFAULT_CONFIDENCE};
use crate::mc::stats::ellipse::{impact_ellipse, ImpactEllipse, Impacts, MAX_IMPACT_OBJECTS};
use crate::mc::stats::order::{distribution_sorted, extreme_runs, Distribution};
use crate::mc::stats::sensitivity::{ranks, sensitivity_ranked, ResultSensitivity};
use crate::mc::stats::sobol::ResultSobol;
use crate::mc::stats::{finite_sorted, study, summarize_sorted, wilson_interval, Summary, Z_95};
use crate::mission::Mission;
use crate::sim::{FlightBuffers, FlyOptions, Simulation, Until};
use crate::tune::WarmStart;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, PoisonError};

/// Default seed of `vsb montecarlo` (printed with every result): the SS-520-5 launch date,
/// 2018-02-03.
pub const DEFAULT_SEED: u64 = 20_180_203;

/// What one run produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOutput {
    /// Osculating perigee altitude at last burnout, km.
    pub perigee_altitude_km: f64,
    /// Osculating apogee altitude at last burnout, km (infinite when unbound).
    pub apogee_altitude_km: f64,
    /// Inertial speed at last burnout, m/s.
    pub burnout_speed_inertial_m_s: f64,
    /// Relative flight-path angle at last burnout, degrees.
    pub burnout_flight_path_angle_deg: f64,
    /// The last stage's ignition delay the guidance solved, s (guided batches only).
    pub solved_ignition_delay_s: Option<f64>,
    /// Where the flight and its spent stages came down (empty unless
    /// [`RunOptions::impacts`]).
    pub impacts: Impacts,
}

/// What a run flies beyond its last burnout, and where a guided run's solve starts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunOptions {
    /// Fly every spent stage to its impact, and the flight itself to its impact when its
    /// osculating perigee at last burnout is below the ground (a ballistic arc).
    pub impacts: bool,
    /// With `impacts`: fly every run straight to impact (a suborbital mission) rather than to
    /// burnout and again to impact only when the arc meets the ground.
    pub fly_to_impact: bool,
    /// Where a guided run's solve starts, as [`nominal_warm_start`] gives it for the mission
    /// (`Some(None)`: the nominal has no solution, each run searches in full); `None`: not
    /// known yet, so each guided run solves the nominal first (what [`guided_mission`] does).
    /// [`RunOptions::guided_for`] fills it once, as every guided batch does: the results are
    /// the same either way.
    pub warm_start: Option<Option<WarmStart>>,
}

impl RunOptions {
    /// Options for `m`: impacts when asked for or when `m`'s nominal flight is suborbital
    /// (osculating perigee below the ground at last burnout), flown straight to impact then.
    pub fn for_mission(m: &Mission, impacts_asked: bool) -> Result<RunOptions> {
        let f = Simulation::new(m.clone()).fly(&FlyOptions {
            until: Until::Burnout,
            ..FlyOptions::default()
        })?;
        let suborbital = f.elements.perigee_altitude_m() < 0.0;
        Ok(RunOptions {
            impacts: impacts_asked || suborbital,
            fly_to_impact: suborbital,
            warm_start: None,
        })
    }

    /// These options with the warm start of `m`'s guided runs filled in when `guided` (and not
    /// already set): [`nominal_warm_start`]. Unchanged otherwise.
    pub fn guided_for(&self, m: &Mission, guided: bool) -> RunOptions {
        let mut o = *self;
        if guided && o.warm_start.is_none() {
            o.warm_start = Some(nominal_warm_start(m));
        }
        o
    }
}

/// Why one run failed: the error's kind (for grouping) and its full message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFailure {
    /// What kind of failure (e.g. [`ErrorKind::NoLiftoff`]).
    pub kind: ErrorKind,
    /// The error's message, as `vsb run` would print it.
    pub message: String,
}

impl From<&Error> for RunFailure {
    fn from(e: &Error) -> Self {
        RunFailure {
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

impl From<&DispersionError> for RunFailure {
    fn from(e: &DispersionError) -> Self {
        RunFailure {
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// One run: its index, its dispersed input values, and its result or failure.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Run index.
    pub index: u64,
    /// Dispersed values, one per declared dispersion, in the dispersion's unit.
    pub inputs: Vec<f64>,
    /// Outputs, or why the run failed.
    pub result: std::result::Result<RunOutput, RunFailure>,
}

/// The RNG of run `index` under `seed`: stream `index` of ChaCha8 keyed by `seed`.
pub fn rng_for(seed: u64, index: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(index);
    r
}

/// The dispersed input values of run `index` (nominal + offset, in each dispersion's unit).
pub fn draw_inputs(
    m: &Mission,
    disps: &[Dispersion],
    seed: u64,
    index: u64,
) -> std::result::Result<Vec<f64>, String> {
    let mut out = Vec::with_capacity(disps.len());
    draw_into(m, disps, seed, index, &mut out)?;
    Ok(out)
}

/// [`draw_inputs`] appended to `out` (no other allocation); on a failed draw, `out` holds the
/// values drawn before it.
fn draw_into(
    m: &Mission,
    disps: &[Dispersion],
    seed: u64,
    index: u64,
    out: &mut Vec<f64>,
) -> std::result::Result<(), String> {
    let mut rng = rng_for(seed, index);
    for d in disps {
        out.push(nominal(m, d.target) + d.dist.sample(&mut rng)?);
    }
    Ok(())
}

/// The mission of run `index`, dispersed; on failure, the values drawn so far (none if the
/// draw itself failed) and why.
pub fn dispersed_mission(
    m: &Mission,
    seed: u64,
    index: u64,
) -> std::result::Result<(Vec<f64>, Mission), (Vec<f64>, DispersionError)> {
    let inputs = draw_inputs(m, &m.dispersions, seed, index)
        .map_err(|e| (Vec::new(), DispersionError::Draw(e)))?;
    match apply(m, &m.dispersions, &inputs) {
        Ok(d) => Ok((inputs, d)),
        Err(e) => Err((inputs, DispersionError::OutOfRange(e))),
    }
}

/// The mission a guided run flies, and the ignition delay its guidance commanded. The on-board
/// rule knows the state it measures at the last stage's ignition (launch and lower stages as
/// dispersed) but only the nominal last stage, so the φ = 0 delay is solved on `dm` with the
/// last stage reset to `m`'s; the dispersed vehicle then flies that command plus its own
/// sequencer error (the last stage's ignition-delay dispersion).
///
/// The solve starts from `m`'s own φ = 0 solution ([`nominal_warm_start`], solved here: a
/// batch solves it once, [`guided_mission_from`]), so a replayed run gives its batch record.
pub fn guided_mission(m: &Mission, dm: Mission) -> Result<(Mission, f64)> {
    guided_mission_from(m, dm, nominal_warm_start(m).as_ref())
}

/// What a guided run's guidance solves on: the dispersed mission `dm` with its last stage
/// reset to `m`'s (the rule measures the state at ignition but knows only the nominal stage).
pub fn guidance_model(m: &Mission, dm: &Mission) -> Mission {
    let last = dm.vehicle.stages.len() - 1;
    let mut model = dm.clone();
    model.vehicle.stages[last] = m.vehicle.stages[last].clone();
    model
}

/// The warm start of `m`'s guided runs: its nominal φ = 0 solution and slope
/// ([`WarmStart::nominal`]); `None` when the nominal has none (each run then searches in full).
pub fn nominal_warm_start(m: &Mission) -> Option<WarmStart> {
    if m.vehicle.stages.len() < 2 {
        return None;
    }
    WarmStart::nominal(m).ok()
}

/// [`guided_mission`] with the solve started from `warm` (`None`: the full search from the
/// mission's delay, [`crate::tune::solve_ignition_delay`]).
pub fn guided_mission_from(
    m: &Mission,
    dm: Mission,
    warm: Option<&WarmStart>,
) -> Result<(Mission, f64)> {
    let mut s = RunScratch::flying(Simulation::new(dm));
    let solved = s.guide(m, warm)?;
    Ok((s.sim.mission, solved))
}

/// Flies run `index` of `m` to its last burnout; `guided` re-solves the last stage's
/// ignition delay for φ = 0 at burnout first (see [`crate::tune`]).
pub fn run_one(m: &Mission, seed: u64, index: u64, guided: bool) -> RunRecord {
    run_one_with(m, seed, index, guided, &RunOptions::default())
}

/// [`run_one`] with impacts as `o` asks. The burnout state does not depend on `o`: the
/// flight is the same up to its last burnout whatever it flies after. A batch gives the same
/// record: it flies the same path ([`RunScratch::run`]), reusing one scratch per worker.
pub fn run_one_with(m: &Mission, seed: u64, index: u64, guided: bool, o: &RunOptions) -> RunRecord {
    RunScratch::new(m).run(m, seed, index, guided, o)
}

/// Flies one dispersed mission `dm` of `m` and reads its outputs.
pub fn fly_dispersed(
    m: &Mission,
    dm: Mission,
    guided: bool,
    o: &RunOptions,
) -> std::result::Result<RunOutput, RunFailure> {
    RunScratch::flying(Simulation::new(dm)).fly(m, guided, o)
}

/// What a Monte Carlo worker reuses from one run to the next: the dispersed mission, reset
/// field by field from the nominal before each run's dispersions are written into it
/// ([`perturb_into`]) and rebuilt in place ([`Simulation::rebuild`]); a guided run's guidance
/// model and its trial flights; and the flight's lists ([`FlightBuffers`]). After the first
/// run a plain run allocates only its record's inputs (unless the mission disperses its wind,
/// which is copied); a failed run also builds its message.
pub struct RunScratch {
    /// The dispersed mission being flown.
    sim: Simulation,
    /// A guided run's guidance model: the dispersed mission with `m`'s last stage.
    model: Option<Simulation>,
    /// The flights' lists.
    flight: FlightBuffers,
}

impl RunScratch {
    /// A scratch for runs of `m`.
    pub fn new(m: &Mission) -> RunScratch {
        RunScratch::flying(Simulation::new(m.clone()))
    }

    /// A scratch whose dispersed mission is `sim`'s.
    fn flying(sim: Simulation) -> RunScratch {
        RunScratch {
            sim,
            model: None,
            flight: FlightBuffers::new(),
        }
    }

    /// Run `index` of `m` under `seed` ([`run_one_with`]); this scratch must have been made
    /// for `m` ([`RunScratch::new`]).
    pub fn run(
        &mut self,
        m: &Mission,
        seed: u64,
        index: u64,
        guided: bool,
        o: &RunOptions,
    ) -> RunRecord {
        debug_assert_eq!(
            self.sim.mission.vehicle.stages.len(),
            m.vehicle.stages.len(),
            "a RunScratch flies variants of the mission it was made for"
        );
        // The record's one allocation.
        let mut inputs = Vec::with_capacity(m.dispersions.len());
        if let Err(e) = draw_into(m, &m.dispersions, seed, index, &mut inputs) {
            return RunRecord {
                index,
                inputs: Vec::new(),
                result: Err(RunFailure::from(&DispersionError::Draw(e))),
            };
        }
        let changes = changes_of(&m.dispersions, &inputs);
        if let Err(e) = perturb_into(&mut self.sim.mission, m, changes) {
            let result = Err(RunFailure::from(&DispersionError::OutOfRange(e)));
            return RunRecord {
                index,
                inputs,
                result,
            };
        }
        let result = self.fly(m, guided, o);
        RunRecord {
            index,
            inputs,
            result,
        }
    }

    /// Flies the dispersed mission in `self.sim.mission` (guided: its last stage's ignition
    /// delay solved first) and reads its outputs.
    fn fly(
        &mut self,
        m: &Mission,
        guided: bool,
        o: &RunOptions,
    ) -> std::result::Result<RunOutput, RunFailure> {
        let opts = FlyOptions {
            until: if o.impacts && o.fly_to_impact {
                Until::Impact
            } else {
                Until::Burnout
            },
            spent_stages: o.impacts,
            ..FlyOptions::default()
        };
        let fail = |e: Error| RunFailure::from(&e);
        let delay = if guided {
            let solved = match o.warm_start {
                Some(w) => self.guide(m, w.as_ref()),
                None => self.guide(m, nominal_warm_start(m).as_ref()),
            };
            Some(solved.map_err(fail)?)
        } else {
            self.sim.rebuild();
            None
        };
        let f = self.sim.fly_into(&opts, &mut self.flight).map_err(fail)?;
        let mut impacts = Impacts::default();
        if o.impacts {
            for s in self.flight.spent_stages() {
                if let (Some(g), Some(slot)) = (s.impact(), impacts.0.get_mut(s.stage)) {
                    *slot = Some((g.latitude_rad, g.longitude_rad));
                }
            }
            let mut payload = f.impact;
            if payload.is_none() && !o.fly_to_impact && f.elements.perigee_altitude_m() < 0.0 {
                // An orbital mission's run that came out ballistic: fly it on to its impact. A
                // failure of that second flight leaves the impact out, not the run.
                let again = FlyOptions {
                    until: Until::Impact,
                    ..FlyOptions::default()
                };
                payload = self
                    .sim
                    .fly_into(&again, &mut self.flight)
                    .ok()
                    .and_then(|g| g.impact);
            }
            impacts.0[0] = payload.map(|g| (g.latitude_rad, g.longitude_rad));
        }
        Ok(RunOutput {
            perigee_altitude_km: f.elements.perigee_altitude_m() / 1e3,
            apogee_altitude_km: f.elements.apogee_altitude_m() / 1e3,
            burnout_speed_inertial_m_s: f.burnout.v_inertial.norm(),
            burnout_flight_path_angle_deg: f.burnout.flight_path_angle_rad().to_degrees(),
            solved_ignition_delay_s: delay,
            impacts,
            // `f` is a copy: the lists stay in the buffers.
        })
    }

    /// The guidance of a guided run ([`guided_mission`]) on the dispersed mission in
    /// `self.sim.mission`: solves the φ = 0 delay on its guidance model ([`guidance_model`],
    /// built in place) from `warm`, sets the flown delay (the solution plus the sequencer's
    /// dispersion) and rebuilds the simulation; returns the solved delay.
    fn guide(&mut self, m: &Mission, warm: Option<&WarmStart>) -> Result<f64> {
        let dm = &self.sim.mission;
        let last = dm.vehicle.stages.len() - 1;
        let model = self
            .model
            .get_or_insert_with(|| Simulation::new(dm.clone()));
        copy_variant(&mut model.mission, dm);
        copy_variant_stage(&mut model.mission, m, last);
        model.rebuild();
        let solved = match warm {
            Some(w) => {
                crate::tune::solve_ignition_delay_warm_in(model, w, &mut self.flight)?
                    .ignition_delay_s
            }
            None => {
                crate::tune::solve_ignition_delay(
                    &model.mission,
                    &crate::tune::Rule::FlightPathAngle,
                )?
                .ignition_delay_s
            }
        };
        let dm = &mut self.sim.mission;
        let sequencer_error =
            dm.vehicle.stages[last].ignition_delay_s - m.vehicle.stages[last].ignition_delay_s;
        dm.set_ignition_delay(last, (solved + sequencer_error).max(0.0))?;
        self.sim.rebuild();
        Ok(solved)
    }
}

/// One [`RunScratch`] per worker thread of a batch's pool, made on a worker's first run.
struct Scratches<'m> {
    mission: &'m Mission,
    slots: Vec<Mutex<Option<RunScratch>>>,
}

impl<'m> Scratches<'m> {
    fn new(mission: &'m Mission, threads: usize) -> Self {
        Scratches {
            mission,
            slots: (0..threads.max(1)).map(|_| Mutex::new(None)).collect(),
        }
    }

    /// Calls `f` with the scratch of the current worker (its own slot: never contended).
    fn with<R>(&self, f: impl FnOnce(&mut RunScratch) -> R) -> R {
        let i = rayon::current_thread_index().unwrap_or(0) % self.slots.len();
        let mut slot = self.slots[i].lock().unwrap_or_else(PoisonError::into_inner);
        f(slot.get_or_insert_with(|| RunScratch::new(self.mission)))
    }
}

/// Batch settings.
#[derive(Debug, Clone, Copy)]
pub struct Batch {
    /// Number of runs.
    pub runs: u64,
    /// Seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Re-solve each run's last-stage ignition delay in flight.
    pub guided: bool,
}

/// How many runs [`run_stream`] flies between two hand-overs to its sink. The records of at
/// most two chunks are held at once (the one being flown and the one being written), ~300 B
/// each: ~1.2 MB, whatever the batch size. A chunk boundary costs the workers one wait for the
/// slowest run of the chunk, ~1/1000 of a chunk's time at 2048 runs of the VSB-30-3.
pub const STREAM_CHUNK: u64 = 2048;

/// The worker pool of a batch.
fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Invalid(format!("--threads {threads}: {e}")))
}

/// Flies the runs `runs` (a range of run indices; the whole batch is `0..b.runs`) on
/// `b.threads` workers and hands each record to `sink` in run-index order, whatever the
/// thread count; `progress` is called once per finished run (from any thread). The sink of
/// one chunk runs while the next chunk flies. `cancel` stops the batch early (the result is
/// then [`Error::Interrupted`] and the sink has seen a prefix of the records); a sink error
/// stops it too and is returned.
pub fn run_stream(
    m: &Mission,
    b: &Batch,
    runs: std::ops::Range<u64>,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
    sink: &mut (dyn FnMut(RunRecord) -> Result<()> + Send),
) -> Result<()> {
    run_stream_with(m, b, &RunOptions::default(), runs, progress, cancel, sink)
}

/// [`run_stream`] with each run flown as `o` asks ([`run_one_with`]).
pub fn run_stream_with(
    m: &Mission,
    b: &Batch,
    o: &RunOptions,
    runs: std::ops::Range<u64>,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
    sink: &mut (dyn FnMut(RunRecord) -> Result<()> + Send),
) -> Result<()> {
    let o = &o.guided_for(m, b.guided);
    let pool = pool(b.threads)?;
    let scratches = Scratches::new(m, pool.current_num_threads());
    let fly = |chunk: std::ops::Range<u64>| -> Vec<Option<RunRecord>> {
        chunk
            .into_par_iter()
            .map(|i| {
                if cancel.load(Ordering::Relaxed) {
                    return None;
                }
                let r = scratches.with(|s| s.run(m, b.seed, i, b.guided, o));
                progress();
                Some(r)
            })
            .collect()
    };
    pool.install(|| stream_chunks(runs, cancel, sink, |chunk| Ok(fly(chunk))))
}

/// The chunked pipeline of a streamed batch, on the current pool: `fly` flies the runs of one
/// chunk of [`STREAM_CHUNK`] run indices (`None` for a run skipped after `cancel`) while the
/// previous chunk's records go to `sink`, in run-index order. Shared by [`run_stream_with`]
/// and the lanes experiment (`mc::lanes`), which fly a chunk differently.
pub(crate) fn stream_chunks(
    runs: std::ops::Range<u64>,
    cancel: &AtomicBool,
    sink: &mut (dyn FnMut(RunRecord) -> Result<()> + Send),
    fly: impl Fn(std::ops::Range<u64>) -> Result<Vec<Option<RunRecord>>> + Sync,
) -> Result<()> {
    let mut done: Vec<Option<RunRecord>> = Vec::new();
    let mut start = runs.start;
    loop {
        let end = start.saturating_add(STREAM_CHUNK).min(runs.end);
        let (written, flown) = rayon::join(
            || {
                done.drain(..)
                    .try_for_each(|r| r.map_or(Err(Error::Interrupted), &mut *sink))
            },
            || fly(start..end),
        );
        written?;
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Interrupted);
        }
        if start >= runs.end {
            return Ok(());
        }
        done = flown?;
        start = end;
    }
}

/// Flies every run of the batch on `threads` workers; `progress` is called once per finished
/// run (from any thread); `cancel` stops the batch early (the result is then
/// [`Error::Interrupted`]). [`run_stream`] collected: every record is kept (~300 B a run).
pub fn run_batch(
    m: &Mission,
    b: &Batch,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<RunRecord>> {
    run_batch_with(m, b, &RunOptions::default(), progress, cancel)
}

/// [`run_batch`] with each run flown as `o` asks ([`run_one_with`]).
pub fn run_batch_with(
    m: &Mission,
    b: &Batch,
    o: &RunOptions,
    progress: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<RunRecord>> {
    let mut out = Vec::with_capacity(usize::try_from(b.runs.min(1 << 20)).unwrap_or(0));
    run_stream_with(m, b, o, 0..b.runs, progress, cancel, &mut |r| {
        out.push(r);
        Ok(())
    })?;
    Ok(out)
}

/// What the exact statistics of a batch keep, folded from its records one at a time
/// ([`BatchAccumulator::push`]): the four outputs of each successful run (perigee, apogee,
/// burnout speed and flight-path angle: the quantiles need every value, no sketch), one bit
/// per run for success, the run-index spans pushed, and counts — 32 B per successful run and
/// 1/8 B per run. The summary ([`BatchAccumulator::summary`]) is a function of the records
/// pushed and their order only, so a single batch, merged shards and a replay of a stored
/// record file give the same bytes.
///
/// The dispersed inputs are not kept: those of run `i` are [`draw_inputs`]`(m, &m.dispersions,
/// seed, i)`, a deterministic function of `(seed, i)`, so a statistic that needs them with the
/// outputs (sensitivities) re-draws them for the runs [`BatchAccumulator::successful_runs`]
/// lists (a ChaCha8 draw per run, ~1 µs) instead of storing them.
#[derive(Debug, Clone)]
pub struct BatchAccumulator {
    min_perigee_km: f64,
    runs: u64,
    /// Run-index spans pushed, in push order (one span for a contiguous batch).
    spans: Vec<std::ops::Range<u64>>,
    /// Bit k: whether the k-th run pushed succeeded.
    ok: Vec<u64>,
    perigee_km: Vec<f64>,
    apogee_km: Vec<f64>,
    speed_m_s: Vec<f64>,
    fpa_deg: Vec<f64>,
    /// The impacts of the successful runs that have any: (ordinal among the successes,
    /// impacts) — empty when no impact is flown, so an orbital study pays nothing.
    impacts: Vec<(u64, Impacts)>,
    orbits: u64,
    reasons: std::collections::BTreeMap<&'static str, u64>,
    failure_runs: std::collections::BTreeMap<String, Vec<u64>>,
}

impl BatchAccumulator {
    /// An empty accumulator; a run is an orbit when its perigee ≥ `min_perigee_km`.
    pub fn new(min_perigee_km: f64) -> Self {
        BatchAccumulator {
            min_perigee_km,
            runs: 0,
            spans: Vec::new(),
            ok: Vec::new(),
            perigee_km: Vec::new(),
            apogee_km: Vec::new(),
            speed_m_s: Vec::new(),
            fpa_deg: Vec::new(),
            impacts: Vec::new(),
            orbits: 0,
            reasons: Default::default(),
            failure_runs: Default::default(),
        }
    }

    /// Folds in one run's record (the record is not kept).
    pub fn push(&mut self, r: &RunRecord) {
        let k = self.runs;
        self.runs += 1;
        match self.spans.last_mut() {
            Some(s) if s.end == r.index => s.end += 1,
            _ => self.spans.push(r.index..r.index + 1),
        }
        if k % 64 == 0 {
            self.ok.push(0);
        }
        match &r.result {
            Ok(o) => {
                if let Some(w) = self.ok.last_mut() {
                    *w |= 1 << (k % 64);
                }
                self.perigee_km.push(o.perigee_altitude_km);
                self.apogee_km.push(o.apogee_altitude_km);
                self.speed_m_s.push(o.burnout_speed_inertial_m_s);
                self.fpa_deg.push(o.burnout_flight_path_angle_deg);
                if o.impacts != Impacts::default() {
                    self.impacts
                        .push((self.perigee_km.len() as u64 - 1, o.impacts));
                }
                if o.perigee_altitude_km >= self.min_perigee_km {
                    self.orbits += 1;
                }
            }
            Err(e) => {
                *self.reasons.entry(e.kind.name()).or_default() += 1;
                // The smallest indices, kept bounded (a batch may have 10⁸ failures).
                let runs = self
                    .failure_runs
                    .entry(e.kind.name().to_string())
                    .or_default();
                if runs.len() < FAILURE_RUNS_SHOWN || runs.last().is_some_and(|&l| r.index < l) {
                    let at = runs.partition_point(|&x| x < r.index);
                    runs.insert(at, r.index);
                    runs.truncate(FAILURE_RUNS_SHOWN);
                }
            }
        }
    }

    /// Runs pushed.
    pub fn runs(&self) -> u64 {
        self.runs
    }

    /// Runs pushed that failed.
    pub fn failed_runs(&self) -> u64 {
        self.runs - self.perigee_km.len() as u64
    }

    /// The orbit threshold on the perigee altitude, km.
    pub fn min_perigee_km(&self) -> f64 {
        self.min_perigee_km
    }

    /// The successful runs in push order: run index and outputs `[perigee_altitude_km,
    /// apogee_altitude_km, burnout_speed_inertial_m_s, burnout_flight_path_angle_deg]`.
    pub fn successful_runs(&self) -> impl Iterator<Item = (u64, [f64; 4])> + '_ {
        self.spans
            .iter()
            .flat_map(|s| s.clone())
            .enumerate()
            .filter(|(k, _)| (self.ok[k / 64] >> (k % 64)) & 1 == 1)
            .zip(0..)
            .map(|((_, i), j)| {
                (
                    i,
                    [
                        self.perigee_km[j],
                        self.apogee_km[j],
                        self.speed_m_s[j],
                        self.fpa_deg[j],
                    ],
                )
            })
    }

    /// The data of the Monte Carlo figures (the successful runs' outputs, in push order).
    pub fn plot_data(&self, title: String) -> crate::plot::McPlotData {
        crate::plot::McPlotData {
            perigee_km: self.perigee_km.clone(),
            apogee_km: self.apogee_km.clone(),
            burnout_speed_m_s: self.speed_m_s.clone(),
            burnout_fpa_deg: self.fpa_deg.clone(),
            orbit_threshold_km: self.min_perigee_km,
            title,
        }
    }

    /// The run index of each successful run, in push order.
    fn success_indices(&self) -> impl Iterator<Item = u64> + '_ {
        self.spans
            .iter()
            .flat_map(|s| s.clone())
            .enumerate()
            .filter(|(k, _)| (self.ok[k / 64] >> (k % 64)) & 1 == 1)
            .map(|(_, i)| i)
    }

    /// The stored output column `j` of [`study::RESULTS`] (one value per success, push order).
    fn output_column(&self, j: usize) -> &[f64] {
        match j {
            0 => &self.perigee_km,
            1 => &self.apogee_km,
            2 => &self.speed_m_s,
            _ => &self.fpa_deg,
        }
    }

    /// The impact slots that came down in at least one successful run.
    fn impact_slots(&self) -> Vec<usize> {
        (0..MAX_IMPACT_OBJECTS)
            .filter(|&k| self.impacts.iter().any(|(_, imp)| imp.0[k].is_some()))
            .collect()
    }

    /// The impact range from the site of slot `k`, km, per success in push order (NaN where
    /// the object did not come down): the column [`study::result_columns`] builds.
    fn impact_range_column(&self, m: &Mission, k: usize) -> Vec<f64> {
        let (lat0, lon0) = (m.latitude_rad, m.longitude_rad);
        let mut col = vec![f64::NAN; self.perigee_km.len()];
        for (j, imp) in &self.impacts {
            if let Some((la, lo)) = imp.0[k] {
                col[*j as usize] = crate::sim::great_circle_m(lat0, lon0, la, lo) / 1e3;
            }
        }
        col
    }

    /// The impact points `(run, latitude, longitude)` of slot `k`, in push order.
    fn impact_points(&self, k: usize) -> Vec<(u64, f64, f64)> {
        let mut impacts = self.impacts.iter().peekable();
        let mut pts = Vec::new();
        for (j, i) in self.success_indices().enumerate() {
            let Some((o, imp)) = impacts.peek() else {
                break;
            };
            if *o == j as u64 {
                if let Some((la, lo)) = imp.0[k] {
                    pts.push((i, la, lo));
                }
                impacts.next();
            }
        }
        pts
    }

    /// The successful runs that carry impact points, as records (index, no inputs, outputs,
    /// impacts), in push order: what the impact maps of `vsb montecarlo` draw.
    pub fn impact_records(&self) -> Vec<RunRecord> {
        let mut impacts = self.impacts.iter().peekable();
        let mut out = Vec::with_capacity(self.impacts.len());
        for (j, (index, o)) in self.successful_runs().enumerate() {
            let Some((k, imp)) = impacts.peek() else {
                break;
            };
            if *k == j as u64 {
                out.push(RunRecord {
                    index,
                    inputs: Vec::new(),
                    result: Ok(RunOutput {
                        perigee_altitude_km: o[0],
                        apogee_altitude_km: o[1],
                        burnout_speed_inertial_m_s: o[2],
                        burnout_flight_path_angle_deg: o[3],
                        solved_ignition_delay_s: None,
                        impacts: *imp,
                    }),
                });
                impacts.next();
            }
        }
        out
    }

    /// The dispersed inputs of the first `most` successful runs, re-drawn from `(seed,
    /// index)` ([`draw_inputs`]), as one column per dispersion, and the positions (among the
    /// successes) of the runs kept — all of them, unless a draw failed (it cannot for a run
    /// that succeeded).
    fn input_columns(&self, m: &Mission, seed: u64, most: usize) -> (Vec<Vec<f64>>, Vec<usize>) {
        let nd = m.dispersions.len();
        let p = most.min(self.perigee_km.len());
        let runs: Vec<u64> = self.success_indices().take(p).collect();
        // Drawn in parallel (each run's draw is its own stream), gathered in push order.
        let draws: Vec<Option<Vec<f64>>> = runs
            .par_iter()
            .map(|&i| {
                draw_inputs(m, &m.dispersions, seed, i)
                    .ok()
                    .filter(|v| v.len() == nd)
            })
            .collect();
        let mut x: Vec<Vec<f64>> = (0..nd).map(|_| Vec::with_capacity(p)).collect();
        let mut kept = Vec::with_capacity(p);
        for (j, v) in draws.into_iter().enumerate() {
            if let Some(v) = v {
                for (c, xv) in x.iter_mut().zip(v) {
                    c.push(xv);
                }
                kept.push(j);
            }
        }
        (x, kept)
    }

    /// The summary of the runs pushed at the default confidence; `wall_time_s` is left 0 for
    /// the caller.
    pub fn summary(&self, m: &Mission, b: &Batch) -> McSummary {
        self.summary_at(m, b, DEFAULT_CONFIDENCE)
    }

    /// The summary of the runs pushed, its bounds at `confidence` (0 < c < 1).
    ///
    /// Memory beyond the accumulator's own 32 B per success: one sorted copy of one result
    /// column at a time (8 B per success; the extremes' runs are found in a separate pass, so
    /// no (run, value) pairs are stored), and for the sensitivities the inputs of the first
    /// [`SENSITIVITY_MAX_RUNS`] successes with their ranks (16 B per input and run, ≤ 1.6 MB
    /// per input whatever N).
    ///
    /// The re-draw of the inputs, their ranks and the sensitivities of the results run on
    /// `b.threads` workers (each column on its own, so the figures are the same at any thread
    /// count); the sorted result columns are made one at a time, as the memory bound says.
    pub fn summary_at(&self, m: &Mission, b: &Batch, confidence: f64) -> McSummary {
        let work = || self.summary_on_pool(m, b, confidence);
        match pool(b.threads) {
            Ok(p) => p.install(work),
            // The batch built the same pool: not reachable in practice; the figures do not
            // depend on where they are computed.
            Err(_) => work(),
        }
    }

    /// [`BatchAccumulator::summary_at`], on the current rayon pool.
    fn summary_on_pool(&self, m: &Mission, b: &Batch, confidence: f64) -> McSummary {
        // Sensitivities on the first SENSITIVITY_MAX_RUNS successes in run order (all of them
        // in a study of up to 10⁵ runs): their inputs re-drawn, ranked once for every result.
        let names: Vec<String> = m.dispersions.iter().map(|d| d.name.clone()).collect();
        let (x, kept) = if names.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            self.input_columns(m, b.seed, SENSITIVITY_MAX_RUNS)
        };
        let x_ranks: Vec<Vec<f64>> = x.par_iter().map(|c| ranks(c)).collect();
        let mut distribution = std::collections::BTreeMap::new();
        // Each result's values on the runs kept for the sensitivities (≤ SENSITIVITY_MAX_RUNS
        // each), regressed on the inputs in parallel once every column is read.
        let mut sensitivity_y: Vec<(String, Vec<f64>)> = Vec::new();
        let mut summaries: [Option<Summary>; 4] = [None; 4];
        let mut fold = |key: String, col: &[f64], summary: Option<&mut Option<Summary>>| {
            let sorted = finite_sorted(col);
            if let Some(s) = summary {
                *s = summarize_sorted(&sorted);
            }
            let ext = extreme_runs(self.success_indices().zip(col.iter().copied()));
            if let Some((lo, hi)) = ext {
                if let Some(d) = distribution_sorted(&sorted, lo, hi, confidence) {
                    distribution.insert(key.clone(), d);
                }
            }
            drop(sorted);
            if !names.is_empty() {
                sensitivity_y.push((key, kept.iter().map(|&j| col[j]).collect()));
            }
        };
        for (j, s) in summaries.iter_mut().enumerate() {
            fold(
                study::RESULTS[j].0.to_string(),
                self.output_column(j),
                Some(s),
            );
        }
        let slots = self.impact_slots();
        for &k in &slots {
            let col = self.impact_range_column(m, k);
            fold(study::impact_range_key(k), &col, None);
        }
        let sensitivity: std::collections::BTreeMap<String, ResultSensitivity> = sensitivity_y
            .into_par_iter()
            .map(|(key, y)| {
                let s = sensitivity_ranked(&names, &x, Some(&x_ranks), &y);
                (key, s)
            })
            .collect();
        drop((x, x_ranks, kept));
        let (lat0, lon0) = (m.latitude_rad, m.longitude_rad);
        let impact_ellipses: Vec<ImpactEllipse> = slots
            .iter()
            .filter_map(|&k| {
                impact_ellipse(&Impacts::object_name(k), &self.impact_points(k), lat0, lon0)
            })
            .collect();
        let [perigee, apogee, speed, fpa] = summaries;
        let n = self.runs;
        let (lo, hi) = wilson_interval(self.orbits, n, Z_95);
        let mut failure_reasons: Vec<(String, u64)> = self
            .reasons
            .iter()
            .map(|(k, n)| (k.to_string(), *n))
            .collect();
        failure_reasons.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        McSummary {
            mission: m.name.clone(),
            runs: n,
            seed: b.seed,
            threads: b.threads,
            guided: b.guided,
            failed_runs: self.failed_runs(),
            orbit_fraction: if n > 0 {
                self.orbits as f64 / n as f64
            } else {
                0.0
            },
            orbit_fraction_ci95: [lo, hi],
            min_perigee_km_for_orbit: self.min_perigee_km,
            perigee_altitude_km: perigee,
            apogee_altitude_km: apogee,
            burnout_speed_inertial_m_s: speed,
            burnout_flight_path_angle_deg: fpa,
            dispersions: m.dispersions.iter().map(|d| d.name.clone()).collect(),
            failure_reasons,
            failure_runs: self.failure_runs.clone(),
            orbit_probability: OrbitProbability::new(self.orbits, n, confidence),
            distribution,
            sensitivity,
            impact_ellipses,
            sobol: None,
            wall_time_s: 0.0,
        }
    }
}

/// Statistics of a batch.
#[derive(Debug, Clone, Serialize)]
pub struct McSummary {
    /// Mission name.
    pub mission: String,
    /// Runs flown.
    pub runs: u64,
    /// Seed.
    pub seed: u64,
    /// Worker threads.
    pub threads: usize,
    /// Whether each run re-solved its last-stage ignition delay (`--guided`).
    pub guided: bool,
    /// Runs that failed (their reasons are in the CSV).
    pub failed_runs: u64,
    /// Fraction of all runs whose osculating perigee ≥ the threshold (failures count as not).
    pub orbit_fraction: f64,
    /// Wilson 95 % interval of the orbit fraction.
    pub orbit_fraction_ci95: [f64; 2],
    /// The orbit threshold on the perigee altitude, km.
    pub min_perigee_km_for_orbit: f64,
    /// Perigee altitude of the successful runs, km.
    pub perigee_altitude_km: Option<Summary>,
    /// Apogee altitude of the bound successful runs, km.
    pub apogee_altitude_km: Option<Summary>,
    /// Burnout inertial speed, m/s.
    pub burnout_speed_inertial_m_s: Option<Summary>,
    /// Burnout relative flight-path angle, degrees.
    pub burnout_flight_path_angle_deg: Option<Summary>,
    /// Declared dispersions (CSV column names).
    pub dispersions: Vec<String>,
    /// Failure counts by kind ([`ErrorKind::name`], e.g. `no-liftoff`), most frequent first
    /// (every kind that occurred).
    pub failure_reasons: Vec<(String, u64)>,
    /// For each failure kind, the first [`FAILURE_RUNS_SHOWN`] run indices that failed so
    /// (in index order), to replay with `vsb montecarlo --run I`.
    pub failure_runs: std::collections::BTreeMap<String, Vec<u64>>,
    /// Orbit probability with its Wilson and Clopper–Pearson intervals and one-sided lower
    /// bound at the study's confidence.
    pub orbit_probability: OrbitProbability,
    /// Per result: skewness, the runs of the extremes, percentiles with order-statistic
    /// bounds.
    pub distribution: std::collections::BTreeMap<String, Distribution>,
    /// Per result: Spearman and SRC of every dispersed input, and R².
    pub sensitivity: std::collections::BTreeMap<String, ResultSensitivity>,
    /// Impact footprint of each object that came down (empty unless impacts were flown).
    pub impact_ellipses: Vec<ImpactEllipse>,
    /// Sobol indices per result (`--sobol` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sobol: Option<std::collections::BTreeMap<String, ResultSobol>>,
    /// Wall time of the batch including start-up and statistics, s.
    pub wall_time_s: f64,
}

/// The most successful runs (the first in run order) the sensitivities of a summary use: the
/// rank correlations and regressions hold every input column with its ranks (~16 B per input
/// and run), so above 10⁵ runs they are taken on this prefix — its sampling error on a
/// correlation, ~1/√10⁵ = 0.003, is far below what a reader draws from one — and each
/// result's `runs` says how many were used. The same prefix for a single study and merged
/// shards.
pub const SENSITIVITY_MAX_RUNS: usize = 100_000;

/// How many failed run indices [`McSummary::failure_runs`] keeps per kind.
pub const FAILURE_RUNS_SHOWN: usize = 5;

/// Summarises a batch; `wall_time_s` is filled in by the caller. The records folded in order
/// by a [`BatchAccumulator`].
pub fn summarize_batch(
    m: &Mission,
    b: &Batch,
    records: &[RunRecord],
    min_perigee_km: f64,
) -> McSummary {
    summarize_batch_with(m, b, records, min_perigee_km, DEFAULT_CONFIDENCE)
}

/// [`summarize_batch`] with the bounds at `confidence` (0 < c < 1): a pure function of the
/// records in index order.
pub fn summarize_batch_with(
    m: &Mission,
    b: &Batch,
    records: &[RunRecord],
    min_perigee_km: f64,
    confidence: f64,
) -> McSummary {
    let mut acc = BatchAccumulator::new(min_perigee_km);
    for r in records {
        acc.push(r);
    }
    acc.summary_at(m, b, confidence)
}

/// The per-run CSV: index, each dispersed input, outputs, outcome, error (units in headers);
/// inputs at 9 decimals, outputs at 6 ([`crate::mc::records::RunsCsv`], which streams it).
pub fn runs_csv(m: &Mission, records: &[RunRecord], min_perigee_km: f64) -> Result<Vec<u8>> {
    use crate::mc::records::{Precision, RunsCsv};
    let buf = Vec::with_capacity(160 * (records.len() + 1));
    let mut w = RunsCsv::new(buf, m, min_perigee_km, Precision::Report)?;
    for r in records {
        w.row(r)?;
    }
    w.finish()
}
