//! Atmosphere models: the thesis's 21-layer model (Tewari 2007) and the U.S. Standard
//! Atmosphere 1976 below 86 km.
//!
//! Both are built once ([`AtmosphereModel::thesis`], [`AtmosphereModel::ussa76`]), with every
//! layer's base pressure and formula coefficients precomputed, and then queried with
//! [`AtmosphereModel::at`], which allocates nothing, scans at most 21 layers by bisection and
//! never panics. See `docs/atmosphere.md` for the sources, the corrections to the printed
//! formulas and a side-by-side comparison of the two models.

use crate::consts::{G0_M_S2, GAMMA_AIR, R_EARTH_M, R_UNIVERSAL_J_MOL_K};

/// Lowest altitude either model evaluates, m. The first layer is extended down to it (USSA-76's
/// Table I starts at −5 km); below it, the state at −5 km is returned.
const ALTITUDE_FLOOR_M: f64 = -5_000.0;

/// Sea-level pressure p₁ of both models, Pa (thesis §4.5; USSA-76 P₀).
const SEA_LEVEL_PRESSURE_PA: f64 = 101_325.0;

/// Top of the thesis model's stated validity, m (Tewari 2007: 0–2000 km).
const THESIS_CEILING_M: f64 = 2.0e6;

/// One row of thesis tables 4.9–4.12 (Tewari 2007), in the table's units.
struct ThesisRow {
    base_km: f64,
    base_temperature_k: f64,
    gas_constant_j_kg_k: f64,
    lapse_k_km: f64,
}

const fn row(base_km: f64, t_k: f64, r_j_kg_k: f64, lapse_k_km: f64) -> ThesisRow {
    ThesisRow {
        base_km,
        base_temperature_k: t_k,
        gas_constant_j_kg_k: r_j_kg_k,
        lapse_k_km,
    }
}

/// Thesis tables 4.9–4.12 as printed: h_i (km, geometric), T_i (K), R_i (J/(kg·K)), a_i (K/km).
const THESIS_TABLE: [ThesisRow; 21] = [
    // Table 4.9, troposphere.
    row(0.0, 288.15, 287.0, -6.5),
    // Table 4.10, stratosphere.
    row(11.0191, 216.65, 287.0, 0.0),
    row(20.0631, 216.65, 287.0, 1.0),
    row(32.1619, 228.65, 287.0, 2.8),
    // Table 4.11, mesosphere.
    row(47.3501, 270.65, 287.0, 0.0),
    row(51.4125, 270.65, 287.0, -2.8),
    row(71.8020, 214.65, 287.02, -2.0),
    // Table 4.12, thermosphere and the start of the exosphere.
    row(86.0, 186.946, 287.02, 1.693),
    row(100.0, 210.02, 287.84, 5.0),
    row(110.0, 257.0, 291.06, 10.0),
    row(120.0, 349.49, 308.79, 20.0),
    row(150.0, 892.79, 311.80, 15.0),
    row(160.0, 1022.2, 313.69, 10.0),
    row(170.0, 1103.4, 321.57, 7.0),
    row(190.0, 1205.4, 336.68, 5.0),
    row(230.0, 1322.3, 366.84, 4.0),
    row(300.0, 1432.1, 416.88, 3.3),
    row(400.0, 1487.4, 463.36, 2.6),
    row(500.0, 1506.1, 493.63, 1.7),
    row(600.0, 1506.1, 514.08, 1.1),
    row(700.0, 1507.6, 514.08, 0.0),
];

/// Number of layers in the thesis model.
const THESIS_LAYER_COUNT: usize = THESIS_TABLE.len();

/// USSA-76 universal gas constant R*, J/(kmol·K) (U.S. Standard Atmosphere 1976, p. 2; not the
/// CODATA value in `consts`, so that the standard's tables are reproduced).
const USSA76_R_STAR_J_KMOL_K: f64 = 8_314.32;

/// USSA-76 sea-level mean molar mass M₀, kg/kmol (U.S. Standard Atmosphere 1976, p. 9).
const USSA76_M0_KG_KMOL: f64 = 28.964_4;

/// USSA-76 effective Earth radius r₀ for geopotential altitude, m (U.S. Standard Atmosphere
/// 1976, eq. 18).
const USSA76_R0_M: f64 = 6_356_766.0;

/// Geometric altitude where USSA-76's hydrostatic part ends and this module hands over to the
/// thesis layers, m (U.S. Standard Atmosphere 1976: Z₇ = 86 km).
const USSA76_TOP_M: f64 = 86_000.0;

/// USSA-76 layers below 86 km: base geopotential altitude H_b (km′) and molecular-scale lapse
/// rate L_b (K/km′) (U.S. Standard Atmosphere 1976, Table 4). Base temperatures follow from
/// T_M0 = 288.15 K and the lapse rates.
const USSA76_TABLE: [(f64, f64); 7] = [
    (0.0, -6.5),
    (11.0, 0.0),
    (20.0, 1.0),
    (32.0, 2.8),
    (47.0, 0.0),
    (51.0, -2.8),
    (71.0, -2.0),
];

/// USSA-76 sea-level temperature T₀, K (U.S. Standard Atmosphere 1976, Table 4).
const USSA76_T0_K: f64 = 288.15;

/// Geometric altitude where the USSA-76 molar-mass ratio table starts, m (Table 8).
const USSA76_MOLAR_RATIO_START_M: f64 = 80_000.0;

/// Spacing of the USSA-76 molar-mass ratio table, m (Table 8).
const USSA76_MOLAR_RATIO_STEP_M: f64 = 500.0;

/// USSA-76 ratio M/M₀ at 80.0, 80.5, …, 86.0 km geometric (U.S. Standard Atmosphere 1976,
/// Table 8); linear in between, 1 below 80 km.
const USSA76_MOLAR_RATIO: [f64; 13] = [
    1.0, 0.999_996, 0.999_989, 0.999_971, 0.999_941, 0.999_909, 0.999_870, 0.999_829, 0.999_786,
    0.999_741, 0.999_694, 0.999_641, 0.999_579,
];

/// Thermodynamic state of the air at one altitude (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtmState {
    /// Temperature, K.
    pub temperature_k: f64,
    /// Pressure, Pa.
    pub pressure_pa: f64,
    /// Density, kg/m³.
    pub density_kg_m3: f64,
    /// Speed of sound √(γ R T), m/s.
    pub speed_of_sound_m_s: f64,
    /// Specific gas constant of the layer, J/(kg·K).
    pub gas_constant_j_kg_k: f64,
    /// Mean molar mass, kg/mol.
    pub molar_mass_kg_mol: f64,
}

