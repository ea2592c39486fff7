//! Applying drawn dispersion values to a mission: the nominal value of each [`Target`], and the
//! dispersed mission, every value checked by the rule of its mission-file key
//! ([`crate::mission::limits`]).

use crate::dispersion::{Dispersion, Target};
use crate::mission::{limits, Departure, Mission, Rule};
use crate::models::propulsion::{table_scale, Engine, ThrustLaw};
use crate::vehicle::Stage;

/// The nominal value of `target` in `m`, in the target's unit (degrees for angles, 1 for the
/// scale factors, the current bias or shift — 0 as read from a file — for steering and wind).
pub fn nominal(m: &Mission, target: Target) -> f64 {
    let st = &m.vehicle.stages;
    match target {
        Target::Elevation => m.elevation_rad.to_degrees(),
        Target::Azimuth => m.azimuth_rad.to_degrees(),
        Target::HoldTime => match m.departure {
            Departure::Hold { time_s } => time_s,
            _ => f64::NAN,
        },
        Target::RailLength => match m.departure {
            Departure::Rail { length_m } => length_m,
            _ => f64::NAN,
        },
        Target::InitialSpeed => match m.departure {
            Departure::Speed { speed_m_s } => speed_m_s,
            _ => f64::NAN,
        },
        Target::ThrustScale(_) | Target::CdScale => 1.0,
        Target::Isp(k) => st[k].engine.isp_s,
        Target::PropellantMass(k) => st[k].propellant_mass_kg,
        Target::StructuralMass(k) => st[k].structural_mass_kg,
        Target::IgnitionDelay(k) => st[k].ignition_delay_s,
        Target::SeparationDelay(k) => st[k].separation_delay_s,
        Target::SteeringPitch(k) => st[k].steering.pitch_bias_rad.to_degrees(),
        Target::SteeringAzimuth(k) => st[k].steering.azimuth_bias_rad.to_degrees(),
        Target::SteeringTime(k) => st[k].steering.time_shift_s,
        Target::WindSpeedScale => m.wind.speed_scale(),
        Target::WindDirection => m.wind.direction_bias_rad().to_degrees(),
    }
}

/// The rule a dispersed value of `target` must satisfy: the rule of its mission-file key.
pub fn rule_of(target: Target) -> Rule {
    match target {
        Target::Elevation => limits::ELEVATION_DEG,
        Target::Azimuth => limits::AZIMUTH_DEG,
        Target::HoldTime => limits::HOLD_TIME_S,
        Target::RailLength => limits::RAIL_LENGTH_M,
        Target::InitialSpeed => limits::INITIAL_SPEED_M_S,
        Target::ThrustScale(_) | Target::WindSpeedScale | Target::CdScale => limits::SCALE,
        Target::Isp(_) => limits::ISP_S,
        Target::PropellantMass(_) | Target::StructuralMass(_) => limits::MASS_KG,
        Target::IgnitionDelay(_) => limits::IGNITION_DELAY_S,
        Target::SeparationDelay(_) => limits::SEPARATION_DELAY_S,
        Target::SteeringPitch(_)
        | Target::SteeringAzimuth(_)
        | Target::SteeringTime(_)
        | Target::WindDirection => limits::BIAS,
    }
}

/// The values a dispersed `target` of `m` may take: [`rule_of`]'s interval, and for a
/// structure the areal-mass floor ([`limits::MIN_AREAL_MASS_KG_M2`]) on its reference area.
pub fn valid_interval(m: &Mission, target: Target) -> (f64, f64) {
    let (lo, hi) = rule_of(target).interval();
    match target {
        Target::StructuralMass(k) => (
            lo.max(limits::MIN_AREAL_MASS_KG_M2 * m.vehicle.stages[k].reference_area_m2),
            hi,
        ),
        _ => (lo, hi),
    }
}

