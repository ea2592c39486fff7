//! Propulsion: a stage's thrust and mass flow against time since ignition (`docs/model.md` §6).
//!
//! The engine's law gives the vacuum thrust F_vac; a stage with a nozzle exit area A_e delivers
//! F = F_vac − p_a A_e at ambient pressure p_a ([`ambient_thrust_n`]), its mass flow staying
//! F_vac / (Isp_vac g0). Without one (A_e = 0, the default and the thesis's model) the thrust
//! does not vary with ambient pressure.

use crate::consts::G0_M_S2;

/// Thrust law of one stage.
#[derive(Clone, Debug, PartialEq)]
pub enum ThrustLaw {
    /// Constant thrust `Isp g0 m_p / t_b` (thesis eq 4.84, 4.87).
    Constant {
        /// Thrust, N.
        thrust_n: f64,
    },
    /// Piecewise-linear thrust through (time, thrust) points from ignition, already scaled so
    /// that the total impulse is `Isp g0 m_p`.
    Table {
        /// Times since ignition, s (starting at 0, strictly increasing; last = burn time).
        time_s: Vec<f64>,
        /// Thrust at each time, N (scaled).
        thrust_n: Vec<f64>,
    },
}

/// A stage's engine: specific impulse, burn time and thrust law.
#[derive(Clone, Debug, PartialEq)]
pub struct Engine {
    /// Specific impulse, s.
    pub isp_s: f64,
    /// Burn time, s.
    pub burn_time_s: f64,
    /// Thrust against time since ignition.
    pub law: ThrustLaw,
}

/// The factor that scales a thrust table's `shape` on `time_s` to the total impulse
/// `Isp g0 m_p` (trapezoidal area), as [`Engine::from_table`] applies it.
pub(crate) fn table_scale(isp_s: f64, propellant_kg: f64, time_s: &[f64], shape: &[f64]) -> f64 {
    let area: f64 = time_s
        .windows(2)
        .zip(shape.windows(2))
        .map(|(t, f)| 0.5 * (f[0] + f[1]) * (t[1] - t[0]))
        .sum();
    isp_s * G0_M_S2 * propellant_kg / area
}

impl Engine {
    /// Constant thrust burning `propellant_kg` in `burn_time_s` at `isp_s`.
    pub fn constant(isp_s: f64, propellant_kg: f64, burn_time_s: f64) -> Self {
        Engine {
            isp_s,
            burn_time_s,
            law: ThrustLaw::Constant {
                thrust_n: isp_s * G0_M_S2 * propellant_kg / burn_time_s,
            },
        }
    }

    /// A thrust table (any units of thrust: only its shape matters), scaled so that its
    /// total impulse is `Isp g0 m_p`. The burn lasts to the table's last time.
    /// The caller validates the table (≥ 2 points, times from 0 strictly increasing,
    /// thrust ≥ 0 with positive area).
    pub fn from_table(isp_s: f64, propellant_kg: f64, time_s: Vec<f64>, shape: &[f64]) -> Self {
        let scale = table_scale(isp_s, propellant_kg, &time_s, shape);
        let burn_time_s = *time_s.last().unwrap_or(&0.0);
        Engine {
            isp_s,
            burn_time_s,
            law: ThrustLaw::Table {
                time_s,
                thrust_n: shape.iter().map(|f| f * scale).collect(),
            },
        }
    }

    /// Exhaust velocity `Isp g0`, m/s.
    pub fn exhaust_velocity_m_s(&self) -> f64 {
        self.isp_s * G0_M_S2
    }

    /// Thrust at `tau_s` seconds after ignition (zero outside the burn), N.
    #[inline(always)]
    pub fn thrust_n(&self, tau_s: f64) -> f64 {
        if !(0.0..=self.burn_time_s).contains(&tau_s) {
            return 0.0;
        }
        match &self.law {
            ThrustLaw::Constant { thrust_n } => *thrust_n,
            ThrustLaw::Table { time_s, thrust_n } => {
                let i = time_s
                    .partition_point(|&x| x <= tau_s)
                    .clamp(1, time_s.len() - 1);
                let f = (tau_s - time_s[i - 1]) / (time_s[i] - time_s[i - 1]);
                thrust_n[i - 1] + f * (thrust_n[i] - thrust_n[i - 1])
            }
        }
    }

    /// Propellant mass flow at `tau_s` after ignition, kg/s (positive): thrust / (Isp g0).
    #[inline]
    pub fn mass_flow_kg_s(&self, tau_s: f64) -> f64 {
        self.thrust_n(tau_s) / self.exhaust_velocity_m_s()
    }