impl AtmState {
    fn new(
        temperature_k: f64,
        pressure_pa: f64,
        gas_constant_j_kg_k: f64,
        molar_mass_kg_mol: f64,
    ) -> Self {
        Self {
            temperature_k,
            pressure_pa,
            density_kg_m3: pressure_pa / (gas_constant_j_kg_k * temperature_k),
            speed_of_sound_m_s: sound_speed_m_s(gas_constant_j_kg_k, temperature_k),
            gas_constant_j_kg_k,
            molar_mass_kg_mol,
        }
    }
}

/// Speed of sound √(γ R T), m/s, of air with gas constant `gas_constant_j_kg_k` at
/// `temperature_k`: the one expression [`AtmState`] and the `speed_of_sound_m_s` methods share.
#[inline]
fn sound_speed_m_s(gas_constant_j_kg_k: f64, temperature_k: f64) -> f64 {
    (GAMMA_AIR * gas_constant_j_kg_k * temperature_k).sqrt()
}

/// How pressure varies across a layer, with the coefficients precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Profile {
    /// ln(p/p_i) = `exponent` · ln(T/T_i) + `linear_per_m` · (h − h_i).
    Gradient { exponent: f64, linear_per_m: f64 },
    /// ln(p/p_i) = −`inv_scale_height_per_m` · (h − h_i) · [1 − `half_beta_per_m` · (h + h_i)].
    Isothermal {
        inv_scale_height_per_m: f64,
        half_beta_per_m: f64,
    },
}

/// One layer of a piecewise-linear temperature profile.
///
/// The formulas are `docs/model.md` §4 (thesis eqs 4.39–4.41, corrected) with gravity
/// g = g0 (1 − β h). With β = 0 and h the geopotential altitude they are exactly the USSA-76
/// hydrostatic formulas (eqs 33a, 33b), so both models share this type.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layer {
    /// Base height h_i, m (geometric for the thesis, geopotential for USSA-76).
    base_m: f64,
    /// Base temperature T_i, K.
    base_temperature_k: f64,
    /// Lapse rate a_i, K/m.
    lapse_k_m: f64,
    /// Specific gas constant R_i, J/(kg·K).
    gas_constant_j_kg_k: f64,
    /// Base pressure p_i, Pa.
    base_pressure_pa: f64,
    /// Mean molar mass R_univ / R_i, kg/mol (the thesis model's; computed once here rather
    /// than divided out on every evaluation).
    molar_mass_kg_mol: f64,
    profile: Profile,
}

impl Layer {
    /// Builds a layer; `lapse_k_m == 0` selects the isothermal formula.
    fn new(
        base_m: f64,
        base_temperature_k: f64,
        lapse_k_m: f64,
        gas_constant_j_kg_k: f64,
        base_pressure_pa: f64,
        beta_per_m: f64,
    ) -> Self {
        let profile = if lapse_k_m.abs() > 0.0 {
            let g_over_ar = G0_M_S2 / (lapse_k_m * gas_constant_j_kg_k);
            Profile::Gradient {
                exponent: -g_over_ar
                    * (1.0 + beta_per_m * (base_temperature_k / lapse_k_m - base_m)),
                linear_per_m: beta_per_m * g_over_ar,
            }
        } else {
            Profile::Isothermal {
                inv_scale_height_per_m: G0_M_S2 / (gas_constant_j_kg_k * base_temperature_k),
                half_beta_per_m: 0.5 * beta_per_m,
            }
        };
        Self {
            base_m,
            base_temperature_k,
            lapse_k_m,
            gas_constant_j_kg_k,
            base_pressure_pa,
            molar_mass_kg_mol: R_UNIVERSAL_J_MOL_K / gas_constant_j_kg_k,
            profile,
        }
    }

    /// Temperature at height `h_m` of this layer's coordinate, K (as [`Layer::evaluate`]).
    #[inline]
    fn temperature_k(&self, h_m: f64) -> f64 {
        self.base_temperature_k + self.lapse_k_m * (h_m - self.base_m)
    }

    /// Temperature (K) and pressure (Pa) at height `h_m` of this layer's coordinate.
    #[inline]
    fn evaluate(&self, h_m: f64) -> (f64, f64) {
        let dh_m = h_m - self.base_m;
        let temperature_k = self.base_temperature_k + self.lapse_k_m * dh_m;
        let ln_ratio = match self.profile {
            Profile::Gradient {
                exponent,
                linear_per_m,
            } => {
                exponent * (self.lapse_k_m * dh_m / self.base_temperature_k).ln_1p()
                    + linear_per_m * dh_m
            }
            Profile::Isothermal {
                inv_scale_height_per_m,
                half_beta_per_m,
            } => -inv_scale_height_per_m * dh_m * (1.0 - half_beta_per_m * (h_m + self.base_m)),
        };
        (temperature_k, self.base_pressure_pa * ln_ratio.exp())
    }
}

/// Index of the layer containing `h_m`: the last whose base is ≤ `h_m`, or the first layer for
/// heights below it (and for NaN).
///
/// A plain scan from the ground up, not a binary search: an ascent spends most of its
/// evaluations in the lowest layers, where the scan stops after one or two well-predicted
/// compares, while the branchless `partition_point` puts all its compares on the RHS critical
/// path (issue 13's profile: 39 % of cycles in the atmosphere). Same index for every input.
#[inline]
fn layer_index(layers: &[Layer], h_m: f64) -> usize {
    let mut i = 0;
    while i + 1 < layers.len() && layers[i + 1].base_m <= h_m {
        i += 1;
    }
    i
}

/// Chains base pressures from p₁ = 101 325 Pa: each p_{i+1} is layer i's formula at h_{i+1}, so
/// pressure is continuous.
fn chain_layers<const N: usize>(bases: [(f64, f64, f64, f64); N], beta_per_m: f64) -> [Layer; N] {
    let mut layers = [Layer::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0); N];
    let mut base_pressure_pa = SEA_LEVEL_PRESSURE_PA;
    for (i, &(base_m, base_temperature_k, lapse_k_m, gas_constant_j_kg_k)) in
        bases.iter().enumerate()
    {
        if i > 0 {
            base_pressure_pa = layers[i - 1].evaluate(base_m).1;
        }
        layers[i] = Layer::new(
            base_m,
            base_temperature_k,
            lapse_k_m,
            gas_constant_j_kg_k,
            base_pressure_pa,
            beta_per_m,
        );
    }
    layers
}

