//! Spent stages: each jettisoned structure flown ballistically from its separation to impact
//! (Cartesian equations, no thrust, the stage's own diameter and reference area, the mission's
//! Cd model or the stage's `drag_coefficient`, the mission's wind), or reported as in orbit when
//! its osculating perigee at separation is above the orbit threshold.

use super::driver::{band_chatter, numerical_error, run_arc, ArcSpec, Band};
use super::dynamics::Phase;
use super::events::{Edge, EventKind, Watch};
use super::flight::{GroundPoint, ScratchLists, Snapshot, SpentFate, SpentStage};
use super::recorder::{Recorder, RecorderLists};
use super::state::{Cart, Form, FreeY};
use super::{FlyOptions, Simulation, MAX_COAST_S};
use crate::error::Result;
use crate::models::steering::Command;
use crate::numerics::integrate::Dense;
use crate::numerics::integrate::Stats;

/// Flies stage `k`'s structure (mass `dry_kg`) from its separation state `s`, its recorder
/// writing into `lists` (its trajectory rows then move into the result).
pub(super) fn fly(
    sim: &Simulation,
    opts: &FlyOptions,
    k: usize,
    s: &Snapshot,
    dry_kg: f64,
    lists: &mut ScratchLists,
) -> Result<SpentStage> {
    let m = &sim.mission;
    let models = &sim.models;
    let stage = &m.vehicle.stages[k];
    let sep = Snapshot {
        mass_kg: dry_kg,
        losses: Default::default(),
        ..*s
    };
    let el = sep.elements();
    if el.perigee_altitude_m() >= m.orbit_threshold_m {
        return Ok(SpentStage {
            stage: k + 1,
            separation: sep,
            fate: SpentFate::Orbit {
                perigee_altitude_m: el.perigee_altitude_m(),
                apogee_altitude_m: el.apogee_altitude_m(),
            },
            samples: Vec::new(),
        });
    }
    let w = models.omega_rad_s;
    let fig = models.figure;
    let sn = move |t: f64, y: &FreeY| Cart::snap_free(w, fig, t, y);
    let mach0 = models.air_velocity(&sep.r, &sep.v_relative).norm()
        / models.atmosphere.at(sep.altitude_m()).speed_of_sound_m_s;
    let mut band = Band::new(models, mach0);
    let phase = |band: &Band| Phase {
        burning: None,
        exit_area_m2: 0.0,
        area_m2: stage.reference_area_m2,
        length_m: stage.diameter_m,
        transonic: band.inside,
        cd_fixed: stage.drag_coefficient,
        launch: sim.launch_angles(),
        held: false,
        plain: models.wind.is_calm(),
        steer: Command::AlongAir,
    };
    let rows = opts
        .sample_dt_s
        .map_or(0, |dt| ((2000.0 / dt) as usize).min(1_000_000) + 16);
    let lists = RecorderLists {
        events: &mut lists.events,
        samples: &mut lists.samples,
        apsides: &mut lists.apsides,
    };
    let mut rec = Recorder::new(lists, opts.sample_dt_s, rows, 4, sep.altitude_m());
    rec.event(models, &phase(&band), EventKind::Separation(k), sep);
    rec.next_sample_s = sep.t;
    let mut stats = Stats::default();
    let (mut t, mut y) = (
        sep.t,
        Cart::initial_free(w, &sep.r, &sep.v_relative, dry_kg),
    );
    let t_end = sep.t + MAX_COAST_S;
    let mut h_guess = None;
    let fate = loop {
        let ph = phase(&band);
        let spec = ArcSpec {
            models,
            settings: &m.integrator,
            band: &band,
            snap: &sn,
            radius: Cart::radius_free,
            impact: true,
            apogee: false,
            perigee: false,
            rail: None,
            // The recorder's samples interpolate; without them the ends suffice.
            dense: if opts.sample_dt_s.is_some() {
                Dense::Always
            } else {
                Dense::AtEvents
            },
        };
        let sys = Cart::free(models, ph);
        let observer = |st: &crate::numerics::integrate::Step<{ super::state::NF }>| {
            rec.samples_in(models, &ph, st, &sn);
        };
        let (watch, out) = run_arc(&spec, &sys, t, y, t_end, h_guess, &mut stats, observer)
            .map_err(|e| {
                let name = format!("{}: stage {} (spent)", m.name, k + 1);
                numerical_error(
                    &name,
                    e,
                    sn(t, &y).altitude_m(),
                    "ballistic fall",
                    m.integrator.h_max,
                )
            })?;
        (t, y, h_guess) = (out.t, out.y, Some(out.h_last));
        let s = sn(t, &y);
        match watch {
            Some(Watch::Impact) => {
                rec.event(models, &phase(&band), EventKind::Impact, s);
                break SpentFate::Impact(GroundPoint::under(&s, m.latitude_rad, m.longitude_rad));
            }
            Some(edge @ (Watch::MachLow | Watch::MachHigh)) => {
                let edge = if edge == Watch::MachLow {
                    Edge::Low
                } else {
                    Edge::High
                };
                let Some(kind) = band.cross(edge, t) else {
                    return Err(band_chatter(&m.name, t, &s));
                };
                rec.event(models, &phase(&band), kind, s);
            }
            _ => break SpentFate::NoImpact { time_s: t },
        }
    };
    Ok(SpentStage {
        stage: k + 1,
        separation: sep,
        fate,
        samples: std::mem::take(rec.samples),
    })
}