    /// Thrust at the start of the burn, N (the level of a constant-thrust engine).
    pub fn initial_thrust_n(&self) -> f64 {
        self.thrust_n(0.0)
    }
}

/// Thrust at ambient pressure `p_a_pa` of an engine delivering `vacuum_thrust_n` in vacuum
/// through a nozzle exit of `exit_area_m2`: F = F_vac − p_a A_e (Sutton & Biblarz, *Rocket
/// Propulsion Elements*, 9th ed., eq 3-21 with the exit pressure term written as the vacuum
/// thrust), never below zero (a nozzle overexpanded past that point separates its flow), N.
/// The mass flow does not depend on it: F_vac / (Isp_vac g0).
#[inline]
pub fn ambient_thrust_n(vacuum_thrust_n: f64, p_a_pa: f64, exit_area_m2: f64) -> f64 {
    if vacuum_thrust_n > 0.0 {
        (vacuum_thrust_n - p_a_pa * exit_area_m2).max(0.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_ambient_pressure_thrust() {
        // Oracle: hand calculation. An engine of 100 kN vacuum thrust, Isp_vac 280 s, exit area
        // 0.2 m² at sea level (101 325 Pa, USSA-76) loses 20 265 N: F = 79 735 N, and its
        // sea-level Isp is F / ṁ = 280 × 79 735 / 100 000 = 223.258 s; in vacuum it delivers
        // the full 100 kN; a nozzle whose p_a A_e exceeds F_vac delivers 0.
        let e = Engine::constant(280.0, 1000.0, 280.0 * G0_M_S2 * 1000.0 / 100e3);
        let f_vac = e.thrust_n(1.0);
        assert!((f_vac - 100e3).abs() < 1e-6);
        let f_sl = ambient_thrust_n(f_vac, 101_325.0, 0.2);
        assert!((f_sl - 79_735.0).abs() < 1e-6, "{f_sl}");
        let isp_sl = f_sl / (e.mass_flow_kg_s(1.0) * G0_M_S2);
        assert!((isp_sl - 223.258).abs() < 1e-3, "{isp_sl}");
        assert!((ambient_thrust_n(f_vac, 0.0, 0.2) - f_vac).abs() < 1e-9);
        assert!((ambient_thrust_n(f_vac, 101_325.0, 0.0) - f_vac).abs() < 1e-9);
        assert!(ambient_thrust_n(f_vac, 101_325.0, 2.0).abs() < 1e-12);
        assert!(ambient_thrust_n(0.0, 101_325.0, 0.2).abs() < 1e-12);
    }

    #[test]
    fn xval_thesis_constant_thrust_level() {
        // Oracle: thesis table 4.1 / 5.2, VSB-30 first stage: T = 261 × 9.80665 × 677 / 12.66
        // = 2559.536 × 677 / 12.66 = 136 872.5 N (hand calculation), and ṁ = 677/12.66 = 53.476 kg/s.
        let e = Engine::constant(261.0, 677.0, 12.66);
        assert!(
            (e.thrust_n(5.0) - 136_872.5).abs() < 0.1,
            "{}",
            e.thrust_n(5.0)
        );
        assert!((e.mass_flow_kg_s(5.0) - 53.476).abs() < 1e-3);
        assert!(e.thrust_n(12.7).abs() < 1e-12 && e.thrust_n(-0.1).abs() < 1e-12);
    }

    #[test]
    fn analytic_table_total_impulse_and_propellant() {
        // Oracle: the table is scaled so ∫T dt = Isp g0 m_p exactly; trapezoid rule is exact
        // for a piecewise-linear curve, and ∫ṁ dt = m_p.
        let e = Engine::from_table(
            262.0,
            898.0,
            vec![0.0, 2.0, 15.0, 20.0],
            &[1.0, 3.0, 2.0, 0.0],
        );
        let n = 200_000;
        let dt = e.burn_time_s / n as f64;
        let (mut it, mut mp) = (0.0, 0.0);
        for k in 0..n {
            let t = (k as f64 + 0.5) * dt;
            it += e.thrust_n(t) * dt;
            mp += e.mass_flow_kg_s(t) * dt;
        }
        let want = 262.0 * G0_M_S2 * 898.0;
        assert!((it - want).abs() / want < 1e-8, "impulse {it} vs {want}");
        assert!((mp - 898.0).abs() < 1e-5);
        assert!((e.burn_time_s - 20.0).abs() < 1e-15);
    }
}
