//! Atmosphere models. PLACEHOLDER interface — the real models replace this file.

/// Thermodynamic state of the air at one altitude (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtmState {
    /// Temperature, K.
    pub temperature_k: f64,
    /// Pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s.
    pub speed_of_sound_m_s: f64,
    /// Specific gas constant of the layer, J/(kg·K).
    pub gas_constant_j_kg_k: f64,
    /// Mean molar mass, kg/mol.
    pub molar_mass_kg_mol: f64,
}

/// The atmosphere a mission flies through, chosen per mission.
#[derive(Clone, Debug)]
pub enum AtmosphereModel {
    /// The thesis's 21-layer model.
    Thesis,
    /// USSA-76.
    Ussa76,
}

impl AtmosphereModel {
    /// Placeholder.
    pub fn thesis() -> Self {
        AtmosphereModel::Thesis
    }
    /// Placeholder.
    pub fn ussa76() -> Self {
        AtmosphereModel::Ussa76
    }
    /// The state at geometric altitude `altitude_m` above the spherical Earth of radius R_E.
    pub fn at(&self, altitude_m: f64) -> AtmState {
        let t = 288.15;
        let r = 287.0;
        let p = 101_325.0 * (-altitude_m / 8000.0).exp();
        AtmState {
            temperature_k: t,
            pressure_pa: p,
            density_kg_m3: p / (r * t),
            speed_of_sound_m_s: (1.4 * r * t).sqrt(),
            gas_constant_j_kg_k: r,
            molar_mass_kg_mol: crate::consts::R_UNIVERSAL_J_MOL_K / r,
        }
    }
}