/// The thesis's 21-layer atmosphere (Tewari 2007, thesis §4.5, tables 4.9–4.12), as restated in
/// `docs/model.md` §4; altitude is geometric, in m above the sphere of radius R_E.
///
/// - Layer i: T = T_i + a_i (h − h_i) with h_i, T_i, R_i, a_i exactly as printed; gravity
///   g0 (1 − β h), β = 2 / R_E; ρ = p / (R_i T); a_s = √(γ R_i T); M = R_univ / R_i.
/// - p₁ = 101 325 Pa and each base pressure is the layer below evaluated at its top, so pressure
///   is continuous. The isothermal formula uses `(h + h_i)` (the integral of g0 (1 − β h)),
///   not the printed `(h − h_i)` of eq 4.41.
/// - The printed T_i are kept even where they do not continue the lapse rate below, so T and ρ
///   jump at most layer bases: by 0.1–1.1 K at 11.02, 32.16, 47.35, 71.80 and 86 km, and by up
///   to 275 K in the thermosphere (at 400 km, 1762.1 K from below against the printed 1487.4 K).
///   Density therefore rises across the bases at 32.16, 47.35, 100, 110, 150, 160, 400, 500,
///   600 and 700 km (by up to 8.9 %, at 500 km), is continuous at 20.06 and 51.41 km and falls
///   across the other bases; inside each layer it decreases strictly.
/// - Valid 0–2000 km; the top layer (≥ 700 km) is isothermal at 1507.6 K. Below 0 the first
///   layer is extended down to −5 km (the state at −5 km is returned below that). Above 2000 km,
///   where the linearised gravity would soon make pressure grow again (its minimum is at
///   R_E / 2 ≈ 3189 km), the top layer continues isothermal under inverse-square gravity
///   g0 (R_E / r)², with pressure continuous at 2000 km: density keeps falling towards a floor
///   about e⁻⁶¹ below its 2000 km value and stays positive and finite.
#[derive(Clone, Debug)]
pub struct ThesisAtmosphere {
    layers: [Layer; THESIS_LAYER_COUNT],
    /// Pressure at the 2000 km ceiling, Pa.
    ceiling_pressure_pa: f64,
    /// g0 R_E² / (R T) of the top layer, m: the inverse-square isothermal coefficient.
    top_gravity_length_m: f64,
}

impl ThesisAtmosphere {
    /// Builds the model, chaining the 21 base pressures once.
    pub fn new() -> Self {
        let beta_per_m = 2.0 / R_EARTH_M;
        let layers = chain_layers(
            THESIS_TABLE.map(|r| {
                (
                    r.base_km * 1e3,
                    r.base_temperature_k,
                    r.lapse_k_km * 1e-3,
                    r.gas_constant_j_kg_k,
                )
            }),
            beta_per_m,
        );
        let top = &layers[THESIS_LAYER_COUNT - 1];
        let ceiling_pressure_pa = top.evaluate(THESIS_CEILING_M).1;
        let top_gravity_length_m =
            G0_M_S2 * R_EARTH_M * R_EARTH_M / (top.gas_constant_j_kg_k * top.base_temperature_k);
        Self {
            layers,
            ceiling_pressure_pa,
            top_gravity_length_m,
        }
    }

    /// The state at geometric altitude `altitude_m` (m above the sphere of radius R_E).
    ///
    /// Allocation-free and panic-free; finite for every finite altitude (and for +∞); NaN in
    /// gives NaN out.
    #[inline(always)]
    pub fn at(&self, altitude_m: f64) -> AtmState {
        let h_m = if altitude_m < ALTITUDE_FLOOR_M {
            ALTITUDE_FLOOR_M
        } else {
            altitude_m
        };
        let layer = &self.layers[layer_index(&self.layers, h_m)];
        let (temperature_k, pressure_pa) = if h_m > THESIS_CEILING_M {
            let inv_r_ceiling = 1.0 / (R_EARTH_M + THESIS_CEILING_M);
            let inv_r = 1.0 / (R_EARTH_M + h_m);
            let ln_ratio = -self.top_gravity_length_m * (inv_r_ceiling - inv_r);
            (
                layer.base_temperature_k,
                self.ceiling_pressure_pa * ln_ratio.exp(),
            )
        } else {
            layer.evaluate(h_m)
        };
        AtmState::new(
            temperature_k,
            pressure_pa,
            layer.gas_constant_j_kg_k,
            layer.molar_mass_kg_mol,
        )
    }
}

impl ThesisAtmosphere {
    /// The speed of sound at `altitude_m`, m/s: `at(altitude_m).speed_of_sound_m_s` bit for
    /// bit, without the pressure (no `ln_1p`, no `exp`) — what a Mach number needs.
    #[inline]
    pub fn speed_of_sound_m_s(&self, altitude_m: f64) -> f64 {
        let h_m = if altitude_m < ALTITUDE_FLOOR_M {
            ALTITUDE_FLOOR_M
        } else {
            altitude_m
        };
        let layer = &self.layers[layer_index(&self.layers, h_m)];
        let temperature_k = if h_m > THESIS_CEILING_M {
            layer.base_temperature_k
        } else {
            layer.temperature_k(h_m)
        };
        sound_speed_m_s(layer.gas_constant_j_kg_k, temperature_k)
    }
}

impl Default for ThesisAtmosphere {
    fn default() -> Self {
        Self::new()
    }
}

/// U.S. Standard Atmosphere 1976 (NOAA/NASA/USAF), 0–86 km, thesis layers above; altitude is
/// geometric, in m.
///
/// - Below 86 km, faithful to the standard: geometric altitude Z → geopotential
///   H = r₀ Z / (r₀ + Z) with r₀ = 6 356 766 m; the seven layers of Table 4 (base H_b, lapse
///   L_b, T_M0 = 288.15 K); R* = 8314.32 J/(kmol·K), M₀ = 28.9644 kg/kmol, g0 = 9.80665 m/s²;
///   base pressures chained from 101 325 Pa by the hydrostatic formulas (eqs 33a, 33b).
/// - Between 80 and 86 km the molar-mass ratio M/M₀ of Table 8 (linear between its 0.5 km
///   entries) gives the kinetic temperature T = T_M M/M₀ and M = M₀ M/M₀; pressure, density and
///   speed of sound depend on T_M / M only and are unaffected, as in the standard.
/// - The gas constant is R* / M and the molar mass M (the standard's values, which differ from
///   the CODATA R_univ / R by 1.7e-5).
/// - From 86 km up, the state is the thesis model's ([`ThesisAtmosphere`]): the standard's
///   upper atmosphere (diffusive species, 86–1000 km) is not implemented. At the hand-over
///   density drops by 0.89 % (6.958e-6 → 6.896e-6 kg/m³) and pressure by 0.90 %; see
///   `docs/atmosphere.md`.
/// - Below 0 the first layer is extended to −5 km (the standard's tables start there); below
///   that the state at −5 km is returned.
#[derive(Clone, Debug)]
pub struct Ussa76 {
    layers: [Layer; 7],
    upper: ThesisAtmosphere,
}

