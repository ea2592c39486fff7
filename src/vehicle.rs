//! The vehicle: stages, payload, and the flight sequence they imply (no physics here).
//!
//! Timeline (thesis table 5.2): stage 1 ignites at t = 0; stage k burns out `burn_time_s` after
//! its ignition; its structure separates `separation_delay_s` after burnout; stage k+1 ignites
//! `ignition_delay_s` after that separation. The last stage's structure leaves with the payload
//! separation, `payload.separation_delay_s` after the last burnout.

use crate::models::propulsion::Engine;
use crate::models::steering::Programme;

/// One stage, validated, SI units. Read through the getters of the same names
/// (`stage.propellant_mass_kg()`, `stage.engine()`, …); only the crate builds or changes one.
#[derive(Debug, Clone)]
pub struct Stage {
    /// Name for reports.
    pub(crate) name: String,
    /// Propellant mass, kg.
    pub(crate) propellant_mass_kg: f64,
    /// Structural (inert) mass, dropped at separation, kg.
    pub(crate) structural_mass_kg: f64,
    /// Engine.
    pub(crate) engine: Engine,
    /// Delay from the previous separation to ignition, s (0 for stage 1).
    pub(crate) ignition_delay_s: f64,
    /// Delay from burnout to separation, s (unused for the last stage).
    pub(crate) separation_delay_s: f64,
    /// Drag reference area while this stage is the lowest, m².
    pub(crate) reference_area_m2: f64,
    /// Characteristic length for the Knudsen number, m.
    pub(crate) diameter_m: f64,
    /// Steering programme while this stage is the lowest one attached.
    pub(crate) steering: Programme,
    /// Constant Cd of the spent stage after separation (`None`: the mission's drag model).
    pub(crate) drag_coefficient: Option<f64>,
    /// Nozzle exit area, m² (0: thrust independent of ambient pressure;
    /// [`crate::models::propulsion::ambient_thrust_n`]).
    pub(crate) nozzle_exit_area_m2: f64,
}

/// The payload, SI units, read through the getters of the same names (`payload.mass_kg()`, …).
#[derive(Debug, Clone)]
pub struct Payload {
    /// Mass, kg.
    pub(crate) mass_kg: f64,
    /// Delay from last burnout to separation (thesis t_sc), s.
    pub(crate) separation_delay_s: f64,
    /// Drag diameter after separation, m.
    pub(crate) diameter_m: f64,
    /// Drag reference area after separation, m².
    pub(crate) reference_area_m2: f64,
    /// Constant Cd after separation (`None`: the mission's drag model).
    pub(crate) drag_coefficient: Option<f64>,
}

/// Stages (lowest first) and payload, read through [`Vehicle::stages`] and
/// [`Vehicle::payload`].
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// Stages, first to burn first.
    pub(crate) stages: Vec<Stage>,
    /// Payload.
    pub(crate) payload: Payload,
}

/// A discrete event of the sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SequenceEvent {
    /// Ignition of stage k (0-based); stage 0's is liftoff.
    Ignition(usize),
    /// Burnout of stage k.
    Burnout(usize),
    /// Separation of stage k's structure (not the last stage).
    Separation(usize),
    /// Payload separation (the last stage's structure leaves).
    PayloadSeparation,
}

impl Stage {
    /// Name for reports.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Propellant mass, kg.
    pub fn propellant_mass_kg(&self) -> f64 {
        self.propellant_mass_kg
    }

    /// Structural (inert) mass, dropped at separation, kg.
    pub fn structural_mass_kg(&self) -> f64 {
        self.structural_mass_kg
    }

    /// Engine.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// Delay from the previous separation to ignition, s (0 for stage 1).
    pub fn ignition_delay_s(&self) -> f64 {
        self.ignition_delay_s
    }

    /// Delay from burnout to separation, s (unused for the last stage).
    pub fn separation_delay_s(&self) -> f64 {
        self.separation_delay_s
    }

    /// Drag reference area while this stage is the lowest, m².
    pub fn reference_area_m2(&self) -> f64 {
        self.reference_area_m2
    }

    /// Characteristic length for the Knudsen number, m.
    pub fn diameter_m(&self) -> f64 {
        self.diameter_m
    }

    /// Steering programme while this stage is the lowest one attached.
    pub fn steering(&self) -> &Programme {
        &self.steering
    }