/// How far one declared dispersion can take its value ([`reach`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reach {
    /// The dispersion (CSV column name).
    pub name: String,
    /// The nominal value, in the column's unit.
    pub nominal: f64,
    /// The smallest and largest values a draw can give (±∞ for a normal).
    pub reachable: [f64; 2],
    /// The values the key allows.
    pub valid: [f64; 2],
    /// The probability that one run's draw leaves `valid` (that run then fails as
    /// out-of-range and the batch goes on).
    pub out_of_range_probability: f64,
}

/// For each of `m`'s dispersions: the values it can reach, the values its key allows, and how
/// often a draw leaves them (analytic: the distribution's CDF at the limits).
pub fn reach(m: &Mission) -> Vec<Reach> {
    m.dispersions
        .iter()
        .map(|d| {
            let x0 = nominal(m, d.target);
            let (a, b) = d.dist.support();
            let (lo, hi) = valid_interval(m, d.target);
            Reach {
                name: d.name.clone(),
                nominal: x0,
                reachable: [x0 + a, x0 + b],
                valid: [lo, hi],
                out_of_range_probability: d.dist.probability_outside(lo - x0, hi - x0),
            }
        })
        .collect()
}

/// Rebuilds engine `e` in place after its Isp, propellant or thrust scale changed: `e` holds
/// the nominal engine (with the new `isp_s`), which becomes what [`Engine::constant`] or
/// [`Engine::from_table`] build for the new values — the same arithmetic, in the same order,
/// so the same bits (`rebuild_engine_matches_the_constructors` checks it) — with a thrust
/// table's vectors rewritten where they are, not reallocated.
fn rebuild_engine(e: &mut Engine, isp_s: f64, propellant_kg: f64, burn_scale: f64) {
    match &mut e.law {
        ThrustLaw::Constant { .. } => {
            *e = Engine::constant(isp_s, propellant_kg, e.burn_time_s * burn_scale);
        }
        ThrustLaw::Table { time_s, thrust_n } => {
            // `Engine::from_table(isp_s, propellant_kg, time_s × burn_scale, thrust_n)`.
            for t in time_s.iter_mut() {
                *t *= burn_scale;
            }
            let scale = table_scale(isp_s, propellant_kg, time_s, thrust_n);
            for f in thrust_n.iter_mut() {
                *f *= scale;
            }
            e.burn_time_s = *time_s.last().unwrap_or(&0.0);
            e.isp_s = isp_s;
        }
    }
}

/// Copies `src`'s engine into `dst` (the same law), reusing a thrust table's vectors.
fn copy_engine(dst: &mut Engine, src: &Engine) {
    dst.isp_s = src.isp_s;
    dst.burn_time_s = src.burn_time_s;
    match (&mut dst.law, &src.law) {
        (
            ThrustLaw::Table { time_s, thrust_n },
            ThrustLaw::Table {
                time_s: t0,
                thrust_n: f0,
            },
        ) => {
            time_s.clone_from(t0);
            thrust_n.clone_from(f0);
        }
        (d, s) => d.clone_from(s),
    }
}

/// Copies every field of stage `src` a dispersion (or the guidance) can change into `dst`.
fn copy_stage_dispersable(dst: &mut Stage, src: &Stage) {
    copy_engine(&mut dst.engine, &src.engine);
    dst.propellant_mass_kg = src.propellant_mass_kg;
    dst.structural_mass_kg = src.structural_mass_kg;
    dst.ignition_delay_s = src.ignition_delay_s;
    dst.separation_delay_s = src.separation_delay_s;
    dst.steering.pitch_bias_rad = src.steering.pitch_bias_rad;
    dst.steering.azimuth_bias_rad = src.steering.azimuth_bias_rad;
    dst.steering.time_shift_s = src.steering.time_shift_s;
}

/// Copies every field a [`Target`] can change, but the wind, from `src` into `dst`: two
/// variants of one mission (the same vehicle and models), so `dst` becomes `src` field by
/// field, reusing its storage.
fn copy_dispersable_but_wind(dst: &mut Mission, src: &Mission) {
    dst.elevation_rad = src.elevation_rad;
    dst.azimuth_rad = src.azimuth_rad;
    dst.departure = src.departure;
    dst.drag.cd_scale = src.drag.cd_scale;
    for (d, s) in dst.vehicle.stages.iter_mut().zip(&src.vehicle.stages) {
        copy_stage_dispersable(d, s);
    }
}

