//! Ideal ΔV budget of a stacked vehicle (Tsiolkovsky), thesis eqs 4.1–4.7.
//!
//! Stage k lifts everything above it, `m0_(k+1)` (the next stage's lift-off mass, or the
//! payload for the last stage):
//!
//! ```text
//! m0_k = m_pk + m_sk + m0_(k+1)          mf_k = m0_k − m_pk
//! σ_k = m_sk / (m_sk + m_pk)             λ_k = m0_(k+1) / m0_k
//! ΔV_k = v_e,k ln(m0_k / mf_k) = −v_e,k ln[σ_k + (1 − σ_k) λ_k]      v_e,k = Isp_k g0
//! ```
//!
//! No gravity, drag or steering losses: this is the budget a trajectory spends.

use serde::Serialize;

use super::{non_negative, RocketStage};
use crate::{Error, Result};

/// ΔV figures of one stage.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StageDeltaV {
    /// Structural ratio σ = m_s / (m_s + m_p), eq 4.6.
    pub sigma: f64,
    /// Payload ratio λ = m0_(k+1) / m0_k, eq 4.7.
    pub lambda: f64,
    /// Mass ratio m0 / mf at the stage's burnout.
    pub mass_ratio: f64,
    /// Exhaust velocity Isp · g0, m/s, eq 4.5.
    pub exhaust_velocity_m_s: f64,
    /// Ideal velocity increment of the stage, m/s, eq 4.1.
    pub delta_v_m_s: f64,
    /// Mass at the stage's ignition (it and everything above it), kg.
    pub initial_mass_kg: f64,
    /// Mass at the stage's burnout, kg.
    pub burnout_mass_kg: f64,
}

/// The ΔV budget of a whole vehicle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DeltaVBudget {
    /// One entry per stage, first (bottom) stage first.
    pub stages: Vec<StageDeltaV>,
    /// Payload carried by the last stage, kg.
    pub payload_kg: f64,
    /// Lift-off mass, kg.
    pub liftoff_mass_kg: f64,
    /// Sum of the stages' ΔV, m/s, eq 4.3.
    pub total_delta_v_m_s: f64,
}

/// The ΔV budget of `stages` (bottom first) carrying `payload_kg` (≥ 0).
///
/// Errors: an empty stage list, a stage with a non-positive or non-finite mass (σ outside
/// (0, 1)) or Isp, a negative payload.
pub fn delta_v(stages: &[RocketStage], payload_kg: f64) -> Result<DeltaVBudget> {
    if stages.is_empty() {
        return Err(Error::Invalid(
            "the vehicle has no stages: give at least one stage".into(),
        ));
    }
    for (i, s) in stages.iter().enumerate() {
        s.validate(i + 1)?;
    }
    non_negative("payload mass `payload_kg`", payload_kg, "kg")?;

    // Walk from the top down so each stage knows what it carries.
    let mut carried = payload_kg;
    let mut out = Vec::with_capacity(stages.len());
    for s in stages.iter().rev() {
        let m0 = carried + s.gross_mass_kg();
        let mf = m0 - s.propellant_mass_kg;
        let ve = s.exhaust_velocity_m_s();
        let ratio = m0 / mf;
        out.push(StageDeltaV {
            sigma: s.sigma(),
            lambda: carried / m0,
            mass_ratio: ratio,
            exhaust_velocity_m_s: ve,
            delta_v_m_s: ve * ratio.ln(),
            initial_mass_kg: m0,
            burnout_mass_kg: mf,
        });
        carried = m0;
    }
    out.reverse();
    let total = out.iter().map(|s| s.delta_v_m_s).sum();
    Ok(DeltaVBudget {
        stages: out,
        payload_kg,
        liftoff_mass_kg: carried,
        total_delta_v_m_s: total,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analytic_single_stage_mass_ratio_e() {
        // Hand calculation: m0 = 2.718281828…·mf gives ΔV = v_e exactly.
        let e = std::f64::consts::E;
        let s = RocketStage::new(e - 1.0, 0.5, 300.0);
        let b = delta_v(&[s], 0.5).unwrap();
        let ve = 300.0 * crate::consts::G0_M_S2;
        assert!((b.total_delta_v_m_s - ve).abs() < 1e-9 * ve);
        // eq 4.1 and eq 4.2 agree.
        let st = b.stages[0];
        let eq41 = -ve * (st.sigma + (1.0 - st.sigma) * st.lambda).ln();
        assert!((eq41 - st.delta_v_m_s).abs() < 1e-9);
    }
}