impl Ussa76 {
    /// Builds the model, chaining the seven base pressures once.
    pub fn new() -> Self {
        let gas_constant_j_kg_k = USSA76_R_STAR_J_KMOL_K / USSA76_M0_KG_KMOL;
        let mut bases = [(0.0, 0.0, 0.0, 0.0); 7];
        let mut base_temperature_k = USSA76_T0_K;
        for (i, &(base_km, lapse_k_km)) in USSA76_TABLE.iter().enumerate() {
            if i > 0 {
                let (previous_km, previous_lapse_k_km) = USSA76_TABLE[i - 1];
                base_temperature_k += previous_lapse_k_km * (base_km - previous_km);
            }
            bases[i] = (
                base_km * 1e3,
                base_temperature_k,
                lapse_k_km * 1e-3,
                gas_constant_j_kg_k,
            );
        }
        Self {
            layers: chain_layers(bases, 0.0),
            upper: ThesisAtmosphere::new(),
        }
    }

    /// The state at geometric altitude `altitude_m` (m).
    ///
    /// Allocation-free and panic-free; finite for every finite altitude (and for +∞); NaN in
    /// gives NaN out.
    #[inline]
    pub fn at(&self, altitude_m: f64) -> AtmState {
        if altitude_m >= USSA76_TOP_M {
            return self.upper.at(altitude_m);
        }
        let (z_m, h_m, layer) = self.locate(altitude_m);
        let (molecular_temperature_k, pressure_pa) = layer.evaluate(h_m);
        let ratio = molar_mass_ratio(z_m);
        let molar_mass_kg_kmol = USSA76_M0_KG_KMOL * ratio;
        AtmState::new(
            molecular_temperature_k * ratio,
            pressure_pa,
            USSA76_R_STAR_J_KMOL_K / molar_mass_kg_kmol,
            molar_mass_kg_kmol * 1e-3,
        )
    }
}

impl Ussa76 {
    /// Below 86 km: the geometric altitude `altitude_m` floored ([`ALTITUDE_FLOOR_M`]), its
    /// geopotential altitude and the layer holding it.
    #[inline]
    fn locate(&self, altitude_m: f64) -> (f64, f64, &Layer) {
        let z_m = if altitude_m < ALTITUDE_FLOOR_M {
            ALTITUDE_FLOOR_M
        } else {
            altitude_m
        };
        let h_m = USSA76_R0_M * z_m / (USSA76_R0_M + z_m);
        (z_m, h_m, &self.layers[layer_index(&self.layers, h_m)])
    }

    /// The speed of sound at `altitude_m`, m/s: `at(altitude_m).speed_of_sound_m_s` bit for
    /// bit, without the pressure.
    #[inline]
    pub fn speed_of_sound_m_s(&self, altitude_m: f64) -> f64 {
        if altitude_m >= USSA76_TOP_M {
            return self.upper.speed_of_sound_m_s(altitude_m);
        }
        let (z_m, h_m, layer) = self.locate(altitude_m);
        let ratio = molar_mass_ratio(z_m);
        let molar_mass_kg_kmol = USSA76_M0_KG_KMOL * ratio;
        sound_speed_m_s(
            USSA76_R_STAR_J_KMOL_K / molar_mass_kg_kmol,
            layer.temperature_k(h_m) * ratio,
        )
    }
}

impl Default for Ussa76 {
    fn default() -> Self {
        Self::new()
    }
}

/// USSA-76 M/M₀ at geometric altitude `z_m` < 86 km (Table 8, linear between entries).
#[inline]
fn molar_mass_ratio(z_m: f64) -> f64 {
    if z_m <= USSA76_MOLAR_RATIO_START_M || z_m.is_nan() {
        return 1.0;
    }
    let x = (z_m - USSA76_MOLAR_RATIO_START_M) / USSA76_MOLAR_RATIO_STEP_M;
    let last = USSA76_MOLAR_RATIO.len() - 2;
    // `x` is in (0, 12) for z < 86 km; the cast saturates and `min` keeps the index in range.
    let i = (x as usize).min(last);
    let fraction = x - i as f64;
    USSA76_MOLAR_RATIO[i] + (USSA76_MOLAR_RATIO[i + 1] - USSA76_MOLAR_RATIO[i]) * fraction
}

/// The atmosphere a mission flies through, chosen per mission.
// Built once per mission and shared by reference: 450 bytes of padding in the smaller variant
// cost nothing, while boxing `Ussa76` would add a pointer chase to every `at` call.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AtmosphereModel {
    /// The thesis's 21-layer model (Tewari 2007), valid 0–2000 km.
    Thesis(ThesisAtmosphere),
    /// U.S. Standard Atmosphere 1976, 0–86 km, thesis layers above.
    Ussa76(Ussa76),
    /// No air at all (zero pressure and density, so zero drag): for analytic checks. The
    /// temperature and gas constant of sea level are kept so that Mach numbers stay finite.
    Vacuum,
}

/// Sea-level temperature kept by [`AtmosphereModel::Vacuum`], K (USSA-76 T0).
const VACUUM_NOMINAL_TEMPERATURE_K: f64 = 288.15;
/// Gas constant kept by [`AtmosphereModel::Vacuum`], J/(kg·K) (thesis table 4.9, layer 1).
const VACUUM_NOMINAL_GAS_CONSTANT_J_KG_K: f64 = 287.0;

impl AtmosphereModel {
    /// The thesis's 21-layer model ([`ThesisAtmosphere`]); precomputes the base pressures once.
    pub fn thesis() -> Self {
        Self::Thesis(ThesisAtmosphere::new())
    }

    /// USSA-76 below 86 km, thesis layers above ([`Ussa76`]).
    pub fn ussa76() -> Self {
        Self::Ussa76(Ussa76::new())
    }

    /// The speed of sound at `altitude_m`, m/s: `at(altitude_m).speed_of_sound_m_s` bit for
    /// bit, at the cost of the temperature alone (the Mach band-edge events need no more).
    #[inline]
    pub fn speed_of_sound_m_s(&self, altitude_m: f64) -> f64 {
        match self {
            Self::Thesis(model) => model.speed_of_sound_m_s(altitude_m),
            Self::Ussa76(model) => model.speed_of_sound_m_s(altitude_m),
            Self::Vacuum => sound_speed_m_s(
                VACUUM_NOMINAL_GAS_CONSTANT_J_KG_K,
                VACUUM_NOMINAL_TEMPERATURE_K,
            ),
        }
    }