/// The wind of `src` into `dst` (copied only when they differ: a dispersed wind).
fn copy_wind(dst: &mut Mission, src: &Mission) {
    if dst.wind != src.wind {
        dst.wind.clone_from(&src.wind);
    }
}

/// Makes `dst`, a variant of `src`'s mission (a copy of the same nominal, changed only by
/// dispersions and the guidance: [`perturb_into`], [`Mission::set_ignition_delay`]), equal to
/// `src` field by field, reusing its storage.
pub fn copy_variant(dst: &mut Mission, src: &Mission) {
    copy_dispersable_but_wind(dst, src);
    copy_wind(dst, src);
}

/// Makes `dst`'s stage `k` equal to `src`'s (variants of one mission, as for [`copy_variant`]).
pub fn copy_variant_stage(dst: &mut Mission, src: &Mission, k: usize) {
    copy_stage_dispersable(&mut dst.vehicle.stages[k], &src.vehicle.stages[k]);
}

/// The mission with every dispersion's value (`values[i]` for `disps[i]`, already nominal +
/// offset) applied; an error names the value that left its valid range.
pub fn apply(m: &Mission, disps: &[Dispersion], values: &[f64]) -> Result<Mission, String> {
    let mut out = m.clone();
    perturb_into(&mut out, m, changes_of(disps, values))?;
    Ok(out)
}

/// The `(target, value)` pairs of dispersions `disps` drawn as `values`.
pub fn changes_of<'a>(
    disps: &'a [Dispersion],
    values: &'a [f64],
) -> impl Iterator<Item = (Target, f64)> + Clone + 'a {
    disps.iter().map(|d| d.target).zip(values.iter().copied())
}

/// The mission with each `(target, value)` set (values in the target's unit, as
/// [`nominal`] gives them), every value checked by the same rule as the mission
/// file's key ([`crate::mission::limits`]); an error names the CSV column, e.g.
/// `stage2_isp_s = 0 after dispersion: must be in [1, 1000]`.
pub fn perturbed(m: &Mission, changes: &[(Target, f64)]) -> Result<Mission, String> {
    let mut out = m.clone();
    perturb_into(&mut out, m, changes.iter().copied())?;
    Ok(out)
}