    /// Constant Cd of the spent stage after separation (`None`: the mission's drag model).
    pub fn drag_coefficient(&self) -> Option<f64> {
        self.drag_coefficient
    }

    /// Nozzle exit area, m² (0: thrust independent of ambient pressure).
    pub fn nozzle_exit_area_m2(&self) -> f64 {
        self.nozzle_exit_area_m2
    }
}

impl Payload {
    /// Mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Delay from last burnout to separation (thesis t_sc), s.
    pub fn separation_delay_s(&self) -> f64 {
        self.separation_delay_s
    }

    /// Drag diameter after separation, m.
    pub fn diameter_m(&self) -> f64 {
        self.diameter_m
    }

    /// Drag reference area after separation, m².
    pub fn reference_area_m2(&self) -> f64 {
        self.reference_area_m2
    }

    /// Constant Cd after separation (`None`: the mission's drag model).
    pub fn drag_coefficient(&self) -> Option<f64> {
        self.drag_coefficient
    }
}

impl Vehicle {
    /// Stages, first to burn first.
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }

    /// Payload.
    pub fn payload(&self) -> &Payload {
        &self.payload
    }

    /// Lift-off mass, kg.
    pub fn liftoff_mass_kg(&self) -> f64 {
        self.payload.mass_kg
            + self
                .stages
                .iter()
                .map(|s| s.propellant_mass_kg + s.structural_mass_kg)
                .sum::<f64>()
    }

    /// Ignition times of every stage, s.
    pub fn ignition_times_s(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.stages.len());
        self.ignition_times_into(&mut out);
        out
    }

    /// [`Vehicle::ignition_times_s`] written into `out` (emptied first), so a reused vector
    /// allocates nothing.
    pub fn ignition_times_into(&self, out: &mut Vec<f64>) {
        out.clear();
        let mut t = 0.0;
        for (k, s) in self.stages.iter().enumerate() {
            if k > 0 {
                t += s.ignition_delay_s;
            }
            out.push(t);
            t += s.engine.burn_time_s + s.separation_delay_s;
        }
    }

    /// The dated events of the sequence, in time order (simultaneous events keep their
    /// logical order: burnout, separation, ignition).
    pub fn timeline(&self) -> Vec<(f64, SequenceEvent)> {
        let ign = self.ignition_times_s();
        let mut events = Vec::with_capacity(3 * self.stages.len() + 1);
        self.each_sequence_event(&ign, |t, e| events.push((t, e)));
        events
    }

    /// Hands each event of [`Vehicle::timeline`] to `f`, in its order, for the stages'
    /// ignition times `ignition_times_s` ([`Vehicle::ignition_times_s`]): the timeline
    /// without a vector of its own.
    pub fn each_sequence_event(
        &self,
        ignition_times_s: &[f64],
        mut f: impl FnMut(f64, SequenceEvent),
    ) {
        let n = self.stages.len();
        let ign = ignition_times_s;
        for (k, s) in self.stages.iter().enumerate() {
            let bo = ign[k] + s.engine.burn_time_s;
            f(ign[k], SequenceEvent::Ignition(k));
            f(bo, SequenceEvent::Burnout(k));
            if k + 1 < n {
                f(bo + s.separation_delay_s, SequenceEvent::Separation(k));
            } else {
                f(
                    bo + self.payload.separation_delay_s,
                    SequenceEvent::PayloadSeparation,
                );
            }
        }
    }

    /// Mass dropped at a sequence event, kg.
    pub fn jettisoned_kg(&self, e: SequenceEvent) -> f64 {
        match e {
            SequenceEvent::Separation(k) => self.stages[k].structural_mass_kg,
            SequenceEvent::PayloadSeparation => self
                .stages
                .last()
                .map(|s| s.structural_mass_kg)
                .unwrap_or(0.0),
            _ => 0.0,
        }
    }

    /// Drag area and Kn length of the configuration whose lowest stage is `lowest`.
    pub fn aero_shape(&self, lowest: Option<usize>) -> (f64, f64) {
        match lowest {
            Some(k) => (self.stages[k].reference_area_m2, self.stages[k].diameter_m),
            None => (self.payload.reference_area_m2, self.payload.diameter_m),
        }
    }
}