    /// The state at geometric altitude `altitude_m` in m above the spherical Earth of radius
    /// R_E (altitude = |r| − R_E).
    ///
    /// Hot path: allocation-free, panic-free, finite for every finite altitude.
    #[inline]
    pub fn at(&self, altitude_m: f64) -> AtmState {
        match self {
            Self::Thesis(model) => model.at(altitude_m),
            Self::Ussa76(model) => model.at(altitude_m),
            Self::Vacuum => AtmState {
                temperature_k: VACUUM_NOMINAL_TEMPERATURE_K,
                pressure_pa: 0.0,
                density_kg_m3: 0.0,
                speed_of_sound_m_s: (GAMMA_AIR
                    * VACUUM_NOMINAL_GAS_CONSTANT_J_KG_K
                    * VACUUM_NOMINAL_TEMPERATURE_K)
                    .sqrt(),
                gas_constant_j_kg_k: VACUUM_NOMINAL_GAS_CONSTANT_J_KG_K,
                molar_mass_kg_mol: R_UNIVERSAL_J_MOL_K / VACUUM_NOMINAL_GAS_CONSTANT_J_KG_K,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Asserts |actual − expected| ≤ tol · |expected|, printing all three.
    fn assert_rel(actual: f64, expected: f64, tol: f64, what: &str) {
        let err = ((actual - expected) / expected).abs();
        assert!(
            err <= tol,
            "{what}: expected {expected:e}, got {actual:e}, relative error {err:e} > {tol:e}"
        );
    }

    /// Asserts |actual − expected| ≤ tol, printing all three.
    fn assert_abs(actual: f64, expected: f64, tol: f64, what: &str) {
        let err = (actual - expected).abs();
        assert!(
            err <= tol,
            "{what}: expected {expected}, got {actual}, error {err:e} > {tol:e}"
        );
    }

    /// The largest f64 below a positive `x`.
    fn just_below(x: f64) -> f64 {
        f64::from_bits(x.to_bits() - 1)
    }

    /// Base altitudes of the thesis layers, m.
    fn thesis_bases_m() -> Vec<f64> {
        THESIS_TABLE.iter().map(|r| r.base_km * 1e3).collect()
    }

    // Thesis hand derivations: β = 2/R_E = 2/6 378 137 m = 3.135712e-7 1/m, g0 = 9.80665 m/s²;
    // arithmetic evaluated in double precision, intermediates shown to 7 digits. The
    // tolerance 1e-9 covers the digits written for the expected values.
    const HAND_TOL: f64 = 1e-9;

    /// The layer scan agrees with a binary search (`partition_point`, the independent method)
    /// at every base, just below and above it, between bases, far outside and for NaN.
    #[test]
    fn layer_scan_equals_binary_search() {
        let m = ThesisAtmosphere::new();
        let by_search = |h: f64| {
            m.layers
                .partition_point(|l| l.base_m <= h)
                .saturating_sub(1)
        };
        let mut hs = vec![f64::NAN, f64::NEG_INFINITY, f64::INFINITY, -1e9, 1e12];
        for l in &m.layers {
            let below = if l.base_m > 0.0 {
                just_below(l.base_m)
            } else {
                -1.0
            };
            hs.extend([l.base_m, below, l.base_m + 0.5, l.base_m + 1e4]);
        }
        for h in hs {
            assert_eq!(layer_index(&m.layers, h), by_search(h), "h = {h}");
        }
    }

    #[test]
    fn xval_thesis_hand_troposphere_5_km() {
        // Oracle: table 4.9 + eq 4.40 by hand. Layer 1: h_1 = 0, T_1 = 288.15 K, R = 287.0,
        // a = −6.5e-3 K/m. T = 288.15 − 6.5·5 = 255.65 K. g0/(aR) = 9.80665/(−6.5e-3·287)
        // = −5.256848; T_1/a = −44 330.77 m; exponent n = 5.256848·(1 + β·(−44 330.77 − 0))
        // = 5.183773; base 1 − 6.5e-3·5000/288.15 = 0.8872115 → base^n = 0.5377552;
        // exp(β·g0/(aR)·5000) = exp(−1.648396e-6·5000) = 0.9917919;
        // p = 101 325 · 0.5377552 · 0.9917919 = 54 040.805 07 Pa;
        // ρ = p/(287·255.65) = 0.736 536 233 4 kg/m³; a_s = √(1.4·287·255.65) = 320.499 875 2 m/s.
        let s = ThesisAtmosphere::new().at(5_000.0);
        assert_abs(s.temperature_k, 255.65, 1e-9, "T(5 km)");
        assert_rel(s.pressure_pa, 54_040.805_07, HAND_TOL, "p(5 km)");
        assert_rel(s.density_kg_m3, 0.736_536_233_4, HAND_TOL, "ρ(5 km)");
        assert_rel(s.speed_of_sound_m_s, 320.499_875_2, HAND_TOL, "a_s(5 km)");
        assert_rel(s.gas_constant_j_kg_k, 287.0, 1e-15, "R(5 km)");
        // M = R_univ/R = 8.314 462 618/287.0 = 0.028 970 253 kg/mol.
        assert_rel(s.molar_mass_kg_mol, 0.028_970_253_02, HAND_TOL, "M(5 km)");
    }

    #[test]
    fn xval_model_md_thesis_22619_pa_at_11_km_geopotential() {
        // Oracle: docs/model.md §4 ("22 619 Pa" at 11 km geopotential), the layer-2 base h_2 =
        // 11.0191 km geometric (11 km geopotential); by hand: base 1 − 6.5e-3·11 019.1/288.15
        // = 0.7514345 → ^5.183773 = 0.2273253; exp(−1.648396e-6·11 019.1) = 0.9820001;
        // p = 101 325·0.2273253·0.9820001 = 22 619.13 Pa. docs/model.md prints 5 significant
        // digits, so ±0.5 Pa is its rounding. (At 11.000 km the thesis model gives 22 687 Pa.)
        let s = ThesisAtmosphere::new().at(11_019.1);
        assert_abs(
            s.pressure_pa,
            22_619.0,
            0.5,
            "p(11.0191 km) vs docs/model.md §4",
        );
        assert_rel(
            s.pressure_pa,
            22_619.129_80,
            HAND_TOL,
            "p(11.0191 km) by hand",
        );
    }

    #[test]
    fn xval_thesis_hand_isothermal_15_km() {
        // Oracle: table 4.10 + eq 4.41 corrected to (h + h_i), by hand. Layer 2: h_2 = 11 019.1 m,
        // T = 216.65 K, R = 287.0, p_2 = 22 619.130 Pa (previous test).
        // g0/(R T) = 9.80665/(287·216.65) = 1.577176e-4 1/m; h − h_2 = 3980.9 m;
        // 1 − β(15 000 + 11 019.1)/2 = 0.9959206; exponent −1.577176e-4·3980.9·0.9959206
        // = −0.6252966; p = 22 619.130·e^−0.6252966 = 12 103.557 40 Pa;
        // ρ = p/(287·216.65) = 0.194 658 083 8 kg/m³.
        let s = ThesisAtmosphere::new().at(15_000.0);
        assert_abs(s.temperature_k, 216.65, 1e-12, "T(15 km)");
        assert_rel(s.pressure_pa, 12_103.557_40, HAND_TOL, "p(15 km)");
        assert_rel(s.density_kg_m3, 0.194_658_083_8, HAND_TOL, "ρ(15 km)");
    }

    #[test]
    fn xval_thesis_hand_thermosphere_200_km_over_190_km() {
        // Oracle: table 4.12 + eq 4.40 by hand, across layer 15 only (h_15 = 190 km,
        // T = 1205.4 K, R = 336.68, a = 5e-3 K/m). T(200 km) = 1205.4 + 5·10 = 1255.4 K.
        // g0/(aR) = 9.80665/(5e-3·336.68) = 5.825502; T/a − h_i = 241 080 − 190 000 = 51 080 m;
        // n = −5.825502·(1 + β·51 080) = −5.825502·1.016017 = −5.918810;
        // base 1 + 50/1205.4 = 1.041480 → base^n = 0.7861899;
        // exp(β·5.825502·10 000) = exp(0.01826710) = 1.018435;
        // p(200)/p(190) = 0.7861899·1.018435 = 0.800 683 262 9; ρ = p/(336.68·1255.4).
        let m = ThesisAtmosphere::new();
        let (base, s) = (m.at(190e3), m.at(200e3));
        assert_abs(s.temperature_k, 1255.4, 1e-9, "T(200 km)");
        assert_rel(
            s.pressure_pa / base.pressure_pa,
            0.800_683_262_9,
            HAND_TOL,
            "p(200 km)/p(190 km)",
        );
        assert_rel(
            s.density_kg_m3,
            s.pressure_pa / (336.68 * 1255.4),
            1e-14,
            "ρ(200 km) = p/(R T)",
        );
    }

    #[test]
    fn xval_thesis_hand_top_isothermal_1000_km_over_700_km() {
        // Oracle: table 4.12 + eq 4.41 corrected, by hand, across layer 21 (h_21 = 700 km,
        // T = 1507.6 K, R = 514.08). g0/(R T) = 9.80665/(514.08·1507.6) = 1.265330e-5 1/m;
        // 1 − β(1000 + 700)e3/2 = 0.7334645; exponent −1.265330e-5·3e5·0.7334645 = −2.784224;
        // p(1000)/p(700) = e^−2.784224 = 0.061 777 004 21.
        let m = ThesisAtmosphere::new();
        let (base, s) = (m.at(700e3), m.at(1000e3));
        assert_abs(s.temperature_k, 1507.6, 1e-12, "T(1000 km)");
        assert_rel(
            s.pressure_pa / base.pressure_pa,
            0.061_777_004_21,
            HAND_TOL,
            "p(1000 km)/p(700 km)",
        );
    }

    #[test]
    fn xval_thesis_base_pressures_independent_chain() {
        // Oracle: an independent Python evaluation of docs/model.md §4's chain (the script is in
        // docs/atmosphere.md), not this code's output; p_i in Pa at h_i of tables 4.9–4.12, to 13
        // significant digits (tolerance 1e-12).
        const EXPECTED_PA: [f64; 21] = [
            1.013250000000e5,
            2.261912979713e4,
            5.470387469060e3,
            8.673656414761e2,
            1.110105416183e2,
            6.699979744994e1,
            3.934489116653e0,
            3.700079617807e-1,
            3.568187998694e-2,
            8.734778341614e-3,
            3.003565845345e-3,
            6.562046136932e-4,
            4.813759545068e-4,
            3.650212327735e-4,
            2.233828488389e-4,
            9.686865420646e-5,
            2.984286918462e-5,
            7.997972214378e-6,
            2.591707072792e-6,
            9.210192505318e-7,
            3.479119127290e-7,
        ];
        let m = ThesisAtmosphere::new();
        for (h_m, expected) in thesis_bases_m().into_iter().zip(EXPECTED_PA) {
            assert_rel(
                m.at(h_m).pressure_pa,
                expected,
                1e-12,
                &format!("p({h_m} m)"),
            );
        }
    }

    #[test]
    fn analytic_thesis_pressure_continuous_at_every_base() {
        // Oracle: continuity by construction (docs/model.md §4); one ulp below each base is in the
        // layer below, and dp/p over one ulp (< 2e-10 m) is < 1e-14.
        let m = ThesisAtmosphere::new();
        for h_m in thesis_bases_m().into_iter().skip(1) {
            let (below, at) = (m.at(just_below(h_m)), m.at(h_m));
            assert_rel(
                below.pressure_pa,
                at.pressure_pa,
                1e-12,
                &format!("p at {h_m} m"),
            );
        }
    }

    #[test]
    fn analytic_thesis_pressure_decreasing_density_positive_0_to_2000_km() {
        // Oracle: hydrostatics (dp/dh = −ρ g < 0 while 1 − βh > 0, i.e. below 3189 km).
        let m = ThesisAtmosphere::new();
        let mut previous = m.at(0.0);
        for k in 1..=20_000 {
            let s = m.at(f64::from(k) * 100.0);
            assert!(
                s.density_kg_m3 > 0.0,
                "ρ({} m) = {}",
                k * 100,
                s.density_kg_m3
            );
            assert!(
                s.pressure_pa < previous.pressure_pa,
                "p not decreasing at {} m",
                k * 100
            );
            previous = s;
        }
    }

    #[test]
    fn analytic_thesis_density_decreasing_within_each_layer() {
        // Oracle: dρ/dh = −(ρ/T)(g/R + a) < 0 in every layer: a ≥ 0, or (layers 1, 6, 7)
        // a ≥ −6.5e-3 K/m against g/R ≥ 0.034 K/m.
        let m = ThesisAtmosphere::new();
        let mut previous = (0, m.at(0.0));
        for k in 1..=20_000 {
            let h_m = f64::from(k) * 100.0;
            let layer = layer_index(&m.layers, h_m);
            let s = m.at(h_m);
            if layer == previous.0 {
                assert!(
                    s.density_kg_m3 < previous.1.density_kg_m3,
                    "ρ not decreasing at {h_m} m in layer {}",
                    layer + 1
                );
            }
            previous = (layer, s);
        }
    }

    #[test]
    fn xval_thesis_density_jumps_at_bases_are_the_printed_temperature_steps() {
        // Oracle: tables 4.9–4.12 by hand: with p continuous, ρ⁺/ρ⁻ = (R_{i−1} T⁻)/(R_i T_i),
        // T⁻ = T_{i−1} + a_{i−1}(h_i − h_{i−1}); e.g. at 500 km T⁻ = 1487.4 + 2.6·100 = 1747.4 K,
        // ρ⁺/ρ⁻ = 463.36·1747.4/(493.63·1506.1) = 1.0891. Density is therefore NOT monotone:
        // it rises across exactly these bases (km), and falls across the others.
        const RISES_KM: [f64; 10] = [
            32.1619, 47.3501, 100.0, 110.0, 150.0, 160.0, 400.0, 500.0, 600.0, 700.0,
        ];
        let m = ThesisAtmosphere::new();
        let mut rises = Vec::new();
        let mut largest_rise: f64 = 0.0;
        for i in 1..THESIS_LAYER_COUNT {
            let (lo, hi) = (&THESIS_TABLE[i - 1], &THESIS_TABLE[i]);
            let t_below_k = lo.base_temperature_k + lo.lapse_k_km * (hi.base_km - lo.base_km);
            let expected = (lo.gas_constant_j_kg_k * t_below_k)
                / (hi.gas_constant_j_kg_k * hi.base_temperature_k);
            let h_m = hi.base_km * 1e3;
            let ratio = m.at(h_m).density_kg_m3 / m.at(just_below(h_m)).density_kg_m3;
            assert_rel(
                ratio,
                expected,
                1e-12,
                &format!("ρ⁺/ρ⁻ at {} km", hi.base_km),
            );
            if ratio > 1.0 {
                rises.push(hi.base_km);
                largest_rise = largest_rise.max(ratio - 1.0);
            }
        }
        assert_eq!(
            rises.len(),
            RISES_KM.len(),
            "bases where ρ rises: {rises:?}"
        );
        for (got, want) in rises.iter().zip(RISES_KM) {
            assert_abs(*got, want, 1e-9, "base where ρ rises (km)");
        }
        // The largest rise, 8.91 % at 500 km (hand value above), stated in the doc comment.
        assert_abs(largest_rise, 0.0891, 5e-4, "largest density rise");
    }

    #[test]
    fn analytic_thesis_above_ceiling_continuous_and_decreasing() {
        // Oracle: isothermal hydrostatics under g0 (R_E/r)²: p(r)/p_c =
        // exp(−g0 R_E²/(R T) (1/r_c − 1/r)); the limit is e^−61.43899 (g0 R_E²/(R T r_c) by hand:
        // 9.80665·6 378 137²/(514.08·1507.6·8 378 137) = 61.438 990 026).
        let m = ThesisAtmosphere::new();
        let c = m.at(THESIS_CEILING_M);
        let above = m.at(THESIS_CEILING_M * (1.0 + f64::EPSILON));
        assert_rel(
            above.pressure_pa,
            c.pressure_pa,
            1e-12,
            "p continuous at 2000 km",
        );
        assert_rel(
            m.at(f64::INFINITY).pressure_pa / c.pressure_pa,
            (-61.438_990_026_33_f64).exp(),
            1e-9,
            "p(∞)/p(2000 km)",
        );
        let mut previous = c;
        for k in 1..=1000 {
            let s = m.at(THESIS_CEILING_M + f64::from(k) * 1e5);
            assert!(s.density_kg_m3 > 0.0 && s.density_kg_m3 < previous.density_kg_m3);
            assert_abs(s.temperature_k, 1507.6, 1e-12, "T above 2000 km");
            previous = s;
        }
    }

    /// USSA-76 Table I (geometric altitude), as printed: Z (km), T (K), p (Pa), ρ (kg/m³).
    /// p and ρ carry 5 significant digits (4 for ρ at 86 km), T 3 decimals (2 at 86 km).
    const USSA76_TABLE_I: [(f64, f64, f64, f64); 14] = [
        (0.0, 288.150, 1.013_25e5, 1.2250),
        (1.0, 281.651, 8.9876e4, 1.1117),
        (5.0, 255.676, 5.4048e4, 7.3643e-1),
        (10.0, 223.252, 2.6500e4, 4.1351e-1),
        (11.0, 216.774, 2.2700e4, 3.6480e-1),
        (20.0, 216.650, 5.5293e3, 8.8910e-2),
        (30.0, 226.509, 1.1970e3, 1.8410e-2),
        (32.0, 228.490, 8.8906e2, 1.3555e-2),
        (40.0, 250.350, 2.8714e2, 3.9957e-3),
        (50.0, 270.650, 7.9779e1, 1.0269e-3),
        (60.0, 247.021, 2.1958e1, 3.0968e-4),
        (70.0, 219.585, 5.2209, 8.2829e-5),
        (80.0, 198.639, 1.0524, 1.8458e-5),
        (86.0 - 1e-9, 186.87, 3.7338e-1, 6.958e-6),
    ];

    #[test]
    fn xval_ussa76_table_i_geometric() {
        // Oracle: U.S. Standard Atmosphere 1976 (NOAA/NASA/USAF), Table I. Tolerances: 1e-4
        // relative for the 5-digit p and ρ (half a unit of the last digit is ≤ 7e-5, and the
        // standard's own 1976 computation differs from exact arithmetic by a fraction of a unit),
        // 0.01 K for T. 86 km is read just below the hand-over (the USSA-76 side).
        let m = Ussa76::new();
        for (z_km, t_k, p_pa, rho) in USSA76_TABLE_I {
            let s = m.at(z_km * 1e3);
            assert_abs(s.temperature_k, t_k, 0.01, &format!("T({z_km} km)"));
            assert_rel(s.pressure_pa, p_pa, 1e-4, &format!("p({z_km} km)"));
            assert_rel(s.density_kg_m3, rho, 1e-4, &format!("ρ({z_km} km)"));
        }
    }

    #[test]
    fn xval_ussa76_table_4_base_pressures() {
        // Oracle: U.S. Standard Atmosphere 1976, Table 4: P_b at H_b = 0, 11, 20, 32, 47, 51,
        // 71 km′ (7 significant digits printed; 1e-6 relative).
        const EXPECTED_PA: [f64; 7] = [
            101_325.0, 22_632.06, 5_474.889, 868.0187, 110.9063, 66.938_87, 3.956_420,
        ];
        let m = Ussa76::new();
        for (layer, expected) in m.layers.iter().zip(EXPECTED_PA) {
            assert_rel(
                layer.base_pressure_pa,
                expected,
                1e-6,
                &format!("P_b at {} m′", layer.base_m),
            );
        }
    }

    #[test]
    fn xval_ussa76_molar_mass_ratio_80_to_86_km() {
        // Oracle: U.S. Standard Atmosphere 1976, Table 8 and §1.2.4: T = T_M·M/M₀, and ρ, p,
        // a_s depend on T_M/M only. At 86 km⁻ T_M = 186.946 K, M/M₀ = 0.999579 →
        // T = 186.8673 K, M = 28.9644·0.999579 = 28.952 206 kg/kmol.
        let m = Ussa76::new();
        let s = m.at(just_below(USSA76_TOP_M));
        assert_abs(s.temperature_k, 186.867_3, 1e-4, "T(86 km⁻)");
        assert_rel(s.molar_mass_kg_mol, 0.028_952_206, 1e-7, "M(86 km⁻)");
        // Speed of sound √(γ R* T_M/M₀) = √(1.4·8314.32·186.946/28.9644) = 274.0963 m/s.
        assert_rel(s.speed_of_sound_m_s, 274.096_32, 1e-6, "a_s(86 km⁻)");
        // 83.25 km is halfway between the 83.0 and 83.5 km entries: M/M₀ = 0.999 849 5.
        let t_m = m.layers[6]
            .evaluate(USSA76_R0_M * 83_250.0 / (USSA76_R0_M + 83_250.0))
            .0;
        let s = m.at(83_250.0);
        assert_rel(s.temperature_k, t_m * 0.999_849_5, 1e-12, "T(83.25 km)");
        // Continuity at 80 km, where the correction starts.
        let (below, at) = (m.at(just_below(80e3)), m.at(80e3));
        assert_rel(below.temperature_k, at.temperature_k, 1e-12, "T at 80 km");
    }

    #[test]
    fn ussa76_hands_over_to_thesis_layers_at_86_km() {
        // Oracle: the documented design (USSA-76 0–86 km, thesis layers above) and the two
        // hand-checked sides: USSA-76 Table I ρ(86 km) = 6.958e-6, thesis p_8/(R_8 T_8) =
        // 0.370 008/(287.02·186.946) = 6.8958e-6 kg/m³: a −0.89 % step.
        let (ussa, thesis) = (Ussa76::new(), ThesisAtmosphere::new());
        for z_m in [86e3, 90e3, 150e3, 700e3, 5e6] {
            assert_eq!(
                ussa.at(z_m),
                thesis.at(z_m),
                "USSA-76 above 86 km at {z_m} m"
            );
        }
        let step = ussa.at(86e3).density_kg_m3 / ussa.at(just_below(86e3)).density_kg_m3 - 1.0;
        assert_abs(step, -0.0089, 2e-4, "density step at 86 km");
    }

    #[test]
    fn analytic_ussa76_pressure_continuous_at_every_base() {
        // Oracle: continuity by construction (USSA-76 eqs 33a, 33b chained from P₀).
        let m = Ussa76::new();
        for (h_km, _) in USSA76_TABLE.iter().skip(1) {
            let z_m = USSA76_R0_M * h_km * 1e3 / (USSA76_R0_M - h_km * 1e3);
            let (below, at) = (m.at(just_below(z_m)), m.at(z_m));
            assert_rel(
                below.pressure_pa,
                at.pressure_pa,
                1e-12,
                &format!("p at {z_m} m"),
            );
        }
    }

    #[test]
    fn robust_no_nan_no_panic_minus_1_km_to_1e5_km() {
        // Oracle: the interface contract (finite, positive state for every finite altitude).
        let models = [AtmosphereModel::thesis(), AtmosphereModel::ussa76()];
        let linear = (0..=100_000).map(|k| -1_000.0 + f64::from(k) * 100.0); // −1 … 9999 km
        let logarithmic = (0..=1_000).map(|k| 10f64.powf(3.0 + 5.0 * f64::from(k) / 1000.0)); // 1 km … 1e5 km
        let extremes = [
            -1e300,
            -f64::MAX,
            f64::MAX,
            f64::INFINITY,
            -f64::INFINITY,
            -0.0,
        ];
        for h_m in linear.chain(logarithmic).chain(extremes) {
            for model in &models {
                let s = model.at(h_m);
                for (name, v) in [
                    ("T", s.temperature_k),
                    ("p", s.pressure_pa),
                    ("ρ", s.density_kg_m3),
                    ("a_s", s.speed_of_sound_m_s),
                    ("R", s.gas_constant_j_kg_k),
                    ("M", s.molar_mass_kg_mol),
                ] {
                    assert!(
                        v.is_finite() && v > 0.0,
                        "{name}({h_m} m) = {v} for {model:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn robust_floor_below_minus_5_km_and_nan_propagates() {
        // Oracle: the documented floor (state at −5 km below it) and NaN in, NaN out.
        for model in [AtmosphereModel::thesis(), AtmosphereModel::ussa76()] {
            assert_eq!(model.at(-6e3), model.at(ALTITUDE_FLOOR_M));
            assert!(model.at(f64::NAN).density_kg_m3.is_nan());
        }
    }

    #[test]
    fn speed_of_sound_alone_is_the_full_state_s_bit_for_bit() {
        // Oracle: the full state's √(γ R T). The Mach events use the short path, so any
        // difference in a single bit would change flights; swept through every layer of both
        // models (every 250 m to 3000 km, across the 86 km hand-over and the 2000 km ceiling),
        // below the floor, at the layer bases themselves and at ±∞.
        for model in [
            AtmosphereModel::thesis(),
            AtmosphereModel::ussa76(),
            AtmosphereModel::Vacuum,
        ] {
            let bases = THESIS_TABLE.iter().map(|r| r.base_km * 1e3);
            let sweep = (-40..12_000).map(|i| 250.0 * i as f64);
            for h in sweep
                .chain(bases)
                .chain([f64::INFINITY, f64::NEG_INFINITY, 85_999.9])
            {
                let full = model.at(h).speed_of_sound_m_s;
                let short = model.speed_of_sound_m_s(h);
                assert_eq!(full.to_bits(), short.to_bits(), "{model:?} at {h} m");
            }
            assert!(
                model.speed_of_sound_m_s(f64::NAN).is_nan()
                    == model.at(f64::NAN).speed_of_sound_m_s.is_nan()
            );
        }
    }
}