/// [`perturbed`] written into `out`, a variant of `m` (a copy of it, e.g. the previous run's
/// dispersed mission, changed only by dispersions and the guidance): `out` is first reset to
/// `m` field by field ([`copy_variant`]), then each change is applied; nothing is allocated
/// unless the mission has a wind dispersion (a dispersed wind is a new copy of `m`'s). On an
/// error `out` is left part-way and must be reset before it is flown.
pub fn perturb_into<I>(out: &mut Mission, m: &Mission, changes: I) -> Result<(), String>
where
    I: Iterator<Item = (Target, f64)> + Clone,
{
    copy_dispersable_but_wind(out, m);
    // Wind speed scale and direction bias, applied together.
    let mut wind = (m.wind.speed_scale(), m.wind.direction_bias_rad());
    let mut wind_touched = false;
    for (target, v) in changes.clone() {
        let rule = rule_of(target);
        if !rule.holds(v) {
            return Err(format!(
                "{} = {v} after dispersion: {}",
                target.column(),
                rule.describe()
            ));
        }
        let st = &mut out.vehicle.stages;
        match target {
            Target::Elevation => out.elevation_rad = v.to_radians(),
            Target::Azimuth => out.azimuth_rad = v.to_radians(),
            Target::HoldTime => out.departure = Departure::Hold { time_s: v },
            Target::RailLength => out.departure = Departure::Rail { length_m: v },
            Target::InitialSpeed => out.departure = Departure::Speed { speed_m_s: v },
            // Applied with the engine's rebuild below.
            Target::ThrustScale(_) => {}
            Target::Isp(k) => st[k].engine.isp_s = v,
            Target::PropellantMass(k) => st[k].propellant_mass_kg = v,
            Target::StructuralMass(k) => {
                let area = st[k].reference_area_m2;
                if !crate::mission::areal_mass_holds(v, area) {
                    // The column is named (allocated) for the message only.
                    crate::mission::areal_mass_ok(&target.column(), v, area)?;
                }
                st[k].structural_mass_kg = v;
            }
            Target::IgnitionDelay(k) => st[k].ignition_delay_s = v,
            Target::SeparationDelay(k) => st[k].separation_delay_s = v,
            Target::SteeringPitch(k) => st[k].steering.pitch_bias_rad = v.to_radians(),
            Target::SteeringAzimuth(k) => st[k].steering.azimuth_bias_rad = v.to_radians(),
            Target::SteeringTime(k) => st[k].steering.time_shift_s = v,
            Target::WindSpeedScale => {
                wind.0 = v;
                wind_touched = true;
            }
            Target::WindDirection => {
                wind.1 = v.to_radians();
                wind_touched = true;
            }
            Target::CdScale => out.drag.cd_scale = v,
        }
    }
    if wind_touched {
        out.wind = m.wind.dispersed(wind.0, wind.1);
    } else {
        copy_wind(out, m);
    }
    // Each stage whose Isp, propellant or thrust scale is dispersed gets its engine rebuilt
    // (bottom first; the last thrust scale given for a stage counts).
    for k in 0..out.vehicle.stages.len() {
        let mut touched = false;
        let mut thrust_scale = 1.0;
        for (target, v) in changes.clone() {
            match target {
                Target::ThrustScale(j) if j == k => {
                    thrust_scale = v;
                    touched = true;
                }
                Target::Isp(j) | Target::PropellantMass(j) if j == k => touched = true,
                _ => {}
            }
        }
        if touched {
            let s = &mut out.vehicle.stages[k];
            let (isp, prop) = (s.engine.isp_s, s.propellant_mass_kg);
            rebuild_engine(&mut s.engine, isp, prop, 1.0 / thrust_scale);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The in-place rebuild gives the engine the constructors build (the original
    /// clone-and-construct path), bit for bit, for a constant thrust and for a table.
    #[test]
    fn rebuild_engine_matches_the_constructors() {
        let bits = |e: &Engine| {
            let law = match &e.law {
                ThrustLaw::Constant { thrust_n } => vec![thrust_n.to_bits()],
                ThrustLaw::Table { time_s, thrust_n } => {
                    time_s.iter().chain(thrust_n).map(|x| x.to_bits()).collect()
                }
            };
            (e.isp_s.to_bits(), e.burn_time_s.to_bits(), law)
        };
        let shape = [0.4, 1.0, 1.0, 0.2, 0.0];
        let times = vec![0.0, 0.2, 13.0, 15.5, 16.5];
        for nominal in [
            Engine::constant(261.0, 677.0, 12.66),
            Engine::from_table(265.0, 668.0, times.clone(), &shape),
        ] {
            for (isp, prop, scale) in [(263.1, 671.3, 1.0 / 1.021), (259.0, 690.0, 1.0)] {
                let expected = match &nominal.law {
                    ThrustLaw::Constant { .. } => {
                        Engine::constant(isp, prop, nominal.burn_time_s * scale)
                    }
                    ThrustLaw::Table { time_s, thrust_n } => Engine::from_table(
                        isp,
                        prop,
                        time_s.iter().map(|t| t * scale).collect(),
                        thrust_n,
                    ),
                };
                let mut e = nominal.clone();
                e.isp_s = isp;
                rebuild_engine(&mut e, isp, prop, scale);
                assert_eq!(bits(&e), bits(&expected));
                // And copying the nominal back restores it.
                copy_engine(&mut e, &nominal);
                assert_eq!(bits(&e), bits(&nominal));
            }
        }
    }
}
